//! Training: the staged curriculum around ARS, the evaluation after every iteration,
//! and the run directory (resolved config, log, latest and best policies), written
//! atomically every iteration so a run can be resumed bit for bit or stopped at any time.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::ars;
use crate::claims::{self, Judgement};
use crate::cluster::{Cluster, Wire};
use crate::config::{Algorithm, ConfigError, Judge, RobotConfig, Setup, SimConfig, StageConfig, Start, stage_of};
use crate::env::{Env, OBS_DIM, OBS_NAMES, Scenario};
use crate::eval;
use crate::eval::PolicyController;
use crate::io::write_atomic;
use crate::obs::PAPER_DIM;
use crate::policy::{self, LinearPolicy, PolicyError, Provenance};
use crate::rundir::RunDir;
use crate::sim::terrain::TerrainKind;

mod choose;
mod steered;
use choose::{choose_on, earlier_stage, judged_before, judged_with, stage_start};

/// Salts of the keyed draws of a direction's scenario.
const SALT_SLOPE: u64 = 1;
const SALT_HEADING: u64 = 2;
const SALT_SENSOR: u64 = 3;
const SALT_FRICTION: u64 = 4;
const SALT_MASS: u64 = 5;
const SALT_TORQUE: u64 = 6;
const SALT_RAMP: u64 = 7;
const SALT_TERRAIN: u64 = 8;
/// The hobby-servo effects', in the order of [`crate::config::HOBBY_RANGES`].
const SALT_HOBBY: [u64; 5] = [9, 10, 11, 12, 13];
/// A steered rollout's: whether it is steered, its first speed and yaw rate, when the
/// command changes, the second speed and yaw rate.
const SALT_STEER: [u64; 6] = [14, 15, 16, 17, 18, 19];

/// A training run that could not go on.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A config problem.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A policy file problem.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// The run directory is not usable.
    #[error("{0}")]
    RunDir(String),
    /// The robot could not be built.
    #[error("cannot build the robot: {0}")]
    Robot(#[from] crate::kinematics::KinematicsError),
    /// A rollout or evaluation walk failed (on this or another rank).
    #[error("{0}")]
    Walk(String),
}

pub use crate::rundir::LogRow;

/// Where training stands: what a checkpoint restores.
#[derive(Debug, Clone)]
struct State {
    policy: LinearPolicy,
    iteration: usize,
    best_eval: f64,
    best_policy: LinearPolicy,
    best_iteration: usize,
    log: Vec<LogRow>,
    env_steps: u64,
    elapsed_before_s: f64,
}

/// What a run returns when it stops.
#[derive(Debug, Clone)]
pub struct TrainSummary {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Every log row, from iteration 0.
    pub log: Vec<LogRow>,
    /// The iteration of the best evaluation.
    pub best_iteration: usize,
    /// True when stopped early (Ctrl-C) after a consistent checkpoint.
    pub interrupted: bool,
    /// The run's own choice (`[choose]`), when it made one at the end: the iteration
    /// chosen and its judgement.
    pub chosen: Option<(usize, Judgement)>,
    /// The iteration written as `policy_selected.toml` when it is not the chosen one: the
    /// stages after the last judging stage started from its choice and trained on, so the
    /// run ships where they ended ([`shipped_after`]), or (`steered_choice`) the best of
    /// the last stage's iterations on held-out steered walks.
    pub carried_to: Option<usize>,
    /// True when `carried_to` was chosen on held-out steered walks (`choose_steered`).
    pub steered_choice: bool,
    /// The choices on held-out walks this process made, in order: how long each took.
    pub choice_times: Vec<ChoiceTime>,
    /// This process's wall-clock time (s), from its start to its choice of the policy
    /// to ship.
    pub wall_s: f64,
}

/// How long one choice on held-out walks took.
#[derive(Debug, Clone, PartialEq)]
pub struct ChoiceTime {
    /// The first and the last candidate iteration.
    pub iterations: (usize, usize),
    /// True for the choice on held-out steered walks (`choose_steered`).
    pub steered: bool,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// `choose()`, its time among `candidates` added to `times`.
fn timed<T>(
    times: &mut Vec<ChoiceTime>,
    candidates: impl IntoIterator<Item = usize>,
    steered: bool,
    choose: impl FnOnce() -> Result<T, TrainError>,
) -> Result<T, TrainError> {
    let since = Instant::now();
    let out = choose()?;
    let its: Vec<usize> = candidates.into_iter().collect();
    let first = its.first().copied().unwrap_or(0);
    let iterations = (first, its.last().copied().unwrap_or(first));
    times.push(ChoiceTime { iterations, steered, seconds: since.elapsed().as_secs_f64() });
    Ok(out)
}

/// What the log keeps of one evaluation walk.
#[derive(Debug, Clone, Copy)]
struct EvalWalk {
    total_reward: f64,
    distance_m: f64,
    fell: bool,
    control_steps: usize,
    cross_slope_steps: usize,
}

impl Wire for EvalWalk {
    fn put(&self, out: &mut Vec<u8>) {
        (self.total_reward, (self.distance_m, (self.fell, (self.control_steps, self.cross_slope_steps)))).put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (total_reward, (distance_m, (fell, (control_steps, cross_slope_steps)))) = Wire::take(input)?;
        Some(Self { total_reward, distance_m, fell, control_steps, cross_slope_steps })
    }
}

/// The evaluation of a policy on the configured slopes (no exploration noise), one walk
/// per slope, spread over `cluster`.
fn evaluate_policy(setup: &Setup, policy: &LinearPolicy, cluster: &Cluster) -> Result<Vec<EvalWalk>, TrainError> {
    let seconds = setup.eval.episode_steps as f64 / setup.sim.physics.control_hz;
    let slopes = &setup.eval.slopes_deg;
    cluster
        .map(slopes.len(), |i| {
            let scenario = Scenario {
                terrain: TerrainKind::Plane,
                slope_rad: slopes[i].to_radians(),
                heading_rad: setup.eval.heading_deg.to_radians(),
                seed: setup.eval.seed,
            };
            let mut c = PolicyController { policy: policy.clone() };
            eval::evaluate(&setup.robot, &setup.sim, scenario, seconds, &mut c, false)
                .map(|o| EvalWalk {
                    total_reward: o.metrics.total_reward,
                    distance_m: o.metrics.distance_m,
                    fell: o.metrics.fell,
                    control_steps: o.metrics.control_steps,
                    cross_slope_steps: o.metrics.cross_slope_steps,
                })
                .map_err(|e| TrainError::from(e).to_string())
        })
        .into_iter()
        .map(|r| r.map_err(TrainError::Walk))
        .collect()
}

/// One training rollout of `policy` on `scenario` with `robot` in `sim`: the sum of the
/// rewards of one episode; with `states`, the paper's components of every observation it
/// saw are appended (for V2-t).
fn rollout(
    (setup, stage, steps, cap): (&Setup, &str, usize, Option<f64>),
    policy: &LinearPolicy,
    (robot, mut sim): (&RobotConfig, SimConfig),
    scenario: Scenario,
    plan: Option<SteerPlan>,
    states: Option<&mut Vec<[f64; PAPER_DIM]>>,
) -> Result<(f64, u64), TrainError> {
    sim.episode.steps = steps;
    let mut env = Env::new(robot, &sim, scenario)?;
    let mut tracker = plan.map(|p| {
        env.set_steering(Some(crate::steer::Steering::new(&robot.steer, &robot.gait, p.first)));
        Tracker::new(p, &env, robot, &sim)
    });
    let mut obs = env.observation();
    let mut total = 0.0;
    let mut seen = states;
    let limit_deg = claims::limit_at_deg(scenario.slope_rad.to_degrees());
    // Progress (m) and control steps after the first second, for the cost of walking slow.
    let (mut progress_m, mut walked) = (0.0, 0usize);
    loop {
        if let Some(s) = seen.as_deref_mut() {
            s.push(std::array::from_fn(|i| obs[i]));
        }
        if let Some(t) = &tracker
            && env.control_steps() == t.plan.change_step
        {
            env.set_command(t.plan.second);
        }
        let step = env.step(&policy.act(&obs));
        total += match (&mut tracker, setup.commands.as_ref()) {
            (Some(t), Some(c)) => t.reward(&step.info, env.control_steps(), &sim, c),
            _ => step.reward,
        };
        // The claims' deviations are taken after the first second, and so is this cost
        // (a steered rollout pays its `[commands] shaping_share` of it).
        if let Some(s) = setup.shaping.as_ref().filter(|_| step.info.time_s > eval::WARMUP_S) {
            let cost = s.cost(limit_deg, step.info.roll_dev_rad, step.info.pitch_dev_rad);
            let cost = cap.map_or(cost, |c| cost.min(c));
            total -= match (&tracker, setup.commands.as_ref()) {
                (Some(_), Some(c)) => c.shaping_share * cost,
                _ => cost,
            };
            progress_m += step.info.progress_m;
            walked += 1;
        }
        obs = step.obs;
        if step.done {
            break;
        }
    }
    if let Some(s) = setup.shaping.as_ref().filter(|_| tracker.is_none() && walked > 0) {
        let speed_mps = progress_m / (walked as f64 * sim.control_dt_s());
        let at = (stage, scenario.slope_rad.to_degrees());
        total -= s.slow_cost(at, speed_mps, robot.gait.own_speed_mps(), walked);
    }
    Ok((total, env.control_steps() as u64))
}

/// The commands of a steered rollout: the first, and from `change_step` on the second.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SteerPlan {
    first: crate::steer::Command,
    second: crate::steer::Command,
    change_step: usize,
}

