//! The simulation settings (`configs/sim.toml`): physics rates, terrain, sensors,
//! estimator, episode, reward and pushes.

use serde::{Deserialize, Serialize};

use super::{Checker, Validate, builtin, is_zero};

/// Which surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TerrainKind {
    /// One infinite incline through the origin.
    Plane,
    /// Flat run-up, incline, crest, plateau (paper Fig. 6).
    Ramp,
    /// A smooth random height field (seeded by the walk's seed) on top of the incline.
    Hills,
}

impl std::str::FromStr for TerrainKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plane" => Ok(Self::Plane),
            "ramp" => Ok(Self::Ramp),
            "hills" => Ok(Self::Hills),
            other => Err(format!("unknown terrain `{other}`: expected `plane`, `ramp` or `hills`")),
        }
    }
}

impl std::fmt::Display for TerrainKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Plane => "plane",
            Self::Ramp => "ramp",
            Self::Hills => "hills",
        })
    }
}

/// The default simulation settings, `configs/sim.toml`, compiled into the binary.
pub const DEFAULT_SIM_TOML: &str = include_str!("../../configs/sim.toml");

/// The world and episode around the robot: physics, terrain, sensors, estimator,
/// termination and reward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Physics rates and solver settings.
    pub physics: PhysicsConfig,
    /// Ground contact and the ramp's shape.
    pub terrain: TerrainConfig,
    /// IMU and encoder noise.
    pub sensors: SensorConfig,
    /// Attitude filter and slope estimate.
    pub estimator: EstimatorConfig,
    /// Episode length and termination.
    pub episode: EpisodeConfig,
    /// Reward weights (paper eq. 17).
    pub reward: RewardConfig,
    /// A sideways shove of the trunk during the walk (off unless `push.force_n` > 0).
    #[serde(default)]
    pub push: PushConfig,
}

/// A horizontal force on the trunk, to the robot's left (negative: to its right), for a
/// while during the walk: the lateral-push disturbance of the robustness grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    /// Force (N), horizontal and perpendicular to the trunk's heading; 0 = no push.
    pub force_n: f64,
    /// When the push starts, from the start of the walk (s).
    pub start_s: f64,
    /// How long it lasts (s).
    pub duration_s: f64,
}

impl Default for PushConfig {
    fn default() -> Self {
        Self { force_n: 0.0, start_s: 5.0, duration_s: 0.1 }
    }
}

impl SimConfig {
    /// The built-in default simulation settings.
    pub fn default_sim() -> Self {
        builtin(DEFAULT_SIM_TOML, "configs/sim.toml")
    }

    /// Physics steps per control step.
    pub fn substeps_per_control(&self) -> usize {
        (self.physics.rate_hz / self.physics.control_hz).round() as usize
    }

    /// Physics step (s).
    pub fn dt_s(&self) -> f64 {
        1.0 / self.physics.rate_hz
    }

    /// Control period (s).
    pub fn control_dt_s(&self) -> f64 {
        1.0 / self.physics.control_hz
    }
}

/// Physics rates and rapier solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics steps per second (Hz): at least 240 and a whole multiple of `control_hz`.
    pub rate_hz: f64,
    /// Policy and trajectory-parameter updates per second (Hz).
    pub control_hz: f64,
    /// Rapier substeps per physics step (`num_solver_iterations`).
    pub substeps: usize,
    /// Rapier PGS iterations per substep (`num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Rapier stabilization iterations per substep (≥ 1, or a standing robot creeps).
    pub stabilization_iterations: usize,
    /// Gravitational acceleration (m/s²).
    pub gravity_mps2: f64,
    /// Viscous damping of the passive knee and elbow joints (N·m·s/rad).
    pub passive_joint_damping_nms_per_rad: f64,
}

/// Ground contact and the ramp's geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainConfig {
    /// Coulomb friction coefficient between foot and ground.
    pub friction: f64,
    /// Ramp: length of the flat run-up before the incline starts (m), measured from the
    /// robot's start along the walking direction.
    pub ramp_run_up_m: f64,
    /// Ramp: horizontal length of the incline (m); the plateau follows the crest.
    pub ramp_incline_m: f64,
    /// The `hills` terrain's height field (`[terrain.hills]`). A config that leaves it
    /// out, or gives exactly the defaults, resolves to the same text and hash as before
    /// the section existed, so older run directories and policy files stay valid.
    #[serde(default, skip_serializing_if = "HillsConfig::is_default")]
    pub hills: HillsConfig,
}

