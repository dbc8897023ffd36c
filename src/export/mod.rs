//! `spotdog export`: the whole on-board controller ([`crate::onboard::Onboard`]) as a
//! portable C99 library, with the policy, robot and gait numbers of a config written in as
//! exact hexadecimal constants.
//!
//! The C code (`spotdog.c`, `spotdog.h`, `example_main.c`, `Makefile`, beside this file)
//! is the same for every robot; `spotdog_params.h` holds the numbers and `README.md` says
//! how to use it. The C follows the Rust controller operation by operation, so built in
//! double without contraction or fast-math it gives the same servo targets to the bit
//! (tests/export.rs checks it).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::config::{RobotConfig, SERVOS, Setup, SimConfig};
use crate::env::SETTLE_S;
use crate::gait::LEGS;
use crate::kinematics::{FiveBar, JointAngles};
use crate::obs::{
    CROSS_ROLL_SCALE_RAD, CROSS_SLOPE_DEADBAND_RAD, CROSS_SLOPE_SCALE_RAD, CROSS_YAW_SCALE_RAD, PAPER_DIM,
    TURN_SLOPE_PITCH_SCALE_RAD,
};
use crate::onboard::{Onboard, OnboardError};
use crate::policy::{self, LinearPolicy, Provenance};
use crate::sim::robot::hip_a_in_body;

const SPOTDOG_H: &str = include_str!("spotdog.h");
const SPOTDOG_C: &str = include_str!("spotdog.c");
const EXAMPLE_MAIN_C: &str = include_str!("example_main.c");
const ROBOT_MAIN_C: &str = include_str!("robot_main.c");
const MAKEFILE: &str = include_str!("Makefile");
const README_MD: &str = include_str!("README.md");

