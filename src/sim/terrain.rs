//! Terrain: an inclined plane of any slope and heading, the paper's ramp (flat run-up,
//! incline, crest, plateau), or seeded hills (a smooth random height field, on top of the
//! incline). The robot always starts at the origin walking along +x; the terrain is
//! turned so the walking direction makes `heading` with the fall line.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

use crate::config::{HillsConfig, TerrainConfig};

pub use crate::config::TerrainKind;

/// The largest slope magnitude a terrain accepts (deg).
pub const MAX_SLOPE_DEG: f64 = 45.0;

/// The most plane waves a hills field sums.
pub const MAX_WAVES: usize = 16;

/// One plane wave of a hills field: height `amplitude · sin(kx x + ky y + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Wave {
    /// Wave vector (rad/m).
    kx: f64,
    ky: f64,
    /// Phase (rad).
    phase: f64,
}

/// The height field of the `hills` terrain: a sum of plane waves, drawn from a seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hills {
    waves: [Wave; MAX_WAVES],
    count: usize,
    /// Height of each wave (m), set so the steepest grid point has the configured slope.
    amplitude_m: f64,
    /// Side of the square field (m).
    pub size_m: f64,
    /// Grid spacing of the collider (m).
    pub cell_m: f64,
    /// Half side of the support-plane square (m).
    pub support_half_span_m: f64,
}

impl Hills {
    /// The field of `seed` with the shape in `cfg`.
    pub fn new(cfg: &HillsConfig, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6869_6c6c_735f_7631); // "hills_v1"
        let mut waves = [Wave::default(); MAX_WAVES];
        let count = cfg.waves.clamp(1, MAX_WAVES);
        let [lo, hi] = cfg.wavelength_m;
        for w in waves.iter_mut().take(count) {
            let dir = rng.random::<f64>() * std::f64::consts::TAU;
            let lambda = lo + rng.random::<f64>() * (hi - lo);
            let k = std::f64::consts::TAU / lambda;
            *w = Wave { kx: k * dir.cos(), ky: k * dir.sin(), phase: rng.random::<f64>() * std::f64::consts::TAU };
        }
        let mut hills = Self {
            waves,
            count,
            amplitude_m: 1.0,
            size_m: cfg.size_m,
            cell_m: cfg.cell_m,
            support_half_span_m: cfg.support_half_span_m,
        };
        // Scale so the steepest grid point of the unit field has the configured slope.
        let n = hills.samples();
        let mut steepest: f64 = 0.0;
        for i in 0..n {
            for j in 0..n {
                let (x, y) = hills.sample_xy(i, j);
                let (gx, gy) = hills.gradient(x, y);
                steepest = steepest.max(gx.hypot(gy));
            }
        }
        hills.amplitude_m = if steepest > 0.0 { cfg.max_slope_deg.to_radians().tan() / steepest } else { 0.0 };
        hills
    }

    /// Height samples along each side of the grid.
    pub fn samples(&self) -> usize {
        (self.size_m / self.cell_m).round() as usize + 1
    }

    /// World (x, y) of grid sample (row i, column j): columns run along +x, rows along −y
    /// (the order of the collider's height matrix once it is turned z-up).
    fn sample_xy(&self, i: usize, j: usize) -> (f64, f64) {
        let half = (self.samples() - 1) as f64 * self.cell_m / 2.0;
        (-half + j as f64 * self.cell_m, half - i as f64 * self.cell_m)
    }

    /// Height of the field (m).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.amplitude_m * self.waves[..self.count].iter().map(|w| (w.kx * x + w.ky * y + w.phase).sin()).sum::<f64>()
    }

    /// Gradient (∂h/∂x, ∂h/∂y) of the field.
    pub fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (mut gx, mut gy) = (0.0, 0.0);
        for w in &self.waves[..self.count] {
            let c = (w.kx * x + w.ky * y + w.phase).cos();
            gx += w.kx * c;
            gy += w.ky * c;
        }
        (self.amplitude_m * gx, self.amplitude_m * gy)
    }

    /// The support-plane gradient under (x, y): central differences over ± the half span
    /// in x and in y (the plane fitted to the heights at the middles of the square's four
    /// sides).
    pub fn support_gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let d = self.support_half_span_m;
        let gx = (self.height_at(x + d, y) - self.height_at(x - d, y)) / (2.0 * d);
        let gy = (self.height_at(x, y + d) - self.height_at(x, y - d)) / (2.0 * d);
        (gx, gy)
    }

    /// True when (x, y) lies on the field.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let half = self.size_m / 2.0;
        x.abs() <= half && y.abs() <= half
    }
}

