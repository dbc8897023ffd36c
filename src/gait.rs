//! The trot generator: a phase clock, diagonal pairs half a cycle apart, and one
//! semi-elliptical foot trajectory per leg shaped by the 12-D action (paper eq. 16).
//!
//! Per leg, with centre (c_x, c_z) = standing foot + (x shift, z shift), step length L
//! and clearance h, and the leg's phase φ ∈ [0, 1):
//!
//! * swing, φ ∈ [0, 1 − β): s = φ/(1 − β), foot = (c_x − (L/2)·cos πs, c_z + h·sin πs):
//!   the upper half of the ellipse, from the back to the front;
//! * stance, φ ∈ [1 − β, 1): s = (φ − 1 + β)/β, foot = (c_x + L/2 − L·s, c_z): the flat
//!   chord, back at the constant speed fL/β, which pushes the body forward.
//!
//! β is the duty factor (`gait.duty_factor`): 0.5 is the ideal trot with no double
//! support; a little more gives both pairs a moment on the ground at each transfer.
//!
//! FL and RR have phase offset 0, FR and RL offset ½. The trajectory parameters follow a
//! new action at no more than `param_rate_mps`, so targets stay continuous.

use serde::{Deserialize, Serialize};

use crate::kinematics::{FiveBar, JointAngles, KinematicsError, Point2};

/// Bounds of the action and the trot's settings live with the gait (`[gait]` of the
/// robot file).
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

impl GaitConfig {
    /// The gait's own speed (m/s): a foot in stance moves its nominal step length in
    /// duty / frequency seconds.
    pub fn own_speed_mps(&self) -> f64 {
        self.step_length_m.nominal * self.frequency_hz / self.duty_factor
    }
}

/// Leaves a zero soft start out of a resolved config (runs from before it keep their hash).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Number of legs.
pub const LEGS: usize = 4;
/// Dimension of the action (paper eq. 16).
pub const ACTION_DIM: usize = 12;
/// Leg names, in the order used everywhere (action, servo targets, contacts).
pub const LEG_NAMES: [&str; LEGS] = ["FL", "FR", "RL", "RR"];

/// The action component that `a` becomes when the robot is mirrored left for right: the
/// same kind on the leg across (FL ↔ FR, RL ↔ RR). Step lengths and shifts lie in the
/// legs' planes, so none changes sign.
pub const fn mirror_action(a: usize) -> usize {
    a ^ 1
}
/// Phase offset of each leg (cycles): diagonal pairs FL+RR and FR+RL half a cycle apart.
pub const PHASE_OFFSET: [f64; LEGS] = [0.0, 0.5, 0.5, 0.0];

/// Names of the action components, in order.
pub fn action_names() -> [String; ACTION_DIM] {
    std::array::from_fn(|i| {
        let kind = ["step_length", "x_shift", "z_shift"][i / LEGS];
        format!("{kind}_{}", LEG_NAMES[i % LEGS])
    })
}

/// The physical trajectory parameters of all four legs (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitParams {
    /// Step length, the ellipse's major axis, per leg (m).
    pub step_length_m: [f64; LEGS],
    /// Forward shift of the ellipse centre, per leg (m).
    pub x_shift_m: [f64; LEGS],
    /// Upward shift of the ellipse centre, per leg (m).
    pub z_shift_m: [f64; LEGS],
}

impl GaitParams {
    fn as_array(&self) -> [f64; ACTION_DIM] {
        let mut out = [0.0; ACTION_DIM];
        out[..4].copy_from_slice(&self.step_length_m);
        out[4..8].copy_from_slice(&self.x_shift_m);
        out[8..].copy_from_slice(&self.z_shift_m);
        out
    }
    fn from_array(a: [f64; ACTION_DIM]) -> Self {
        Self {
            step_length_m: [a[0], a[1], a[2], a[3]],
            x_shift_m: [a[4], a[5], a[6], a[7]],
            z_shift_m: [a[8], a[9], a[10], a[11]],
        }
    }
}

