//! Choosing the policy to ship from a run: walk every iteration's policy (the run's
//! `history/`) on the claim slopes with held-out sensor seeds, and keep
//! the one that meets the deviation limits best.
//!
//! The training's own `policy_best.toml` is the best *evaluation reward* (four slopes, one
//! sensor seed). The reward prizes progress and the mean of its Gaussian kernels, while
//! the paper's claims are about peaks (the largest roll and pitch deviation of a walk), so
//! the reward's best is not always the steadiest walk. Selection walks each policy on
//! `slopes_deg` with each of `seeds` (metrics over seconds 1 to the end, as `spotdog eval`)
//! and ranks them by the mean over slopes of the mean over seeds of max(roll, pitch).
//! With [`AnyHeading`], a candidate within the limits must also pass every walk of a
//! slope × heading grid and of hills (walked only for the candidates within the limits).

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::config::Setup;
use crate::env::Scenario;
use crate::eval::PolicyController;
use crate::eval::{self, Metrics};
use crate::grid;
use crate::kinematics::KinematicsError;
use crate::policy::{self, LinearPolicy, PolicyError};
use crate::rundir::RunDir;
use crate::sim::terrain::TerrainKind;

/// What can stop a selection.
#[derive(Debug, thiserror::Error)]
pub enum SelectError {
    /// The run directory or its history is missing or unreadable.
    #[error("{0}")]
    Run(String),
    /// A history policy file is bad.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// The selection settings are bad.
    #[error("{0}")]
    Spec(String),
    /// The robot could not be built.
    #[error("cannot build the robot: {0}")]
    Robot(#[from] KinematicsError),
}

/// How to walk and judge the candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct SelectSpec {
    /// Slopes to walk straight up (deg).
    pub slopes_deg: Vec<f64>,
    /// Largest allowed max(roll, pitch) deviation on each slope (deg), worst over seeds.
    pub limits_deg: Vec<f64>,
    /// Sensor-noise seeds (one walk per slope and seed).
    pub seeds: Vec<u64>,
    /// Length of each walk (s).
    pub seconds: f64,
    /// Largest allowed sideways drift, in percent of the distance walked.
    pub max_drift_pct: f64,
    /// Also require every heading and hills (`None`: the fall line only).
    pub any_heading: Option<AnyHeading>,
}

/// The walks beyond the fall line a candidate must pass ([`grid::passes`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AnyHeading {
    /// Plane grids: (slopes, headings) in degrees, each walked with the first of the
    /// spec's seeds.
    pub grids: Vec<(Vec<f64>, Vec<f64>)>,
    /// Hills walks (slope 0): one field per seed.
    pub hills_seeds: Vec<u64>,
}

impl SelectSpec {
    fn check(&self) -> Result<(), SelectError> {
        let bad = |m: String| Err(SelectError::Spec(m));
        if self.slopes_deg.is_empty() || self.seeds.is_empty() {
            return bad("selection needs at least one slope and one seed".into());
        }
        if self.slopes_deg.len() != self.limits_deg.len() {
            return bad(format!(
                "{} slopes but {} limits: give one deviation limit per slope",
                self.slopes_deg.len(),
                self.limits_deg.len()
            ));
        }
        if let Some(l) = self.limits_deg.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
            return bad(format!("deviation limit {l}° must be a positive number of degrees"));
        }
        if !(self.seconds.is_finite() && self.seconds > eval::WARMUP_S) {
            return bad(format!("walks of {} s are too short: metrics start after {} s", self.seconds, eval::WARMUP_S));
        }
        Ok(())
    }
}

/// How one candidate walked one slope (over all seeds).
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeScore {
    /// The slope (deg).
    pub slope_deg: f64,
    /// Largest roll deviation over the seeds (deg).
    pub worst_roll_deg: f64,
    /// Largest pitch deviation over the seeds (deg).
    pub worst_pitch_deg: f64,
    /// Mean over seeds of max(roll, pitch) deviation (deg).
    pub mean_dev_deg: f64,
    /// Largest sideways drift over the seeds (% of the distance).
    pub worst_drift_pct: f64,
    /// Mean forward speed (m/s).
    pub mean_speed_mps: f64,
    /// Mean walk reward.
    pub mean_reward: f64,
    /// Every walk completed (no fall, no turn-round ending).
    pub all_completed: bool,
}

