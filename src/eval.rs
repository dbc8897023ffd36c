//! Evaluation: walk a controller on a terrain for a while and measure what a user cares
//! about (progress, straightness, attitude deviation from the slope, falls, loop gaps,
//! estimator error, simulation speed); optionally keep a per-step trace.

use std::time::Instant;

use serde::Serialize;

use crate::config::{RobotConfig, SimConfig};
use crate::env::{Env, OBS_DIM, Scenario, StepInfo, Termination, wrap_angle};
use crate::gait::{ACTION_DIM, LEG_NAMES, LEGS};
use crate::kinematics::KinematicsError;
use crate::obs::{CROSS_SLOPE_DIM, PAPER_DIM};
use crate::onboard::{OnboardError, ServoController};
use crate::policy::LinearPolicy;

/// Metrics are taken after this much walking (s), so the start-up transient is excluded.
pub const WARMUP_S: f64 = 1.0;
/// The slope estimate's error is averaged after this much walking (s).
pub const ESTIMATOR_WARMUP_S: f64 = 2.0;

/// Something that chooses the raw 12-D action from the 11-D observation.
pub trait Controller {
    /// Short name for reports (`open-loop`, `policy`, `pid`).
    fn name(&self) -> &str;
    /// The raw action for this control step.
    fn act(&mut self, obs: &[f64; OBS_DIM]) -> [f64; ACTION_DIM];
}

/// A policy as a controller for evaluation.
#[derive(Debug, Clone)]
pub struct PolicyController {
    /// The policy.
    pub policy: LinearPolicy,
}

impl Controller for PolicyController {
    fn name(&self) -> &str {
        "policy"
    }
    fn act(&mut self, obs: &[f64; OBS_DIM]) -> [f64; ACTION_DIM] {
        self.policy.act(obs)
    }
}

/// The fixed trot: always the zero action, i.e. the nominal gait.
#[derive(Debug, Clone, Copy, Default)]
pub struct OpenLoop;

impl Controller for OpenLoop {
    fn name(&self) -> &str {
        "open-loop"
    }
    fn act(&mut self, _obs: &[f64; OBS_DIM]) -> [f64; ACTION_DIM] {
        [0.0; ACTION_DIM]
    }
}

/// What one evaluation measured. Angles in degrees, lengths in metres (this is an edge).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    /// Terrain kind.
    pub terrain: String,
    /// Slope (deg).
    pub slope_deg: f64,
    /// Walking direction relative to the fall line (deg).
    pub heading_deg: f64,
    /// Controller name.
    pub controller: String,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Walk length asked for (s).
    pub seconds: f64,
    /// Progress along the walking direction after the first second (m).
    pub distance_m: f64,
    /// Mean forward speed after the first second (m/s).
    pub speed_mps: f64,
    /// Sideways displacement after the first second (m, positive = left).
    pub lateral_drift_m: f64,
    /// Change of heading after the first second (deg, positive = left).
    pub yaw_drift_deg: f64,
    /// Largest |body roll − slope roll| after the first second (deg).
    pub max_roll_dev_deg: f64,
    /// Largest |body pitch − slope pitch| after the first second (deg).
    pub max_pitch_dev_deg: f64,
    /// RMS roll deviation after the first second (deg).
    pub rms_roll_dev_deg: f64,
    /// RMS pitch deviation after the first second (deg).
    pub rms_pitch_dev_deg: f64,
    /// True when the robot fell (deviation past the limit, or the trunk hit the ground).
    pub fell: bool,
    /// When it fell (s), if it did.
    pub fall_time_s: Option<f64>,
    /// How the walk ended.
    pub ending: Ending,
    /// What happened (see [`outcome`]).
    pub outcome: WalkOutcome,
    /// The metrics above are taken from this time on (s): [`WARMUP_S`], or 0 for a walk
    /// shorter than twice that (a short walk, or one that ended early: then they cover the
    /// whole walk).
    pub metrics_from_s: f64,
    /// Largest loop-closure gap of any leg during the walk (mm).
    pub max_loop_gap_mm: f64,
    /// Mean |estimated − true slope roll| after two seconds (deg).
    pub slope_roll_err_deg: f64,
    /// Mean |estimated − true slope pitch| after two seconds (deg).
    pub slope_pitch_err_deg: f64,
    /// Largest |estimated − true slope| of roll or pitch after two seconds (deg).
    pub slope_max_err_deg: f64,
    /// Sum of rewards over the walk.
    pub total_reward: f64,
    /// Control steps taken.
    pub control_steps: usize,
    /// Time walked, to the end or to the fall (s).
    pub walked_s: f64,
    /// Simulated seconds per wall-clock second.
    pub realtime_factor: f64,
    /// Physics steps per wall-clock second.
    pub physics_steps_per_s: f64,
    /// Control steps whose observation read a cross slope (a cross-slope component past
    /// its dead band, [`crate::obs::CROSS_SLOPE_DEADBAND_RAD`]). None of a walk's do
    /// straight up a slope: then every policy that differs only in the cross-slope and
    /// command columns walks it alike, to the bit, when not steered.
    pub cross_slope_steps: usize,
    /// How well a steered walk followed its commands (steered walks only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracking: Option<Tracking>,
    /// How a waypoint walk followed its path (waypoint walks only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathFollowing>,
}

