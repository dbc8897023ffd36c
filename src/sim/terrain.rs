//! Terrain: an inclined plane of any slope and heading, or the paper's ramp (flat run-up,
//! incline, crest, plateau). The robot always starts at the origin walking along +x;
//! the terrain is turned so the walking direction makes `heading` with the fall line.

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use crate::config::TerrainConfig;

/// Which surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TerrainKind {
    /// One infinite incline through the origin.
    Plane,
    /// Flat run-up, incline, crest, plateau (paper Fig. 6).
    Ramp,
}

impl std::str::FromStr for TerrainKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plane" => Ok(Self::Plane),
            "ramp" => Ok(Self::Ramp),
            other => Err(format!("unknown terrain `{other}`: expected `plane` or `ramp`")),
        }
    }
}

impl std::fmt::Display for TerrainKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Plane => "plane",
            Self::Ramp => "ramp",
        })
    }
}

/// The largest slope magnitude a terrain accepts (deg).
pub const MAX_SLOPE_DEG: f64 = 45.0;

/// A terrain instance.
///
/// Slope α > 0 rises along the walking direction when the heading ψ is 0 (α < 0 falls);
/// ψ = 90° walks across the fall line with the uphill side on the robot's right; ψ = 180°
/// walks straight down. In world coordinates the surface of a plane is
/// z = tan α · (x cos ψ − y sin ψ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terrain {
    /// Plane or ramp.
    pub kind: TerrainKind,
    /// Slope of the incline (rad).
    pub slope_rad: f64,
    /// Walking direction relative to the uphill fall line (rad).
    pub heading_rad: f64,
    /// Ramp: flat run-up length from the start (m).
    pub run_up_m: f64,
    /// Ramp: horizontal length of the incline (m).
    pub incline_m: f64,
}

impl Terrain {
    /// A terrain from its kind, slope and heading (rad) and the ramp geometry in `cfg`.
    pub fn new(kind: TerrainKind, slope_rad: f64, heading_rad: f64, cfg: &TerrainConfig) -> Self {
        Self { kind, slope_rad, heading_rad, run_up_m: cfg.ramp_run_up_m, incline_m: cfg.ramp_incline_m }
    }

    /// Horizontal unit vector pointing uphill (world x, y).
    pub fn uphill(&self) -> (f64, f64) {
        (self.heading_rad.cos(), -self.heading_rad.sin())
    }

    /// Signed distance along the uphill direction of the horizontal point (x, y) (m).
    fn along(&self, x: f64, y: f64) -> f64 {
        let (ux, uy) = self.uphill();
        x * ux + y * uy
    }

    /// The local incline (rad) under horizontal point (x, y): α on the incline, 0 on the
    /// ramp's run-up and plateau.
    pub fn local_slope_rad(&self, x: f64, y: f64) -> f64 {
        match self.kind {
            TerrainKind::Plane => self.slope_rad,
            TerrainKind::Ramp => {
                let s = self.along(x, y);
                if s < self.run_up_m || s >= self.run_up_m + self.incline_m { 0.0 } else { self.slope_rad }
            }
        }
    }