/// A raw action that cannot be mapped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A component of the raw action is NaN.
    #[error("action component {index} ({name}) is NaN")]
    NaNAction {
        /// Index in the 12-D action.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A foot target could not be reached (only possible with a config that was not
    /// validated).
    #[error("leg {leg}: {source}")]
    Kinematics {
        /// Leg name.
        leg: &'static str,
        /// The kinematic failure.
        source: KinematicsError,
    },
}

/// Maps raw policy outputs to physical trajectory parameters.
///
/// Component i uses the range of its kind: raw −1 → `min`, 0 → `nominal`, +1 → `max`,
/// linear in between on each side; raw values beyond ±1 (including ±∞) are clipped to
/// the bound. NaN is an error. So every raw action maps inside the validated envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionMap {
    ranges: [ActionRange; 3],
    /// Per-leg nominal step lengths set by steering (m), in place of the range's nominal.
    step_nominal_m: Option<[f64; LEGS]>,
}

impl ActionMap {
    /// The map for a gait config.
    pub fn new(gait: &GaitConfig) -> Self {
        Self { ranges: [gait.step_length_m, gait.x_shift_m, gait.z_shift_m], step_nominal_m: None }
    }

    /// The map with each leg's step length centred on `nominal_m` (from steering) instead
    /// of the range's nominal: raw −1 … +1 still spans the range's offsets below and above
    /// it, and the result stays within ±max (a negative step length walks backwards).
    pub fn with_step_lengths(&self, nominal_m: [f64; LEGS]) -> Self {
        Self { step_nominal_m: Some(nominal_m), ..*self }
    }

    /// The parameters of the zero action: the nominal (open-loop) gait.
    pub fn nominal(&self) -> GaitParams {
        GaitParams::from_array(std::array::from_fn(|i| self.ranges[i / LEGS].nominal))
    }

    /// Raw action → physical parameters (see the type's docs).
    pub fn map(&self, raw: &[f64; ACTION_DIM]) -> Result<GaitParams, GaitError> {
        let mut out = [0.0; ACTION_DIM];
        for (i, (&a, o)) in raw.iter().zip(out.iter_mut()).enumerate() {
            if a.is_nan() {
                return Err(GaitError::NaNAction { index: i, name: action_names()[i].clone() });
            }
            let r = self.ranges[i / LEGS];
            let a = a.clamp(-1.0, 1.0);
            *o = match self.step_nominal_m {
                Some(n) if i < LEGS => {
                    let off = if a >= 0.0 { a * (r.max - r.nominal) } else { a * (r.nominal - r.min) };
                    (n[i] + off).clamp(-r.max, r.max)
                }
                _ if a >= 0.0 => r.nominal + a * (r.max - r.nominal),
                _ => r.nominal + a * (r.nominal - r.min),
            };
        }
        Ok(GaitParams::from_array(out))
    }
}

/// The trot generator's state: phase clock and current (rate-limited) parameters.
#[derive(Debug, Clone)]
pub struct TrotGenerator {
    frequency_hz: f64,
    clearance_m: f64,
    duty_factor: f64,
    param_rate_mps: f64,
    start_ramp_s: f64,
    elapsed_s: f64,
    stance: Point2,
    phase: f64,
    current: [f64; ACTION_DIM],
    target: [f64; ACTION_DIM],
}

impl TrotGenerator {
    /// A generator at phase 0 about the standing foot position `stance` (leg frame, m),
    /// heading for the nominal gait of `gait`. It starts from a zero step length, so the
    /// first targets are the standing pose, and the step length grows at the parameter
    /// rate limit: no jump from standing. With `gait.start_ramp_s` > 0 the step length is
    /// also scaled by t / start_ramp_s until then: the trunk speeds up over that time
    /// instead of in one step cycle.
    pub fn new(gait: &GaitConfig, stance: Point2) -> Self {
        let nominal = ActionMap::new(gait).nominal().as_array();
        let mut standing = nominal;
        standing[..LEGS].fill(0.0);
        Self {
            frequency_hz: gait.frequency_hz,
            clearance_m: gait.clearance_m,
            duty_factor: gait.duty_factor,
            param_rate_mps: gait.param_rate_mps,
            start_ramp_s: gait.start_ramp_s,
            elapsed_s: 0.0,
            stance,
            phase: 0.0,
            current: standing,
            target: nominal,
        }
    }