/// The commands of direction `k` at iteration `it` (both signs share them): `None` when the
/// stage does not steer or the draw leaves this direction unsteered.
fn direction_commands(setup: &Setup, it: usize, k: usize) -> Option<SteerPlan> {
    let stage = &setup.stage[stage_of(&setup.stage, it)];
    let c = setup.commands.as_ref().filter(|_| stage.commands)?;
    let draw = |salt: u64, range: [f64; 2]| keyed_uniform(setup.seed, it, k, salt, range);
    if draw(SALT_STEER[0], [0.0, 1.0]) >= c.share {
        return None;
    }
    let command = |a: u64, b: u64| crate::steer::Command::Velocity {
        speed_mps: draw(a, c.speed_mps),
        yaw_rate_rad_s: draw(b, c.yaw_rate_deg_s).to_radians(),
    };
    Some(SteerPlan {
        first: command(SALT_STEER[1], SALT_STEER[2]),
        second: command(SALT_STEER[4], SALT_STEER[5]),
        change_step: (draw(SALT_STEER[3], c.change_s) * setup.sim.physics.control_hz).round() as usize,
    })
}

/// A value uniform in `[lo, hi)` keyed on (seed, iteration, direction, salt).
fn keyed_uniform(seed: u64, it: usize, k: usize, salt: u64, [lo, hi]: [f64; 2]) -> f64 {
    // 53 random bits → [0, 1).
    let u = (ars::keyed_u64(seed, it as u64, k as u64, salt) >> 11) as f64 / (1u64 << 53) as f64;
    lo + u * (hi - lo)
}

/// A steered rollout's reward: how the walk followed its commands, measured over the last
/// gait cycle (the trot swings speed and yaw within a cycle), with the sim's attitude and
/// height kernels, and the yaw kernel on the true yaw's lag behind the commanded heading.
struct Tracker {
    plan: SteerPlan,
    /// Trunk position (world x, y; m) and true yaw (rad, unwrapped) after each step, the
    /// start first.
    past: Vec<(f64, f64, f64)>,
    /// The commanded heading, integrated from the true yaw at the start (rad, unwrapped).
    heading_rad: f64,
    /// Steps in a gait cycle.
    cycle_steps: usize,
}

impl Tracker {
    fn new(plan: SteerPlan, env: &Env, robot: &RobotConfig, sim: &SimConfig) -> Self {
        let b = env.world().body_state();
        let yaw = b.euler().yaw_rad;
        let cycle_steps = ((1.0 / robot.gait.frequency_hz) / sim.control_dt_s()).round().max(1.0) as usize;
        Self { plan, past: vec![(b.position_m.x, b.position_m.y, yaw)], heading_rad: yaw, cycle_steps }
    }

    fn reward(
        &mut self,
        info: &crate::env::StepInfo,
        step: usize,
        sim: &SimConfig,
        c: &crate::config::CommandsConfig,
    ) -> f64 {
        use crate::steer::Command;
        let dt = sim.control_dt_s();
        let command = if step > self.plan.change_step { self.plan.second } else { self.plan.first };
        let Command::Velocity { speed_mps, yaw_rate_rad_s } = command else { return 0.0 };
        self.heading_rad += yaw_rate_rad_s * dt;
        let last = self.past.last().map_or(0.0, |p| p.2);
        let yaw = last + crate::sim::wrap_angle(info.true_euler.yaw_rad - last);
        let p = info.body.position_m;
        self.past.push((p.x, p.y, yaw));
        let n = self.cycle_steps.min(self.past.len() - 1);
        let (x0, y0, yaw0) = self.past[self.past.len() - 1 - n];
        let span_s = n as f64 * dt;
        let mid = 0.5 * (yaw0 + yaw);
        let speed = ((p.x - x0) * mid.cos() + (p.y - y0) * mid.sin()) / span_s;
        let rate = (yaw - yaw0) / span_s;
        let r = &sim.reward;
        let g = |w: f64, e: f64| (-w * e * e).exp();
        let reward = g(r.w_roll, info.roll_dev_rad)
            + g(r.w_pitch, info.pitch_dev_rad)
            + g(r.w_yaw, crate::sim::wrap_angle(yaw - self.heading_rad))
            + g(r.w_height, info.height_err_m)
            + g(c.w_speed, speed - speed_mps)
            + g(c.w_yaw_rate, rate - yaw_rate_rad_s);
        if reward.is_finite() { reward } else { 0.0 }
    }
}

/// Which observation components a stage trains (`None`: all).
fn trained_components(stage: &StageConfig) -> Option<[bool; OBS_DIM]> {
    if stage.train_observations.is_empty() {
        return None;
    }
    Some(std::array::from_fn(|i| stage.train_observations.iter().any(|n| n == OBS_NAMES[i])))
}

/// The scenario of direction `k` at iteration `it` (both signs share it).
fn direction_scenario(setup: &Setup, it: usize, k: usize) -> Scenario {
    let stage = &setup.stage[stage_of(&setup.stage, it)];
    let (s, i, k) = (setup.seed, it as u64, k as u64);
    Scenario {
        terrain: stage.terrains[ars::keyed_index(s, i, k, SALT_TERRAIN, stage.terrains.len())],
        slope_rad: stage.slopes_deg[ars::keyed_index(s, i, k, SALT_SLOPE, stage.slopes_deg.len())].to_radians(),
        heading_rad: stage.headings_deg[ars::keyed_index(s, i, k, SALT_HEADING, stage.headings_deg.len())].to_radians(),
        seed: ars::keyed_u64(s, i, k, SALT_SENSOR),
    }
}