/// How a waypoint walk followed its path ([`evaluate_waypoints`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PathFollowing {
    /// Waypoints reached (the start not counted) of those on the path.
    pub reached: usize,
    /// Waypoints on the path (the start not counted).
    pub waypoints: usize,
    /// Largest distance of the trunk from the path while following it (m).
    pub cross_track_max_m: f64,
    /// RMS distance of the trunk from the path while following it (m).
    pub cross_track_rms_m: f64,
    /// The path's length (m).
    pub length_m: f64,
    /// Time to the last waypoint (s), if reached.
    pub finished_s: Option<f64>,
    /// The trunk's distance from the last waypoint at the walk's end (m), if reached:
    /// past it the walk holds its place ([`crate::steer::PlaceHold`]).
    pub end_offset_m: Option<f64>,
}

/// How a steered walk followed its commands. The speed and the yaw rate are averaged
/// over one gait cycle (the trot swings both within a step), the speed along the trunk's
/// forward axis; samples within [`SETTLE_S`] of the start or of a command change are left
/// out.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Tracking {
    /// RMS of (speed − commanded speed) (m/s).
    pub speed_rms_err_mps: f64,
    /// RMS of (yaw rate − commanded yaw rate) (deg/s), on commands that give a yaw rate.
    pub yaw_rate_rms_err_deg_s: f64,
    /// Largest |yaw − held heading| (deg), on heading-hold commands.
    pub heading_max_err_deg: Option<f64>,
    /// RMS of (yaw − held heading) (deg), on heading-hold commands.
    pub heading_rms_err_deg: Option<f64>,
    /// Samples judged (control steps).
    pub samples: usize,
    /// Total turn (deg, left +): the yaw walked through, unwrapped.
    pub turned_deg: f64,
}

/// The figure of a steered walk (control steps of `dt_s`, gait cycles of `cycle_s`):
/// commanded against actual speed and yaw rate (each averaged over a gait cycle), and
/// the path from above, with the waypoints of a waypoint walk.
/// Control steps on each side of a sample that make one gait cycle of `cycle_s`.
fn half_cycle_steps(cycle_s: f64, dt_s: f64) -> usize {
    ((0.5 * cycle_s / dt_s).round() as usize).max(1)
}

/// The forward speed (m/s, along the trunk's x axis at step `k`) and the yaw rate (rad/s)
/// averaged over the `half` steps on each side of step `k`: the trot swings both within a
/// step. Needs `half ≤ k < trace.len() − half`.
fn cycle_average(trace: &[StepInfo], k: usize, half: usize, dt_s: f64) -> (f64, f64) {
    let (a, s, b) = (&trace[k - half], &trace[k], &trace[k + half]);
    let span_s = (2 * half) as f64 * dt_s;
    let forward = s.body.rotation * nalgebra::Vector3::x();
    let v = (b.body.position_m - a.body.position_m).dot(&forward) / span_s;
    let w = crate::sim::wrap_angle(b.true_euler.yaw_rad - a.true_euler.yaw_rad) / span_s;
    (v, w)
}

pub fn tracking_panels(
    trace: &[StepInfo],
    cycle_s: f64,
    dt_s: f64,
    waypoints: Option<&crate::steer::Waypoints>,
) -> Vec<crate::plot::Panel> {
    use crate::plot::{Panel, Series};
    let half = half_cycle_steps(cycle_s, dt_s);
    let (mut v, mut w, mut vc, mut wc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in half..trace.len().saturating_sub(half) {
        let s = &trace[k];
        let (speed, rate) = cycle_average(trace, k, half, dt_s);
        v.push((s.time_s, speed));
        w.push((s.time_s, rate.to_degrees()));
        if let Some(c) = s.commanded {
            vc.push((s.time_s, c.speed_mps));
            wc.push((s.time_s, c.yaw_rate_rad_s.to_degrees()));
        }
    }
    let line = |name: &str, points, color, dashed| Series { name: name.into(), points, color, dashed, faint: false };
    let start = trace.first().map_or_else(nalgebra::Vector3::zeros, |s| s.body.position_m);
    let path: Vec<(f64, f64)> =
        trace.iter().map(|s| (s.body.position_m.x - start.x, s.body.position_m.y - start.y)).collect();
    let mut from_above = vec![line("trunk", path, 2, false)];
    if let Some(w) = waypoints {
        from_above.insert(0, line("waypoints", w.points.clone(), 5, true));
    }
    let panel = |title: &str, x: &str, y: &str, series| Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        markers: Vec::new(),
        shade_until: None,
        integer_x: false,
    };
    vec![
        panel(
            "forward speed",
            "time (s)",
            "speed (m/s)",
            vec![line("commanded", vc, 5, true), line("walked (over a gait cycle)", v, 0, false)],
        ),
        panel(
            "yaw rate",
            "time (s)",
            "yaw rate (deg/s, left +)",
            vec![line("commanded", wc, 5, true), line("walked (over a gait cycle)", w, 3, false)],
        ),
        panel("the path from above", "x from the start (m)", "y (m, left +)", from_above),
    ]
}

/// After the start and after each command change, tracking is judged from this long on
/// (s).
pub const SETTLE_S: f64 = 1.5;