    /// Gait phase of pair FL+RR (cycles, in [0, 1)).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// The parameters the trajectory uses now (they lag a new action, rate-limited).
    pub fn current_params(&self) -> GaitParams {
        GaitParams::from_array(self.current)
    }

    /// Sets the parameters to move towards.
    pub fn set_params(&mut self, params: GaitParams) {
        self.target = params.as_array();
    }

    /// Advances the clock and the parameters by `dt_s` and returns the new foot targets.
    pub fn advance(&mut self, dt_s: f64) -> [Point2; LEGS] {
        self.elapsed_s += dt_s;
        self.phase += self.frequency_hz * dt_s;
        self.phase -= self.phase.floor();
        let max_step = self.param_rate_mps * dt_s;
        for (c, t) in self.current.iter_mut().zip(self.target) {
            *c += (t - *c).clamp(-max_step, max_step);
        }
        self.foot_targets()
    }

    /// The soft-start factor in [0, 1]: how much of the step length the trajectory uses
    /// now (1 once `gait.start_ramp_s` has passed, or without a ramp).
    pub fn start_factor(&self) -> f64 {
        if self.start_ramp_s > 0.0 { (self.elapsed_s / self.start_ramp_s).min(1.0) } else { 1.0 }
    }

    /// Which feet are on the stance chord at the current phase: the contacts the gait
    /// expects, for a robot without foot switches.
    pub fn in_stance(&self) -> [bool; LEGS] {
        std::array::from_fn(|leg| (self.phase + PHASE_OFFSET[leg]).fract() >= 1.0 - self.duty_factor)
    }

    /// The foot target of every leg at the current phase (leg frame, m).
    pub fn foot_targets(&self) -> [Point2; LEGS] {
        let p = GaitParams::from_array(self.current);
        let ramp = self.start_factor();
        std::array::from_fn(|leg| {
            let phase = (self.phase + PHASE_OFFSET[leg]).fract();
            let centre = Point2::new(self.stance.x_m + p.x_shift_m[leg], self.stance.z_m + p.z_shift_m[leg]);
            ellipse_point(centre, ramp * p.step_length_m[leg], self.clearance_m, self.duty_factor, phase)
        })
    }

    /// The eight servo targets (per leg θ1, θ2) for the current foot targets.
    pub fn servo_targets(&self, leg: &FiveBar) -> Result<[JointAngles; LEGS], GaitError> {
        let feet = self.foot_targets();
        let mut out = [JointAngles { theta1_rad: 0.0, theta2_rad: 0.0 }; LEGS];
        for (i, foot) in feet.iter().enumerate() {
            out[i] = leg.inverse(*foot).map_err(|source| GaitError::Kinematics { leg: LEG_NAMES[i], source })?;
        }
        Ok(out)
    }

    /// An upper bound on the speed of any foot target (m/s) for this config, over every
    /// action sequence: the nominal swing and stance speeds at the largest step length
    /// plus what the rate-limited parameters can add.
    pub fn max_target_speed_mps(gait: &GaitConfig) -> f64 {
        let l_max = gait.step_length_m.max.max(gait.step_length_m.min.abs());
        let f = gait.frequency_hz;
        let swing_s = (1.0 - gait.duty_factor) / f;
        let swing = std::f64::consts::PI / swing_s * (0.5 * l_max).max(gait.clearance_m);
        let stance = f * l_max / gait.duty_factor;
        // x moves by ½ of a step-length change plus all of an x-shift change; z by all of
        // a z-shift change (the clearance is fixed).
        let from_params = gait.param_rate_mps * (1.5f64.powi(2) + 1.0).sqrt();
        // The soft start scales the step length, moving x by up to ½·L_max per ramp time.
        let from_ramp = if gait.start_ramp_s > 0.0 { 0.5 * l_max / gait.start_ramp_s } else { 0.0 };
        swing.max(stance) + from_params + from_ramp
    }
}

