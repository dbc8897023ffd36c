// The parts of three.js the pages use, exposed as window.THREE (a classic script, so the
// pages open from a file:// address without modules or a server).
import {
  AmbientLight, BoxGeometry, BufferAttribute, BufferGeometry, Color, CylinderGeometry,
  DirectionalLight, DoubleSide, Fog, Group, HemisphereLight, Line, LineBasicMaterial,
  LineSegments, MathUtils, Mesh, MeshLambertMaterial, MeshStandardMaterial, Object3D,
  PerspectiveCamera, Quaternion, Scene, SphereGeometry, Spherical, Vector3, WebGLRenderer,
  EdgesGeometry, PlaneGeometry, GridHelper, AxesHelper, REVISION,
} from 'three';
window.THREE = {
  AmbientLight, BoxGeometry, BufferAttribute, BufferGeometry, Color, CylinderGeometry,
  DirectionalLight, DoubleSide, Fog, Group, HemisphereLight, Line, LineBasicMaterial,
  LineSegments, MathUtils, Mesh, MeshLambertMaterial, MeshStandardMaterial, Object3D,
  PerspectiveCamera, Quaternion, Scene, SphereGeometry, Spherical, Vector3, WebGLRenderer,
  EdgesGeometry, PlaneGeometry, GridHelper, AxesHelper, REVISION,
};