/// How `trace` followed the commands it was steered by (`changes`: the schedule's change
/// times, s); `None` if no step was steered.
pub fn tracking(trace: &[StepInfo], changes: &[f64], cycle_s: f64, dt_s: f64) -> Option<Tracking> {
    if trace.iter().all(|s| s.commanded.is_none()) {
        return None;
    }
    let half = half_cycle_steps(cycle_s, dt_s);
    let (mut v2, mut nv, mut w2, mut nw, mut h2, mut nh, mut hmax) = (0.0, 0, 0.0, 0, 0.0, 0, 0.0_f64);
    for k in half..trace.len().saturating_sub(half) {
        let s = &trace[k];
        let Some(c) = s.commanded else { continue };
        let t = s.time_s;
        let settled = t >= SETTLE_S && changes.iter().all(|&ch| !(ch <= t && t < ch + SETTLE_S));
        if !settled {
            continue;
        }
        let (v, w) = cycle_average(trace, k, half, dt_s);
        v2 += (v - c.speed_mps).powi(2);
        nv += 1;
        match c.heading_rad {
            Some(h) => {
                let e = crate::sim::wrap_angle(s.true_euler.yaw_rad - h).to_degrees();
                h2 += e * e;
                nh += 1;
                hmax = hmax.max(e.abs());
            }
            None => {
                w2 += (w - c.yaw_rate_rad_s).to_degrees().powi(2);
                nw += 1;
            }
        }
    }
    let rms = |sum: f64, n: usize| if n > 0 { (sum / n as f64).sqrt() } else { 0.0 };
    let turned = trace
        .windows(2)
        .map(|p| crate::sim::wrap_angle(p[1].true_euler.yaw_rad - p[0].true_euler.yaw_rad))
        .sum::<f64>();
    Some(Tracking {
        speed_rms_err_mps: rms(v2, nv),
        yaw_rate_rms_err_deg_s: rms(w2, nw),
        heading_max_err_deg: (nh > 0).then_some(hmax),
        heading_rms_err_deg: (nh > 0).then(|| rms(h2, nh)),
        samples: nv,
        turned_deg: turned.to_degrees(),
    })
}

impl Metrics {
    /// Walked the whole time: no fall and no early ending.
    pub fn completed(&self) -> bool {
        !self.fell && self.ending == Ending::Completed
    }

    /// The larger of the largest roll and pitch deviations (deg): what the paper's
    /// attitude limits bound.
    pub fn largest_dev_deg(&self) -> f64 {
        self.max_roll_dev_deg.max(self.max_pitch_dev_deg)
    }

    /// Sideways drift in percent of the distance walked; infinite when the walk made no
    /// forward progress.
    pub fn drift_pct(&self) -> f64 {
        if self.distance_m > 0.0 { 100.0 * self.lateral_drift_m.abs() / self.distance_m } else { f64::INFINITY }
    }
}

/// How a walk ended (in JSON and CSV by its kebab-case name: `completed`, `fell`,
/// `body-contact`, `non-finite-state`, `non-finite-action`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ending {
    /// It walked the whole time.
    Completed,
    /// Roll or pitch deviation past the episode's limit.
    Fell,
    /// The trunk touched the ground.
    BodyContact,
    /// The physics produced NaN or infinity.
    NonFiniteState,
    /// The controller gave a NaN or no answer.
    NonFiniteAction,
}

impl Ending {
    /// The ending of a walk stopped by `t` (`None`: it ran to its end).
    pub fn of(t: Option<Termination>) -> Self {
        match t {
            None => Ending::Completed,
            Some(Termination::Fell { .. }) => Ending::Fell,
            Some(Termination::BodyContact) => Ending::BodyContact,
            Some(Termination::NonFiniteState) => Ending::NonFiniteState,
            Some(Termination::NonFiniteAction) => Ending::NonFiniteAction,
        }
    }

    /// The name in JSON, CSV and messages.
    pub fn name(self) -> &'static str {
        match self {
            Ending::Completed => "completed",
            Ending::Fell => "fell",
            Ending::BodyContact => "body-contact",
            Ending::NonFiniteState => "non-finite-state",
            Ending::NonFiniteAction => "non-finite-action",
        }
    }
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What happened on a walk, worst first (in JSON and CSV as its words: `fell at 2.4 s`,
/// `ended at 2.0 s (body-contact)`, `turned round`, `slid back`, `stopped`, `turned`,
/// `completed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WalkOutcome {
    /// It fell at this time (s).
    FellAt(f64),
    /// It ended early at this time (s) without falling, for this reason.
    EndedAt(f64, Ending),
    /// Its heading changed by more than 90°.
    TurnedRound,
    /// Net distance backwards.
    SlidBack,
    /// Slower than [`STOPPED_SPEED_MPS`].
    Stopped,
    /// Its heading changed by more than [`PASS_YAW_DRIFT_DEG`].
    Turned,
    /// None of those.
    Completed,
}

impl std::fmt::Display for WalkOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WalkOutcome::FellAt(t) => write!(f, "fell at {t:.1} s"),
            WalkOutcome::EndedAt(t, why) => write!(f, "ended at {t:.1} s ({why})"),
            WalkOutcome::TurnedRound => f.write_str("turned round"),
            WalkOutcome::SlidBack => f.write_str("slid back"),
            WalkOutcome::Stopped => f.write_str("stopped"),
            WalkOutcome::Turned => f.write_str("turned"),
            WalkOutcome::Completed => f.write_str("completed"),
        }
    }
}

impl Serialize for WalkOutcome {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The result of one evaluation.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The metrics.
    pub metrics: Metrics,
    /// One row per control step (empty unless asked for).
    pub trace: Vec<StepInfo>,
}

