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
//! With `any_heading`, a candidate within the limits must also pass every walk of the
//! report's slope × heading grids and of hills (walked only for the candidates within
//! the limits). A run that sets `[choose]` makes this choice itself as it trains.

use std::path::{Path, PathBuf};

use crate::claims::{self, AttitudeClaim, BeyondWalks, SlopeWalks};
use crate::config::Setup;
use crate::eval::{self, PolicyController};
use crate::grid::{self, Cell, ControllerFactory, Grid};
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
    /// The chosen policy could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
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
    /// Also require every walk beyond the paper: the report's grids (on the first of
    /// `seeds`) and a hills walk per seed.
    pub any_heading: bool,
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

    /// The limits as claims every walk must meet.
    fn claims(&self) -> Vec<AttitudeClaim> {
        self.slopes_deg
            .iter()
            .zip(&self.limits_deg)
            .map(|(&slope_deg, &limit_deg)| AttitudeClaim { slope_deg, limit_deg, min_share_within: 1.0 })
            .collect()
    }

    /// The walks beyond the paper a candidate within the limits must pass.
    fn beyond(&self) -> Option<BeyondWalks> {
        self.any_heading
            .then(|| BeyondWalks { seconds: self.seconds, ..BeyondWalks::on_seeds(self.seeds[0], &self.seeds) })
    }
}

/// One iteration's policy, judged.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The training iteration the policy comes from.
    pub iteration: usize,
    /// Its history file.
    pub path: PathBuf,
    /// One judgement per slope of the spec.
    pub per_slope: Vec<SlopeWalks>,
    /// Mean over slopes of the mean largest deviation (deg): lower is better.
    pub score_deg: f64,
    /// Completed every walk, within every limit and the drift bound (and, with
    /// `any_heading`, passed every grid and hills walk).
    pub passes: bool,
    /// With `any_heading`, for a candidate within the limits: (walks passed, walks).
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
    // Every candidate is a controller of one grid, named by its iteration.
    let controllers: Vec<(String, ControllerFactory)> = policies
        .iter()
        .map(|(it, _, p)| {
            let p = p.clone();
            let f: ControllerFactory = Box::new(move || Box::new(PolicyController { policy: p.clone() }));
            (it.to_string(), f)
        })
        .collect();
    let heading = [setup.eval.heading_deg];
    let grid = Grid::nominal(&controllers, &spec.slopes_deg, &heading, spec.seconds, &spec.seeds, TerrainKind::Plane);
    let cells = grid::run(&setup.robot, &setup.sim, &grid)?;
    let claims = spec.claims();
    let mut judged: Vec<Candidate> =
        policies.iter().map(|(it, path, _)| candidate(*it, path, &cells, &claims)).collect();
    if let Some(beyond) = spec.beyond() {
        for (c, (_, _, policy)) in judged.iter_mut().zip(&policies).filter(|(c, _)| c.passes) {
            let b = claims::beyond(setup, policy, &beyond)?;
            let walks = [b.coarse, b.fine, b.hills];
            let (passed, walked) = (walks.iter().map(|p| p.passed).sum(), walks.iter().map(|p| p.walks).sum());
            c.any_heading = Some((passed, walked));
            c.passes = passed == walked;
        }
    }
    Ok(judged)
}

/// The judgement of the candidate of `iteration` from its cells of the grid.
fn candidate(iteration: usize, path: &Path, cells: &[Cell], claims: &[AttitudeClaim]) -> Candidate {
    let name = iteration.to_string();
    let per_slope: Vec<SlopeWalks> = claims
        .iter()
        .map(|c| {
            let walks: Vec<eval::Metrics> = cells
                .iter()
                .filter(|x| x.controller == name && x.slope_deg == c.slope_deg)
                .map(|x| x.metrics.clone())
                .collect();
            SlopeWalks::of(*c, &walks)
        })
        .collect();
    let score_deg = per_slope.iter().map(|s| s.mean_dev_deg).sum::<f64>() / per_slope.len() as f64;
    let passes = per_slope.iter().all(|s| s.limit_met() && s.straight());
    Candidate { iteration, path: path.to_path_buf(), per_slope, score_deg, passes, any_heading: None }
}

/// The candidates best first: those within the limits, then (with `any_heading`) those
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

/// A selection asked for: the run, what to walk, which iterations, where to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The run directory (its config.toml and history/).
    pub run: PathBuf,
    /// How to judge.
    pub spec: SelectSpec,
    /// Iterations from this one on.
    pub from: usize,
    /// Iterations up to this one (`None`: the last).
    pub to: Option<usize>,
    /// Where to write the chosen policy (`None`: `RUN/policy_selected.toml`).
    pub out: Option<PathBuf>,
}

/// What a selection did.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Every candidate judged, by iteration.
    pub judged: Vec<Candidate>,
    /// The judgement's CSV (`RUN/select.csv`).
    pub csv: PathBuf,
    /// The chosen candidate's iteration and where its policy was written; `None` when no
    /// candidate qualifies (nothing but the CSV is written then).
    pub chosen: Option<(usize, PathBuf)>,
}

/// Runs a selection: judges the run's iterations in range, writes `select.csv` and copies
/// the chosen policy (atomically) to its place.
pub fn run(req: &Request) -> Result<Selection, SelectError> {
    let dir = RunDir::new(&req.run);
    if !dir.holds_run() {
        return Err(SelectError::Run(format!("{} is not a run directory: it has no config.toml", req.run.display())));
    }
    let setup = Setup::load_resolved(&dir.config()).map_err(|e| SelectError::Run(e.to_string()))?;
    let candidates: Vec<_> =
        history(&req.run)?.into_iter().filter(|(it, _)| *it >= req.from && req.to.is_none_or(|to| *it <= to)).collect();
    if candidates.is_empty() {
        let to = req.to.map_or_else(|| "the last".to_string(), |t| t.to_string());
        return Err(SelectError::Spec(format!(
            "--from {} --to {to}: {} has no iteration in that range",
            req.from,
            req.run.display()
        )));
    }
    let judged = judge(&setup, &candidates, &req.spec)?;
    let csv_path = req.run.join(crate::rundir::SELECT_CSV);
    let mut files = vec![(csv_path.clone(), csv(&req.spec, &judged).into_bytes())];
    let chosen = match choose(&judged) {
        None => None,
        Some(best) => {
            let out = req.out.clone().unwrap_or_else(|| dir.selected());
            let bytes = std::fs::read(&best.path)
                .map_err(|e| SelectError::Run(format!("cannot read {}: {e}", best.path.display())))?;
            files.push((out.clone(), bytes));
            Some((best.iteration, out))
        }
    };
    // The judgement and the choice together, or (a failure on the way) neither.
    crate::io::write_files(&files)?;
    Ok(Selection { judged, csv: csv_path, chosen })
}