/// A terrain instance.
///
/// Slope α > 0 rises along the walking direction when the heading ψ is 0 (α < 0 falls);
/// ψ = 90° walks across the fall line with the uphill side on the robot's right; ψ = 180°
/// walks straight down. In world coordinates the surface of a plane is
/// z = tan α · (x cos ψ − y sin ψ); hills add their height field to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terrain {
    /// Plane, ramp or hills.
    pub kind: TerrainKind,
    /// Slope of the incline (rad).
    pub slope_rad: f64,
    /// Walking direction relative to the uphill fall line (rad).
    pub heading_rad: f64,
    /// Ramp: flat run-up length from the start (m).
    pub run_up_m: f64,
    /// Ramp: horizontal length of the incline (m).
    pub incline_m: f64,
    /// Hills: the height field (set by [`Terrain::new`] for `Hills`; without it a terrain
    /// is the bare incline).
    hills: Option<Hills>,
}

impl Terrain {
    /// A terrain from its kind, slope and heading (rad), the seed of a hills field, and
    /// the ramp and hills geometry in `cfg`.
    pub fn new(kind: TerrainKind, slope_rad: f64, heading_rad: f64, seed: u64, cfg: &TerrainConfig) -> Self {
        let hills = (kind == TerrainKind::Hills).then(|| Hills::new(&cfg.hills, seed));
        Self { kind, slope_rad, heading_rad, run_up_m: cfg.ramp_run_up_m, incline_m: cfg.ramp_incline_m, hills }
    }

    /// The hills' height field, if this terrain has one.
    pub fn hills(&self) -> Option<&Hills> {
        self.hills.as_ref()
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
    /// ramp's run-up and plateau; on hills the steepness of the support plane.
    pub fn local_slope_rad(&self, x: f64, y: f64) -> f64 {
        match self.kind {
            TerrainKind::Plane => self.slope_rad,
            TerrainKind::Ramp => {
                let s = self.along(x, y);
                if s < self.run_up_m || s >= self.run_up_m + self.incline_m { 0.0 } else { self.slope_rad }
            }
            TerrainKind::Hills => match self.hills {
                Some(_) => self.normal_at(x, y).z.clamp(-1.0, 1.0).acos(),
                None => self.slope_rad,
            },
        }
    }

    /// Surface height at horizontal point (x, y) (m).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let s = self.along(x, y);
        let t = self.slope_rad.tan();
        match self.kind {
            TerrainKind::Plane => t * s,
            TerrainKind::Ramp => t * (s - self.run_up_m).clamp(0.0, self.incline_m),
            TerrainKind::Hills => t * s + self.hills.as_ref().map_or(0.0, |h| h.height_at(x, y)),
        }
    }

    /// Upward unit normal of the surface at horizontal point (x, y); on hills, of the
    /// support plane under it (see [`Hills::support_gradient`]).
    pub fn normal_at(&self, x: f64, y: f64) -> Vector3<f64> {
        let (ux, uy) = self.uphill();
        if let Some(h) = self.hills.as_ref() {
            let t = self.slope_rad.tan();
            let (gx, gy) = h.support_gradient(x, y);
            return Vector3::new(-(t * ux + gx), -(t * uy + gy), 1.0).normalize();
        }
        let t = self.local_slope_rad(x, y).tan();
        Vector3::new(-t * ux, -t * uy, 1.0).normalize()
    }

