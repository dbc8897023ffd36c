//! Configuration files: serde structs with `deny_unknown_fields`, one loader for all of
//! them, and validation that names the file, the key, the bad value and what is allowed.
//!
//! Units are in the key names (`_m`, `_kg`, `_nm`, `_rad_s`, `_hz`, `_deg`).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::gait;
use crate::kinematics::{FiveBar, Point2};
use crate::sim::terrain::TerrainKind;

/// One thing wrong with a configuration value.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted key, e.g. `leg.l1_m`.
    pub key: String,
    /// The value found, as text.
    pub value: String,
    /// What would be accepted.
    pub allowed: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` = {}: {}", self.key, self.value, self.allowed)
    }
}

/// A configuration that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this kind of config (syntax, unknown or missing
    /// key, wrong type).
    #[error("config file {}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, which names the key and line.
        message: String,
    },
    /// A file named by a run file that is not there.
    #[error(
        "cannot read the {key} file {} named by {} ({key} = {name:?}; paths are relative to the folder of the run file, so copy robot.toml and sim.toml beside it or give their paths): {source}",
        path.display(),
        run_file.display()
    )]
    Named {
        /// `robot` or `sim`.
        key: String,
        /// The value in the run file.
        name: String,
        /// The run file.
        run_file: PathBuf,
        /// The file looked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Values that parse but are not allowed.
    #[error("config file {}: {}", path.display(), problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Everything wrong, in file order.
        problems: Vec<Problem>,
    },
}

impl ConfigError {
    /// The problems of an `Invalid` error (empty for the other kinds).
    pub fn problems(&self) -> &[Problem] {
        match self {
            Self::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

/// Collects validation problems.
#[derive(Debug, Default)]
pub struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    /// Records a problem.
    pub fn fail(&mut self, key: &str, value: impl fmt::Display, allowed: impl Into<String>) {
        self.problems.push(Problem { key: key.to_string(), value: value.to_string(), allowed: allowed.into() });
    }
    /// `value` must be finite and > 0.
    pub fn positive(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value > 0.0) {
            self.fail(key, value, "must be a positive finite number");
        }
    }
    /// `value` must be finite and ≥ 0.
    pub fn non_negative(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value >= 0.0) {
            self.fail(key, value, "must be a finite number ≥ 0");
        }
    }
    /// `value` must be finite and in `[lo, hi]`.
    pub fn within(&mut self, key: &str, value: f64, lo: f64, hi: f64) {
        if !(value.is_finite() && (lo..=hi).contains(&value)) {
            self.fail(key, value, format!("must be between {lo} and {hi}"));
        }
    }
    /// True when nothing has failed so far.
    pub fn is_clean(&self) -> bool {
        self.problems.is_empty()
    }
    fn finish(self, path: &Path) -> Result<(), ConfigError> {
        if self.problems.is_empty() {
            Ok(())
        } else {
            Err(ConfigError::Invalid { path: path.to_path_buf(), problems: self.problems })
        }
    }
}

/// A configuration that can check its own values.
pub trait Validate {
    /// Records every problem in `check`.
    fn validate(&self, check: &mut Checker);
}

/// Parses TOML text as config `T` and validates it; `path` names the source in errors.
pub fn from_toml_str<T: DeserializeOwned + Validate>(text: &str, path: &Path) -> Result<T, ConfigError> {
    let value: T =
        toml::from_str(text).map_err(|e| ConfigError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
    let mut check = Checker::default();
    value.validate(&mut check);
    check.finish(path)?;
    Ok(value)
}

/// Parses one of the config files compiled into the binary (`name` is its path under the
/// repository). They are tested to parse and validate (tests/config.rs, tests/pid.rs), so a
/// failure here is a build defect, not a user error.
pub fn builtin<T: DeserializeOwned + Validate>(text: &str, name: &str) -> T {
    from_toml_str(text, Path::new(name)).unwrap_or_else(|e| panic!("built-in {name} is invalid: {e}"))
}

/// Reads, parses and validates config file `path`.
pub fn load<T: DeserializeOwned + Validate>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io { path: path.to_path_buf(), source })?;
    from_toml_str(&text, path)
}

/// The default robot description, `configs/robot.toml`, compiled into the binary.
pub const DEFAULT_ROBOT_TOML: &str = include_str!("../configs/robot.toml");

/// Spot Dog as data: body, legs, servos, standing pose and gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The body (trunk with electronics and servos).
    pub body: BodyConfig,
    /// The five-bar legs (all four alike).
    pub leg: LegConfig,
    /// The hip position servos (eight alike).
    pub servo: ServoConfig,
    /// The standing pose.
    pub stance: StanceConfig,
    /// The trot generator and the bounds of the action.
    pub gait: GaitConfig,
    /// Servo pulse widths for the exported controller (`spotdog export`); not used in the
    /// simulation. Left out, or exactly the defaults, it is not written to resolved
    /// configs, so hashes do not change.
    #[serde(default, skip_serializing_if = "CalibrationConfig::is_default")]
    pub calibration: CalibrationConfig,
}

/// Number of servos.
pub const SERVOS: usize = 8;

/// How the exported controller turns servo angles into pulse widths, per servo in the
/// order FL θ1, FL θ2, FR θ1, FR θ2, RL θ1, RL θ2, RR θ1, RR θ2:
/// pulse_us = neutral_us + direction · us_per_rad · (angle_rad − zero_rad), clamped to
/// [min_us, max_us].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationConfig {
    /// The pulse width at `zero_rad` (µs).
    pub neutral_us: [f64; SERVOS],
    /// The leg-frame servo angle (rad, from the leg's +x towards +z) that gets
    /// `neutral_us`; empty: the standing pose's angles.
    pub zero_rad: Vec<f64>,
    /// +1 when a longer pulse turns the servo from the leg's +x towards +z, −1 otherwise.
    pub direction: [f64; SERVOS],
    /// Pulse width per radian (µs/rad): 2000/π for 500–2500 µs over 180°.
    pub us_per_rad: [f64; SERVOS],
    /// Shortest pulse sent (µs).
    pub min_us: f64,
    /// Longest pulse sent (µs).
    pub max_us: f64,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        Self {
            neutral_us: [1500.0; SERVOS],
            zero_rad: Vec::new(),
            direction: [1.0; SERVOS],
            us_per_rad: [2000.0 / std::f64::consts::PI; SERVOS],
            min_us: 500.0,
            max_us: 2500.0,
        }
    }
}

impl CalibrationConfig {
    /// True when every value is the default (then it is not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    fn validate(&self, check: &mut Checker) {
        check.positive("calibration.min_us", self.min_us);
        check.positive("calibration.max_us", self.max_us);
        if self.min_us >= self.max_us {
            check.fail(
                "calibration.max_us",
                self.max_us,
                format!("must be above calibration.min_us = {}", self.min_us),
            );
        }
        for i in 0..SERVOS {
            check.within(&format!("calibration.neutral_us[{i}]"), self.neutral_us[i], self.min_us, self.max_us);
            check.positive(&format!("calibration.us_per_rad[{i}]"), self.us_per_rad[i]);
            let d = self.direction[i];
            if d != 1.0 && d != -1.0 {
                check.fail(&format!("calibration.direction[{i}]"), d, "must be 1 or -1");
            }
        }
        if !(self.zero_rad.is_empty() || self.zero_rad.len() == SERVOS) {
            check.fail(
                "calibration.zero_rad",
                format!("{:?}", self.zero_rad),
                "needs 8 angles (FL θ1, FL θ2, FR θ1, … RR θ2) or none (the standing pose)",
            );
        }
        for (i, z) in self.zero_rad.iter().enumerate() {
            check.within(
                &format!("calibration.zero_rad[{i}]"),
                *z,
                -2.0 * std::f64::consts::PI,
                2.0 * std::f64::consts::PI,
            );
        }
    }
}

impl RobotConfig {
    /// The built-in default robot.
    pub fn default_robot() -> Self {
        builtin(DEFAULT_ROBOT_TOML, "configs/robot.toml")
    }

    /// The leg's five-bar geometry.
    pub fn five_bar(&self) -> Result<FiveBar, crate::kinematics::KinematicsError> {
        FiveBar::new(self.leg.l_m, self.leg.l1_m, self.leg.l2_m, self.leg.l3_m)
    }

    /// The standing foot position in each leg's frame (m, relative to hip servo A).
    pub fn stance_foot(&self) -> Point2 {
        Point2::new(self.stance.foot_x_m, self.stance.foot_z_m)
    }

    /// Height of the body centre above flat ground when standing (m).
    pub fn standing_height_m(&self) -> f64 {
        -self.stance.foot_z_m + self.leg.foot_radius_m - self.body.hip_z_m
    }
}

/// The trunk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyConfig {
    /// Length along x, forward (m).
    pub length_m: f64,
    /// Width along y, left (m).
    pub width_m: f64,
    /// Height along z, up (m).
    pub height_m: f64,
    /// Mass of the trunk: frame, battery and electronics, without the four hip blocks
    /// that carry the servos (kg).
    pub mass_kg: f64,
    /// Forward offset of the midpoint of each front leg's two hip servos from the body
    /// centre (m); rear legs sit at −hip_x_m.
    pub hip_x_m: f64,
    /// Lateral offset of each leg plane from the body centre (m); left legs at +hip_y_m.
    pub hip_y_m: f64,
    /// Vertical offset of the hip servo axes from the body centre (m, up positive).
    pub hip_z_m: f64,
}

/// One five-bar leg (see `kinematics` for the drawing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegConfig {
    /// Mass of the hip block with its two servos, rigidly fixed to the trunk (kg).
    pub hip_mass_kg: f64,
    /// Hip servo spacing AF (m); F sits l_m ahead of A.
    pub l_m: f64,
    /// Crank length AB = FE (m).
    pub l1_m: f64,
    /// Coupler length BC = CE (m).
    pub l2_m: f64,
    /// Foot extension CD of link BC beyond the knee (m).
    pub l3_m: f64,
    /// Mass of each crank, AB and FE (kg).
    pub crank_mass_kg: f64,
    /// Mass of the long link BD, coupler plus foot extension (kg).
    pub lower_link_mass_kg: f64,
    /// Mass of coupler EC (kg).
    pub coupler_mass_kg: f64,
    /// Radius of the spherical foot at D (m).
    pub foot_radius_m: f64,
}

/// A hobby position servo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoConfig {
    /// Position gain (N·m/rad).
    pub kp_nm_per_rad: f64,
    /// Damping (N·m·s/rad).
    pub kd_nms_per_rad: f64,
    /// Stall torque limit (N·m).
    pub max_torque_nm: f64,
    /// No-load speed limit (rad/s).
    pub max_speed_rad_s: f64,
    /// Reflected rotor inertia (kg·m²) added to the driven joint.
    pub armature_kgm2: f64,
}

/// The standing pose: the foot position in every leg's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StanceConfig {
    /// Foot x relative to hip servo A (m, forward); l/2 puts it under the hips' midpoint.
    pub foot_x_m: f64,
    /// Foot z relative to hip servo A (m, negative = below): the standing height.
    pub foot_z_m: f64,
}

/// A bounded action component: raw policy output −1 maps to `min`, 0 to `nominal`, +1 to
/// `max` (piecewise linear); outputs beyond ±1 are clipped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionRange {
    /// Value at raw −1 and below (m).
    pub min: f64,
    /// Value at raw 0: the open-loop gait (m).
    pub nominal: f64,
    /// Value at raw +1 and above (m).
    pub max: f64,
}

/// The trot generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitConfig {
    /// Gait cycle frequency (Hz).
    pub frequency_hz: f64,
    /// Swing height: semi-minor axis of the ellipse (m).
    pub clearance_m: f64,
    /// Fraction of the cycle each foot spends in stance (0.5 = no double support).
    pub duty_factor: f64,
    /// Largest rate at which any trajectory parameter follows a new action (m/s), so foot
    /// targets stay continuous when the action changes.
    pub param_rate_mps: f64,
    /// Smallest transmission angle allowed anywhere in the gait envelope (deg): the
    /// workspace margin.
    pub min_transmission_deg: f64,
    /// Step length per leg, the ellipse's major axis (m).
    pub step_length_m: ActionRange,
    /// Forward shift of the ellipse centre (m).
    pub x_shift_m: ActionRange,
    /// Upward shift of the ellipse centre (m).
    pub z_shift_m: ActionRange,
    /// Soft start (s): from standing, the step length grows linearly from 0 to full over
    /// this time, so the trunk speeds up gently instead of within one step cycle (which
    /// sets it rocking for ~1.5 s). 0 = full step from the first cycle (and left out of
    /// resolved configs, so runs from before the key keep their hash).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub start_ramp_s: f64,
}

fn check_range(check: &mut Checker, key: &str, r: &ActionRange) {
    let ok = [r.min, r.nominal, r.max].iter().all(|v| v.is_finite()) && r.min <= r.nominal && r.nominal <= r.max;
    if !ok {
        check.fail(
            key,
            format!("{{ min = {}, nominal = {}, max = {} }}", r.min, r.nominal, r.max),
            "needs finite min ≤ nominal ≤ max",
        );
    }
}

impl Validate for RobotConfig {
    fn validate(&self, check: &mut Checker) {
        let b = &self.body;
        check.positive("body.length_m", b.length_m);
        check.positive("body.width_m", b.width_m);
        check.positive("body.height_m", b.height_m);
        check.positive("body.mass_kg", b.mass_kg);
        check.positive("body.hip_x_m", b.hip_x_m);
        check.positive("body.hip_y_m", b.hip_y_m);
        check.within("body.hip_z_m", b.hip_z_m, -b.height_m.abs(), b.height_m.abs());
        let l = &self.leg;
        for (key, v) in [
            ("leg.l_m", l.l_m),
            ("leg.l1_m", l.l1_m),
            ("leg.l2_m", l.l2_m),
            ("leg.l3_m", l.l3_m),
            ("leg.hip_mass_kg", l.hip_mass_kg),
            ("leg.crank_mass_kg", l.crank_mass_kg),
            ("leg.lower_link_mass_kg", l.lower_link_mass_kg),
            ("leg.coupler_mass_kg", l.coupler_mass_kg),
            ("leg.foot_radius_m", l.foot_radius_m),
        ] {
            check.positive(key, v);
        }
        let s = &self.servo;
        check.positive("servo.kp_nm_per_rad", s.kp_nm_per_rad);
        check.non_negative("servo.kd_nms_per_rad", s.kd_nms_per_rad);
        check.positive("servo.max_torque_nm", s.max_torque_nm);
        check.positive("servo.max_speed_rad_s", s.max_speed_rad_s);
        check.non_negative("servo.armature_kgm2", s.armature_kgm2);
        let g = &self.gait;
        check.within("gait.frequency_hz", g.frequency_hz, 0.1, 10.0);
        check.positive("gait.clearance_m", g.clearance_m);
        check.within("gait.duty_factor", g.duty_factor, 0.5, 0.8);
        check.positive("gait.param_rate_mps", g.param_rate_mps);
        check.within("gait.min_transmission_deg", g.min_transmission_deg, 0.0, 60.0);
        check.within("gait.start_ramp_s", g.start_ramp_s, 0.0, 10.0);
        self.calibration.validate(check);
        check_range(check, "gait.step_length_m", &g.step_length_m);
        check_range(check, "gait.x_shift_m", &g.x_shift_m);
        check_range(check, "gait.z_shift_m", &g.z_shift_m);
        if g.step_length_m.min < 0.0 {
            check.fail("gait.step_length_m.min", g.step_length_m.min, "a step length must be ≥ 0");
        }
        if !check.is_clean() {
            return; // the geometry checks below need sane numbers
        }
        let leg = match self.five_bar() {
            Ok(leg) => leg,
            Err(e) => {
                check.fail("leg.l_m", l.l_m, e.to_string());
                return;
            }
        };
        let min_sin = g.min_transmission_deg.to_radians().sin();
        let stance = self.stance_foot();
        match leg.inverse_pose(stance) {
            Ok(pose) if pose.conditioning() >= min_sin => {}
            Ok(pose) => check.fail(
                "stance.foot_z_m",
                stance.z_m,
                format!(
                    "the standing pose is too close to a singular configuration (transmission {:.1}° < gait.min_transmission_deg = {}°)",
                    pose.conditioning().asin().to_degrees(),
                    g.min_transmission_deg
                ),
            ),
            Err(e) => check.fail(
                "stance.foot_z_m",
                format!("{} (with stance.foot_x_m = {})", stance.z_m, stance.x_m),
                format!("the standing pose must be reachable: {e}"),
            ),
        }
        if let Err(bad) = gait::check_envelope(&leg, stance, g) {
            check.fail(
                bad.key,
                bad.value,
                format!(
                    "the gait envelope leaves the leg's workspace at foot (x {:.4} m, z {:.4} m): {}",
                    bad.at.x_m, bad.at.z_m, bad.reason
                ),
            );
        }
    }
}

/// The default simulation settings, `configs/sim.toml`, compiled into the binary.
pub const DEFAULT_SIM_TOML: &str = include_str!("../configs/sim.toml");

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

/// Leaves an off (zero) optional term out of a resolved config, so that configs written
/// before the term existed keep their hash.
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Validate for SimConfig {
    fn validate(&self, check: &mut Checker) {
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

/// Which ARS variant (Mania et al. 2018).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Algorithm {
    /// V1-t: plain parameters, top-b directions.
    #[serde(rename = "v1-t")]
    V1t,
    /// V2-t: V1-t on states normalised by their running mean and std.
    #[serde(rename = "v2-t")]
    V2t,
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::V1t => "v1-t",
            Self::V2t => "v2-t",
        })
    }
}

/// Augmented Random Search settings (paper §III-E, §IV).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArsConfig {
    /// `v1-t` (the paper's) or `v2-t`.
    pub algorithm: Algorithm,
    /// Step size α.
    pub step_size: f64,
    /// Exploration noise ν (std of the parameter perturbation).
    pub noise: f64,
    /// Directions N sampled per iteration (2N rollouts).
    pub directions: usize,
    /// Top directions b used in the update (b ≤ N).
    pub top_directions: usize,
    /// Control steps per training rollout (500 × 20 ms = 10 s).
    pub episode_steps: usize,
    /// Standard deviation of the random initial W (Algorithm 1, line 1); 0 starts from
    /// W = 0, the open-loop gait.
    pub init_std: f64,
}

/// Evaluation of the current policy after every iteration (no exploration noise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainEvalConfig {
    /// Slopes evaluated (deg).
    pub slopes_deg: Vec<f64>,
    /// Heading of the evaluation walks (deg).
    pub heading_deg: f64,
    /// Control steps per evaluation walk.
    pub episode_steps: usize,
    /// Sensor-noise seed of the evaluation walks (the same every iteration).
    pub seed: u64,
}

/// One stage of the curriculum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    /// Name for logs.
    pub name: String,
    /// ARS iterations in this stage.
    pub iterations: usize,
    /// Slopes a rollout is drawn from (deg; one per direction, uniformly).
    pub slopes_deg: Vec<f64>,
    /// Headings a rollout is drawn from (deg).
    pub headings_deg: Vec<f64>,
    /// Terrains a rollout is drawn from (`plane`, `ramp`, `hills`; the slope and heading
    /// above lie under hills too). Left out, or `["plane"]`, it is not written to the
    /// resolved config, so older runs keep their hash.
    #[serde(default = "plane_only", skip_serializing_if = "is_plane_only")]
    pub terrains: Vec<TerrainKind>,
    /// The observation components (names of the policy file's `observation`) whose
    /// columns of W this stage trains, and whose normaliser statistics it updates; the
    /// rest of the policy is frozen exactly. Empty (the default): all of them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub train_observations: Vec<String>,
}

fn plane_only() -> Vec<TerrainKind> {
    vec![TerrainKind::Plane]
}

fn is_plane_only(t: &[TerrainKind]) -> bool {
    t == [TerrainKind::Plane]
}

/// Domain randomisation of the training rollouts: each direction (both of its signs)
/// walks a robot and ground drawn uniformly from these ranges, keyed on (seed,
/// iteration, direction) like its slope. The per-iteration evaluation walks the nominal
/// robot, so the log stays comparable from run to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomizeConfig {
    /// Foot–ground friction coefficient, [low, high].
    pub friction: [f64; 2],
    /// Factor on the trunk mass, [low, high] (1 = nominal).
    pub body_mass_scale: [f64; 2],
    /// Factor on the servos' maximum torque, [low, high] (1 = nominal).
    pub servo_torque_scale: [f64; 2],
    /// The gait's soft start `gait.start_ramp_s`, [low, high] (s); absent = the robot's.
    /// A short ramp starts the walk with the trunk rocking: a disturbance to learn from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_ramp_s: Option<[f64; 2]>,
}

impl RandomizeConfig {
    /// Checks every range under `randomize.*`.
    fn validate(&self, check: &mut Checker) {
        let ramp = self.start_ramp_s.map(|r| ("randomize.start_ramp_s", r, 0.0, 10.0));
        for (key, [lo, hi], min, max) in [
            ("randomize.friction", self.friction, 0.05, 2.0),
            ("randomize.body_mass_scale", self.body_mass_scale, 0.5, 2.0),
            ("randomize.servo_torque_scale", self.servo_torque_scale, 0.3, 2.0),
        ]
        .into_iter()
        .chain(ramp)
        {
            check.within(key, lo, min, max);
            check.within(key, hi, min, max);
            if lo > hi {
                check.fail(key, format!("[{lo}, {hi}]"), "must be [low, high] with low <= high");
            }
        }
    }
}

/// The training settings of a run (everything but the robot and the sim).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSettings {
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum, in order.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
}

impl TrainSettings {
    /// The settings from copies of their parts (a run file and a resolved config both
    /// hold them as loose fields).
    fn from_fields(
        seed: u64,
        ars: &ArsConfig,
        eval: &TrainEvalConfig,
        stage: &[StageConfig],
        randomize: &Option<RandomizeConfig>,
    ) -> Self {
        Self { seed, ars: ars.clone(), eval: eval.clone(), stage: stage.to_vec(), randomize: randomize.clone() }
    }

    /// Total iterations of the curriculum.
    pub fn total_iterations(&self) -> usize {
        self.stage.iter().map(|s| s.iterations).sum()
    }

    /// The stage (index) that iteration `it` (0-based) belongs to; iterations past the
    /// curriculum stay in the last stage.
    pub fn stage_of(&self, it: usize) -> usize {
        stage_of(&self.stage, it)
    }

    /// Sets the total number of iterations: the curriculum is cut after `total` (stages
    /// that would get no iterations are dropped) or its last stage is lengthened.
    pub fn set_total_iterations(&mut self, total: usize) {
        let mut left = total;
        for s in &mut self.stage {
            s.iterations = s.iterations.min(left);
            left -= s.iterations;
        }
        if let Some(last) = self.stage.last_mut() {
            last.iterations += left;
        }
        let keep_first = self.stage.first().cloned();
        self.stage.retain(|s| s.iterations > 0);
        if self.stage.is_empty()
            && let Some(first) = keep_first
        {
            self.stage.push(first); // total = 0: keep a stage so the curriculum stays valid
        }
    }
}

/// The index of the stage of `stages` that iteration `it` (0-based) belongs to; iterations
/// past the curriculum stay in the last stage.
pub fn stage_of(stages: &[StageConfig], it: usize) -> usize {
    let mut end = 0;
    for (i, s) in stages.iter().enumerate() {
        end += s.iterations;
        if it < end {
            return i;
        }
    }
    stages.len().saturating_sub(1)
}

fn check_slopes(check: &mut Checker, key: &str, slopes: &[f64]) {
    if slopes.is_empty() {
        check.fail(key, "[]", "needs at least one slope");
    }
    for v in slopes {
        check.within(key, *v, -45.0, 45.0);
    }
}

impl Validate for TrainSettings {
    fn validate(&self, check: &mut Checker) {
        let a = &self.ars;
        check.positive("ars.step_size", a.step_size);
        check.positive("ars.noise", a.noise);
        if a.directions == 0 {
            check.fail("ars.directions", a.directions, "needs at least 1 direction");
        }
        if a.top_directions == 0 || a.top_directions > a.directions {
            check.fail(
                "ars.top_directions",
                a.top_directions,
                format!("must be between 1 and ars.directions = {}", a.directions),
            );
        }
        if a.episode_steps == 0 {
            check.fail("ars.episode_steps", a.episode_steps, "must be at least 1");
        }
        check.within("ars.init_std", a.init_std, 0.0, 10.0);
        check_slopes(check, "eval.slopes_deg", &self.eval.slopes_deg);
        check.within("eval.heading_deg", self.eval.heading_deg, -360.0, 360.0);
        if self.eval.episode_steps == 0 {
            check.fail("eval.episode_steps", self.eval.episode_steps, "must be at least 1");
        }
        if self.stage.is_empty() {
            check.fail("stage", "[]", "the curriculum needs at least one [[stage]]");
        }
        for (i, s) in self.stage.iter().enumerate() {
            if s.iterations == 0 {
                check.fail(&format!("stage[{i}].iterations"), s.iterations, "must be at least 1");
            }
            check_slopes(check, &format!("stage[{i}].slopes_deg"), &s.slopes_deg);
            if s.headings_deg.is_empty() {
                check.fail(&format!("stage[{i}].headings_deg"), "[]", "needs at least one heading (e.g. [0.0])");
            }
            for name in &s.train_observations {
                if !crate::env::OBS_NAMES.contains(&name.as_str()) {
                    check.fail(
                        &format!("stage[{i}].train_observations"),
                        format!("{name:?}"),
                        format!("must name observation components: {}", crate::env::OBS_NAMES.join(", ")),
                    );
                }
            }
            if s.terrains.is_empty() {
                check.fail(&format!("stage[{i}].terrains"), "[]", "needs at least one terrain (e.g. [\"plane\"])");
            }
            for h in &s.headings_deg {
                check.within(&format!("stage[{i}].headings_deg"), *h, -360.0, 360.0);
            }
        }
        if let Some(r) = &self.randomize {
            r.validate(check);
        }
    }
}

/// The top-level file a run is described by (`configs/train.toml`): which robot and
/// which simulation settings (paths relative to this file), and the training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainFile {
    /// The robot description, relative to this file.
    pub robot: PathBuf,
    /// The simulation settings, relative to this file.
    pub sim: PathBuf,
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (`[randomize]`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
}

impl Validate for TrainFile {
    fn validate(&self, check: &mut Checker) {
        self.settings().validate(check);
    }
}

impl TrainFile {
    fn settings(&self) -> TrainSettings {
        TrainSettings::from_fields(self.seed, &self.ars, &self.eval, &self.stage, &self.randomize)
    }
}

/// Everything a run needs, resolved: what a run directory's `config.toml` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setup {
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
    /// The robot.
    pub robot: RobotConfig,
    /// The simulation settings.
    pub sim: SimConfig,
    /// Hashes of the configs this run was extended from (`train --resume DIR
    /// --iterations N` past its end): checkpoints written under them are this run's, since
    /// a longer last stage leaves every earlier iteration as it was.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extended_from: Vec<String>,
}