/// The point of the semi-elliptical trajectory at leg phase `phase` ∈ [0, 1) with duty
/// factor `duty` (the stance fraction of the cycle).
pub fn ellipse_point(centre: Point2, step_length_m: f64, clearance_m: f64, duty: f64, phase: f64) -> Point2 {
    let half = 0.5 * step_length_m;
    let swing = 1.0 - duty;
    if phase < swing {
        let a = std::f64::consts::PI * phase / swing;
        Point2::new(centre.x_m - half * a.cos(), centre.z_m + clearance_m * a.sin())
    } else {
        let s = (phase - swing) / duty;
        Point2::new(centre.x_m + half - step_length_m * s, centre.z_m)
    }
}

/// Where the gait envelope leaves the workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeViolation {
    /// The config key most responsible.
    pub key: &'static str,
    /// Its value, as text.
    pub value: String,
    /// A foot position outside the workspace.
    pub at: Point2,
    /// Why it is outside.
    pub reason: String,
}

/// Checks that every foot position the gait can command — the whole box from the
/// furthest-back to the furthest-forward ellipse point and from the lowest chord to the
/// highest swing, on a 1 mm grid — is reachable with every transmission angle at least
/// `gait.min_transmission_deg` from singular.
pub fn check_envelope(leg: &FiveBar, stance: Point2, gait: &GaitConfig) -> Result<(), EnvelopeViolation> {
    let min_sin = gait.min_transmission_deg.to_radians().sin();
    let half_l = 0.5 * gait.step_length_m.max;
    let x0 = stance.x_m + gait.x_shift_m.min - half_l;
    let x1 = stance.x_m + gait.x_shift_m.max + half_l;
    let z0 = stance.z_m + gait.z_shift_m.min;
    let z1 = stance.z_m + gait.z_shift_m.max + gait.clearance_m;
    let steps = |lo: f64, hi: f64| ((hi - lo) / 1e-3).ceil().max(1.0) as usize;
    let (nx, nz) = (steps(x0, x1), steps(z0, z1));
    let half_nominal = 0.5 * gait.step_length_m.nominal;
    let within_nominal_steps = |x: f64| {
        (stance.x_m + gait.x_shift_m.min - half_nominal..=stance.x_m + gait.x_shift_m.max + half_nominal).contains(&x)
    };
    for iz in 0..=nz {
        for ix in 0..=nx {
            let p = Point2::new(x0 + (x1 - x0) * ix as f64 / nx as f64, z0 + (z1 - z0) * iz as f64 / nz as f64);
            let reason = match leg.inverse_pose(p) {
                Ok(pose) if pose.conditioning() >= min_sin => continue,
                Ok(pose) => format!(
                    "transmission angle {:.1}° is below gait.min_transmission_deg = {}°",
                    pose.conditioning().asin().to_degrees(),
                    gait.min_transmission_deg
                ),
                Err(e) => e.to_string(),
            };
            // Blame the bound of the band the point lies in: the swing band above the
            // highest chord, the lowest chord, or the forward/backward reach.
            let (key, value) = if p.z_m > stance.z_m + gait.z_shift_m.max + 1e-9 {
                ("gait.clearance_m", format!("{} (with gait.z_shift_m.max = {})", gait.clearance_m, gait.z_shift_m.max))
            } else if (p.z_m - z0).abs() < 1e-9 && gait.z_shift_m.min < 0.0 && within_nominal_steps(p.x_m) {
                ("gait.z_shift_m.min", gait.z_shift_m.min.to_string())
            } else {
                ("gait.step_length_m.max", format!("{} (with the x shift range)", gait.step_length_m.max))
            };
            return Err(EnvelopeViolation { key, value, at: p, reason });
        }
    }
    Ok(())
}