/// Walks `controller` for `seconds` on `scenario` and measures it.
pub fn evaluate(
    robot: &RobotConfig,
    sim: &SimConfig,
    scenario: Scenario,
    seconds: f64,
    controller: &mut dyn Controller,
    keep_trace: bool,
) -> Result<Outcome, KinematicsError> {
    let (sim, started, mut env) = walk_env(robot, sim, scenario, seconds)?;
    let name = controller.name().to_string();
    let mut step = |env: &mut Env, obs: &[f64; OBS_DIM]| env.step(&controller.act(obs));
    let how = Walk { sim: &sim, scenario, seconds, name: &name, started, keep_trace };
    Ok(walk(&mut env, &how, &mut step))
}

/// Walks `controller` for `seconds` on `scenario` steered by `schedule` (speed and
/// yaw-rate commands, or heading hold: [`crate::steer`]), and measures it, how it tracked
/// the commands included ([`Metrics::tracking`]).
pub fn evaluate_steered(
    robot: &RobotConfig,
    sim: &SimConfig,
    scenario: Scenario,
    seconds: f64,
    controller: &mut dyn Controller,
    schedule: &crate::steer::Schedule,
    keep_trace: bool,
) -> Result<Outcome, KinematicsError> {
    let (sim, started, mut env) = walk_env(robot, sim, scenario, seconds)?;
    env.calibrate_gyro(robot.steer.gyro_calibration_s);
    let first = schedule.at(0.0).unwrap_or(crate::steer::Command::Velocity { speed_mps: 0.0, yaw_rate_rad_s: 0.0 });
    env.set_steering(Some(crate::steer::Steering::new(&robot.steer, &robot.gait, first)));
    let dt_s = sim.control_dt_s();
    let name = controller.name().to_string();
    let mut step = |env: &mut Env, obs: &[f64; OBS_DIM]| {
        if let Some(c) = schedule.at(env.control_steps() as f64 * dt_s) {
            env.set_command(c);
        }
        env.step(&controller.act(obs))
    };
    let how = Walk { sim: &sim, scenario, seconds, name: &name, started, keep_trace: true };
    let mut out = walk(&mut env, &how, &mut step);
    out.metrics.tracking = tracking(&out.trace, &schedule.changes(), 1.0 / robot.gait.frequency_hz, dt_s);
    if !keep_trace {
        out.trace.clear();
    }
    Ok(out)
}

/// Where a waypoint walk ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathEnd {
    /// At its time limit: past the last point it holds its place there.
    AtTimeLimit,
    /// At the last point (or at the time limit, if it never gets there).
    AtLastPoint,
}

/// Walks `controller` along `waypoints` at `speed_mps` (the pair) on `scenario`: each step the
/// line-of-sight guidance ([`crate::steer::Waypoints::guide`]) sets a heading to hold,
/// from the trunk's position (the simulator's, as a position fix such as motion capture
/// would give a real robot) and the robot's own estimated yaw, and slows towards a turn
/// ([`crate::steer::approach_speed_mps`]). The walk lasts `seconds`,
/// holding its place once past the last waypoint, or ends there (`end`).
pub fn evaluate_waypoints(
    robot: &RobotConfig,
    sim: &SimConfig,
    scenario: Scenario,
    seconds: f64,
    controller: &mut dyn Controller,
    (waypoints, speed_mps): (&crate::steer::Waypoints, f64),
    (end, keep_trace): (PathEnd, bool),
) -> Result<Outcome, KinematicsError> {
    use crate::steer::{Command, Steering};
    let (sim, started, mut env) = walk_env(robot, sim, scenario, seconds)?;
    env.calibrate_gyro(robot.steer.gyro_calibration_s);
    let start = env.world().body_state().position_m;
    env.set_steering(Some(Steering::new(&robot.steer, &robot.gait, Command::Heading { speed_mps, heading_rad: 0.0 })));
    let dt_s = sim.control_dt_s();
    let name = controller.name().to_string();
    let mut leg = Some(0);
    let mut finished_s = None;
    let mut following = Vec::new();
    // The robot's estimated yaw (rad), as of the last step.
    let mut yaw_rad = 0.0;
    let mut end_offset_m = None;
    let last = waypoints.points.last().copied().unwrap_or_default();
    let mut hold = crate::steer::PlaceHold::default();
    let mut step = |env: &mut Env, obs: &[f64; OBS_DIM]| {
        let p = env.world().body_state().position_m - start;
        if let Some(l) = leg {
            following.push(waypoints.cross_track_m(p.x, p.y));
            match waypoints.guide(l, p.x, p.y) {
                Some((heading_rad, next)) => {
                    leg = Some(next);
                    let speed_mps = crate::steer::approach_speed_mps(speed_mps, heading_rad - yaw_rad);
                    env.set_command(Command::Heading { speed_mps, heading_rad });
                }
                None => {
                    leg = None;
                    finished_s = Some(env.control_steps() as f64 * dt_s);
                }
            }
        }
        if finished_s.is_some() {
            end_offset_m = Some((p.x - last.0).hypot(p.y - last.1));
            // A walk that ends at the last point takes its last step there in place.
            let held = hold.command(waypoints, (p.x, p.y), speed_mps, yaw_rad).filter(|_| end == PathEnd::AtTimeLimit);
            env.set_command(held.unwrap_or(Command::Velocity { speed_mps: 0.0, yaw_rate_rad_s: 0.0 }));
        }
        let mut step = env.step(&controller.act(obs));
        step.done |= end == PathEnd::AtLastPoint && finished_s.is_some();
        yaw_rad = step.info.est_euler.yaw_rad;
        step
    };
    let how = Walk { sim: &sim, scenario, seconds, name: &name, started, keep_trace: true };
    let mut out = walk(&mut env, &how, &mut step);
    let n = waypoints.points.len().saturating_sub(1);
    let reached = match (leg, finished_s) {
        (_, Some(_)) => n,
        (Some(l), None) => l,
        (None, None) => 0,
    };
    let rms = if following.is_empty() {
        0.0
    } else {
        (following.iter().map(|e| e * e).sum::<f64>() / following.len() as f64).sqrt()
    };
    out.metrics.path = Some(PathFollowing {
        reached,
        waypoints: n,
        cross_track_max_m: following.iter().copied().fold(0.0, f64::max),
        cross_track_rms_m: rms,
        length_m: waypoints.length_m(),
        finished_s,
        end_offset_m,
    });
    if !keep_trace {
        out.trace.clear();
    }
    Ok(out)
}