    /// True when (x, y) is on the terrain (hills end at the edge of their field).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.hills.as_ref().is_none_or(|h| h.contains(x, y))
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
        let collider = match (self.kind, self.hills) {
            (TerrainKind::Plane, _) | (TerrainKind::Hills, None) => {
                let half_thickness = 1.0;
                let n = self.normal_at(0.0, 0.0);
                let rot = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap_or_else(UnitQuaternion::identity);
                let centre = -n * half_thickness;
                ColliderBuilder::cuboid(200.0, 200.0, half_thickness as f32).position(pose_from(centre, rot))
            }
            (TerrainKind::Ramp, _) => {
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
            (TerrainKind::Hills, Some(h)) => {
                // parry's height field is y-up with columns along x and rows along z;
                // turned +90° about x, its z axis points along world −y, which is the
                // order of `Hills::sample_xy`. Heights are stored column by column.
                let n = h.samples();
                let mut heights = Vec::with_capacity(n * n);
                for j in 0..n {
                    for i in 0..n {
                        let (x, y) = h.sample_xy(i, j);
                        heights.push(self.height_at(x, y) as Real);
                    }
                }
                let side = ((n - 1) as f64 * h.cell_m) as Real;
                let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
                ColliderBuilder::heightfield_with_flags(
                    rapier3d::parry::utils::Array2::new(n, n, heights),
                    Vector::new(side, 1.0, side),
                    HeightFieldFlags::FIX_INTERNAL_EDGES,
                )
                .position(pose_from(Vector3::zeros(), rot))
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
        TerrainConfig { friction: 0.8, ramp_run_up_m: 0.4, ramp_incline_m: 1.0, hills: HillsConfig::default() }
    }

    #[test]
    fn plane_rises_along_heading_zero_and_sideways_at_ninety() {
        let up = Terrain::new(TerrainKind::Plane, 10f64.to_radians(), 0.0, 0, &cfg());
        assert!((up.height_at(1.0, 0.0) - 10f64.to_radians().tan()).abs() < 1e-12);
        let across = Terrain::new(TerrainKind::Plane, 10f64.to_radians(), 90f64.to_radians(), 0, &cfg());
        assert!(across.height_at(1.0, 0.0).abs() < 1e-12);
        assert!(across.height_at(0.0, -1.0) > 0.17, "uphill is on the right at heading 90°");
        let n = up.normal_at(0.0, 0.0);
        assert!((n.z - 10f64.to_radians().cos()).abs() < 1e-12 && n.x < 0.0);
    }

    #[test]
    fn ramp_has_run_up_incline_and_plateau() {
        let r = Terrain::new(TerrainKind::Ramp, 11f64.to_radians(), 0.0, 0, &cfg());
        assert_eq!(r.height_at(0.2, 0.0), 0.0);
        assert_eq!(r.local_slope_rad(0.2, 0.0), 0.0);
        assert!((r.local_slope_rad(0.9, 0.0) - 11f64.to_radians()).abs() < 1e-12);
        let top = 11f64.to_radians().tan();
        assert!((r.height_at(3.0, 0.0) - top).abs() < 1e-12);
        assert_eq!(r.local_slope_rad(3.0, 0.0), 0.0);
    }

    #[test]
    fn surface_frame_is_on_the_surface() {
        let t = Terrain::new(TerrainKind::Plane, -12f64.to_radians(), 30f64.to_radians(), 0, &cfg());
        let q = t.surface_frame_at(0.0, 0.0);
        let z = q * Vector3::z();
        assert!((z - t.normal_at(0.0, 0.0)).norm() < 1e-12);
        let x = q * Vector3::x();
        assert!(x.y.abs() < 1e-12 && x.x > 0.0);
    }

    fn hills(seed: u64) -> Terrain {
        Terrain::new(TerrainKind::Hills, 0.0, 0.0, seed, &cfg())
    }

    #[test]
    fn hills_collider_is_the_height_field() {
        // The collider's surface (a ray straight down) lies on `height_at` to within the
        // error of its 0.1 m triangles (well under a millimetre for these wavelengths).
        for (seed, slope_deg, heading_deg) in [(1, 0.0, 0.0), (7, 6.0, 40.0)] {
            let t = Terrain::new(
                TerrainKind::Hills,
                f64::to_radians(slope_deg),
                f64::to_radians(heading_deg),
                seed,
                &cfg(),
            );
            let mut world = PhysicsWorld::new();
            let h = t.build(&mut world, 0.8, InteractionGroups::all());
            let c = &world.colliders[h];
            for k in 0..200 {
                // Off the grid lines: parry's ray misses a vertical ray through an edge.
                let (x, y) = (((k * 37) % 100) as f64 * 0.12 - 5.987, ((k * 61) % 100) as f64 * 0.12 - 6.013);
                let top = 50.0;
                let ray = Ray::new(Vector::new(x as f32, y as f32, top as f32), Vector::new(0.0, 0.0, -1.0));
                let toi = c.shape().cast_ray(c.position(), &ray, 100.0, true);
                let z = top - f64::from(toi.unwrap_or(f32::NAN));
                assert!(
                    (z - t.height_at(x, y)).abs() < 2e-3,
                    "seed {seed} at ({x}, {y}): collider {z} vs field {}",
                    t.height_at(x, y)
                );
            }
        }
    }

    #[test]
    fn hills_are_seeded_and_as_steep_as_configured() {
        assert_eq!(hills(3), hills(3));
        assert_ne!(hills(3).height_at(1.0, 2.0), hills(4).height_at(1.0, 2.0));
        for seed in 1..6 {
            let t = hills(seed);
            let (mut steepest, mut tilt_dirs) = (0.0f64, [false; 4]);
            for i in -40..=40 {
                for j in -40..=40 {
                    let (x, y) = (f64::from(i) * 0.15, f64::from(j) * 0.15);
                    let s = t.local_slope_rad(x, y).to_degrees();
                    steepest = steepest.max(s);
                    let n = t.normal_at(x, y);
                    if s > 6.0 {
                        tilt_dirs[usize::from(n.x > 0.0) + 2 * usize::from(n.y > 0.0)] = true;
                    }
                }
            }
            // The support plane smooths the steepest point (12°) a little.
            assert!((9.0..=12.0).contains(&steepest), "seed {seed}: steepest support plane {steepest}°");
            assert!(tilt_dirs.iter().all(|&d| d), "seed {seed}: slopes face every quadrant");
        }
    }

    #[test]
    fn hills_add_to_the_incline() {
        let c = cfg();
        let incline = Terrain::new(TerrainKind::Plane, 8f64.to_radians(), 0.5, 1, &c);
        let flat = hills(2);
        let both = Terrain::new(TerrainKind::Hills, 8f64.to_radians(), 0.5, 2, &c);
        for (x, y) in [(0.0, 0.0), (3.0, -2.0), (-4.5, 1.0)] {
            let sum = incline.height_at(x, y) + flat.height_at(x, y);
            assert!((both.height_at(x, y) - sum).abs() < 1e-12);
        }
        assert!(both.contains(14.0, -14.0) && !both.contains(15.5, 0.0) && incline.contains(1e3, 1e3));
        assert!(both.hills().is_some() && incline.hills().is_none());
        // Kind `Hills` without a field (kind set by hand) is the bare incline throughout.
        let bare = Terrain { kind: TerrainKind::Hills, ..incline };
        assert_eq!(bare.local_slope_rad(1.0, 2.0), incline.local_slope_rad(1.0, 2.0));
        assert_eq!(bare.normal_at(1.0, 2.0), incline.normal_at(1.0, 2.0));
        assert_eq!(bare.height_at(1.0, 2.0), incline.height_at(1.0, 2.0));
    }
}