/// The robot and world of direction `k` at iteration `it`: the nominal ones, or drawn
/// from the `[randomize]` ranges (both signs share them).
fn direction_world(setup: &Setup, it: usize, k: usize) -> (RobotConfig, SimConfig) {
    let (mut robot, mut sim) = (setup.robot.clone(), setup.sim.clone());
    if let Some(r) = &setup.randomize {
        let draw = |salt: u64, range: [f64; 2]| keyed_uniform(setup.seed, it, k, salt, range);
        sim.terrain.friction = draw(SALT_FRICTION, r.friction);
        robot.body.mass_kg *= draw(SALT_MASS, r.body_mass_scale);
        robot.servo.max_torque_nm *= draw(SALT_TORQUE, r.servo_torque_scale);
        if let Some(range) = r.start_ramp_s {
            robot.gait.start_ramp_s = draw(SALT_RAMP, range);
        }
        // The hobby-servo effects, each when its range is given.
        for ((range, salt), value) in r.hobby().into_iter().zip(SALT_HOBBY).zip(robot.servo.hobby_mut()) {
            if let Some(range) = range {
                *value = draw(salt, range);
            }
        }
    }
    (robot, sim)
}

fn provenance(setup: &Setup, iteration: usize, eval_reward: Option<f64>) -> Provenance {
    Provenance {
        seed: setup.seed,
        iteration,
        eval_reward,
        config_hash: setup.hash(),
        spotdog_version: env!("CARGO_PKG_VERSION").to_string(),
        algorithm: setup.ars.algorithm.to_string(),
    }
}

/// (mean return, return per slope, mean distance, falls) of an evaluation.
fn eval_row(metrics: &[EvalWalk]) -> (f64, Vec<f64>, f64, usize) {
    let per: Vec<f64> = metrics.iter().map(|m| m.total_reward).collect();
    let n = per.len().max(1) as f64;
    let mean = per.iter().sum::<f64>() / n;
    let dist = metrics.iter().map(|m| m.distance_m).sum::<f64>() / n;
    let falls = metrics.iter().filter(|m| m.fell).count();
    (mean, per, dist, falls)
}

/// Writes the checkpoint of `st`: the log, the best policy, the iteration's policy in
/// `history/` and the latest policy, all together or (a failure on the way) none. They
/// land in that order, the latest policy last: it is the commit point, so a kill between
/// two renames leaves a checkpoint that [`load_state`] resumes from (rows and files
/// past the latest policy's iteration are written again, to the same bytes).
fn write_checkpoint(dir: &Path, setup: &Setup, st: &State) -> Result<(), TrainError> {
    let run = RunDir::new(dir);
    crate::io::all_or_nothing(|| {
        run.write_log(&setup.eval.slopes_deg, &st.log)?;
        let best = policy::to_toml(&st.best_policy, &provenance(setup, st.best_iteration, Some(st.best_eval)));
        write_atomic(&run.best(), best.as_bytes())?;
        let eval = st.log.last().map(|r| r.eval_mean);
        let latest = policy::to_toml(&st.policy, &provenance(setup, st.iteration, eval));
        // Every iteration's policy stays in history/, to walk or ship any of them later.
        write_atomic(&run.history(st.iteration), latest.as_bytes())?;
        write_atomic(&run.latest(), latest.as_bytes())
    })?;
    Ok(())
}

/// Starts a new run in `dir` (which must not hold a run already).
pub fn start(setup: &Setup, dir: &Path) -> Result<(), TrainError> {
    let run = RunDir::new(dir);
    if run.holds_run() {
        return Err(TrainError::RunDir(format!(
            "{} already holds a run (config.toml exists): resume it with --resume {}, or choose another --out",
            dir.display(),
            dir.display()
        )));
    }
    // The folder is made with its config.toml, or (a failure) not at all.
    write_atomic(&run.config(), setup.to_toml().as_bytes())?;
    Ok(())
}

/// Loads the state of the run in `dir`, or `None` when it has no checkpoint yet (a new
/// run, or one killed before its first checkpoint landed). Reads and checks everything
/// and changes nothing: a damaged run folder is refused with what to do about it.
fn load_state(setup: &Setup, dir: &Path) -> Result<Option<State>, TrainError> {
    let run = RunDir::new(dir);
    let damaged = |what: String| TrainError::RunDir(format!("{what}; nothing was changed"));
    let latest = run.latest();
    if !latest.exists() {
        return match last_trace(&run) {
            Some(it) if it > 0 => Err(damaged(format!(
                "{} is missing, but the run folder holds iteration {it}: copy history/iteration_{it:04}.toml there \
                 (or the last iteration that log.csv and history/ both have) and resume again",
                latest.display()
            ))),
            _ => Ok(None),
        };
    }
    let (policy, prov) = policy::load(&latest).map_err(|e| {
        damaged(format!(
            "{e} (restore policy_latest.toml from history/iteration_NNNN.toml, the last iteration log.csv has, and resume again)"
        ))
    })?;
    if prov.config_hash != setup.hash() && !setup.extended_from.contains(&prov.config_hash) {
        return Err(damaged(format!(
            "{}: its config hash {} does not match {}/config.toml ({}): config.toml was edited; put it back \
             as the run wrote it, or train a new run with the edited config",
            latest.display(),
            prov.config_hash,
            dir.display(),
            setup.hash()
        )));
    }
    let (best_policy, best_prov) = policy::load(&run.best()).map_err(|e| {
        damaged(format!("{e} (restore policy_best.toml from history/, the iteration of the best eval_mean in log.csv)"))
    })?;
    let read =
        run.read_log().map_err(|e| damaged(format!("{e} (log.csv is damaged: restore it, or train a new run)")))?;
    if read.slopes.len() != setup.eval.slopes_deg.len() {
        return Err(damaged(format!(
            "{} has {} evaluation slopes, its config.toml {}",
            run.log().display(),
            read.slopes.len(),
            setup.eval.slopes_deg.len()
        )));
    }
    // Rows past the last checkpointed policy belong to no checkpoint (a kill between the
    // renames of one): they are written again.
    let log: Vec<LogRow> = read.rows.into_iter().filter(|r| r.iteration <= prov.iteration).collect();
    check_complete(&run, &log, prov.iteration, best_prov.iteration).map_err(damaged)?;
    let last = log.last().cloned().ok_or_else(|| damaged(format!("{} has no rows", run.log().display())))?;
    Ok(Some(State {
        policy,
        iteration: prov.iteration,
        best_eval: best_prov.eval_reward.unwrap_or(f64::NEG_INFINITY),
        best_policy,
        best_iteration: best_prov.iteration,
        env_steps: last.env_steps,
        elapsed_before_s: last.elapsed_s,
        log,
    }))
}

/// The last iteration the run folder has any trace of (a log row or a history file).
fn last_trace(run: &RunDir) -> Option<usize> {
    let logged = run.read_log().ok().and_then(|l| l.rows.last().map(|r| r.iteration));
    let kept = run.history_files().ok().and_then(|h| h.last().map(|(i, _)| *i));
    logged.max(kept)
}

/// Checks that `log` has one row per iteration 0..=`iteration`, in order, and that
/// `history/` has each of those iterations' policy, and the best one.
fn check_complete(run: &RunDir, log: &[LogRow], iteration: usize, best: usize) -> Result<(), String> {
    if let Some((i, r)) = log.iter().enumerate().find(|(i, r)| r.iteration != *i) {
        return Err(format!(
            "{} has iteration {} where iteration {i} belongs: the log was edited; restore it, or train a new run",
            run.log().display(),
            r.iteration
        ));
    }
    if log.len() != iteration + 1 {
        return Err(format!(
            "{} ends at iteration {}, but policy_latest.toml is iteration {iteration}: the log was cut short; \
             restore it, or train a new run",
            run.log().display(),
            log.len().saturating_sub(1)
        ));
    }
    let have: std::collections::BTreeSet<usize> = run
        .history_files()
        .map_err(|e| format!("{e}; restore it, or train a new run"))?
        .into_iter()
        .map(|(i, _)| i)
        .collect();
    if let Some(gap) = (0..=iteration).chain([best]).find(|i| !have.contains(i)) {
        return Err(format!(
            "{} is missing: history/ must keep every iteration's policy (the run's choice and `spotdog select` \
             read them); restore it, or train a new run",
            run.history(gap).display()
        ));
    }
    Ok(())
}