/// The world of a walk of `seconds` (its episode that long) and when it started.
fn walk_env(
    robot: &RobotConfig,
    sim: &SimConfig,
    scenario: Scenario,
    seconds: f64,
) -> Result<(SimConfig, Instant, Env), KinematicsError> {
    let mut sim = sim.clone();
    sim.episode.steps = episode_steps(&sim, seconds);
    let started = Instant::now();
    let env = Env::new(robot, &sim, scenario)?;
    Ok((sim, started, env))
}

fn episode_steps(sim: &SimConfig, seconds: f64) -> usize {
    (seconds * sim.physics.control_hz).round().max(1.0) as usize
}

/// Walks an on-board controller ([`crate::onboard`]), ticked at the physics rate, for
/// `seconds` on `scenario` and measures it as [`evaluate`] does; `name` labels it. The
/// controller sees the first sample and the settling ticks too, as on the robot (the
/// robot stands during them whatever it answers). With a `schedule` the controller steers
/// itself by its commands, each sent before the control period it starts, and the
/// tracking is measured from what the controller says it commanded, as
/// [`evaluate_steered`] does.
pub fn evaluate_onboard(
    robot: &RobotConfig,
    sim: &SimConfig,
    scenario: Scenario,
    seconds: f64,
    (name, controller): (&str, &mut dyn ServoController),
    schedule: Option<&crate::steer::Schedule>,
    keep_trace: bool,
) -> Result<Outcome, OnboardError> {
    let mut sim = sim.clone();
    sim.episode.steps = episode_steps(&sim, seconds);
    let dt_s = sim.control_dt_s();
    let started = Instant::now();
    let mut env = Env::recording(robot, &sim, scenario)?;
    if schedule.is_some() {
        env.calibrate_gyro(robot.steer.gyro_calibration_s);
    }
    let settle = env.take_recording();
    let first = settle.first.ok_or_else(|| OnboardError::Program {
        program: name.to_string(),
        message: "the environment kept no first sample".into(),
    })?;
    let mut next = controller.start(&first)?;
    // The command of control period k goes out before the tick that starts it: the last
    // settling tick for the first, the last tick of period k - 1 for the others.
    let mut sent = schedule.and_then(|s| s.at(0.0));
    if sent.is_some() {
        controller.set_command(sent)?;
    }
    for (_, sample) in &settle.ticks {
        next = controller.tick(sample)?;
    }
    env.set_next_targets(next);
    let mut failure = None;
    let mut step = |env: &mut Env, _: &[f64; OBS_DIM]| {
        let commanded = controller.commanded();
        if let Some(c) = schedule.and_then(|s| s.at((env.control_steps() + 1) as f64 * dt_s))
            && sent != Some(c)
        {
            sent = Some(c);
            if let Err(e) = controller.set_command(sent) {
                failure.get_or_insert(e);
            }
        }
        let mut step = env.step_ticked(&mut |sample| {
            if failure.is_some() {
                return None;
            }
            match controller.tick(sample) {
                Ok(t) => Some(t),
                Err(e) => {
                    failure.get_or_insert(e);
                    None
                }
            }
        });
        if schedule.is_some() {
            step.info.commanded = commanded;
        }
        step
    };
    let how = Walk { sim: &sim, scenario, seconds, name, started, keep_trace: keep_trace || schedule.is_some() };
    let mut outcome = walk(&mut env, &how, &mut step);
    if let Some(s) = schedule {
        outcome.metrics.tracking = tracking(&outcome.trace, &s.changes(), 1.0 / robot.gait.frequency_hz, dt_s);
        if !keep_trace {
            outcome.trace.clear();
        }
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(outcome),
    }
}

/// How a walk is run and labelled.
struct Walk<'a> {
    /// The world's settings (its episode as long as the walk).
    sim: &'a SimConfig,
    /// Where it walks.
    scenario: Scenario,
    /// How long it was asked to walk (s).
    seconds: f64,
    /// The controller's name.
    name: &'a str,
    /// When it started (for the speed figures).
    started: Instant,
    /// Keep every control step's measurements.
    keep_trace: bool,
}

