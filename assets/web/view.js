// Spot Dog in 3-D, shared by the replay page and the drive page: the scene (three.js, as
// window.THREE), the robot's trunk, five-bar links and feet, the terrain from a height
// grid, an orbiting and a following camera, and the time charts beside the view.
(function () {
  'use strict';
  const T = window.THREE;

  // A frame's numbers (src/web/mod.rs, FRAME_LAYOUT).
  const F = { t: 0, x: 1, y: 2, z: 3, qx: 4, qy: 5, qz: 6, qw: 7, roll: 8, sroll: 9, pitch: 10, spitch: 11, contact: 12, legs: 16 };
  // Joints per leg in a frame: A F B E C D; the links between them.
  const LINKS = [[0, 1], [0, 2], [2, 4], [4, 5], [1, 3], [3, 4]];
  // FL, FR, RL, RR: the left legs red, the right legs green (as in the GIF replay).
  const LEG_COLORS = [0xd62728, 0x2ca02c, 0xd62728, 0x2ca02c];
  const LEG_NAMES = ['FL', 'FR', 'RL', 'RR'];

  function webglAvailable() {
    try {
      const c = document.createElement('canvas');
      return !!(c.getContext('webgl2') || c.getContext('webgl'));
    } catch (e) {
      return false;
    }
  }

  const Y_AXIS = new T.Vector3(0, 1, 0);

  class View {
    // container: the element the canvas fills; robot: {body: [length, width, height] (m)}.
    constructor(container, robot) {
      this.container = container;
      this.renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
      this.renderer.setPixelRatio(window.devicePixelRatio || 1);
      container.appendChild(this.renderer.domElement);
      this.scene = new T.Scene();
      this.scene.background = new T.Color(0xe9eff5);
      this.camera = new T.PerspectiveCamera(40, 1, 0.01, 300);
      this.camera.up.set(0, 0, 1);
      this.scene.add(new T.HemisphereLight(0xffffff, 0x8a7a66, 1.6));
      const sun = new T.DirectionalLight(0xffffff, 1.6);
      sun.position.set(-2, -3, 6);
      this.scene.add(sun);

      const [len, wid, hgt] = robot.body;
      this.trunk = new T.Group();
      const box = new T.BoxGeometry(len, wid, hgt);
      this.trunk.add(new T.Mesh(box, new T.MeshStandardMaterial({ color: 0x1f77b4, roughness: 0.6, metalness: 0.1 })));
      this.trunk.add(new T.LineSegments(new T.EdgesGeometry(box), new T.LineBasicMaterial({ color: 0x0b3c61 })));
      // A nose mark: which way is forward.
      const nose = new T.Mesh(new T.BoxGeometry(0.012, wid * 0.6, 0.004), new T.MeshStandardMaterial({ color: 0xffd23f }));
      nose.position.set(len / 2 - 0.008, 0, hgt / 2 + 0.002);
      this.trunk.add(nose);
      this.scene.add(this.trunk);
      this.bodySize = robot.body;

      const unit = new T.CylinderGeometry(0.0035, 0.0035, 1, 8);
      this.links = [];
      for (let leg = 0; leg < 4; leg++) {
        const mat = new T.MeshStandardMaterial({ color: LEG_COLORS[leg], roughness: 0.5 });
        for (let k = 0; k < LINKS.length; k++) {
          const m = new T.Mesh(unit, mat);
          this.scene.add(m);
          this.links.push(m);
        }
      }
      const footGeom = new T.SphereGeometry(0.009, 16, 12);
      this.footOn = new T.MeshStandardMaterial({ color: 0x111111 });
      this.footOff = new T.MeshStandardMaterial({ color: 0xb8b8b8 });
      this.feet = [0, 1, 2, 3].map(() => {
        const m = new T.Mesh(footGeom, this.footOff);
        this.scene.add(m);
        return m;
      });
      this.terrain = null;
      this.path = null;

      // Cameras: 'orbit' turns about a fixed point (the middle of the walk), 'follow'
      // rides behind the robot, turning with it. Drag to turn, wheel to zoom, both modes.
      this.mode = 'follow';
      this.azimuth = -2.3; // rad, about z: follow relative to the heading, orbit absolute
      this.elevation = 0.42; // rad above the horizon
      this.distance = 0.9; // m
      this.orbitTarget = new T.Vector3(0, 0, 0);
      this.orbitDistance = 2.2;
      this.target = new T.Vector3(0, 0, 0);
      this.robotYaw = 0;
      this._pointer(this.renderer.domElement);
      this._resize();
      if (typeof ResizeObserver !== 'undefined') new ResizeObserver(() => this._resize()).observe(container);
      window.addEventListener('resize', () => this._resize());
    }

    _resize() {
      const w = Math.max(1, this.container.clientWidth);
      const h = Math.max(1, this.container.clientHeight);
      this.renderer.setSize(w, h, false);
      this.renderer.domElement.style.width = w + 'px';
      this.renderer.domElement.style.height = h + 'px';
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
      this.dirty = true;
    }

    _pointer(el) {
      let drag = null;
      el.addEventListener('pointerdown', (e) => {
        drag = { x: e.clientX, y: e.clientY };
        el.setPointerCapture(e.pointerId);
      });
      el.addEventListener('pointermove', (e) => {
        if (!drag) return;
        this.azimuth -= (e.clientX - drag.x) * 0.01;
        this.elevation = Math.min(1.5, Math.max(-0.1, this.elevation + (e.clientY - drag.y) * 0.01));
        drag = { x: e.clientX, y: e.clientY };
        this.dirty = true;
      });
      el.addEventListener('pointerup', () => { drag = null; });
      el.addEventListener('wheel', (e) => {
        e.preventDefault();
        this.distance = Math.min(40, Math.max(0.25, this.distance * Math.pow(1.1, Math.sign(e.deltaY))));
        this.dirty = true;
      }, { passive: false });
    }

    setMode(mode) {
      if (mode === this.mode) return;
      // Keep the view where it is when switching.
      this.azimuth += mode === 'orbit' ? this.robotYaw : -this.robotYaw;
      this.mode = mode;
      if (mode === 'orbit') this.distance = Math.max(this.distance, this.orbitDistance);
      if (mode === 'follow') this.distance = Math.min(this.distance, 0.9);
      this.dirty = true;
    }

    // grid: {x0, y0, cell, nx, ny, h: [ny rows of nx heights]} (m).
    setTerrain(grid) {
      if (this.terrain) {
        this.scene.remove(this.terrain);
        this.terrain.geometry.dispose();
      }
      const { nx, ny, x0, y0, cell, h } = grid;
      const pos = new Float32Array(nx * ny * 3);
      const col = new Float32Array(nx * ny * 3);
      let lo = Infinity, hi = -Infinity;
      for (const v of h) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      const span = Math.max(hi - lo, 1e-6);
      for (let j = 0; j < ny; j++) {
        for (let i = 0; i < nx; i++) {
          const k = j * nx + i;
          const x = x0 + i * cell, y = y0 + j * cell, z = h[k];
          pos.set([x, y, z], 3 * k);
          // Earth tones by height, a 0.5 m checker so motion shows on a plane.
          const s = (z - lo) / span;
          const checker = ((Math.floor(x / 0.5) + Math.floor(y / 0.5)) & 1) ? 0.93 : 1.0;
          col.set([(0.62 + 0.25 * s) * checker, (0.72 - 0.08 * s) * checker, (0.55 - 0.2 * s) * checker], 3 * k);
        }
      }
      const idx = [];
      for (let j = 0; j + 1 < ny; j++) {
        for (let i = 0; i + 1 < nx; i++) {
          const a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
          idx.push(a, b, d, a, d, c);
        }
      }
      const g = new T.BufferGeometry();
      g.setAttribute('position', new T.BufferAttribute(pos, 3));
      g.setAttribute('color', new T.BufferAttribute(col, 3));
      g.setIndex(idx);
      g.computeVertexNormals();
      this.terrain = new T.Mesh(g, new T.MeshLambertMaterial({ vertexColors: true, side: T.DoubleSide }));
      this.scene.add(this.terrain);
      // The orbit sees all of it (most of it, for a long walk).
      this.orbitDistance = Math.min(12, Math.max(1.5, 0.85 * Math.hypot(nx - 1, ny - 1) * cell));
      this.orbitTarget.set(x0 + 0.5 * (nx - 1) * cell, y0 + 0.5 * (ny - 1) * cell, h[Math.floor(ny / 2) * nx + Math.floor(nx / 2)]);
      this.dirty = true;
    }

    // The trunk's path as a line (frames: arrays of frame numbers).
    setPath(frames) {
      if (this.path) { this.scene.remove(this.path); this.path.geometry.dispose(); }
      const pts = new Float32Array(frames.length * 3);
      frames.forEach((f, k) => pts.set([f[F.x], f[F.y], f[F.z] - 0.5 * this.bodySize[2]], 3 * k));
      const g = new T.BufferGeometry();
      g.setAttribute('position', new T.BufferAttribute(pts, 3));
      this.path = new T.Line(g, new T.LineBasicMaterial({ color: 0x444444 }));
      this.scene.add(this.path);
    }

    // Puts the robot where frame f has it.
    setFrame(f) {
      this.trunk.position.set(f[F.x], f[F.y], f[F.z]);
      this.trunk.quaternion.set(f[F.qx], f[F.qy], f[F.qz], f[F.qw]);
      const q = this.trunk.quaternion;
      this.robotYaw = Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
      const a = new T.Vector3(), b = new T.Vector3();
      for (let leg = 0; leg < 4; leg++) {
        const base = F.legs + leg * 18;
        LINKS.forEach(([i, j], k) => {
          a.set(f[base + 3 * i], f[base + 3 * i + 1], f[base + 3 * i + 2]);
          b.set(f[base + 3 * j], f[base + 3 * j + 1], f[base + 3 * j + 2]);
          const m = this.links[leg * LINKS.length + k];
          const len = a.distanceTo(b);
          m.visible = len > 1e-6;
          m.position.copy(a).add(b).multiplyScalar(0.5);
          m.scale.set(1, Math.max(len, 1e-6), 1);
          m.quaternion.setFromUnitVectors(Y_AXIS, b.clone().sub(a).normalize());
        });
        const foot = this.feet[leg];
        foot.position.set(f[base + 15], f[base + 16], f[base + 17]);
        foot.material = f[F.contact + leg] ? this.footOn : this.footOff;
      }
      this.target.set(f[F.x], f[F.y], f[F.z]);
      this.dirty = true;
    }

    render() {
      const centre = this.mode === 'orbit' ? this.orbitTarget : this.target;
      const az = this.azimuth + (this.mode === 'follow' ? this.robotYaw : 0);
      const r = this.distance;
      this.camera.position.set(
        centre.x + r * Math.cos(this.elevation) * Math.cos(az),
        centre.y + r * Math.cos(this.elevation) * Math.sin(az),
        centre.z + r * Math.sin(this.elevation));
      this.camera.lookAt(centre);
      this.renderer.render(this.scene, this.camera);
      this.dirty = false;
    }

    // Where the robot is on the canvas (CSS pixels from its top left): the box around
    // the trunk's corners and the feet.
    robotScreenBox() {
      const pts = [];
      const [l, w, h] = this.bodySize;
      for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
        pts.push(new T.Vector3(sx * l / 2, sy * w / 2, sz * h / 2).applyQuaternion(this.trunk.quaternion).add(this.trunk.position));
      }
      this.feet.forEach((m) => pts.push(m.position.clone()));
      const el = this.renderer.domElement;
      let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
      for (const p of pts) {
        const v = p.project(this.camera);
        const x = (v.x + 1) / 2 * el.clientWidth, y = (1 - v.y) / 2 * el.clientHeight;
        x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      }
      return { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
    }
  }

  // A time chart on a canvas: lines of (t, value) over [t0, t1], a cursor at `cursor`.
  // series: [{label, color, t: [...], v: [...], dash}]; opts: {title, unit}.
  function drawLines(canvas, series, t0, t1, cursor, opts) {
    const ctx = prepare(canvas);
    const W = canvas.clientWidth, H = canvas.clientHeight;
    const pad = { l: 40, r: 8, t: 18, b: 18 };
    let lo = Infinity, hi = -Infinity;
    for (const s of series) for (let k = 0; k < s.v.length; k++) {
      if (s.t[k] < t0 || s.t[k] > t1) continue;
      lo = Math.min(lo, s.v[k]); hi = Math.max(hi, s.v[k]);
    }
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    const m = Math.max(0.5, 0.1 * (hi - lo));
    lo -= m; hi += m;
    const X = (t) => pad.l + (t - t0) / Math.max(t1 - t0, 1e-9) * (W - pad.l - pad.r);
    const Y = (v) => pad.t + (hi - v) / (hi - lo) * (H - pad.t - pad.b);
    axes(ctx, W, H, pad, t0, t1, lo, hi, X, Y, opts);
    for (const s of series) {
      ctx.strokeStyle = s.color; ctx.lineWidth = 1.5; ctx.setLineDash(s.dash || []);
      ctx.beginPath();
      let started = false;
      for (let k = 0; k < s.v.length; k++) {
        if (s.t[k] < t0 || s.t[k] > t1) continue;
        if (!started) { ctx.moveTo(X(s.t[k]), Y(s.v[k])); started = true; } else ctx.lineTo(X(s.t[k]), Y(s.v[k]));
      }
      ctx.stroke();
    }
    ctx.setLineDash([]);
    legend(ctx, W, pad, series);
    drawCursor(ctx, X(cursor), pad, H);
  }

  // The feet's contacts as a gait diagram: a bar per leg where the foot is down.
  function drawContacts(canvas, t, contacts, t0, t1, cursor) {
    const ctx = prepare(canvas);
    const W = canvas.clientWidth, H = canvas.clientHeight;
    const pad = { l: 40, r: 8, t: 18, b: 18 };
    const X = (x) => pad.l + (x - t0) / Math.max(t1 - t0, 1e-9) * (W - pad.l - pad.r);
    const rowH = (H - pad.t - pad.b) / 4;
    ctx.fillStyle = '#333'; ctx.font = '11px sans-serif';
    ctx.fillText('foot contacts', pad.l, 12);
    for (let leg = 0; leg < 4; leg++) {
      const y = pad.t + leg * rowH;
      ctx.fillStyle = '#333';
      ctx.fillText(LEG_NAMES[leg], 8, y + rowH * 0.65);
      ctx.fillStyle = leg % 2 === 0 ? '#d62728' : '#2ca02c';
      let start = null;
      for (let k = 0; k <= t.length; k++) {
        const on = k < t.length && t[k] >= t0 && t[k] <= t1 && contacts[k][leg];
        if (on && start === null) start = t[k];
        if (!on && start !== null) {
          const end = t[Math.min(k, t.length - 1)];
          ctx.fillRect(X(start), y + 2, Math.max(1, X(end) - X(start)), rowH - 4);
          start = null;
        }
      }
    }
    ctx.strokeStyle = '#999'; ctx.strokeRect(pad.l, pad.t, W - pad.l - pad.r, H - pad.t - pad.b);
    ticks(ctx, pad, H, t0, t1, X);
    drawCursor(ctx, X(cursor), pad, H);
  }

  function prepare(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, canvas.clientWidth), H = Math.max(1, canvas.clientHeight);
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, W, H);
    return ctx;
  }

  function axes(ctx, W, H, pad, t0, t1, lo, hi, X, Y, opts) {
    ctx.strokeStyle = '#999'; ctx.lineWidth = 1;
    ctx.strokeRect(pad.l, pad.t, W - pad.l - pad.r, H - pad.t - pad.b);
    ctx.fillStyle = '#333'; ctx.font = '11px sans-serif';
    ctx.fillText(opts.title, pad.l, 12);
    const step = niceStep((hi - lo) / 4);
    ctx.strokeStyle = '#eee';
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      ctx.beginPath(); ctx.moveTo(pad.l, Y(v)); ctx.lineTo(W - pad.r, Y(v)); ctx.stroke();
      ctx.fillStyle = '#555';
      ctx.fillText((Math.abs(v) < 1e-9 ? 0 : v).toFixed(step < 1 ? 1 : 0) + (opts.unit || ''), 2, Y(v) + 4);
    }
    ticks(ctx, pad, H, t0, t1, X);
  }

  function ticks(ctx, pad, H, t0, t1, X) {
    const step = niceStep((t1 - t0) / 6);
    ctx.fillStyle = '#555'; ctx.font = '11px sans-serif';
    for (let t = Math.ceil(t0 / step) * step; t <= t1 + 1e-9; t += step) {
      ctx.fillText(t.toFixed(step < 1 ? 1 : 0) + ' s', X(t) - 10, H - 4);
    }
  }

  function niceStep(raw) {
    const p = Math.pow(10, Math.floor(Math.log10(Math.max(raw, 1e-9))));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  }

  function legend(ctx, W, pad, series) {
    let x = W - pad.r - 4;
    ctx.font = '11px sans-serif';
    for (let k = series.length - 1; k >= 0; k--) {
      const s = series[k];
      const w = ctx.measureText(s.label).width;
      x -= w;
      ctx.fillStyle = s.color; ctx.fillText(s.label, x, 12);
      x -= 12;
    }
  }

  function drawCursor(ctx, x, pad, H) {
    ctx.strokeStyle = '#000'; ctx.lineWidth = 1; ctx.setLineDash([3, 3]);
    ctx.beginPath(); ctx.moveTo(x, pad.t); ctx.lineTo(x, H - pad.b); ctx.stroke();
    ctx.setLineDash([]);
  }

  // The three charts beside the view, from frames (arrays of frame numbers).
  function attitudeSeries(frames) {
    const t = frames.map((f) => f[F.t]);
    const col = (i) => frames.map((f) => f[i]);
    return {
      t,
      roll: [
        { label: 'body roll', color: '#d62728', t, v: col(F.roll) },
        { label: 'slope roll', color: '#7f7f7f', t, v: col(F.sroll), dash: [4, 3] },
      ],
      pitch: [
        { label: 'body pitch', color: '#1f77b4', t, v: col(F.pitch) },
        { label: 'slope pitch', color: '#7f7f7f', t, v: col(F.spitch), dash: [4, 3] },
      ],
      contacts: frames.map((f) => [f[F.contact], f[F.contact + 1], f[F.contact + 2], f[F.contact + 3]]),
    };
  }

  window.SpotView = { View, F, drawLines, drawContacts, attitudeSeries, webglAvailable };
})();