/// One iteration's policy, judged.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The training iteration the policy comes from.
    pub iteration: usize,
    /// Its history file.
    pub path: PathBuf,
    /// One score per slope of the spec.
    pub per_slope: Vec<SlopeScore>,
    /// Mean over slopes of `mean_dev_deg` (deg): lower is better.
    pub score_deg: f64,
    /// Completed every walk, within every limit and the drift bound (and, with
    /// [`AnyHeading`], passed every grid and hills walk).
    pub passes: bool,
    /// With [`AnyHeading`], for a candidate within the limits: (walks passed, walks).
    pub any_heading: Option<(usize, usize)>,
}

/// The history files of a run directory, by iteration.
pub fn history(run_dir: &Path) -> Result<Vec<(usize, PathBuf)>, SelectError> {
    RunDir::new(run_dir).history_files().map_err(SelectError::Run)
}

/// Walks every candidate on every slope and seed (in parallel; the result does not depend
/// on the thread count) and judges it.
pub fn judge(setup: &Setup, candidates: &[(usize, PathBuf)], spec: &SelectSpec) -> Result<Vec<Candidate>, SelectError> {
    spec.check()?;
    let policies: Vec<(usize, PathBuf, LinearPolicy)> = candidates
        .iter()
        .map(|(it, p)| Ok((*it, p.clone(), policy::load(p)?.0)))
        .collect::<Result<_, PolicyError>>()?;
    let walks: Vec<(usize, usize, u64)> = (0..policies.len())
        .flat_map(|c| (0..spec.slopes_deg.len()).flat_map(move |s| spec.seeds.iter().map(move |&seed| (c, s, seed))))
        .collect();
    let heading_rad = setup.eval.heading_deg.to_radians();
    let metrics: Vec<Metrics> = walks
        .par_iter()
        .map(|&(c, s, seed)| {
            let scenario =
                Scenario { terrain: TerrainKind::Plane, slope_rad: spec.slopes_deg[s].to_radians(), heading_rad, seed };
            let mut controller = PolicyController { policy: policies[c].2.clone() };
            Ok(eval::evaluate(&setup.robot, &setup.sim, scenario, spec.seconds, &mut controller, false)?.metrics)
        })
        .collect::<Result<_, KinematicsError>>()?;
    let per_cand = spec.slopes_deg.len() * spec.seeds.len();
    let mut judged: Vec<Candidate> = policies
        .iter()
        .zip(metrics.chunks(per_cand))
        .map(|((it, path, _), ms)| {
            let per_slope: Vec<SlopeScore> = ms
                .chunks(spec.seeds.len())
                .zip(&spec.slopes_deg)
                .map(|(walks, &slope_deg)| slope_score(slope_deg, walks))
                .collect();
            let score_deg = per_slope.iter().map(|s| s.mean_dev_deg).sum::<f64>() / per_slope.len() as f64;
            let passes = per_slope.iter().zip(&spec.limits_deg).all(|(s, &limit)| {
                s.all_completed
                    && s.worst_roll_deg.max(s.worst_pitch_deg) <= limit
                    && s.worst_drift_pct < spec.max_drift_pct
            });
            Candidate { iteration: *it, path: path.clone(), per_slope, score_deg, passes, any_heading: None }
        })
        .collect();
    if let Some(any) = &spec.any_heading {
        // `judged` is in the order of `policies`.
        for (c, (_, _, policy)) in judged.iter_mut().zip(&policies).filter(|(c, _)| c.passes) {
            let (passed, walked) = any_heading_walks(setup, policy, any, spec)?;
            c.any_heading = Some((passed, walked));
            c.passes = passed == walked;
        }
    }
    Ok(judged)
}

/// Walks one policy on the grid and hills of `any`: (walks passed, walks).
fn any_heading_walks(
    setup: &Setup,
    policy: &LinearPolicy,
    any: &AnyHeading,
    spec: &SelectSpec,
) -> Result<(usize, usize), SelectError> {
    let p = policy.clone();
    let controllers: Vec<(String, grid::ControllerFactory)> =
        vec![("policy".into(), Box::new(move || Box::new(PolicyController { policy: p.clone() })))];
    let walk = |slopes: &[f64], headings: &[f64], seeds: &[u64], terrain| {
        grid::run(
            &setup.robot,
            &setup.sim,
            &grid::Grid {
                controllers: &controllers,
                conditions: &[grid::Condition::Nominal],
                slopes_deg: slopes,
                headings_deg: headings,
                seconds: spec.seconds,
                seeds,
                terrain,
            },
        )
    };
    let mut cells = Vec::new();
    for (slopes, headings) in &any.grids {
        cells.extend(walk(slopes, headings, &spec.seeds[..1], TerrainKind::Plane)?);
    }
    cells.extend(walk(&[0.0], &[0.0], &any.hills_seeds, TerrainKind::Hills)?);
    Ok((cells.iter().filter(|c| c.passed).count(), cells.len()))
}