/// The walk and its measurement, whatever drives the robot: `step` runs one control step.
fn walk(env: &mut Env, how: &Walk, step_fn: &mut dyn FnMut(&mut Env, &[f64; OBS_DIM]) -> crate::env::Step) -> Outcome {
    let Walk { sim, scenario, seconds, name, started, keep_trace } = *how;
    let steps = sim.episode.steps;
    let physics_before = env.world().steps();
    let mut obs = env.observation();
    let mut trace = Vec::new();
    let mut acc = Accumulator { warmup_s: WARMUP_S, ..Default::default() };
    // The same from the start: what is reported of a walk that ends within WARMUP_S.
    let mut from_start = Accumulator::default();
    let mut ending = Ending::Completed;
    let mut fall_time_s = None;
    let mut total_reward = 0.0;
    let mut cross_slope_steps = 0;
    for _ in 0..steps {
        cross_slope_steps += usize::from(obs[PAPER_DIM..CROSS_SLOPE_DIM].iter().any(|&x| x != 0.0));
        let step = step_fn(env, &obs);
        obs = step.obs;
        total_reward += step.reward;
        acc.add(&step.info);
        from_start.add(&step.info);
        if keep_trace {
            trace.push(step.info);
        }
        if let Some(t) = step.termination {
            ending = Ending::of(Some(t));
            if t.is_fall() {
                fall_time_s = Some(step.info.time_s);
            }
        }
        if step.done {
            break;
        }
    }
    let wall_s = started.elapsed().as_secs_f64().max(1e-9);
    let physics_steps = env.world().steps() - physics_before;
    let sim_s = physics_steps as f64 * env.world().dt_s();
    // After the first second when at least a second of walking follows it; otherwise (a
    // short walk, or one that ended early) over the whole walk.
    let walked_s = env.control_steps() as f64 * sim.control_dt_s();
    let (m, metrics_from_s) =
        if walked_s >= 2.0 * WARMUP_S { (acc.finish(), WARMUP_S) } else { (from_start.finish(), 0.0) };
    let mut metrics = Metrics {
        terrain: scenario.terrain.to_string(),
        slope_deg: scenario.slope_rad.to_degrees(),
        heading_deg: scenario.heading_rad.to_degrees(),
        controller: name.to_string(),
        seed: scenario.seed,
        seconds,
        distance_m: m.distance_m,
        speed_mps: m.speed_mps,
        lateral_drift_m: m.lateral_drift_m,
        yaw_drift_deg: m.yaw_drift_rad.to_degrees(),
        max_roll_dev_deg: m.max_roll_dev_rad.to_degrees(),
        max_pitch_dev_deg: m.max_pitch_dev_rad.to_degrees(),
        rms_roll_dev_deg: m.rms_roll_dev_rad.to_degrees(),
        rms_pitch_dev_deg: m.rms_pitch_dev_rad.to_degrees(),
        fell: fall_time_s.is_some(),
        fall_time_s,
        ending,
        outcome: WalkOutcome::Completed,
        metrics_from_s,
        max_loop_gap_mm: m.max_loop_gap_m * 1e3,
        slope_roll_err_deg: m.slope_roll_err_rad.to_degrees(),
        slope_pitch_err_deg: m.slope_pitch_err_rad.to_degrees(),
        slope_max_err_deg: m.slope_max_err_rad.to_degrees(),
        total_reward,
        control_steps: env.control_steps(),
        walked_s: env.control_steps() as f64 * sim.control_dt_s(),
        realtime_factor: sim_s / wall_s,
        physics_steps_per_s: physics_steps as f64 / wall_s,
        cross_slope_steps,
        tracking: None,
        path: None,
    };
    metrics.outcome = outcome(&metrics);
    Outcome { metrics, trace }
}

/// A walk whose heading drifts by more than this (deg) has `turned` (and does not pass
/// the evaluation grid).
pub const PASS_YAW_DRIFT_DEG: f64 = 20.0;

/// Below this mean forward speed (m/s) a walk that completed has `stopped` (the trot
/// walks at about 0.3 m/s).
pub const STOPPED_SPEED_MPS: f64 = 0.05;

/// What happened on a walk, worst first: `fell at T s` (or `ended at T s (why)` for an
/// early end that is not a fall), `turned round` (heading changed by more than 90°), `slid
/// back` (net distance backwards), `stopped` (slower than [`STOPPED_SPEED_MPS`]), `turned`
/// (heading changed by more than the grid's 20°), else `completed`.
pub fn outcome(m: &Metrics) -> WalkOutcome {
    if let Some(t) = m.fall_time_s {
        return WalkOutcome::FellAt(t);
    }
    if m.ending != Ending::Completed {
        return WalkOutcome::EndedAt(m.walked_s, m.ending);
    }
    if m.yaw_drift_deg.abs() > 90.0 {
        WalkOutcome::TurnedRound
    } else if m.distance_m < 0.0 {
        WalkOutcome::SlidBack
    } else if m.speed_mps < STOPPED_SPEED_MPS {
        WalkOutcome::Stopped
    } else if m.yaw_drift_deg.abs() > PASS_YAW_DRIFT_DEG {
        WalkOutcome::Turned
    } else {
        WalkOutcome::Completed
    }
}

/// Running sums of the metrics.
#[derive(Debug, Default)]
struct Accumulator {
    /// Steps before this time (s) are left out of the attitude and distance metrics.
    warmup_s: f64,
    start: Option<StepInfo>,
    last: Option<StepInfo>,
    distance_m: f64,
    n: usize,
    sum_roll2: f64,
    sum_pitch2: f64,
    max_roll: f64,
    max_pitch: f64,
    max_gap: f64,
    est_n: usize,
    est_roll: f64,
    est_pitch: f64,
    est_max: f64,
}