    /// Surface height at horizontal point (x, y) (m).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let s = self.along(x, y);
        let t = self.slope_rad.tan();
        match self.kind {
            TerrainKind::Plane => t * s,
            TerrainKind::Ramp => t * (s - self.run_up_m).clamp(0.0, self.incline_m),
        }
    }

    /// Upward unit normal of the surface at horizontal point (x, y).
    pub fn normal_at(&self, x: f64, y: f64) -> Vector3<f64> {
        let t = self.local_slope_rad(x, y).tan();
        let (ux, uy) = self.uphill();
        Vector3::new(-t * ux, -t * uy, 1.0).normalize()
    }

    /// Height of point `p` above the surface, measured along the local normal (m).
    pub fn height_above(&self, p: &Vector3<f64>) -> f64 {
        let ground = Vector3::new(p.x, p.y, self.height_at(p.x, p.y));
        (p - ground).dot(&self.normal_at(p.x, p.y))
    }

    /// Unit direction of walking on the surface at (x, y): +x projected onto the local
    /// surface along z.
    pub fn walking_direction_at(&self, x: f64, y: f64) -> Vector3<f64> {
        let n = self.normal_at(x, y);
        // The surface tangent whose horizontal part is +x: (1, 0, -n.x / n.z).
        Vector3::new(1.0, 0.0, -n.x / n.z).normalize()
    }

    /// The rotation that lays a body flat on the surface at (x, y) with its x axis along
    /// the walking direction.
    pub fn surface_frame_at(&self, x: f64, y: f64) -> UnitQuaternion<f64> {
        let n = self.normal_at(x, y);
        let fwd = self.walking_direction_at(x, y);
        let left = n.cross(&fwd);
        let m = nalgebra::Matrix3::from_columns(&[fwd, left, n]);
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
    }

    /// Adds the terrain's fixed collider(s) to the world; returns the collider handle.
    pub fn build(&self, world: &mut PhysicsWorld, friction: f64, groups: InteractionGroups) -> ColliderHandle {
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let collider = match self.kind {
            TerrainKind::Plane => {
                let half_thickness = 1.0;
                let n = self.normal_at(0.0, 0.0);
                let rot = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap_or_else(UnitQuaternion::identity);
                let centre = -n * half_thickness;
                ColliderBuilder::cuboid(200.0, 200.0, half_thickness as f32).position(pose_from(centre, rot))
            }
            TerrainKind::Ramp => {
                // The profile along the uphill direction, extruded sideways.
                let (ux, uy) = self.uphill();
                let side = (-uy, ux);
                let profile =
                    [-100.0, self.run_up_m, self.run_up_m + self.incline_m, self.run_up_m + self.incline_m + 100.0];
                let width = 100.0;
                let mut vertices = Vec::new();
                for &s in &profile {
                    for w in [-width, width] {
                        let (x, y) = (s * ux + w * side.0, s * uy + w * side.1);
                        vertices.push(Vector::new(x as f32, y as f32, self.height_at(x, y) as f32));
                    }
                }
                let mut indices = Vec::new();
                for k in 0..profile.len() as u32 - 1 {
                    let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
                    // Counter-clockwise seen from above: normals point up.
                    indices.push([a, c, b]);
                    indices.push([b, c, d]);
                }
                let flags = TriMeshFlags::FIX_INTERNAL_EDGES;
                match ColliderBuilder::trimesh_with_flags(vertices, indices, flags) {
                    Ok(builder) => builder,
                    // The mesh is built from finite numbers above; a failure is a bug.
                    Err(e) => panic!("ramp mesh rejected by rapier: {e:?}"),
                }
            }
        };
        let collider = collider.friction(friction as f32).restitution(0.0).collision_groups(groups);
        world.insert_collider(collider, Some(ground))
    }
}

/// A rapier pose from an f64 translation and rotation.
pub fn pose_from(t: Vector3<f64>, r: UnitQuaternion<f64>) -> Pose {
    let q = r.into_inner();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> TerrainConfig {
        TerrainConfig { friction: 0.8, ramp_run_up_m: 0.4, ramp_incline_m: 1.0 }
    }

    #[test]
    fn plane_rises_along_heading_zero_and_sideways_at_ninety() {
        let up = Terrain::new(TerrainKind::Plane, 10f64.to_radians(), 0.0, &cfg());
        assert!((up.height_at(1.0, 0.0) - 10f64.to_radians().tan()).abs() < 1e-12);
        let across = Terrain::new(TerrainKind::Plane, 10f64.to_radians(), 90f64.to_radians(), &cfg());
        assert!(across.height_at(1.0, 0.0).abs() < 1e-12);
        assert!(across.height_at(0.0, -1.0) > 0.17, "uphill is on the right at heading 90°");
        let n = up.normal_at(0.0, 0.0);
        assert!((n.z - 10f64.to_radians().cos()).abs() < 1e-12 && n.x < 0.0);
    }

    #[test]
    fn ramp_has_run_up_incline_and_plateau() {
        let r = Terrain::new(TerrainKind::Ramp, 11f64.to_radians(), 0.0, &cfg());
        assert_eq!(r.height_at(0.2, 0.0), 0.0);
        assert_eq!(r.local_slope_rad(0.2, 0.0), 0.0);
        assert!((r.local_slope_rad(0.9, 0.0) - 11f64.to_radians()).abs() < 1e-12);
        let top = 11f64.to_radians().tan();
        assert!((r.height_at(3.0, 0.0) - top).abs() < 1e-12);
        assert_eq!(r.local_slope_rad(3.0, 0.0), 0.0);
    }

    #[test]
    fn surface_frame_is_on_the_surface() {
        let t = Terrain::new(TerrainKind::Plane, -12f64.to_radians(), 30f64.to_radians(), &cfg());
        let q = t.surface_frame_at(0.0, 0.0);
        let z = q * Vector3::z();
        assert!((z - t.normal_at(0.0, 0.0)).norm() < 1e-12);
        let x = q * Vector3::x();
        assert!(x.y.abs() < 1e-12 && x.x > 0.0);
    }
}