/// The resolved config `policy_file` was trained with, if one lies beside it with hash
/// `config_hash` (the policy's provenance) or was extended from it: the `config.toml` of
/// the run it belongs to (its folder, or the folder above `history/`), or, with `beside`,
/// `NAME.config.toml` next to `NAME.toml` (how `policies/` keeps them).
pub fn trained_config(policy_file: &Path, config_hash: &str, beside: bool) -> Option<(Setup, PathBuf)> {
    config_candidates(policy_file, beside).into_iter().find_map(|file| {
        let setup = Setup::load_resolved(&file).ok()?;
        (setup.hash() == config_hash || setup.extended_from.iter().any(|h| h == config_hash)).then_some((setup, file))
    })
}

/// Where [`trained_config`] looks for the config of `policy_file`, first to last.
fn config_candidates(policy_file: &Path, beside: bool) -> Vec<PathBuf> {
    let Some(folder) = policy_file.parent() else { return Vec::new() };
    let beside = policy_file
        .file_stem()
        .filter(|_| beside)
        .map(|stem| folder.join(format!("{}.config.toml", stem.to_string_lossy())));
    let run = |dir: &Path| RunDir::new(dir).config();
    [
        beside,
        Some(run(folder)),
        folder.parent().filter(|_| folder.file_name() == Some(crate::rundir::HISTORY.as_ref())).map(run),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Where the robot and world of a walk, a report or an export came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SetupSource {
    /// The file `--config` named (a run file, or a run directory's `config.toml`).
    Given(PathBuf),
    /// The resolved config the policy was trained with, found beside it ([`trained_config`]).
    Trained(PathBuf),
    /// The built-in `configs/`.
    Builtin,
    /// The built-in `configs/`, though this config lies where the policy's own would: the
    /// policy was not trained with it (another hash), e.g. a policy file copied into
    /// another run's folder.
    NotTrainedWith(PathBuf),
}

impl SetupSource {
    /// In words, for a summary line or a report.
    pub fn describe(&self) -> String {
        match self {
            Self::Given(p) => p.display().to_string(),
            Self::Trained(p) => format!("{} (the config the policy was trained with)", p.display()),
            Self::Builtin => "the built-in configs/".to_string(),
            Self::NotTrainedWith(p) => format!(
                "the built-in configs/ ({} beside the policy is not the config it was trained with: give --config to walk that one)",
                p.display()
            ),
        }
    }

    /// What a walk's summary should say of it: nothing for `--config` and the built-in
    /// configs, which the user asked for.
    pub fn note(&self) -> Option<String> {
        matches!(self, Self::Trained(_) | Self::NotTrainedWith(_)).then(|| self.describe())
    }
}

/// The robot and world to walk (or export) a policy with: `config` if given; else, for a
/// policy file of a run (or, with `beside`, one with a `NAME.config.toml` beside it), the
/// config it was trained with, so that a policy trained for another robot walks that
/// robot; else the built-in one. (The walks leave `beside` off: the policies kept in
/// `policies/` from before the soft start walk with today's robot file.)
pub fn resolve_setup(
    config: Option<&Path>,
    policy: Option<(&Path, &Provenance)>,
    beside: bool,
) -> Result<(Setup, SetupSource), ConfigError> {
    if let Some(path) = config {
        return Ok((Setup::load(path)?, SetupSource::Given(path.to_path_buf())));
    }
    let Some((file, prov)) = policy else { return Ok((Setup::builtin(), SetupSource::Builtin)) };
    if let Some((setup, found)) = trained_config(file, &prov.config_hash, beside) {
        return Ok((setup, SetupSource::Trained(found)));
    }
    let other = config_candidates(file, beside).into_iter().find(|f| f.exists());
    Ok((Setup::builtin(), other.map_or(SetupSource::Builtin, SetupSource::NotTrainedWith)))
}

/// The config of the run in `dir` to resume, extended first to `iterations` if that is
/// more than it has ([`extend`]; the second value is then the total before). Fewer than it
/// has is refused: a resumed run can only be extended.
pub fn resume_setup(dir: &Path, iterations: Option<usize>) -> Result<(Setup, Option<usize>), TrainError> {
    let run = RunDir::new(dir);
    if !run.holds_run() {
        return Err(TrainError::RunDir(format!(
            "{} is not a run directory (it has no config.toml): --resume takes a folder that `spotdog train --out` made",
            dir.display()
        )));
    }
    let setup = Setup::load_resolved(&run.config())?;
    let now = setup.settings().total_iterations();
    match iterations {
        Some(n) if n > now => Ok((extend(&setup, dir, n)?, Some(now))),
        Some(n) if n < now => Err(TrainError::RunDir(format!(
            "--iterations {n} would cut {} short (it has {now} iterations); a resumed run can only be extended",
            dir.display()
        ))),
        _ => Ok((setup, None)),
    }
}

/// Extends the run in `dir` (whose resolved config is `setup`) to `total` iterations by
/// lengthening its last stage: the run's iterations so far are those of the longer
/// curriculum too (every draw is keyed on seed, iteration and direction, and no earlier
/// iteration changes stage). Writes the new `config.toml` (atomically, the only file
/// changed) and returns it; `run` then continues from the last checkpoint.
pub fn extend(setup: &Setup, dir: &Path, total: usize) -> Result<Setup, TrainError> {
    let now = setup.settings().total_iterations();
    if total <= now {
        return Err(TrainError::RunDir(format!(
            "{} has {now} iterations: --iterations {total} would not extend it",
            dir.display()
        )));
    }
    if let Some(last) = setup.stage.last().filter(|s| s.step_size_end.is_some()) {
        return Err(TrainError::RunDir(format!(
            "{}: its last stage ({:?}) decays its step size to step_size_end over its iterations, so a longer \
             stage would have taken other steps; train a new run with --iterations {total}",
            dir.display(),
            last.name
        )));
    }
    let mut longer = setup.clone();
    longer.extended_from.push(setup.hash());
    let mut t = longer.settings();
    t.set_total_iterations(total);
    longer.set_settings(t);
    // The run must resume before its config changes: a damaged folder stays as it was.
    load_state(&longer, dir)?;
    write_atomic(&RunDir::new(dir).config(), longer.to_toml().as_bytes())?;
    Ok(longer)
}

/// A training run as the command line asks for it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Request {
    /// The run file of a new run (`None`: the built-in `configs/train.toml`).
    pub config: Option<PathBuf>,
    /// A run directory to continue (with `iterations` past its end: to extend first).
    pub resume: Option<PathBuf>,
    /// The new run's directory (`None`: `runs/<timestamp>`).
    pub out: Option<PathBuf>,
    /// The new run's training seed, if not the config's.
    pub seed: Option<u64>,
    /// The total number of iterations, if not the config's.
    pub iterations: Option<usize>,
}

/// A run ready to train: its resolved config and its directory (made and holding
/// `config.toml`).
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// The resolved config.
    pub setup: Setup,
    /// The run directory.
    pub dir: PathBuf,
    /// When a resumed run was extended: its iterations before.
    pub extended_from: Option<usize>,
}

/// Resolves `req` into a run ready to train: a resumed run's config (extended if asked),
/// or a new run's (the config file or the built-in one, with the seed and iterations
/// asked for), its directory started.
pub fn prepare(req: &Request) -> Result<Prepared, TrainError> {
    match &req.resume {
        Some(dir) => {
            let (setup, extended_from) = resume_setup(dir, req.iterations)?;
            Ok(Prepared { setup, dir: dir.clone(), extended_from })
        }
        None => {
            let setup = Setup::load_or_builtin(req.config.as_deref())?.overridden(req.seed, req.iterations);
            let dir = req.out.clone().unwrap_or_else(|| crate::rundir::timestamped("runs"));
            start(&setup, &dir)?;
            Ok(Prepared { setup, dir, extended_from: None })
        }
    }
}