impl Validate for Setup {
    fn validate(&self, check: &mut Checker) {
        self.settings().validate(check);
        self.robot.validate(check);
        self.sim.validate(check);
    }
}

/// The built-in default run file, `configs/train.toml`.
pub const DEFAULT_TRAIN_TOML: &str = include_str!("../configs/train.toml");
/// The smoke run file, `configs/smoke.toml` (a few tiny iterations), compiled in.
pub const DEFAULT_SMOKE_TOML: &str = include_str!("../configs/smoke.toml");

impl Setup {
    /// The built-in defaults (`configs/train.toml` with `configs/robot.toml` and
    /// `configs/sim.toml`).
    pub fn builtin() -> Self {
        let file: TrainFile = builtin(DEFAULT_TRAIN_TOML, "configs/train.toml");
        Self::from_parts(file.settings(), RobotConfig::default_robot(), SimConfig::default_sim())
    }

    fn from_parts(t: TrainSettings, robot: RobotConfig, sim: SimConfig) -> Self {
        Self {
            seed: t.seed,
            ars: t.ars,
            eval: t.eval,
            stage: t.stage,
            randomize: t.randomize,
            robot,
            sim,
            extended_from: Vec::new(),
        }
    }

    /// The training settings alone.
    pub fn settings(&self) -> TrainSettings {
        TrainSettings::from_fields(self.seed, &self.ars, &self.eval, &self.stage, &self.randomize)
    }