fn slope_score(slope_deg: f64, walks: &[Metrics]) -> SlopeScore {
    let n = walks.len() as f64;
    let worst = |f: &dyn Fn(&Metrics) -> f64| walks.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let mean = |f: &dyn Fn(&Metrics) -> f64| walks.iter().map(f).sum::<f64>() / n;
    SlopeScore {
        slope_deg,
        worst_roll_deg: worst(&|m| m.max_roll_dev_deg),
        worst_pitch_deg: worst(&|m| m.max_pitch_dev_deg),
        mean_dev_deg: mean(&Metrics::largest_dev_deg),
        worst_drift_pct: worst(&Metrics::drift_pct),
        mean_speed_mps: mean(&|m| m.speed_mps),
        mean_reward: mean(&|m| m.total_reward),
        all_completed: walks.iter().all(Metrics::completed),
    }
}

/// The largest sideways drift a candidate may have (% of the distance): the results
/// table's limit.
pub const DEFAULT_MAX_DRIFT_PCT: f64 = 5.0;

impl AnyHeading {
    /// The heading walks `spotdog report` judges beside the fall line: the coarse grid
    /// (3, 7, 11° × every 45°), the fine grid (1…11° by 2° × every 30°) and a hills walk
    /// per seed.
    pub fn report(hills_seeds: &[u64]) -> Self {
        let walks = crate::claims::BeyondWalks::default();
        Self { grids: vec![walks.coarse, walks.fine], hills_seeds: hills_seeds.to_vec() }
    }
}

/// The candidates best first: those within the limits, then (with [`AnyHeading`]) those
/// that pass the most heading and hills walks, then by score.
pub fn rank(candidates: &[Candidate]) -> Vec<&Candidate> {
    let mut ranked: Vec<&Candidate> = candidates.iter().collect();
    let any_passed = |c: &Candidate| c.any_heading.map_or(0, |(p, _)| p + 1);
    ranked.sort_by(|a, b| {
        b.passes.cmp(&a.passes).then(any_passed(b).cmp(&any_passed(a))).then(a.score_deg.total_cmp(&b.score_deg))
    });
    ranked
}

/// The candidate to ship: the lowest score among those that pass (ties: the earlier
/// iteration); `None` when none passes.
pub fn choose(candidates: &[Candidate]) -> Option<&Candidate> {
    candidates.iter().filter(|c| c.passes).fold(None, |best: Option<&Candidate>, c| match best {
        Some(b) if b.score_deg <= c.score_deg => Some(b),
        _ => Some(c),
    })
}

/// The judgement as CSV: one row per candidate, the per-slope columns named by slope.
pub fn csv(spec: &SelectSpec, candidates: &[Candidate]) -> String {
    let mut head = vec!["iteration".to_string(), "score_deg".into(), "passes".into(), "any_heading_passed".into()];
    for s in &spec.slopes_deg {
        for col in
            ["worst_roll_deg", "worst_pitch_deg", "mean_dev_deg", "worst_drift_pct", "speed_mps", "reward", "completed"]
        {
            head.push(format!("{s}deg_{col}"));
        }
    }
    let mut out = head.join(",") + "\n";
    for c in candidates {
        let any = c.any_heading.map(|(p, n)| format!("{p}/{n}")).unwrap_or_default();
        let mut row = vec![c.iteration.to_string(), format!("{:.4}", c.score_deg), c.passes.to_string(), any];
        for s in &c.per_slope {
            row.extend([
                format!("{:.4}", s.worst_roll_deg),
                format!("{:.4}", s.worst_pitch_deg),
                format!("{:.4}", s.mean_dev_deg),
                format!("{:.3}", s.worst_drift_pct),
                format!("{:.4}", s.mean_speed_mps),
                format!("{:.2}", s.mean_reward),
                s.all_completed.to_string(),
            ]);
        }
        out += &(row.join(",") + "\n");
    }
    out
}