/// Trains a prepared run on `cluster`: rank 0 passes it (and gets the summary back), the
/// other ranks of an MPI job pass `None`, receive rank 0's config and walk their share of
/// every iteration (rank 0 owns the run directory and decides when to stop).
pub fn launch(
    prepared: Option<&Prepared>,
    stop: &AtomicBool,
    on_row: &mut dyn FnMut(&LogRow, &TrainSummaryView),
    cluster: &Cluster,
) -> Result<Option<TrainSummary>, TrainError> {
    let text: String = cluster.share(prepared.map(|p| p.setup.to_toml()));
    match prepared {
        Some(p) => run_on(&p.setup, &p.dir, stop, on_row, cluster).map(Some),
        None => {
            let setup = crate::config::from_toml_str(&text, Path::new("the config rank 0 resolved"))?;
            run_on(&setup, Path::new(""), stop, &mut |_, _| {}, cluster)?;
            Ok(None)
        }
    }
}

/// Runs (or continues) the run in `dir` until the curriculum is done or `stop` is set;
/// `on_row` sees every log row as it is written.
pub fn run(
    setup: &Setup,
    dir: &Path,
    stop: &AtomicBool,
    on_row: &mut dyn FnMut(&LogRow, &TrainSummaryView),
) -> Result<TrainSummary, TrainError> {
    run_on(setup, dir, stop, on_row, &Cluster::local())
}