    /// Replaces the training settings.
    pub fn set_settings(&mut self, t: TrainSettings) {
        self.seed = t.seed;
        self.ars = t.ars;
        self.eval = t.eval;
        self.stage = t.stage;
        self.randomize = t.randomize;
    }

    /// Loads a run file and the robot and sim files it names (relative to it).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let run: TrainFile = load(path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        // A missing robot or sim file: say where it was looked for and why there.
        let named = |key: &str, name: &Path, e: ConfigError| match e {
            ConfigError::Io { path: p, source } => ConfigError::Named {
                key: key.to_string(),
                name: name.display().to_string(),
                run_file: path.to_path_buf(),
                path: p,
                source,
            },
            other => other,
        };
        let robot = load(&base.join(&run.robot)).map_err(|e| named("robot", &run.robot, e))?;
        let sim = load(&base.join(&run.sim)).map_err(|e| named("sim", &run.sim, e))?;
        Ok(Self::from_parts(run.settings(), robot, sim))
    }

    /// Loads a resolved config (a run directory's `config.toml`).
    pub fn load_resolved(path: &Path) -> Result<Self, ConfigError> {
        load(path)
    }

    /// The resolved config as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not serialise the config: {e}\n"))
    }

    /// A stable 64-bit FNV-1a hash of the resolved config, as hex.
    pub fn hash(&self) -> String {
        crate::io::fnv1a_hex(self.to_toml().bytes())
    }
}