/// Finished metrics in SI units.
struct Summary {
    distance_m: f64,
    speed_mps: f64,
    lateral_drift_m: f64,
    yaw_drift_rad: f64,
    max_roll_dev_rad: f64,
    max_pitch_dev_rad: f64,
    rms_roll_dev_rad: f64,
    rms_pitch_dev_rad: f64,
    max_loop_gap_m: f64,
    slope_roll_err_rad: f64,
    slope_pitch_err_rad: f64,
    slope_max_err_rad: f64,
}

impl Accumulator {
    fn add(&mut self, s: &StepInfo) {
        self.max_gap = self.max_gap.max(s.max_loop_gap_m);
        if s.time_s >= ESTIMATOR_WARMUP_S {
            self.est_n += 1;
            let er = wrap_angle(s.est_slope_rad.0 - s.true_slope_rad.0).abs();
            let ep = wrap_angle(s.est_slope_rad.1 - s.true_slope_rad.1).abs();
            self.est_roll += er;
            self.est_pitch += ep;
            self.est_max = self.est_max.max(er).max(ep);
        }
        if s.time_s < self.warmup_s {
            return;
        }
        if self.start.is_none() {
            self.start = Some(*s);
        } else {
            self.distance_m += s.progress_m;
        }
        self.last = Some(*s);
        self.n += 1;
        self.sum_roll2 += s.roll_dev_rad * s.roll_dev_rad;
        self.sum_pitch2 += s.pitch_dev_rad * s.pitch_dev_rad;
        self.max_roll = self.max_roll.max(s.roll_dev_rad.abs());
        self.max_pitch = self.max_pitch.max(s.pitch_dev_rad.abs());
    }

    fn finish(&self) -> Summary {
        let (lateral, yaw, duration) = match (self.start, self.last) {
            (Some(a), Some(b)) => (
                b.body.position_m.y - a.body.position_m.y,
                wrap_angle(b.true_euler.yaw_rad - a.true_euler.yaw_rad),
                b.time_s - a.time_s,
            ),
            _ => (0.0, 0.0, 0.0),
        };
        let n = self.n.max(1) as f64;
        let en = self.est_n.max(1) as f64;
        Summary {
            distance_m: self.distance_m,
            speed_mps: if duration > 0.0 { self.distance_m / duration } else { 0.0 },
            lateral_drift_m: lateral,
            yaw_drift_rad: yaw,
            max_roll_dev_rad: self.max_roll,
            max_pitch_dev_rad: self.max_pitch,
            rms_roll_dev_rad: (self.sum_roll2 / n).sqrt(),
            rms_pitch_dev_rad: (self.sum_pitch2 / n).sqrt(),
            max_loop_gap_m: self.max_gap,
            slope_roll_err_rad: self.est_roll / en,
            slope_pitch_err_rad: self.est_pitch / en,
            slope_max_err_rad: self.est_max,
        }
    }
}