/// The `hills` terrain: a smooth random height field, the sum of `waves` plane waves of
/// random direction, phase and wavelength, scaled so the steepest point of the field is
/// `max_slope_deg`; seeded by the walk's seed. It lies on top of the incline given by the
/// walk's slope and heading (slope 0: hills on level ground).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HillsConfig {
    /// Side of the square field, centred on the start (m); the robot must stay on it.
    pub size_m: f64,
    /// Grid spacing of the collider's height samples (m).
    pub cell_m: f64,
    /// Steepest local slope anywhere on the field (deg), before the incline is added.
    pub max_slope_deg: f64,
    /// Number of plane waves summed (1–16).
    pub waves: usize,
    /// Shortest and longest wavelength (m): the roughness (short = bumpier).
    pub wavelength_m: [f64; 2],
    /// Half the side of the square (centred under the trunk) whose side-midpoint heights
    /// define the support plane, the reference of the attitude metrics and rewards (m).
    pub support_half_span_m: f64,
}

impl Default for HillsConfig {
    fn default() -> Self {
        Self {
            size_m: 30.0,
            cell_m: 0.1,
            max_slope_deg: 12.0,
            waves: 8,
            wavelength_m: [2.0, 6.0],
            support_half_span_m: 0.1,
        }
    }
}

impl HillsConfig {
    /// True when every value is the default (then it is not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// IMU and encoder noise. Biases are drawn once per episode (normal, std as given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Gyro white noise, std per sample (rad/s).
    pub gyro_noise_rad_s: f64,
    /// Gyro bias std per axis (rad/s).
    pub gyro_bias_rad_s: f64,
    /// Accelerometer white noise, std per sample (m/s²).
    pub accel_noise_mps2: f64,
    /// Accelerometer bias std per axis (m/s²).
    pub accel_bias_mps2: f64,
    /// Encoder quantisation step (rad); 0 = exact.
    pub encoder_resolution_rad: f64,
    /// A foot switch reports contact above this normal force (N).
    pub foot_contact_threshold_n: f64,
}

/// Where the observation's attitude and slope come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// Mahony attitude filter on the noisy IMU, slope from the feet in contact.
    Mahony,
    /// The true attitude and true slope (for debugging and comparison only).
    GroundTruth,
}

/// The attitude filter and support-plane slope estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorConfig {
    /// Which estimator feeds the observation.
    pub estimator: EstimatorKind,
    /// Mahony proportional gain on the accelerometer error (1/s).
    pub mahony_kp: f64,
    /// Mahony integral gain (1/s²): learns the gyro bias.
    pub mahony_ki: f64,
    /// Accelerometer readings are trusted when their magnitude differs from g by at most
    /// this fraction of g (a band of 3 accepts 0 to 4 g).
    pub accel_trust_band: f64,
    /// Time constant of the low-pass filter on the slope estimate (s).
    pub slope_time_constant_s: f64,
    /// Take the trunk's own acceleration, from leg odometry, off the accelerometer.
    pub leg_odometry: bool,
    /// Time constant of the low-pass filter on the leg-odometry velocity (s).
    pub odometry_time_constant_s: f64,
}

/// Episode length and termination.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Control steps per training episode (500 × 20 ms = 10 s).
    pub steps: usize,
    /// A fall: |body roll − slope roll| beyond this (deg).
    pub max_roll_dev_deg: f64,
    /// A fall: |body pitch − slope pitch| beyond this (deg).
    pub max_pitch_dev_deg: f64,
}

/// Reward weights: r = Σ exp(−w e²) over roll, pitch, yaw, height (and, when
/// `w_lateral` > 0, lateral offset) errors + W·Δx.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Width of the roll kernel (1/rad²); error = body roll − support-plane roll.
    pub w_roll: f64,
    /// Width of the pitch kernel (1/rad²); error = body pitch − support-plane pitch.
    pub w_pitch: f64,
    /// Width of the yaw kernel (1/rad²); error = body yaw − the walking heading.
    pub w_yaw: f64,
    /// Width of the height kernel (1/m²); error = height above the surface − standing.
    pub w_height: f64,
    /// Weight of the progress along the walking direction per control step (1/m).
    pub w_progress: f64,
    /// Width of the lateral kernel (1/m²); error = sideways offset of the trunk from the
    /// line it started on. Not in the paper (whose straightness comes from the yaw term
    /// alone): 0 leaves the term out, which gives the paper's five-term reward.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub w_lateral: f64,
}

impl Validate for SimConfig {
    fn validate(&self, check: &mut Checker) {
        self.validate_physics(check);
        self.validate_terrain(check);
        self.validate_sensing_and_reward(check);
    }
}