/// The files an export writes.
pub const FILES: [&str; 7] =
    ["spotdog.h", "spotdog.c", "spotdog_params.h", "example_main.c", "robot_main.c", "Makefile", "README.md"];

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The controller cannot run on a robot with this config.
    #[error("{0}")]
    Onboard(#[from] OnboardError),
    /// A number is not finite.
    #[error("{what} is {value}: an exported controller needs finite numbers")]
    NotFinite {
        /// Which number.
        what: String,
        /// Its value.
        value: f64,
    },
    /// The output folder is in the way.
    #[error("{}: {message}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing failed.
    #[error("cannot write the export into {}: {source}", path.display())]
    Io {
        /// Where.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// What was exported.
#[derive(Debug, Clone)]
pub struct Exported {
    /// The folder written.
    pub dir: PathBuf,
    /// The policy's fingerprint ([`policy::fingerprint`]).
    pub policy_hash: String,
    /// The hash of the config the numbers came from.
    pub config_hash: String,
    /// Set when the policy was trained under another config hash than the one exported
    /// (its provenance's `config_hash`).
    pub trained_config_hash: Option<String>,
}

/// `x` as a C99 hexadecimal floating constant that reads back as exactly `x`.
pub fn hex_float(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    let bits = x.to_bits();
    let sign = if bits >> 63 == 1 { "-" } else { "" };
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let mant = bits & ((1u64 << 52) - 1);
    Some(match (exp, mant) {
        (0, 0) => format!("{sign}0x0p+0"),
        (0, m) => format!("{sign}0x0.{m:013x}p-1022"),
        (e, m) => format!("{sign}0x1.{m:013x}p{:+}", e - 1023),
    })
}

struct Params {
    text: String,
}

impl Params {
    fn hex(what: &str, x: f64) -> Result<String, ExportError> {
        hex_float(x).ok_or_else(|| ExportError::NotFinite { what: what.to_string(), value: x })
    }
    fn scalar(&mut self, name: &str, x: f64, doc: &str) -> Result<(), ExportError> {
        let h = Self::hex(name, x)?;
        let _ = writeln!(self.text, "#define {name} {h} /* {x:e}: {doc} */");
        Ok(())
    }
    fn int(&mut self, name: &str, v: usize, doc: &str) {
        let _ = writeln!(self.text, "#define {name} {v} /* {doc} */");
    }
    fn string(&mut self, name: &str, v: &str, doc: &str) {
        let _ = writeln!(self.text, "#define {name} \"{v}\" /* {doc} */");
    }
    fn list(what: &str, xs: &[f64]) -> Result<String, ExportError> {
        let items: Result<Vec<String>, ExportError> =
            xs.iter().enumerate().map(|(i, &x)| Self::hex(&format!("{what}[{i}]"), x)).collect();
        Ok(format!("{{{}}}", items?.join(", ")))
    }
    fn array(&mut self, name: &str, xs: &[f64], doc: &str) -> Result<(), ExportError> {
        let l = Self::list(name, xs)?;
        let _ = writeln!(self.text, "/* {doc} */\n#define {name} {l}");
        Ok(())
    }
    fn rows(&mut self, name: &str, rows: &[Vec<f64>], doc: &str) -> Result<(), ExportError> {
        let items: Result<Vec<String>, ExportError> =
            rows.iter().enumerate().map(|(i, r)| Self::list(&format!("{name}[{i}]"), r)).collect();
        let _ = writeln!(self.text, "/* {doc} */\n#define {name} {{ \\\n    {} }}", items?.join(", \\\n    "));
        Ok(())
    }
}

/// The text of `spotdog_params.h` for `policy` on `setup`'s robot and estimator.
pub fn params_header(
    setup: &Setup,
    policy: &LinearPolicy,
    provenance: &Provenance,
    source: &str,
) -> Result<String, ExportError> {
    let onboard = Onboard::new(&setup.robot, &setup.sim, policy, Default::default())?;
    let leg = setup.robot.five_bar().map_err(OnboardError::from)?;
    let stand = onboard.stand();
    let mut p = Params { text: String::new() };
    header_section(&mut p, setup, policy, provenance, source);
    timing_section(&mut p, &setup.sim, &onboard)?;
    leg_section(&mut p, &setup.robot, &leg, stand)?;
    gait_section(&mut p, &setup.robot)?;
    steer_section(&mut p, &setup.robot, &setup.sim)?;
    policy_section(&mut p, policy)?;
    calibration_section(&mut p, setup, stand)?;
    p.text.push_str("\n#endif\n");
    Ok(p.text)
}

/// The header's guard and where its numbers came from.
fn header_section(p: &mut Params, setup: &Setup, policy: &LinearPolicy, provenance: &Provenance, source: &str) {
    let _ = writeln!(
        p.text,
        "/* Generated by spotdog {} (`spotdog export`) from {source}.\n * Do not edit: change the config or the policy and export again. */\n\
         #ifndef SPOTDOG_PARAMS_H\n#define SPOTDOG_PARAMS_H\n",
        env!("CARGO_PKG_VERSION")
    );
    p.string("SPOTDOG_VERSION", env!("CARGO_PKG_VERSION"), "the spotdog that exported this");
    p.string("SPOTDOG_POLICY_HASH", &policy::fingerprint(policy), "fingerprint of W and the normaliser");
    p.string("SPOTDOG_CONFIG_HASH", &controller_config_hash(setup), "hash of the config the numbers below came from");
    p.string("SPOTDOG_TRAINED_CONFIG_HASH", &provenance.config_hash, "hash of the config the policy was trained with");
    p.int("SPOTDOG_TRAINED_ITERATION", provenance.iteration, "ARS iteration of the policy");
}

/// The tick, the control period, the settling and the estimator.
fn timing_section(p: &mut Params, sim: &SimConfig, onboard: &Onboard) -> Result<(), ExportError> {
    p.text.push_str("\n/* timing */\n");
    p.scalar("SPOTDOG_DT_S", sim.dt_s(), "physics tick: call spotdog_step at this period")?;
    p.int("SPOTDOG_SUBSTEPS", sim.substeps_per_control(), "ticks per control period (the policy runs once per period)");
    p.int("SPOTDOG_SETTLE_TICKS", onboard.settle_ticks(), &format!("ticks of standing first ({SETTLE_S} s)"));
    p.text.push_str("\n/* estimator */\n");
    let e = &sim.estimator;
    p.scalar("SPOTDOG_GRAVITY_MPS2", sim.physics.gravity_mps2, "gravity")?;
    p.scalar("SPOTDOG_MAHONY_KP", e.mahony_kp, "attitude filter proportional gain (1/s)")?;
    p.scalar("SPOTDOG_MAHONY_KI", e.mahony_ki, "attitude filter integral gain (1/s^2)")?;
    p.scalar("SPOTDOG_ACCEL_TRUST_BAND", e.accel_trust_band, "accelerometer used when |a| is within g(1 +- band)")?;
    p.scalar("SPOTDOG_SLOPE_TAU_S", e.slope_time_constant_s, "slope estimate low-pass time constant")?;
    p.int(
        "SPOTDOG_LEG_ODOMETRY",
        usize::from(e.leg_odometry),
        "take leg odometry's acceleration off the accelerometer",
    );
    p.scalar("SPOTDOG_ODOMETRY_TAU_S", e.odometry_time_constant_s, "leg odometry low-pass time constant")?;
    Ok(())
}

/// The five-bar leg, the hips and the standing pose.
fn leg_section(p: &mut Params, robot: &RobotConfig, leg: &FiveBar, stand: JointAngles) -> Result<(), ExportError> {
    p.text.push_str("\n/* the five-bar leg and the standing pose */\n");
    p.scalar("SPOTDOG_L_M", leg.l_m(), "hip servo spacing AF")?;
    p.scalar("SPOTDOG_L1_M", leg.l1_m(), "cranks AB = FE")?;
    p.scalar("SPOTDOG_L2_M", leg.l2_m(), "couplers BC = CE")?;
    p.scalar("SPOTDOG_L3_M", leg.l3_m(), "foot extension CD")?;
    p.scalar("SPOTDOG_LT_M", leg.lt_m(), "BD = l2 + l3")?;
    let hips: Vec<Vec<f64>> = (0..LEGS)
        .map(|i| {
            let h = hip_a_in_body(robot, i);
            vec![h.x, h.y, h.z]
        })
        .collect();
    p.rows("SPOTDOG_HIPS_M", &hips, "hip servo A of each leg in the trunk frame (m): FL, FR, RL, RR")?;
    p.scalar("SPOTDOG_STANCE_X_M", robot.stance.foot_x_m, "standing foot, leg frame")?;
    p.scalar("SPOTDOG_STANCE_Z_M", robot.stance.foot_z_m, "standing foot, leg frame")?;
    p.scalar("SPOTDOG_STAND_THETA1_RAD", stand.theta1_rad, "standing pose, servo A")?;
    p.scalar("SPOTDOG_STAND_THETA2_RAD", stand.theta2_rad, "standing pose, servo F")?;
    Ok(())
}

/// The trot generator and the action ranges.
fn gait_section(p: &mut Params, robot: &RobotConfig) -> Result<(), ExportError> {
    p.text.push_str("\n/* the trot generator */\n");
    let g = &robot.gait;
    p.scalar("SPOTDOG_FREQUENCY_HZ", g.frequency_hz, "gait frequency")?;
    p.scalar("SPOTDOG_CLEARANCE_M", g.clearance_m, "swing height")?;
    p.scalar("SPOTDOG_DUTY_FACTOR", g.duty_factor, "stance fraction of the cycle")?;
    p.scalar("SPOTDOG_PARAM_RATE_MPS", g.param_rate_mps, "rate limit of the trajectory parameters")?;
    p.scalar("SPOTDOG_START_RAMP_S", g.start_ramp_s, "soft start: step length grows over this time (0: none)")?;
    let ranges: Vec<Vec<f64>> =
        [g.step_length_m, g.x_shift_m, g.z_shift_m].iter().map(|r| vec![r.min, r.nominal, r.max]).collect();
    p.rows("SPOTDOG_ACTION_RANGES", &ranges, "step length, x shift, z shift (m): min, nominal, max")?;
    Ok(())
}

/// The steering's limits and gains ([`crate::steer`]), and what they give per control
/// period, computed here as the Rust steering computes them.
fn steer_section(p: &mut Params, robot: &RobotConfig, sim: &SimConfig) -> Result<(), ExportError> {
    p.text.push_str("\n/* steering: speed and yaw-rate commands, heading hold */\n");
    let c = &robot.steer;
    let dt = sim.control_dt_s();
    p.scalar("SPOTDOG_CONTROL_DT_S", dt, "control period: the policy and the steering run at this period")?;
    p.scalar("SPOTDOG_STEER_MIN_SPEED_MPS", c.min_speed_mps, "slowest commanded speed (negative: backwards)")?;
    p.scalar("SPOTDOG_STEER_MAX_SPEED_MPS", c.max_speed_mps, "fastest commanded speed")?;
    p.scalar(
        "SPOTDOG_STEER_MAX_YAW_RATE_RAD_S",
        c.max_yaw_rate_deg_s.to_radians(),
        &format!("largest commanded yaw rate either way ({} deg/s)", c.max_yaw_rate_deg_s),
    )?;
    p.scalar("SPOTDOG_STEER_TRACK_M", c.track_m, "effective track of skid steering")?;
    p.scalar("SPOTDOG_STEER_SPEED_KI", c.speed_ki, "integral gain on the leg-odometry speed error (1/s)")?;
    p.scalar(
        "SPOTDOG_STEER_SPEED_FILTER_K",
        (dt / c.filter_s.max(dt)).min(1.0),
        &format!("low-pass gain per control period on the measured speed (time constant {} s)", c.filter_s),
    )?;
    p.scalar(
        "SPOTDOG_STEER_SPEED_SPAN_MPS",
        0.5 * (c.max_speed_mps - c.min_speed_mps),
        "anti-windup: the speed integral trims at most this",
    )?;
    p.scalar("SPOTDOG_STEER_STRIDE_SPEED_RATIO", c.stride_speed_ratio, "walked speed per stride speed")?;
    p.scalar(
        "SPOTDOG_STEER_SLOPE_SPEED_MPS_PER_RAD",
        c.slope_speed_mps_per_rad,
        "speed the walk loses per rad of slope pitch up its heading, added back (m/s per rad)",
    )?;
    p.scalar(
        "SPOTDOG_STEER_STRIDE_PER_MPS_S",
        robot.gait.duty_factor / robot.gait.frequency_hz,
        "step length per side speed: duty / frequency (s)",
    )?;
    p.scalar("SPOTDOG_STEER_HEADING_ERR_KP", c.heading_err_kp, "yaw rate per rad of lag behind the reference (1/s)")?;
    p.scalar("SPOTDOG_STEER_HEADING_ERR_KI", c.heading_err_ki, "integral gain on that lag (1/s^2)")?;
    p.scalar("SPOTDOG_STEER_HEADING_KP", c.heading_kp, "heading hold: yaw rate per rad still to go (1/s)")?;
    p.scalar(
        "SPOTDOG_GYRO_CALIBRATION_S",
        c.gyro_calibration_s,
        "robot_main.c averages the gyro at rest this long and takes it off every reading",
    )?;
    p.scalar(
        "SPOTDOG_OWN_SPEED_MPS",
        robot.gait.own_speed_mps(),
        "the gait's own speed: nominal step * frequency / duty",
    )?;
    p.scalar(
        "SPOTDOG_COMMAND_SPEED_SCALE_MPS",
        crate::obs::COMMAND_SPEED_SCALE_MPS,
        "command_speed_t = (commanded speed - own speed) / this",
    )?;
    p.scalar(
        "SPOTDOG_COMMAND_YAW_RATE_SCALE_RAD_S",
        crate::obs::COMMAND_YAW_RATE_SCALE_RAD_S,
        "command_yaw_rate_t = commanded yaw rate / this",
    )?;
    Ok(())
}

/// The observation layout, the normaliser and W.
fn policy_section(p: &mut Params, policy: &LinearPolicy) -> Result<(), ExportError> {
    p.text.push_str("\n/* the policy a = W (s - mean) / std */\n");
    let dim = policy.layout.dim();
    p.int("SPOTDOG_OBS_DIM", dim, &format!("observation components ({} layout)", policy.layout.key()));
    p.scalar(
        "SPOTDOG_CROSS_SLOPE_DEADBAND_RAD",
        CROSS_SLOPE_DEADBAND_RAD,
        "a slope roll within this reads as none in the cross-slope components",
    )?;
    p.scalar(
        "SPOTDOG_CROSS_SLOPE_SCALE_RAD",
        CROSS_SLOPE_SCALE_RAD,
        "cross_slope_t = max(|slope roll| - dead band, 0) / this; cross_slope_roll_t the same with the sign of the slope roll",
    )?;
    p.scalar("SPOTDOG_CROSS_YAW_SCALE_RAD", CROSS_YAW_SCALE_RAD, "cross_slope_x_yaw_t = cross_slope_t * yaw_t / this")?;
    p.scalar(
        "SPOTDOG_CROSS_ROLL_SCALE_RAD",
        CROSS_ROLL_SCALE_RAD,
        "cross_slope_x_roll_t = cross_slope_t * roll_t / this",
    )?;
    p.scalar(
        "SPOTDOG_TURN_SLOPE_PITCH_SCALE_RAD",
        TURN_SLOPE_PITCH_SCALE_RAD,
        "command_turn_x_slope_pitch_t = command_turn_t * slope_pitch_t / this",
    )?;
    p.scalar(
        "SPOTDOG_STEEP_FROM_RAD",
        crate::obs::STEEP_FROM_RAD,
        "a slope pitch of at most this reads as none in the steepness components",
    )?;
    p.scalar(
        "SPOTDOG_STEEP_SCALE_RAD",
        crate::obs::STEEP_SCALE_RAD,
        "steep_t = max(|slope pitch| - steep from, 0) / this, positive uphill (slope pitch < 0)",
    )?;
    p.scalar(
        "SPOTDOG_STEEP_PITCH_SCALE_RAD",
        crate::obs::STEEP_PITCH_SCALE_RAD,
        "steep_x_pitch_t = steep_t * (pitch_t - slope pitch) / this",
    )?;
    p.int("SPOTDOG_NORMALIZED", usize::from(policy.normalizer.is_some()), "1: normalise the observation (V2-t)");
    // The normaliser covers the paper's components; mean 0 and std 1 leave the others as
    // they are, to the bit.
    let (mean, std): (Vec<f64>, Vec<f64>) = (0..dim)
        .map(|i| match &policy.normalizer {
            Some(n) if i < PAPER_DIM => (n.mean[i], n.std(i)),
            _ => (0.0, 1.0),
        })
        .unzip();
    p.array("SPOTDOG_OBS_MEAN", &mean, "observation mean")?;
    p.array("SPOTDOG_OBS_STD", &std, "observation standard deviation")?;
    // Only a layout that reads the command can have it (checked when the file is read).
    let attenuated = policy.turn_attenuation != 0.0 && dim >= crate::obs::COMMAND_DIM;
    p.int("SPOTDOG_TURN_ATTENUATION_ON", usize::from(attenuated), "1: scale the answer to the walk while turning");
    p.scalar(
        "SPOTDOG_TURN_ATTENUATION",
        if attenuated { policy.turn_attenuation } else { 0.0 },
        "components 0-14 and 19- scaled by max(0, 1 - this * |command_yaw_rate_t|)",
    )?;
    p.scalar(
        "SPOTDOG_TURN_ATTENUATION_FADE_RAD",
        if attenuated { policy.turn_attenuation_fade_rad } else { 0.0 },
        "if not 0: the attenuation times max(0, 1 - sqrt(obs[9]^2 + obs[10]^2) / this)",
    )?;
    let w: Vec<Vec<f64>> = policy.w.iter().map(|r| r[..dim].to_vec()).collect();
    p.rows("SPOTDOG_W", &w, "W: one row per action component, one column per observation component")?;
    Ok(())
}

/// The servo calibration of the pulse widths.
fn calibration_section(p: &mut Params, setup: &Setup, stand: JointAngles) -> Result<(), ExportError> {
    let robot = &setup.robot;
    p.text.push_str("\n/* servo calibration: pulse = neutral + direction * us_per_rad * (angle - zero), clamped */\n");
    let c = &robot.calibration;
    p.array("SPOTDOG_CAL_NEUTRAL_US", &c.neutral_us, "pulse at the zero angle (us)")?;
    p.array("SPOTDOG_CAL_ZERO_RAD", &zero_angles(setup, stand), "servo angle of the neutral pulse (rad)")?;
    p.array("SPOTDOG_CAL_DIRECTION", &c.direction, "+1 or -1")?;
    p.array("SPOTDOG_CAL_US_PER_RAD", &c.us_per_rad, "us per rad")?;
    p.scalar("SPOTDOG_CAL_MIN_US", c.min_us, "shortest pulse")?;
    p.scalar("SPOTDOG_CAL_MAX_US", c.max_us, "longest pulse")?;
    Ok(())
}

/// The hash of `setup` as far as the controller is concerned: the resolved config with
/// the servo calibration (which training does not see) at its defaults, so a policy's
/// `config_hash` matches it after calibrating.
pub fn controller_config_hash(setup: &Setup) -> String {
    let mut s = setup.clone();
    s.robot.calibration = Default::default();
    s.hash()
}

/// Eight servo angles in the exported order (FL θ1, FL θ2, FR θ1, … RR θ2).
pub fn servo_angles(targets: &crate::onboard::Targets) -> [f64; SERVOS] {
    std::array::from_fn(|i| if i % 2 == 0 { targets[i / 2].theta1_rad } else { targets[i / 2].theta2_rad })
}

/// The angle (rad) that gets each servo's neutral pulse: the calibration's `zero_rad`, or
/// the standing pose's angles when it gives none.
fn zero_angles(setup: &Setup, stand: crate::kinematics::JointAngles) -> [f64; SERVOS] {
    let c = &setup.robot.calibration;
    match <[f64; SERVOS]>::try_from(c.zero_rad.as_slice()) {
        Ok(z) => z,
        Err(_) => servo_angles(&[stand; LEGS]),
    }
}

/// Pulse widths (µs) for servo targets, by the robot's calibration, in the exported C's
/// order of operations. The angle from the servo's zero is wrapped into (−π, π]: the IK's
/// angles are in (−π, π], and a crank that points backwards (θ1 ≈ −3.05 rad standing)
/// crosses ±π within every stride, which without the wrap would read as a 2π turn and
/// drive the pulse to its limit.
pub fn pulse_widths(
    setup: &Setup,
    stand: crate::kinematics::JointAngles,
    targets: &crate::onboard::Targets,
) -> [f64; 8] {
    let c = &setup.robot.calibration;
    let (angle, zero) = (servo_angles(targets), zero_angles(setup, stand));
    std::array::from_fn(|i| {
        let pulse = c.neutral_us[i] + c.direction[i] * c.us_per_rad[i] * crate::sim::wrap_angle(angle[i] - zero[i]);
        pulse.clamp(c.min_us, c.max_us)
    })
}

/// Writes the C library for `policy` into `dir`. `dir` must not exist, be empty, or hold
/// an earlier export (which is replaced whole); the files are written into a temporary
/// folder beside it first, so a failure leaves nothing half-written.
pub fn export(
    setup: &Setup,
    policy: &LinearPolicy,
    provenance: &Provenance,
    source: &str,
    dir: &Path,
) -> Result<Exported, ExportError> {
    let params = params_header(setup, policy, provenance, source)?;
    let config_hash = controller_config_hash(setup);
    let policy_hash = policy::fingerprint(policy);
    let readme = README_MD
        .replace("{{SOURCE}}", source)
        .replace("{{POLICY_HASH}}", &policy_hash)
        .replace("{{CONFIG_HASH}}", &config_hash)
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
        .replace("{{DT_MS}}", &format!("{}", setup.sim.dt_s() * 1e3))
        .replace("{{RATE_HZ}}", &format!("{}", setup.sim.physics.rate_hz))
        .replace("{{CONTROL_HZ}}", &format!("{}", setup.sim.physics.control_hz));
    let contents: [(&str, &str); 7] = [
        ("spotdog.h", SPOTDOG_H),
        ("spotdog.c", SPOTDOG_C),
        ("spotdog_params.h", &params),
        ("example_main.c", EXAMPLE_MAIN_C),
        ("robot_main.c", ROBOT_MAIN_C),
        ("Makefile", MAKEFILE),
        ("README.md", &readme),
    ];
    check_folder(dir)?;
    write_folder(dir, &contents)?;
    let trained_config_hash = (provenance.config_hash != config_hash).then(|| provenance.config_hash.clone());
    Ok(Exported { dir: dir.to_path_buf(), policy_hash, config_hash, trained_config_hash })
}

/// Checks that the export folder `dir` is new, empty or an earlier export (replaced whole);
/// otherwise an error that says why it may not be written.
fn check_folder(dir: &Path) -> Result<(), ExportError> {
    let folder = |message: String| ExportError::Folder { path: dir.to_path_buf(), message };
    if dir.exists() {
        if !dir.is_dir() {
            return Err(folder("exists and is not a folder: choose another --out".into()));
        }
        let entries: Vec<String> = std::fs::read_dir(dir)
            .map_err(|e| folder(format!("cannot read it: {e}")))?
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect();
        let ours = |n: &String| FILES.contains(&n.as_str()) || n.starts_with("spotdog_example");
        let earlier_export = entries.iter().any(|n| n == "spotdog_params.h") && entries.iter().all(ours);
        if !(entries.is_empty() || earlier_export) {
            return Err(folder(format!(
                "is not empty and is not an earlier export ({}): choose a new folder for --out",
                entries.join(", ")
            )));
        }
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !parent.is_dir() {
        return Err(folder(format!(
            "its folder {} does not exist: create it or choose another --out",
            parent.display()
        )));
    }
    Ok(())
}

/// Writes `contents` into a temporary folder beside `dir`, then renames it into place
/// (after moving an earlier export aside); a failure leaves `dir` as it was.
fn write_folder(dir: &Path, contents: &[(&str, &str)]) -> Result<(), ExportError> {
    let files: Vec<(&str, &[u8])> = contents.iter().map(|(name, text)| (*name, text.as_bytes())).collect();
    crate::io::replace_folder(dir, &files).map_err(|e| ExportError::Io { path: dir.to_path_buf(), source: e.source })
}