/// The trace as CSV (angles in degrees, lengths in metres).
pub fn trace_csv(trace: &[StepInfo]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "time_s",
        "x_m",
        "y_m",
        "z_m",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "slope_roll_deg",
        "slope_pitch_deg",
        "imu_roll_deg",
        "imu_pitch_deg",
        "est_roll_deg",
        "est_pitch_deg",
        "est_yaw_deg",
        "est_slope_roll_deg",
        "est_slope_pitch_deg",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(crate::gait::action_names().iter().map(|n| format!("action_{n}")));
    for kind in ["target", "angle"] {
        for leg in LEG_NAMES {
            header.push(format!("servo_{kind}_{leg}_theta1_deg"));
            header.push(format!("servo_{kind}_{leg}_theta2_deg"));
        }
    }
    header.extend(LEG_NAMES.iter().map(|l| format!("contact_{l}")));
    w.write_record(&header)?;
    for s in trace {
        let d = f64::to_degrees;
        let p = s.body.position_m;
        let mut row = vec![
            s.time_s,
            p.x,
            p.y,
            p.z,
            d(s.true_euler.roll_rad),
            d(s.true_euler.pitch_rad),
            d(s.true_euler.yaw_rad),
            d(s.true_slope_rad.0),
            d(s.true_slope_rad.1),
            d(s.raw_imu_rad.0),
            d(s.raw_imu_rad.1),
            d(s.est_euler.roll_rad),
            d(s.est_euler.pitch_rad),
            d(s.est_euler.yaw_rad),
            d(s.est_slope_rad.0),
            d(s.est_slope_rad.1),
        ];
        row.extend(s.action);
        for angles in [&s.servo_targets, &s.servo_angles] {
            for a in angles.iter() {
                row.push(d(a.theta1_rad));
                row.push(d(a.theta2_rad));
            }
        }
        let mut rec: Vec<String> = row.iter().map(|v| format!("{v:.6}")).collect();
        rec.extend((0..LEGS).map(|i| u8::from(s.contacts[i]).to_string()));
        w.write_record(&rec)?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// A short, readable summary of the metrics.
pub fn summary(m: &Metrics) -> String {
    let mut s = walk_summary(m);
    if let Some(p) = &m.path {
        let done = match (p.finished_s, p.end_offset_m) {
            (Some(t), Some(off)) => format!("finished in {t:.1} s, {off:.2} m from the last point at the end"),
            (Some(t), None) => format!("finished in {t:.1} s"),
            _ => "not finished".to_string(),
        };
        s += &format!(
            "\n  waypoints     {} of {} reached ({done}) on a {:.1} m path; cross-track error max {:.3} m rms {:.3} m",
            p.reached, p.waypoints, p.length_m, p.cross_track_max_m, p.cross_track_rms_m
        );
    }
    if let Some(t) = &m.tracking {
        let heading = match (t.heading_max_err_deg, t.heading_rms_err_deg) {
            (Some(max), Some(rms)) => format!(", heading error max {max:.1}° rms {rms:.1}°"),
            _ => String::new(),
        };
        s += &format!(
            "\n  tracking      speed error rms {:.3} m/s, yaw rate error rms {:.1}°/s{heading}; turned {:+.0}° (over {} settled steps)",
            t.speed_rms_err_mps, t.yaw_rate_rms_err_deg_s, t.turned_deg, t.samples
        );
    }
    s
}

fn walk_summary(m: &Metrics) -> String {
    let walked_s = m.walked_s - m.metrics_from_s;
    let after =
        if m.metrics_from_s > 0.0 { "after the first second" } else { "from the start (the walk lasted under 2 s)" };
    format!(
        "spotdog eval: {} {:.1}° heading {:.1}°, {}, {:.1} s, seed {}\n\
         \x20 outcome       {}\n\
         \x20 walked        {:.3} m forward {after} ({:.3} m/s); lateral drift {:+.3} m, yaw drift {:+.1}°\n\
         \x20 vs the slope  roll max {:.2}° rms {:.2}°, pitch max {:.2}° rms {:.2}°  (over {:.1} s)\n\
         \x20 loops         largest closure gap {:.3} mm\n\
         \x20 slope est.    mean error roll {:.2}°, pitch {:.2}°, largest {:.2}° (after {:.0} s)\n\
         \x20 reward        {:.1} over {} control steps\n\
         \x20 simulation    {:.0} physics steps/s, {:.0}× real time",
        m.terrain,
        m.slope_deg,
        m.heading_deg,
        m.controller,
        m.seconds,
        m.seed,
        m.outcome,
        m.distance_m,
        m.speed_mps,
        m.lateral_drift_m,
        m.yaw_drift_deg,
        m.max_roll_dev_deg,
        m.rms_roll_dev_deg,
        m.max_pitch_dev_deg,
        m.rms_pitch_dev_deg,
        walked_s.max(0.0),
        m.max_loop_gap_mm,
        m.slope_roll_err_deg,
        m.slope_pitch_err_deg,
        m.slope_max_err_deg,
        ESTIMATOR_WARMUP_S,
        m.total_reward,
        m.control_steps,
        m.physics_steps_per_s,
        m.realtime_factor,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Scenario;
    use crate::sim::terrain::TerrainKind;

    #[test]
    fn the_outcome_names_what_went_wrong_worst_first() {
        let setup = crate::config::Setup::builtin();
        let scenario = Scenario { terrain: TerrainKind::Plane, slope_rad: 0.0, heading_rad: 0.0, seed: 1 };
        let mut m = evaluate(&setup.robot, &setup.sim, scenario, 2.0, &mut OpenLoop, false).unwrap().metrics;
        assert_eq!(m.outcome, WalkOutcome::Completed);
        let with = |f: &dyn Fn(&mut Metrics)| {
            let mut n = m.clone();
            f(&mut n);
            outcome(&n).to_string()
        };
        assert_eq!(with(&|n| n.yaw_drift_deg = -120.0), "turned round");
        assert_eq!(with(&|n| n.yaw_drift_deg = 25.0), "turned");
        assert_eq!(with(&|n| n.distance_m = -0.4), "slid back");
        assert_eq!(with(&|n| n.speed_mps = 0.01), "stopped");
        assert_eq!(with(&|n| n.ending = Ending::BodyContact), "ended at 2.0 s (body-contact)");
        m.fall_time_s = Some(2.44);
        m.fell = true;
        assert_eq!(outcome(&m).to_string(), "fell at 2.4 s", "a fall comes first");
        // In JSON both read as they always did.
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!((json["ending"].as_str(), json["outcome"].as_str()), (Some("completed"), Some("completed")));
    }

    #[test]
    fn a_walk_that_ends_within_the_first_second_reports_what_it_did() {
        let setup = crate::config::Setup::builtin();
        let steep = Scenario { terrain: TerrainKind::Plane, slope_rad: 40f64.to_radians(), heading_rad: 0.0, seed: 1 };
        let m = evaluate(&setup.robot, &setup.sim, steep, 10.0, &mut OpenLoop, false).unwrap().metrics;
        assert!(m.fell && m.walked_s < 2.0 * WARMUP_S, "40° knocks it over at once: {m:?}");
        assert!(matches!(m.outcome, WalkOutcome::FellAt(_)), "{}", m.outcome);
        assert_eq!(m.metrics_from_s, 0.0);
        assert!(m.max_pitch_dev_deg > 10.0 && m.distance_m != 0.0, "metrics up to the fall: {m:?}");
        let text = summary(&m);
        assert!(text.contains("outcome       fell at") && text.contains("from the start"), "{text}");
    }
}
