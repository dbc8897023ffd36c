//! The robot as data (`configs/robot.toml`): body, legs, servos, standing pose, the gait's
//! bounds (their type is the gait's, [`crate::gait::GaitConfig`]) and the servo calibration.

use serde::{Deserialize, Serialize};

use super::{Checker, Validate, builtin};
use crate::gait::{self, ActionRange, GaitConfig};
use crate::kinematics::{FiveBar, Point2};
use crate::steer::SteerConfig;

/// The default robot description, `configs/robot.toml`, compiled into the binary.
pub const DEFAULT_ROBOT_TOML: &str = include_str!("../../configs/robot.toml");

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
    /// Speed and yaw-rate commands and heading hold ([`crate::steer`]); left out, or
    /// exactly the defaults, it is not written to resolved configs.
    #[serde(default, skip_serializing_if = "SteerConfig::is_default")]
    pub steer: SteerConfig,
}

/// Number of servos.
pub const SERVOS: usize = 8;

/// How the exported controller turns servo angles into pulse widths, per servo in the
/// order FL θ1, FL θ2, FR θ1, FR θ2, RL θ1, RL θ2, RR θ1, RR θ2:
/// pulse_us = neutral_us + direction · us_per_rad · wrap(angle_rad − zero_rad), clamped to
/// [min_us, max_us], with wrap into (−π, π].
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
    /// Pulse frames the servo reads per second (Hz: an analog servo 50, a digital one up
    /// to ~330); the target is held between frames. 0 (the default): a new target every
    /// physics step, an ideal servo.
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub pulse_hz: f64,
    /// Dead band (µs of pulse width): a frame whose target is closer than this to the
    /// target held is ignored. 0 (the default): none.
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub deadband_us: f64,
    /// Pulse width per radian of the servo (µs/rad) that turns `deadband_us` into an
    /// angle; absent: 2000/π (500–2500 µs over 180°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pulse_us_per_rad: Option<f64>,
    /// Command-to-motion latency (s): a frame read moves the servo this much later.
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub latency_s: f64,
    /// Backlash at the horn (degrees, the whole play): the joint moves freely within it
    /// and the servo pushes only from its edges.
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub backlash_deg: f64,
    /// Internal resistance of the battery and wiring (Ω): the supply sags under the
    /// servos' current and their torque and speed with it. 0 (the default): a stiff supply.
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub supply_ohm: f64,
    /// The supply voltage at which `max_torque_nm` and `max_speed_rad_s` hold (V); absent: 6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supply_v: Option<f64>,
    /// Current each servo draws per N·m of torque it gives (A per N·m); absent: 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amps_per_nm: Option<f64>,
}

/// The allowed range of each hobby-servo effect: its key under `[servo]` (and, with
/// `servo_` before it unless it has it, under `[randomize]`), low, high.
pub const HOBBY_RANGES: [(&str, f64, f64); 5] = [
    ("pulse_hz", 0.0, 1000.0),
    ("deadband_us", 0.0, 100.0),
    ("latency_s", 0.0, 0.2),
    ("backlash_deg", 0.0, 10.0),
    ("supply_ohm", 0.0, 5.0),
];

/// The pulse width per radian of a hobby servo when the robot file names none (µs/rad).
pub const DEFAULT_PULSE_US_PER_RAD: f64 = 2000.0 / std::f64::consts::PI;

impl ServoConfig {
    /// True when none of the hobby-servo effects is on (the ideal servo).
    pub fn is_ideal(&self) -> bool {
        self.pulse_hz == 0.0
            && self.deadband_us == 0.0
            && self.latency_s == 0.0
            && self.backlash_deg == 0.0
            && self.supply_ohm == 0.0
    }

    /// The hobby-servo effects in the order of [`HOBBY_RANGES`].
    pub fn hobby_mut(&mut self) -> [&mut f64; 5] {
        [&mut self.pulse_hz, &mut self.deadband_us, &mut self.latency_s, &mut self.backlash_deg, &mut self.supply_ohm]
    }