/// [`run`] with each iteration's rollouts and evaluation walks spread over `cluster`.
/// Under MPI every rank calls it with the same `setup`: rank 0 reads and writes `dir`,
/// sees the rows and decides when to stop (its `stop`); the others only walk their share
/// (they never touch `dir`). Every rank ends with the same policy, bit for bit, as a run
/// alone.
pub fn run_on(
    setup: &Setup,
    dir: &Path,
    stop: &AtomicBool,
    on_row: &mut dyn FnMut(&LogRow, &TrainSummaryView),
    cluster: &Cluster,
) -> Result<TrainSummary, TrainError> {
    let started = Instant::now();
    let total = setup.settings().total_iterations();
    let root = cluster.is_root();
    // Initialise θ (iteration 0: the initial policy, evaluated), or resume.
    let mut st = match init_or_resume(setup, dir, cluster)? {
        Some(st) => st,
        None => {
            let mut st = State::initial(setup);
            let eval = evaluate_policy(setup, &st.policy, cluster)?;
            st.record(&setup.stage[0].name, None, 0, &eval, started.elapsed().as_secs_f64());
            if root {
                publish(dir, setup, &st, total, on_row)?;
            }
            st
        }
    };
    let mut interrupted = false;
    let mut trained = false;
    let mut last_eval: Option<(Views, Vec<EvalWalk>)> = None;
    // The last choice this process made, with its candidates: the choice the run ships
    // when those are the last judging stage's (their checkpoints are written once, so the
    // same walks would judge them alike again).
    let mut made_choice: Option<(Vec<(usize, Judge)>, Choice)> = None;
    // The held-out walks straight up that read no cross slope, for the next choice.
    let mut known = crate::claims::Known::default();
    let mut choice_times: Vec<ChoiceTime> = Vec::new();
    while st.iteration < total {
        if cluster.share(root.then(|| stop.load(Ordering::SeqCst))) {
            interrupted = true;
            break;
        }
        let it = st.iteration; // 0-based index of the update being made
        let si = stage_of(&setup.stage, it);
        let stage = &setup.stage[si];
        if stage.start == Start::Chosen && it == stage_start(setup, si) {
            // The last judging stage's held-out walks choose where it stops (or those of
            // the stage named by start_from, with those judged alike before it).
            let named = stage.start_from.as_deref().and_then(|from| earlier_stage(setup, si, from));
            let candidates = named.map_or_else(|| judged_before(setup, si), |s| judged_with(setup, s));
            let its = candidates.iter().map(|c| c.0);
            let on = &stage.start_ranked_on_deg;
            let chosen =
                timed(&mut choice_times, its, false, || choose_on(setup, dir, &candidates, cluster, &mut known, on))?;
            st.policy = chosen.1.clone();
            // (Ranked on some slopes alone, it is not the choice the run would ship.)
            if on.is_empty() {
                made_choice = Some((candidates, chosen));
            }
        }
        if let Some(from) =
            stage.start_from.as_deref().filter(|_| stage.start != Start::Chosen && it == stage_start(setup, si))
        {
            // Another attempt from where an earlier stage ended (its policy in history/).
            let end = earlier_stage(setup, si, from).map(|s| stage_start(setup, s) + setup.stage[s].iterations);
            let Some(end) = end else {
                return Err(TrainError::RunDir(format!(
                    "stage {:?}: start_from {from:?} names no earlier stage",
                    stage.name
                )));
            };
            let loaded = root.then(|| policy::load(&RunDir::new(dir).history(end)).map(|(p, _)| p));
            let failed = loaded.as_ref().and_then(|r| r.as_ref().err().map(|e| e.to_string()));
            match cluster.share(loaded.map(Result::ok)) {
                Some(p) => st.policy = p,
                None => {
                    return Err(TrainError::RunDir(failed.unwrap_or_else(|| "rank 0 could not load the start".into())));
                }
            }
        }
        if it == stage_start(setup, si) {
            if stage.cancel_cross_slope {
                st.policy.cancel_cross_slope();
            }
            if stage.cancel_turn_slope_pitch == crate::config::TurnCancel::Start {
                st.policy.cancel_turn_slope_pitch();
            }
            if let Some(k) = stage.turn_attenuation {
                // Checked with the config (a number from 0 to 1, a layout with the command).
                st.policy
                    .set_turn_attenuation(k)
                    .map_err(|e| TrainError::RunDir(format!("stage {:?}: turn_attenuation = {e}", stage.name)))?;
            }
            if let Some(fade_deg) = stage.turn_attenuation_fade_deg {
                // Checked with the config (0 to 90°).
                let bad = |e: String| {
                    TrainError::RunDir(format!("stage {:?}: turn_attenuation_fade_deg = {fade_deg}: {e}", stage.name))
                };
                let fade_rad = crate::obs::turn_attenuation_fade_rad_of_deg(fade_deg).map_err(bad)?;
                st.policy.set_turn_attenuation_fade(fade_rad).map_err(bad)?;
            }
        }
        trained = true;
        let trained = trained_components(stage);
        // Perturb, roll out θ ± νδ, update θ (Algorithm 1).
        let (stats, rollouts) = explore(setup, &mut st.policy, it, trained.as_ref(), cluster)?;
        // Normalise: the states the rollouts saw join the running statistics (V2-t).
        normalise(&mut st.policy, &rollouts, trained.as_ref(), setup.ars.mirror);
        st.iteration += 1;
        // Evaluate without noise, log, checkpoint. The evaluation walks are not steered, so
        // when the update moved only the command columns (a stage that trains only those)
        // they would walk as the last ones did, to the bit, and so they would when it moved
        // only the cross-slope ones and the last walks read no cross slope (straight up):
        // those are kept.
        let seen = (st.policy.unsteered(), st.policy.fall_line());
        let alike = |(unsteered, fall_line): &Views, eval: &[EvalWalk]| {
            (seen.0.is_some() && seen.0 == *unsteered)
                || (seen.1.is_some() && seen.1 == *fall_line && eval.iter().all(|w| w.cross_slope_steps == 0))
        };
        let eval = match &last_eval {
            Some((before, eval)) if alike(before, eval) => eval.clone(),
            _ => evaluate_policy(setup, &st.policy, cluster)?,
        };
        last_eval = Some((seen, eval.clone()));
        let steps = rollouts.iter().map(|((sp, _), (sm, _))| sp + sm).sum();
        st.record(&stage.name, Some(&stats), steps, &eval, st.elapsed_before_s + started.elapsed().as_secs_f64());
        if root {
            publish(dir, setup, &st, total, on_row)?;
        }
    }
    // The run's own choice of the policy to ship, once it is complete (again after more
    // training, or when the file is missing).
    let (mut chosen, mut carried_to, mut steered_to) = (None, None, false);
    let last_judged = (0..setup.stage.len()).rev().find(|&i| setup.stage[i].choose != Judge::None);
    if let Some(si) = last_judged.filter(|_| !interrupted && st.iteration >= total) {
        let selected = RunDir::new(dir).selected();
        if trained || !cluster.share(root.then(|| selected.exists())) {
            let candidates = judged_with(setup, si);
            let (iteration, policy, judgement) = match made_choice.take() {
                Some((judged, choice)) if judged == candidates => choice,
                _ => timed(&mut choice_times, candidates.iter().map(|c| c.0), false, || {
                    choose_on(setup, dir, &candidates, cluster, &mut known, &[])
                })?,
            };
            let carried = shipped_after(setup, si);
            let steered_choice = carried.then(|| steered_candidates(setup)).filter(|c| !c.is_empty());
            let steered = match &steered_choice {
                Some(c) => Some(timed(&mut choice_times, c.iter().copied(), true, || {
                    steered::choose_steered(setup, dir, c, cluster)
                })?),
                None => None,
            };
            let (shipped_at, shipped) = match &steered {
                Some((i, p)) => (*i, p),
                None if carried => (st.iteration, &st.policy),
                None => (iteration, &policy),
            };
            if root {
                let eval = st.log.iter().find(|r| r.iteration == shipped_at).map(|r| r.eval_mean);
                let text = policy::to_toml(shipped, &provenance(setup, shipped_at, eval));
                write_atomic(&selected, text.as_bytes())?;
            }
            chosen = Some((iteration, judgement));
            carried_to = carried.then_some(shipped_at);
            steered_to = steered.is_some();
        }
    }
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        log: st.log,
        best_iteration: st.best_iteration,
        interrupted,
        chosen,
        carried_to,
        steered_choice: steered_to,
        choice_times,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The iterations the last stage judges on held-out steered walks when it sets
/// `choose_steered`: every `choose_every` (absent: `[choose] every`) into it, and its
/// last; none otherwise.
pub(crate) fn steered_candidates(setup: &Setup) -> Vec<usize> {
    match (setup.stage.len().checked_sub(1), &setup.choose) {
        (Some(si), Some(c)) if setup.stage[si].choose_steered => choose::every_into(setup, si, c),
        _ => Vec::new(),
    }
}

/// A choice among candidates: the iteration, its policy and its judgement.
type Choice = (usize, LinearPolicy, Judgement);

/// A policy as an unsteered walk sees it, and as one that also reads no cross slope
/// ([`LinearPolicy::unsteered`], [`LinearPolicy::fall_line`]).
type Views = (Option<LinearPolicy>, Option<LinearPolicy>);

/// True when the stages after the last judging stage `si` carry its choice on (the first
/// of them starts from it, `start = "chosen"`): the run then ships its last iteration,
/// the choice trained further (e.g. the steering columns of a `command` run, which read
/// zero on the judged walks). Otherwise it ships the choice itself.
pub(crate) fn shipped_after(setup: &Setup, si: usize) -> bool {
    setup.stage.get(si + 1).is_some_and(|s| s.start == Start::Chosen)
}

/// What one rollout brings back besides its return: its control steps and (V2-t) the
/// states it saw (their paper components, all the normaliser reads).
type Seen = (u64, Vec<[f64; PAPER_DIM]>);

/// Rank 0's checkpoint in `dir`, on every rank (the other ranks get the policy and the
/// iteration, all they need), or `None` to start afresh.
fn init_or_resume(setup: &Setup, dir: &Path, cluster: &Cluster) -> Result<Option<State>, TrainError> {
    let root = cluster.is_root();
    let loaded = if root { load_state(setup, dir)? } else { None };
    if root {
        // What a killed write left (its temporary or backup files) goes now: the checkpoint
        // it belonged to is either whole or not there.
        let run = RunDir::new(dir);
        crate::io::remove_leftovers(run.path())?;
        crate::io::remove_leftovers(&run.history_dir())?;
    }
    let resumed: Option<(usize, LinearPolicy)> =
        cluster.share(root.then(|| loaded.as_ref().map(|s| (s.iteration, s.policy.clone()))));
    Ok(match (loaded, resumed) {
        (Some(s), _) => Some(s),
        (None, Some((iteration, policy))) => Some(State {
            best_policy: policy.clone(),
            policy,
            iteration,
            best_eval: f64::NEG_INFINITY,
            best_iteration: iteration,
            log: Vec::new(),
            env_steps: 0,
            elapsed_before_s: 0.0,
        }),
        (None, None) => None,
    })
}

/// One ARS step on the policy's W: the directions of iteration `it` rolled out on
/// `cluster`, W updated (only the columns of `trained`, if given).
fn explore(
    setup: &Setup,
    policy: &mut LinearPolicy,
    it: usize,
    trained: Option<&[bool; OBS_DIM]>,
    cluster: &Cluster,
) -> Result<(ars::IterationStats, Vec<(Seen, Seen)>), TrainError> {
    let mut theta = policy.flat();
    let pairs = setup.ars.mirror.then(|| policy.mirror_pairs());
    // The columns of the stage, less the weights `ars.frozen` holds (and their mirror
    // images in a mirrored search).
    let frozen = setup.ars.frozen_cells();
    let held = |j: usize| frozen.contains(&policy.param_cell(j));
    let searched = |j: usize| {
        trained.is_none_or(|c| c[policy.param_cell(j).1]) && !held(j) && !pairs.as_ref().is_some_and(|p| held(p[j].0))
    };
    let mask: Option<Vec<bool>> =
        (trained.is_some() || !frozen.is_empty()).then(|| (0..theta.len()).map(searched).collect());
    let stage = &setup.stage[stage_of(&setup.stage, it)];
    let (directions, top, steps) = stage.search(&setup.ars);
    let step = ars::Step {
        seed: setup.seed,
        iteration: it as u64,
        directions,
        top,
        rank: stage.rank.unwrap_or(setup.ars.rank),
        step_size: crate::config::step_size_of(&setup.stage, setup.ars.step_size, it),
        noise: setup.ars.noise,
        mask: mask.as_deref(),
        mirror: pairs.as_deref(),
    };
    let base: &LinearPolicy = policy;
    let cap = stage.shaping_cap;
    let stage = stage.name.as_str();
    let result = ars::iterate(&mut theta, &step, cluster, |perturbed, k| {
        let mut p = base.clone();
        p.set_flat(perturbed);
        let mut states = p.normalizer.is_some().then(Vec::new);
        let (robot, sim) = direction_world(setup, it, k);
        let scenario = direction_scenario(setup, it, k);
        let plan = direction_commands(setup, it, k);
        let (ret, steps) = rollout((setup, stage, steps, cap), &p, (&robot, sim), scenario, plan, states.as_mut())
            .map_err(|e| e.to_string())?;
        Ok((ret, (steps, states.unwrap_or_default())))
    })
    .map_err(TrainError::Walk)?;
    policy.set_flat(&theta);
    Ok(result)
}

/// Every state the rollouts saw, in direction order (plus before minus), into the
/// normaliser (only the components of `trained`, if given; with `mirror`, each followed
/// by its mirror image, so the statistics treat left and right alike); nothing for V1-t.
fn normalise(policy: &mut LinearPolicy, rollouts: &[(Seen, Seen)], trained: Option<&[bool; OBS_DIM]>, mirror: bool) {
    let Some(n) = policy.normalizer.as_mut() else { return };
    let paper: Option<[bool; PAPER_DIM]> = trained.map(|c| std::array::from_fn(|i| c[i]));
    let mut push = |s: &[f64; PAPER_DIM]| match &paper {
        Some(c) => n.push_only(s, c),
        None => n.push(s),
    };
    for ((_, xp), (_, xm)) in rollouts {
        for s in xp.iter().chain(xm) {
            push(s);
            if mirror {
                push(&std::array::from_fn(|i| s[i] * crate::obs::OBS_MIRROR_SIGN[i]));
            }
        }
    }
}

/// Rank 0's part of an iteration's end: the checkpoint, then the row to the display.
fn publish(
    dir: &Path,
    setup: &Setup,
    st: &State,
    total: usize,
    on_row: &mut dyn FnMut(&LogRow, &TrainSummaryView),
) -> Result<(), TrainError> {
    write_checkpoint(dir, setup, st)?;
    if let Some(r) = st.log.last() {
        on_row(r, &TrainSummaryView { total, best_eval: st.best_eval, best_iteration: st.best_iteration });
    }
    Ok(())
}

impl State {
    /// Iteration 0 before its evaluation: W drawn with `ars.init_std` (0: the open loop).
    fn initial(setup: &Setup) -> Self {
        let mut policy = LinearPolicy::zeros_with(setup.ars.observation, setup.ars.algorithm == Algorithm::V2t);
        let init: Vec<f64> = ars::perturbation(setup.seed, u64::MAX, 0, policy.flat().len())
            .into_iter()
            .map(|d| d * setup.ars.init_std)
            .collect();
        policy.set_flat(&init);
        Self {
            best_policy: policy.clone(),
            policy,
            iteration: 0,
            best_eval: f64::NEG_INFINITY,
            best_iteration: 0,
            log: Vec::new(),
            env_steps: 0,
            elapsed_before_s: 0.0,
        }
    }

    /// The evaluation of the current policy: keeps it if it is the best so far and logs
    /// the iteration (`stats` is `None` for iteration 0, which has no rollouts).
    fn record(
        &mut self,
        stage: &str,
        stats: Option<&ars::IterationStats>,
        rollout_steps: u64,
        eval: &[EvalWalk],
        elapsed_s: f64,
    ) {
        let (eval_mean, eval_per_slope, eval_distance_m, eval_falls) = eval_row(eval);
        self.env_steps += rollout_steps + eval.iter().map(|m| m.control_steps as u64).sum::<u64>();
        // A tie goes to the later iteration: it has trained longer on what the evaluation
        // does not see (a stage that trains only the cross-slope columns leaves the
        // fall-line evaluation walks as they were, to the bit).
        if self.log.is_empty() && self.iteration == 0 || eval_mean >= self.best_eval {
            self.best_eval = eval_mean;
            self.best_policy = self.policy.clone();
            self.best_iteration = self.iteration;
        }
        let or_nan = |f: fn(&ars::IterationStats) -> f64| stats.map_or(f64::NAN, f);
        self.log.push(LogRow {
            iteration: self.iteration,
            stage: stage.to_string(),
            rollout_mean: or_nan(|s| s.mean),
            rollout_max: or_nan(|s| s.max),
            rollout_min: or_nan(|s| s.min),
            sigma_r: or_nan(|s| s.sigma_r),
            update_norm: stats.map_or(0.0, |s| s.update_norm),
            eval_mean,
            eval_per_slope,
            eval_distance_m,
            eval_falls,
            env_steps: self.env_steps,
            elapsed_s,
        });
    }
}

/// What a progress display needs besides the row.
#[derive(Debug, Clone, Copy)]
pub struct TrainSummaryView {
    /// Iterations in the whole run.
    pub total: usize,
    /// Best evaluation mean so far.
    pub best_eval: f64,
    /// Its iteration.
    pub best_iteration: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RandomizeConfig;
    use crate::steer::Command;

    fn steering_setup() -> Setup {
        let mut setup = Setup::builtin();
        setup.commands = Some(crate::config::CommandsConfig { share: 0.5, ..Default::default() });
        setup.stage[2].commands = true;
        setup
    }

    #[test]
    fn a_steering_stage_draws_commands_for_its_share_of_the_directions() {
        let setup = steering_setup();
        let first_of = |s: usize| setup.stage[..s].iter().map(|st| st.iterations).sum::<usize>();
        // The stages without commands are not steered.
        assert!((0..16).all(|k| direction_commands(&setup, first_of(1), k).is_none()));
        let it = first_of(2);
        let plans: Vec<SteerPlan> = (0..400).filter_map(|k| direction_commands(&setup, it, k)).collect();
        assert!((160..240).contains(&plans.len()), "{} of 400 steered", plans.len());
        for p in &plans {
            for c in [p.first, p.second] {
                let Command::Velocity { speed_mps, yaw_rate_rad_s } = c else { panic!("{c:?}") };
                assert!((0.05..0.3).contains(&speed_mps) && yaw_rate_rad_s.abs() <= 30f64.to_radians(), "{c:?}");
            }
            assert!((75..=175).contains(&p.change_step), "{p:?}");
        }
        // Both signs of a direction share its plan: the same key, the same draw.
        assert_eq!(direction_commands(&setup, it, 3), direction_commands(&setup, it, 3));
    }

    #[test]
    fn a_steered_rollout_pays_its_share_of_the_attitude_cost() {
        let turn = Command::Velocity { speed_mps: 0.15, yaw_rate_rad_s: 30f64.to_radians() };
        let plan = SteerPlan { first: turn, second: turn, change_step: usize::MAX };
        let sc = Scenario { terrain: TerrainKind::Plane, slope_rad: 11f64.to_radians(), heading_rad: 1.0, seed: 1 };
        let (policy, _) = crate::policy::shipped();
        let ret = |share: f64| {
            let mut setup = steering_setup();
            setup.commands.as_mut().unwrap().shaping_share = share;
            rollout(
                (&setup, "", setup.ars.episode_steps, None),
                &policy,
                (&setup.robot, setup.sim.clone()),
                sc,
                Some(plan),
                None,
            )
            .unwrap()
            .0
        };
        let (all, half, none) = (ret(1.0), ret(0.5), ret(0.0));
        // Turning across 11° rocks the trunk past the cost's threshold.
        assert!(none - all > 100.0, "{none} {all}");
        assert!((half - 0.5 * (all + none)).abs() < 1e-6 * none.abs(), "{all} {half} {none}");
    }

    #[test]
    fn a_stage_s_own_directions_set_how_many_pairs_its_iterations_walk() {
        let mut setup = Setup::builtin();
        setup.ars.episode_steps = 5;
        (setup.stage[1].directions, setup.stage[1].top_directions) = (Some(3), Some(2));
        let first_of = |s: usize| setup.stage[..s].iter().map(|st| st.iterations).sum::<usize>();
        let walked = |it: usize| {
            let mut policy = LinearPolicy::zeros_with(setup.ars.observation, true);
            let (stats, seen) = explore(&setup, &mut policy, it, None, &Cluster::local()).unwrap();
            assert_eq!(stats.returns_minus.len(), stats.returns_plus.len());
            (stats.returns_plus.len(), seen.len())
        };
        assert_eq!(walked(0), (setup.ars.directions, setup.ars.directions));
        assert_eq!(walked(first_of(1)), (3, 3));
        assert_eq!(walked(first_of(2)), (setup.ars.directions, setup.ars.directions));
    }

    #[test]
    fn a_stage_s_shaping_cap_bounds_what_each_step_of_its_rollouts_pays() {
        // The open-loop trot across 11° rocks past the cost's threshold (2.6°).
        let setup = Setup::builtin();
        let sc = Scenario { terrain: TerrainKind::Plane, slope_rad: 11f64.to_radians(), heading_rad: 1.5, seed: 1 };
        let policy = LinearPolicy::zeros_with(setup.ars.observation, true);
        let steps = setup.ars.episode_steps;
        let ret = |setup: &Setup, cap| {
            rollout((setup, "", steps, cap), &policy, (&setup.robot, setup.sim.clone()), sc, None, None).unwrap().0
        };
        let unshaped = Setup { shaping: None, ..setup.clone() };
        let (free, capped, zero, bare) =
            (ret(&setup, None), ret(&setup, Some(5.0)), ret(&setup, Some(0.0)), ret(&unshaped, None));
        assert_eq!(zero, bare, "a cap of 0 is no attitude cost");
        assert!(free < capped && capped < bare, "{free} {capped} {bare}");
        // At most the cap per control step after the first second.
        let paying = steps - (eval::WARMUP_S / setup.sim.control_dt_s()).round() as usize;
        assert!(bare - capped <= 5.0 * paying as f64 + 1e-9, "{} over {paying} steps", bare - capped);
    }

    #[test]
    fn a_rollout_slower_than_the_floor_pays_for_its_shortfall_and_a_steered_one_does_not() {
        // The open-loop trot walks about the gait's own speed (0.3 m/s) on the flat: a
        // floor of half of it costs nothing, one of 1.5 x costs the squared shortfall times
        // the steps after the first second.
        let mut setup = Setup::builtin();
        let sc = Scenario { terrain: TerrainKind::Plane, slope_rad: 0.0, heading_rad: 0.0, seed: 1 };
        let policy = LinearPolicy::zeros_with(setup.ars.observation, true);
        let ret = |setup: &Setup, plan| {
            rollout(
                (setup, "", setup.ars.episode_steps, None),
                &policy,
                (&setup.robot, setup.sim.clone()),
                sc,
                plan,
                None,
            )
        };
        let base = ret(&setup, None).unwrap().0;
        let shaping = setup.shaping.as_mut().unwrap();
        (shaping.slow_below_share, shaping.w_slow_per_mps2) = (Some(0.5), 1000.0);
        assert_eq!(ret(&setup, None).unwrap().0, base);
        setup.shaping.as_mut().unwrap().slow_below_share = Some(1.5);
        let slow = ret(&setup, None).unwrap().0;
        let own = setup.robot.gait.own_speed_mps();
        let steps = setup.ars.episode_steps - (eval::WARMUP_S / setup.sim.control_dt_s()).round() as usize;
        let paid = base - slow;
        // Between the shortfalls at 1.2 x the gait's own speed (it walks a little faster
        // than that speed on the flat) and at a standstill.
        let at = |v: f64| 1000.0 * (1.5 * own - v).powi(2) * steps as f64;
        assert!(paid > at(1.2 * own) && paid < at(0.0), "{paid} {} {}", at(1.2 * own), at(0.0));
        // Kept to steeper slopes or to another stage, the flat walk pays nothing; in the
        // stage named, it pays as before.
        let shaping = setup.shaping.as_mut().unwrap();
        shaping.slow_from_slope_deg = 5.0;
        assert_eq!(ret(&setup, None).unwrap().0, base);
        let shaping = setup.shaping.as_mut().unwrap();
        (shaping.slow_from_slope_deg, shaping.slow_stages) = (0.0, vec!["steep".into()]);
        assert_eq!(ret(&setup, None).unwrap().0, base);
        let in_stage = rollout(
            (&setup, "steep", setup.ars.episode_steps, None),
            &policy,
            (&setup.robot, setup.sim.clone()),
            sc,
            None,
            None,
        );
        assert_eq!(in_stage.unwrap().0, slow);
        setup.shaping.as_mut().unwrap().slow_stages.clear();
        // A steered rollout is paid for following its own command, not this floor.
        setup.commands = Some(crate::config::CommandsConfig::default());
        let slow_command = Command::Velocity { speed_mps: 0.05, yaw_rate_rad_s: 0.0 };
        let plan = SteerPlan { first: slow_command, second: slow_command, change_step: usize::MAX };
        let steered = ret(&setup, Some(plan)).unwrap().0;
        setup.shaping.as_mut().unwrap().slow_below_share = None;
        assert_eq!(ret(&setup, Some(plan)).unwrap().0, steered);
    }

    #[test]
    fn a_steered_rollout_is_paid_for_following_its_command() {
        let setup = steering_setup();
        let left = Command::Velocity { speed_mps: 0.2, yaw_rate_rad_s: 20f64.to_radians() };
        let right = Command::Velocity { speed_mps: 0.2, yaw_rate_rad_s: -20f64.to_radians() };
        let slow = Command::Velocity { speed_mps: 0.05, yaw_rate_rad_s: 20f64.to_radians() };
        let plan = |c| SteerPlan { first: c, second: c, change_step: usize::MAX };
        let sc = Scenario { terrain: TerrainKind::Plane, slope_rad: 0.0, heading_rad: 0.0, seed: 1 };
        let mut env = Env::new(&setup.robot, &setup.sim, sc).unwrap();
        env.set_steering(Some(crate::steer::Steering::new(&setup.robot.steer, &setup.robot.gait, left)));
        let commands = setup.commands.as_ref().unwrap();
        let mut trackers: Vec<Tracker> =
            [left, right, slow].map(|c| Tracker::new(plan(c), &env, &setup.robot, &setup.sim)).into();
        let mut returns = [0.0; 3];
        for _ in 0..250 {
            let step = env.step(&[0.0; crate::gait::ACTION_DIM]);
            for (t, r) in trackers.iter_mut().zip(&mut returns) {
                *r += t.reward(&step.info, env.control_steps(), &setup.sim, commands);
            }
        }
        // The walk turned left at 0.2 m/s: the command it followed pays most.
        let [followed, mirrored, slower] = returns;
        assert!(followed > mirrored + 100.0 && followed > slower + 50.0, "{returns:?}");
        assert!(followed / 250.0 > 4.0, "{returns:?}");
    }

    #[test]
    fn rollouts_draw_their_robot_and_ground_from_the_randomize_ranges() {
        let mut setup = Setup::builtin();
        let r = setup.randomize.clone().expect("the default run randomises");
        assert_eq!(setup.robot.gait.start_ramp_s, 1.0, "the robot starts softly");
        for (it, k) in [(0, 0), (7, 3), (150, 15)] {
            let (robot, sim) = direction_world(&setup, it, k);
            // The default run's rollouts start at full step; everything else is drawn.
            assert_eq!(robot.gait.start_ramp_s, 0.0);
            assert!((r.friction[0]..=r.friction[1]).contains(&sim.terrain.friction));
            let mass = robot.body.mass_kg / setup.robot.body.mass_kg;
            assert!((r.body_mass_scale[0]..=r.body_mass_scale[1]).contains(&mass), "{mass}");
            let torque = robot.servo.max_torque_nm / setup.robot.servo.max_torque_nm;
            assert!((r.servo_torque_scale[0]..=r.servo_torque_scale[1]).contains(&torque), "{torque}");
            assert_eq!(direction_world(&setup, it, k).0, robot, "the same key draws the same robot");
        }
        // Without a start_ramp_s range the rollouts keep the robot's soft start.
        setup.randomize = Some(RandomizeConfig { start_ramp_s: None, ..r });
        assert_eq!(direction_world(&setup, 3, 2).0.gait.start_ramp_s, 1.0);
        setup.randomize = None;
        let (robot, sim) = direction_world(&setup, 3, 2);
        assert_eq!((robot, sim), (setup.robot.clone(), setup.sim.clone()));
    }
}