impl SimConfig {
    fn validate_physics(&self, check: &mut Checker) {
        let p = &self.physics;
        check.within("physics.rate_hz", p.rate_hz, 240.0, 5000.0);
        check.within("physics.control_hz", p.control_hz, 1.0, p.rate_hz.max(1.0));
        if check.is_clean() {
            let ratio = p.rate_hz / p.control_hz;
            if (ratio - ratio.round()).abs() > 1e-9 {
                check.fail(
                    "physics.rate_hz",
                    p.rate_hz,
                    format!("must be a whole multiple of physics.control_hz = {} (e.g. 250 or 500)", p.control_hz),
                );
            }
        }
        if !(1..=64).contains(&p.substeps) {
            check.fail("physics.substeps", p.substeps, "must be between 1 and 64");
        }
        if !(1..=200).contains(&p.pgs_iterations) {
            check.fail("physics.pgs_iterations", p.pgs_iterations, "must be between 1 and 200");
        }
        if !(1..=50).contains(&p.stabilization_iterations) {
            check.fail(
                "physics.stabilization_iterations",
                p.stabilization_iterations,
                "must be between 1 and 50 (0 lets a standing robot creep)",
            );
        }
        check.within("physics.gravity_mps2", p.gravity_mps2, 0.0, 100.0);
        check.non_negative("physics.passive_joint_damping_nms_per_rad", p.passive_joint_damping_nms_per_rad);
    }

    fn validate_terrain(&self, check: &mut Checker) {
        let t = &self.terrain;
        check.within("terrain.friction", t.friction, 0.0, 5.0);
        check.within("push.force_n", self.push.force_n, -200.0, 200.0);
        check.non_negative("push.start_s", self.push.start_s);
        check.non_negative("push.duration_s", self.push.duration_s);
        check.non_negative("terrain.ramp_run_up_m", t.ramp_run_up_m);
        check.positive("terrain.ramp_incline_m", t.ramp_incline_m);
        let h = &t.hills;
        check.within("terrain.hills.size_m", h.size_m, 1.0, 200.0);
        check.within("terrain.hills.cell_m", h.cell_m, 0.01, 1.0);
        if h.size_m / h.cell_m > 1000.0 {
            check.fail(
                "terrain.hills.cell_m",
                h.cell_m,
                format!(
                    "gives more than 1000 cells along the {} m field: use a coarser grid or a smaller field",
                    h.size_m
                ),
            );
        }
        check.within("terrain.hills.max_slope_deg", h.max_slope_deg, 0.0, 30.0);
        if !(1..=16).contains(&h.waves) {
            check.fail("terrain.hills.waves", h.waves, "must be between 1 and 16");
        }
        let [lo, hi] = h.wavelength_m;
        if !(lo.is_finite() && hi.is_finite() && lo >= 4.0 * h.cell_m && lo <= hi) {
            check.fail(
                "terrain.hills.wavelength_m",
                format!("[{lo}, {hi}]"),
                format!("needs 4 cells ({} m) <= shortest <= longest", 4.0 * h.cell_m),
            );
        }
        check.within("terrain.hills.support_half_span_m", h.support_half_span_m, 0.01, 1.0);
    }

    fn validate_sensing_and_reward(&self, check: &mut Checker) {
        let s = &self.sensors;
        check.non_negative("sensors.gyro_noise_rad_s", s.gyro_noise_rad_s);
        check.non_negative("sensors.gyro_bias_rad_s", s.gyro_bias_rad_s);
        check.non_negative("sensors.accel_noise_mps2", s.accel_noise_mps2);
        check.non_negative("sensors.accel_bias_mps2", s.accel_bias_mps2);
        check.non_negative("sensors.encoder_resolution_rad", s.encoder_resolution_rad);
        check.non_negative("sensors.foot_contact_threshold_n", s.foot_contact_threshold_n);
        let e = &self.estimator;
        check.non_negative("estimator.mahony_kp", e.mahony_kp);
        check.non_negative("estimator.mahony_ki", e.mahony_ki);
        check.within("estimator.accel_trust_band", e.accel_trust_band, 0.0, 100.0);
        check.non_negative("estimator.slope_time_constant_s", e.slope_time_constant_s);
        check.non_negative("estimator.odometry_time_constant_s", e.odometry_time_constant_s);
        let ep = &self.episode;
        if ep.steps == 0 {
            check.fail("episode.steps", ep.steps, "must be at least 1");
        }
        check.within("episode.max_roll_dev_deg", ep.max_roll_dev_deg, 1.0, 90.0);
        check.within("episode.max_pitch_dev_deg", ep.max_pitch_dev_deg, 1.0, 90.0);
        let r = &self.reward;
        check.non_negative("reward.w_roll", r.w_roll);
        check.non_negative("reward.w_pitch", r.w_pitch);
        check.non_negative("reward.w_yaw", r.w_yaw);
        check.non_negative("reward.w_height", r.w_height);
        check.non_negative("reward.w_progress", r.w_progress);
        check.non_negative("reward.w_lateral", r.w_lateral);
    }
}