    /// The dead band as an angle (rad).
    pub fn deadband_rad(&self) -> f64 {
        self.deadband_us / self.pulse_us_per_rad.unwrap_or(DEFAULT_PULSE_US_PER_RAD)
    }

    /// The supply's rated voltage (V).
    pub fn supply_v(&self) -> f64 {
        self.supply_v.unwrap_or(6.0)
    }

    /// The current per N·m of torque (A/(N·m)).
    pub fn amps_per_nm(&self) -> f64 {
        self.amps_per_nm.unwrap_or(2.0)
    }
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
        let values = [s.pulse_hz, s.deadband_us, s.latency_s, s.backlash_deg, s.supply_ohm];
        for ((key, lo, hi), v) in HOBBY_RANGES.into_iter().zip(values) {
            check.within(&format!("servo.{key}"), v, lo, hi);
        }
        if let Some(u) = s.pulse_us_per_rad {
            check.within("servo.pulse_us_per_rad", u, 100.0, 5000.0);
        }
        if let Some(v) = s.supply_v {
            check.within("servo.supply_v", v, 1.0, 30.0);
        }
        if let Some(a) = s.amps_per_nm {
            check.within("servo.amps_per_nm", a, 0.0, 20.0);
        }
        let g = &self.gait;
        check.within("gait.frequency_hz", g.frequency_hz, 0.1, 10.0);
        check.positive("gait.clearance_m", g.clearance_m);
        check.within("gait.duty_factor", g.duty_factor, 0.5, 0.8);
        check.positive("gait.param_rate_mps", g.param_rate_mps);
        check.within("gait.min_transmission_deg", g.min_transmission_deg, 0.0, 60.0);
        check.within("gait.start_ramp_s", g.start_ramp_s, 0.0, 10.0);
        self.calibration.validate(check);
        let st = &self.steer;
        check.within("steer.min_speed_mps", st.min_speed_mps, -1.0, 0.0);
        check.within("steer.max_speed_mps", st.max_speed_mps, 0.0, 2.0);
        check.within("steer.max_yaw_rate_deg_s", st.max_yaw_rate_deg_s, 0.0, 360.0);
        check.within("steer.track_m", st.track_m, 0.01, 2.0);
        check.within("steer.gyro_calibration_s", st.gyro_calibration_s, 0.0, 60.0);
        check.within("steer.speed_ki", st.speed_ki, 0.0, 50.0);
        check.within("steer.stride_speed_ratio", st.stride_speed_ratio, 0.2, 5.0);
        check.within("steer.slope_speed_mps_per_rad", st.slope_speed_mps_per_rad, -5.0, 5.0);
        check.within("steer.heading_err_kp", st.heading_err_kp, 0.0, 50.0);
        check.within("steer.heading_err_ki", st.heading_err_ki, 0.0, 50.0);
        check.within("steer.heading_kp", st.heading_kp, 0.0, 50.0);
        check.within("steer.filter_s", st.filter_s, 0.0, 5.0);
        check_range(check, "gait.step_length_m", &g.step_length_m);
        check_range(check, "gait.x_shift_m", &g.x_shift_m);
        check_range(check, "gait.z_shift_m", &g.z_shift_m);
        if g.step_length_m.min < 0.0 {
            check.fail("gait.step_length_m.min", g.step_length_m.min, "a step length must be ≥ 0");
        }
        if !check.is_clean() {
            return; // the geometry checks below need sane numbers
        }
        self.validate_geometry(check);
    }
}

impl RobotConfig {
    /// The standing pose reachable and well conditioned, the gait's envelope inside the
    /// leg's workspace (with sane numbers everywhere).
    fn validate_geometry(&self, check: &mut Checker) {
        let (l, g) = (&self.leg, &self.gait);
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
