//! The PID baseline (the paper's comparison, refs 28–29): the same trot generator, with
//! the per-leg z shifts set by PID loops on the body's roll and pitch relative to the
//! estimated slope, and the step lengths of the left and right legs set apart by a PID
//! loop on the heading. It sees exactly the policy's observation.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{Checker, ConfigError, Validate, load};
use crate::env::OBS_DIM;
use crate::eval::Controller;
use crate::gait::{ACTION_DIM, LEGS};

/// The default gains, `configs/pid.toml`, compiled into the binary.
pub use crate::config::DEFAULT_PID_TOML;

/// Gains of one PID loop, in raw action units per radian (a raw action of ±1 is the end
/// of the component's range).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain (1/rad).
    pub kp: f64,
    /// Integral gain (1/(rad·s)).
    pub ki: f64,
    /// Derivative gain (s/rad).
    pub kd: f64,
    /// Limit of the integral term's contribution (raw action units).
    pub integral_limit: f64,
}

/// The PID baseline's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Roll error (body roll − estimated slope roll) → z shifts, left against right.
    pub roll: PidGains,
    /// Pitch error (body pitch − estimated slope pitch) → z shifts, front against rear.
    pub pitch: PidGains,
    /// Heading error (estimated yaw) → step lengths, left against right.
    pub yaw: PidGains,
    /// Control period (s); the environment's is 0.02.
    pub dt_s: f64,
}

impl Validate for PidConfig {
    fn validate(&self, check: &mut Checker) {
        for (name, g) in [("roll", &self.roll), ("pitch", &self.pitch), ("yaw", &self.yaw)] {
            check.non_negative(&format!("{name}.kp"), g.kp);
            check.non_negative(&format!("{name}.ki"), g.ki);
            check.non_negative(&format!("{name}.kd"), g.kd);
            check.non_negative(&format!("{name}.integral_limit"), g.integral_limit);
        }
        check.positive("dt_s", self.dt_s);
    }
}

impl PidConfig {
    /// The built-in gains.
    pub fn builtin() -> Self {
        crate::config::builtin(DEFAULT_PID_TOML, "configs/pid.toml")
    }

    /// Loads gains from a file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        load(path)
    }

    /// The gains at `path`, or the built-in ones without it.
    pub fn load_or_builtin(path: Option<&Path>) -> Result<Self, ConfigError> {
        path.map_or_else(|| Ok(Self::builtin()), Self::load)
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Loop {
    integral: f64,
    prev: Option<f64>,
}

impl Loop {
    fn output(&mut self, g: &PidGains, error: f64, dt: f64) -> f64 {
        let limit = if g.ki > 0.0 { g.integral_limit / g.ki } else { 0.0 };
        self.integral = (self.integral + error * dt).clamp(-limit, limit);
        let derivative = self.prev.map_or(0.0, |p| (error - p) / dt);
        self.prev = Some(error);
        g.kp * error + g.ki * self.integral + g.kd * derivative
    }
}

/// The PID controller.
#[derive(Debug, Clone)]
pub struct Pid {
    cfg: PidConfig,
    roll: Loop,
    pitch: Loop,
    yaw: Loop,
}

impl Pid {
    /// A controller with zeroed integrators.
    pub fn new(cfg: PidConfig) -> Self {
        Self { cfg, roll: Loop::default(), pitch: Loop::default(), yaw: Loop::default() }
    }
}

/// +1 for the left legs (FL, RL), −1 for the right.
const LEFT: [f64; LEGS] = [1.0, -1.0, 1.0, -1.0];
/// +1 for the front legs (FL, FR), −1 for the rear.
const FRONT: [f64; LEGS] = [1.0, 1.0, -1.0, -1.0];

impl Controller for Pid {
    fn name(&self) -> &str {
        "pid"
    }

    fn act(&mut self, obs: &[f64; OBS_DIM]) -> [f64; ACTION_DIM] {
        let (roll, pitch, yaw) = (obs[6], obs[7], obs[8]);
        let (slope_roll, slope_pitch) = (obs[9], obs[10]);
        let dt = self.cfg.dt_s;
        // Roll > 0: the left side is high; shorten the left legs (raise their ellipse),
        // lengthen the right ones. Pitch > 0: the nose is low; lengthen the front legs.
        let u_roll = self.roll.output(&self.cfg.roll, roll - slope_roll, dt);
        let u_pitch = self.pitch.output(&self.cfg.pitch, pitch - slope_pitch, dt);
        // Yaw > 0: turned left; longer left steps turn it back right.
        let u_yaw = self.yaw.output(&self.cfg.yaw, yaw, dt);
        let mut a = [0.0; ACTION_DIM];
        for leg in 0..LEGS {
            a[leg] = u_yaw * LEFT[leg];
            a[2 * LEGS + leg] = u_roll * LEFT[leg] - u_pitch * FRONT[leg];
        }
        a
    }
}
