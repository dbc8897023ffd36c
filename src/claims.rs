//! The paper's claims, in one place: the targets (the slopes walked straight up and their
//! attitude limits, the drift bound, the speed, the length of a walk), the walks beyond
//! the paper (every heading, hills) with the steadiness asked of them, and the judgement
//! of a policy's walks against all of it. The report, the sweep, `select` and the
//! training's own choice of the policy to ship read their targets and verdicts here.

use serde::{Deserialize, Serialize};

use crate::config::Setup;
use crate::eval::Metrics;
use crate::grid::{self, Cell, ControllerFactory, Grid};
use crate::kinematics::KinematicsError;
use crate::pid::PidConfig;
use crate::policy::LinearPolicy;
use crate::sim::terrain::TerrainKind;

/// Length of every judged walk (s): the paper's 10 s window (Figs. 7–8).
pub const WALK_S: f64 = 10.0;

/// The sensor seeds the claims are judged over by default (one walk per seed, slope and
/// controller), in the syntax of [`crate::seeds::parse_seeds`]. Choosing a policy uses
/// other seeds ([`HELD_OUT_SEEDS`]), so that the claims are never judged on the walks
/// that chose it.
pub const DEFAULT_SEEDS: &str = "1-20";

/// The held-out sensor seeds a policy is chosen on (`spotdog select`, the training's own
/// choice), apart from [`DEFAULT_SEEDS`].
pub const HELD_OUT_SEEDS: &str = "101-110";

/// One attitude claim of the paper: walking straight up `slope_deg`, the largest roll and
/// pitch deviation from the slope stays within `limit_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AttitudeClaim {
    /// The slope walked straight up (deg).
    pub slope_deg: f64,
    /// The largest allowed max(roll, pitch) deviation of a walk (deg).
    pub limit_deg: f64,
    /// The share of walks that must be within the limit (1 = every walk). On 5° one walk
    /// in 20 over the limit stands as parity with the paper, which reports one walk.
    pub min_share_within: f64,
}

impl AttitudeClaim {
    /// The claim in words: `5° within 2°`.
    pub fn label(&self) -> String {
        format!("{}° within {}°", self.slope_deg, self.limit_deg)
    }

    /// The claim as a CSV column name: `within_2deg_on_5deg`.
    pub fn column(&self) -> String {
        format!("within_{}deg_on_{}deg", self.limit_deg, self.slope_deg)
    }

    /// How many of `walks` walks must be within the limit.
    pub fn required(&self, walks: usize) -> usize {
        (self.min_share_within * walks as f64 - 1e-9).ceil().max(0.0) as usize
    }
}

/// The paper's attitude claims: within 2° on 5°, within 3.5° on 11°.
pub const ATTITUDE: [AttitudeClaim; 2] = [
    AttitudeClaim { slope_deg: 5.0, limit_deg: 2.0, min_share_within: 0.95 },
    AttitudeClaim { slope_deg: 11.0, limit_deg: 3.5, min_share_within: 1.0 },
];

/// Their slopes (deg), as the config lists them ([`crate::config::CLAIM_SLOPES_DEG`]).
#[cfg(test)]
const CLAIM_SLOPES: [f64; 2] = [ATTITUDE[0].slope_deg, ATTITUDE[1].slope_deg];

/// The attitude limit at any slope (deg): the paper's limits at its claim slopes, the
/// first below them, the last above, linear in between. What "steady for this slope"
/// means to the training's shaping term.
pub fn limit_at_deg(slope_deg: f64) -> f64 {
    let s = slope_deg.abs();
    let (first, last) = (ATTITUDE[0], ATTITUDE[ATTITUDE.len() - 1]);
    if s <= first.slope_deg {
        return first.limit_deg;
    }
    if s >= last.slope_deg {
        return last.limit_deg;
    }
    let t = (s - first.slope_deg) / (last.slope_deg - first.slope_deg);
    first.limit_deg + t * (last.limit_deg - first.limit_deg)
}

/// A straight path: sideways drift under this share of the distance walked (%).
pub const MAX_DRIFT_PCT: f64 = 5.0;

/// A choice among policies on held-out walks counts a walk as drifting from this share of
/// [`MAX_DRIFT_PCT`] on: the winner of a choice drifts more on walks it was not chosen on.
pub const CHOICE_DRIFT_SHARE: f64 = 0.9;

/// The mean forward speed asked for on the steepest claim slope (m/s).
pub const MIN_SPEED_MPS: f64 = 0.2;

/// The paper's rise of the average evaluation reward during training (%).
pub const REWARD_RISE_PCT: f64 = 70.0;

/// Steadiness beyond the fall line: on slopes up to `up_to_deg`, every walk's largest
/// roll/pitch deviation within `limit_deg`. The paper's 11° limit on gentle slopes, more
/// on steep ones, where planar legs slide across the slope (the aim: the paper's limits
/// on every heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyBand {
    /// The band covers slopes up to this (deg), above the band before it.
    pub up_to_deg: f64,
    /// The largest allowed deviation (deg).
    pub limit_deg: f64,
}

impl SteadyBand {
    /// The band's slopes in words: `≤ 7°`, `over 7°`.
    pub fn label(&self, below: Option<&SteadyBand>) -> String {
        match below {
            None => format!("≤ {}°", self.up_to_deg),
            Some(b) => format!("over {}°", b.up_to_deg),
        }
    }
}

/// The steadiness asked beyond the fall line, gentle slopes first.
pub const STEADY: [SteadyBand; 2] =
    [SteadyBand { up_to_deg: 7.0, limit_deg: 3.5 }, SteadyBand { up_to_deg: 90.0, limit_deg: 5.0 }];

/// The band of [`STEADY`] a slope falls in (its index).
pub fn steady_band(slope_deg: f64) -> usize {
    STEADY.iter().position(|b| slope_deg.abs() <= b.up_to_deg + 1e-9).unwrap_or(STEADY.len() - 1)
}

/// The largest roll/pitch deviation a walk beyond the fall line may have to count as
/// steady (deg): its band's limit ([`STEADY`]).
pub fn steady_limit_deg(slope_deg: f64) -> f64 {
    STEADY[steady_band(slope_deg)].limit_deg
}

/// What [`Judgement::meets_claims`] asks, in words, for walks of `walks` seeds.
pub fn every_claim_in_words(walks: usize) -> String {
    let limits: Vec<String> =
        ATTITUDE.iter().map(|c| format!("{} in {} of {walks} walks", c.label(), c.required(walks))).collect();
    let steepest = ATTITUDE[ATTITUDE.len() - 1].slope_deg;
    format!(
        "{}, drift under {MAX_DRIFT_PCT}%, {steepest}° speed ≥ {MIN_SPEED_MPS} m/s, better than the PID on every claim slope, every walk beyond the paper passed",
        limits.join(", ")
    )
}

/// How the walks of one controller on one claim slope went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlopeWalks {
    /// The claim.
    pub claim: AttitudeClaim,
    /// Walks (one per seed).
    pub walks: usize,
    /// Walks completed within the limit.
    pub within: usize,
    /// Of those, the walks past the choice's share of the limit ([`SlopeWalks::of_sharing`];
    /// 0 at the limit itself): what a choice of policy counts as missed besides the walks
    /// over the limit.
    #[serde(default)]
    pub near_limit: usize,
    /// Every walk completed.
    pub all_completed: bool,
    /// Largest roll deviation of any walk (deg).
    pub worst_roll_deg: f64,
    /// Largest pitch deviation of any walk (deg).
    pub worst_pitch_deg: f64,
    /// Mean over walks of max(roll, pitch) deviation (deg).
    pub mean_dev_deg: f64,
    /// Largest sideways drift (% of the distance).
    pub worst_drift_pct: f64,
    /// Walks that drifted [`CHOICE_DRIFT_SHARE`] of [`MAX_DRIFT_PCT`] or more (or did not
    /// complete): what a choice of policy counts as missed.
    pub drifting: usize,
    /// Mean distance walked after the first second (m).
    pub mean_distance_m: f64,
    /// Mean forward speed (m/s).
    pub mean_speed_mps: f64,
    /// Mean walk reward.
    pub mean_reward: f64,
}

impl SlopeWalks {
    /// Judges `walks` against `claim`.
    pub fn of(claim: AttitudeClaim, walks: &[Metrics]) -> Self {
        Self::of_sharing(claim, walks, 1.0)
    }

    /// Judges `walks` against `claim`, counting in [`SlopeWalks::near_limit`] the walks
    /// within the limit whose largest deviation passes `limit_share` of it.
    pub fn of_sharing(claim: AttitudeClaim, walks: &[Metrics], limit_share: f64) -> Self {
        let n = walks.len().max(1) as f64;
        let mean = |f: &dyn Fn(&Metrics) -> f64| walks.iter().map(f).sum::<f64>() / n;
        let worst = |f: &dyn Fn(&Metrics) -> f64| walks.iter().map(f).fold(0.0, f64::max);
        Self {
            claim,
            walks: walks.len(),
            within: walks.iter().filter(|m| m.completed() && m.largest_dev_deg() <= claim.limit_deg).count(),
            near_limit: walks
                .iter()
                .filter(|m| {
                    let dev = m.largest_dev_deg();
                    m.completed() && dev <= claim.limit_deg && dev > limit_share * claim.limit_deg
                })
                .count(),
            all_completed: walks.iter().all(Metrics::completed),
            worst_roll_deg: worst(&|m| m.max_roll_dev_deg),
            worst_pitch_deg: worst(&|m| m.max_pitch_dev_deg),
            mean_dev_deg: mean(&Metrics::largest_dev_deg),
            worst_drift_pct: worst(&Metrics::drift_pct),
            drifting: walks
                .iter()
                .filter(|m| !m.completed() || m.drift_pct() >= CHOICE_DRIFT_SHARE * MAX_DRIFT_PCT)
                .count(),
            mean_distance_m: mean(&|m| m.distance_m),
            mean_speed_mps: mean(&|m| m.speed_mps),
            mean_reward: mean(&|m| m.total_reward),
        }
    }

    /// The largest deviation of any walk (deg).
    pub fn worst_dev_deg(&self) -> f64 {
        self.worst_roll_deg.max(self.worst_pitch_deg)
    }

    /// Enough walks within the limit ([`AttitudeClaim::required`]), and every walk completed.
    pub fn limit_met(&self) -> bool {
        self.all_completed && self.within >= self.claim.required(self.walks)
    }

    /// Every walk completed and straight ([`MAX_DRIFT_PCT`]).
    pub fn straight(&self) -> bool {
        self.all_completed && self.worst_drift_pct < MAX_DRIFT_PCT
    }

    /// Every walk completed, at a mean speed of at least [`MIN_SPEED_MPS`].
    pub fn fast_enough(&self) -> bool {
        self.all_completed && self.mean_speed_mps >= MIN_SPEED_MPS
    }

    /// Walks over the limit (or past the choice's share of it), plus walks that drifted.
    pub fn walk_misses(&self) -> usize {
        self.walks - self.within + self.near_limit + self.drifting
    }

    /// Lower mean largest deviation and higher mean reward than `other` (the PID's walks
    /// on the same seeds), every walk completed: what "ARS beats the PID" means.
    pub fn better_than(&self, other: &SlopeWalks) -> bool {
        self.all_completed && self.mean_dev_deg < other.mean_dev_deg && self.mean_reward > other.mean_reward
    }
}

/// The walks straight up the claim slopes of one controller: one [`SlopeWalks`] per claim
/// of [`ATTITUDE`], in its order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FallLine {
    /// Per claim slope.
    pub slopes: Vec<SlopeWalks>,
}

impl FallLine {
    /// Every attitude limit met.
    pub fn limits_met(&self) -> bool {
        self.slopes.iter().all(SlopeWalks::limit_met)
    }

    /// Every walk straight.
    pub fn straight(&self) -> bool {
        self.slopes.iter().all(SlopeWalks::straight)
    }

    /// The mean speed on the steepest claim slope reaches [`MIN_SPEED_MPS`].
    pub fn fast_enough(&self) -> bool {
        self.slopes.last().is_some_and(SlopeWalks::fast_enough)
    }

    /// Better than `pid` on every claim slope.
    pub fn better_than(&self, pid: &FallLine) -> bool {
        self.slopes.iter().zip(&pid.slopes).all(|(a, b)| a.better_than(b))
    }

    /// Walks over a limit (or past the choice's share of it), plus walks that drifted,
    /// plus every walk of the steepest slope when it is too slow: what a choice of policy
    /// minimises first.
    pub fn misses(&self) -> usize {
        let slow = if self.fast_enough() { 0 } else { self.slopes.last().map_or(0, |s| s.walks) };
        self.walk_misses() + slow
    }

    /// [`FallLine::misses`] less the steepest slope's when too slow: the misses of single
    /// walks, which more walks of the same policy can only add to.
    pub fn walk_misses(&self) -> usize {
        self.slopes.iter().map(SlopeWalks::walk_misses).sum()
    }

    /// Mean over the claim slopes of the mean largest deviation as a share of the slope's
    /// limit (1 = at the limit): lower is steadier, and 5° (limit 2°) weighs as much as
    /// 11° (limit 3.5°).
    pub fn score(&self) -> f64 {
        self.slopes.iter().map(|s| s.mean_dev_deg / s.claim.limit_deg).sum::<f64>() / self.slopes.len().max(1) as f64
    }

    /// The walks' judgement from cells of one controller (any order).
    pub fn of_cells(cells: &[&Cell]) -> Self {
        Self::of_cells_sharing(cells, 1.0)
    }

    /// [`FallLine::of_cells`], with [`SlopeWalks::near_limit`] past `limit_share` of each limit.
    pub fn of_cells_sharing(cells: &[&Cell], limit_share: f64) -> Self {
        let slopes = ATTITUDE
            .iter()
            .map(|c| {
                let walks: Vec<Metrics> =
                    cells.iter().filter(|x| x.slope_deg == c.slope_deg).map(|x| x.metrics.clone()).collect();
                SlopeWalks::of_sharing(*c, &walks, limit_share)
            })
            .collect();
        Self { slopes }
    }
}

/// The walks beyond the paper: a coarse and a fine slope × heading grid on a plane and
/// walks on hills (slope 0, one field per seed).
///
/// On a plane, slope −s° at heading h is the same walk as s° at h + 180°, so the grids
/// take slopes ≥ 0 and headings all round: every walk a different situation.
#[derive(Debug, Clone, PartialEq)]
pub struct BeyondWalks {
    /// Coarse grid: slopes and headings (deg).
    pub coarse: (Vec<f64>, Vec<f64>),
    /// Fine grid: slopes and headings (deg); its largest deviations are the steadiness.
    pub fine: (Vec<f64>, Vec<f64>),
    /// Sensor seed of the plane grids.
    pub grid_seed: u64,
    /// Seeds of the hills walks.
    pub hills_seeds: Vec<u64>,
    /// Length of every walk (s; [`WALK_S`] unless asked otherwise).
    pub seconds: f64,
    /// Walk the fine grid only when every coarse and hills walk passed (otherwise it
    /// counts as not passed): the cheap first look of a choice among many candidates.
    pub fine_after_coarse: bool,
}

impl Default for BeyondWalks {
    /// Coarse: 3, 7, 11° × every 45° (24 walks); fine: 1…11° by 2° × every 30° (72 walks);
    /// sensor seed 1; hills: seeds 1–20.
    fn default() -> Self {
        Self {
            coarse: (vec![3.0, 7.0, 11.0], (0..8).map(|i| 45.0 * f64::from(i)).collect()),
            fine: ((0..6).map(|i| 1.0 + 2.0 * f64::from(i)).collect(), (0..12).map(|i| 30.0 * f64::from(i)).collect()),
            grid_seed: 1,
            hills_seeds: (1..=20).collect(),
            seconds: WALK_S,
            fine_after_coarse: false,
        }
    }
}

impl BeyondWalks {
    /// The default grids on sensor seed `grid_seed` and hills fields `hills_seeds`
    /// (held-out walks for choosing a policy).
    pub fn on_seeds(grid_seed: u64, hills_seeds: &[u64]) -> Self {
        Self { grid_seed, hills_seeds: hills_seeds.to_vec(), ..Self::default() }
    }

    /// Number of walks.
    pub fn len(&self) -> usize {
        self.coarse.0.len() * self.coarse.1.len() + self.fine.0.len() * self.fine.1.len() + self.hills_seeds.len()
    }

    /// No walks at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Passed walks of a set, and how many.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Passed {
    /// Walks passed ([`grid::passes`]).
    pub passed: usize,
    /// Walks.
    pub walks: usize,
}

impl Passed {
    fn of(cells: &[&Cell]) -> Self {
        Self { passed: cells.iter().filter(|c| c.passed()).count(), walks: cells.len() }
    }

    /// Every walk passed.
    pub fn all(&self) -> bool {
        self.passed == self.walks
    }
}

impl std::fmt::Display for Passed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.passed, self.walks)
    }
}

/// How one controller did beyond the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Beyond {
    /// The coarse grid.
    pub coarse: Passed,
    /// The fine grid.
    pub fine: Passed,
    /// The hills.
    pub hills: Passed,
    /// Per slope of the fine grid: the slope and the largest deviation over its headings
    /// (deg; `None` when a walk on it did not complete).
    pub fine_worst_deg: Vec<(f64, Option<f64>)>,
}

impl Beyond {
    /// Every walk passed.
    pub fn all_passed(&self) -> bool {
        self.coarse.all() && self.fine.all() && self.hills.all()
    }

    /// Walks that did not pass.
    pub fn misses(&self) -> usize {
        [self.coarse, self.fine, self.hills].iter().map(|p| p.walks - p.passed).sum()
    }

    /// Every slope of the fine grid within [`steady_limit_deg`] on every heading.
    pub fn steady(&self) -> bool {
        self.unsteady_slopes() == 0
    }

    /// Slopes of the fine grid where some walk exceeds [`steady_limit_deg`] (or did not
    /// complete).
    pub fn unsteady_slopes(&self) -> usize {
        self.fine_worst_deg.iter().filter(|&&(s, d)| d.is_none_or(|d| d > steady_limit_deg(s))).count()
    }

    /// The judgement from the cells of one controller on the walks of `walks`.
    fn of_cells(walks: &BeyondWalks, coarse: &[&Cell], fine: &[&Cell], hills: &[&Cell]) -> Self {
        let fine_worst_deg = walks
            .fine
            .0
            .iter()
            .map(|&s| {
                let on: Vec<&&Cell> = fine.iter().filter(|c| c.slope_deg == s).collect();
                let worst = on
                    .iter()
                    .all(|c| c.completed())
                    .then(|| on.iter().map(|c| c.metrics.largest_dev_deg()).fold(0.0, f64::max));
                (s, worst)
            })
            .collect();
        Self { coarse: Passed::of(coarse), fine: Passed::of(fine), hills: Passed::of(hills), fine_worst_deg }
    }
}

/// What to walk to judge a policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sensor seeds of the walks straight up the claim slopes.
    pub seeds: Vec<u64>,
    /// The share of each limit past which a walk within it still counts as missed
    /// ([`SlopeWalks::near_limit`]; 1 = none).
    pub limit_share: f64,
    /// Walk the PID on the same seeds, to compare.
    pub pid: Option<PidConfig>,
    /// The walks beyond the paper, if any.
    pub beyond: Option<BeyondWalks>,
}

/// A policy judged (and the PID beside it, when the plan has one).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Judgement {
    /// The policy straight up the claim slopes.
    pub policy: FallLine,
    /// The PID on the same walks.
    pub pid: Option<FallLine>,
    /// The policy beyond the paper.
    pub beyond: Option<Beyond>,
}

impl Judgement {
    /// Better than the PID on every claim slope (false without the PID's walks).
    pub fn beats_pid(&self) -> bool {
        self.pid.as_ref().is_some_and(|q| self.policy.better_than(q))
    }

    /// Every claim of the paper this judgement has walks for: the limits, straight, fast
    /// enough, better than the PID (if walked), and every walk beyond passed (if walked).
    pub fn meets_claims(&self) -> bool {
        self.policy.limits_met()
            && self.policy.straight()
            && self.policy.fast_enough()
            && self.pid.as_ref().is_none_or(|q| self.policy.better_than(q))
            && self.beyond.as_ref().is_none_or(Beyond::all_passed)
    }

    /// The claims missed straight up: [`FallLine::misses`], and one more for every claim
    /// slope on which the policy is not better than the PID (when it was walked): a
    /// tie-breaker among candidates as steady as each other, never worth a walk over a
    /// limit more.
    pub fn fall_line_misses(&self) -> usize {
        let worse = |q: &FallLine| -> usize {
            self.policy.slopes.iter().zip(&q.slopes).filter(|(a, b)| !a.better_than(b)).count()
        };
        self.policy.misses() + self.pid.as_ref().map_or(0, worse)
    }

    /// [`Judgement::fall_line_misses`] on the claim slopes in `slopes_deg` alone: their
    /// walks missed, every walk of the steepest claim slope when it is listed and too
    /// slow, and one for each listed slope on which the policy is not better than the PID.
    pub fn fall_line_misses_on(&self, slopes_deg: &[f64]) -> usize {
        let listed = |s: &SlopeWalks| slopes_deg.contains(&s.claim.slope_deg);
        let p = &self.policy;
        let walks: usize = p.slopes.iter().filter(|s| listed(s)).map(SlopeWalks::walk_misses).sum();
        let slow = p.slopes.last().filter(|s| listed(s) && !p.fast_enough()).map_or(0, |s| s.walks);
        let worse = self
            .pid
            .as_ref()
            .map_or(0, |q| p.slopes.iter().zip(&q.slopes).filter(|(a, b)| listed(a) && !a.better_than(b)).count());
        walks + slow + worse
    }

    /// What a choice among candidates minimises, in order: the claims missed straight up,
    /// the walks beyond not passed, the steadiness limits exceeded, then the score.
    pub fn rank_key(&self) -> (usize, usize, usize, f64) {
        let beyond = self.beyond.as_ref();
        (
            self.fall_line_misses(),
            beyond.map_or(0, Beyond::misses),
            beyond.map_or(0, Beyond::unsteady_slopes),
            self.policy.score(),
        )
    }
}

/// Walks `policy` (and the PID, if the plan has it) as `plan` says, in parallel (the
/// result does not depend on the thread count), and judges the walks.
pub fn judge(setup: &Setup, policy: &LinearPolicy, plan: &Plan) -> Result<Judgement, KinematicsError> {
    judge_reusing(setup, policy, plan, &mut Known::default())
}

/// Judgements straight up the claim slopes, of one setup, whose walks read no cross
/// slope, by the policy's [`LinearPolicy::fall_line`], the seeds and the limit share: a
/// policy that differs from one of them only in the cross-slope and command columns
/// would walk those walks alike, to the bit.
#[derive(Debug, Clone, Default)]
pub struct Known {
    walked: Vec<(LinearPolicy, Vec<u64>, u64, FallLine)>,
    /// The PID's walks straight up, by gains and seeds.
    pid: Vec<(PidConfig, Vec<u64>, FallLine)>,
}

impl Known {
    /// The judgement straight up of a policy whose [`LinearPolicy::fall_line`] is `view`,
    /// on `plan`'s seeds with its limit share.
    fn get(&self, view: &LinearPolicy, plan: &Plan) -> Option<&FallLine> {
        let share = plan.limit_share.to_bits();
        self.walked.iter().find(|(p, seeds, s, _)| p == view && *seeds == plan.seeds && *s == share).map(|w| &w.3)
    }

    /// How many judgements it keeps.
    pub fn len(&self) -> usize {
        self.walked.len()
    }

    /// True when it keeps none.
    pub fn is_empty(&self) -> bool {
        self.walked.is_empty()
    }
}

/// [`judge`] for a policy of `setup`, taking the walks straight up from `known` when they
/// are there for this policy, and adding them to it when none of them read a cross
/// slope. The judgement is the one [`judge`] gives.
pub fn judge_reusing(
    setup: &Setup,
    policy: &LinearPolicy,
    plan: &Plan,
    known: &mut Known,
) -> Result<Judgement, KinematicsError> {
    let (fall_line, _, _) = fall_line_walks(setup, policy, plan, known, None)?;
    // The margin is the candidate's to keep; the PID is judged against the limits.
    let pid = plan.pid.as_ref().map(|g| pid_fall_line(setup, g, &plan.seeds)).transpose()?;
    let beyond = plan.beyond.as_ref().map(|w| beyond(setup, policy, w)).transpose()?;
    Ok(Judgement { policy: fall_line, pid, beyond })
}

/// The judgement of `policy`'s walks straight up on `plan`'s seeds: from `known` when it
/// has them for this policy (no walk taken), else walked, and added to `known` when none
/// read a cross slope. With `stop`, walked [`JUDGE_CHUNK_SEEDS`] seeds at a time and
/// ended as soon as `stop` says so of the walks taken. Returns the judgement of the walks
/// taken, how many were taken and whether it ended early.
fn fall_line_walks(
    setup: &Setup,
    policy: &LinearPolicy,
    plan: &Plan,
    known: &mut Known,
    stop: Option<&dyn Fn(&FallLine) -> bool>,
) -> Result<(FallLine, usize, bool), KinematicsError> {
    let view = policy.fall_line();
    if let Some(fall_line) = view.as_ref().and_then(|v| known.get(v, plan)) {
        return Ok((fall_line.clone(), 0, false));
    }
    let controllers = grid::controllers(Some(policy.clone()), None, false);
    let all = ATTITUDE.len() * plan.seeds.len();
    let chunk = if stop.is_some() { JUDGE_CHUNK_SEEDS } else { plan.seeds.len().max(1) };
    let mut cells: Vec<Cell> = Vec::new();
    for seeds in plan.seeds.chunks(chunk) {
        cells.extend(walk_straight_up(setup, &controllers, seeds)?);
        if let Some(stop) = stop.filter(|_| cells.len() < all) {
            let so_far = FallLine::of_cells_sharing(&cells.iter().collect::<Vec<_>>(), plan.limit_share);
            if stop(&so_far) {
                return Ok((so_far, cells.len(), true));
            }
        }
    }
    let fall_line = FallLine::of_cells_sharing(&cells.iter().collect::<Vec<_>>(), plan.limit_share);
    if let Some(view) = view.filter(|_| cells.iter().all(|c| c.metrics.cross_slope_steps == 0)) {
        known.walked.push((view, plan.seeds.clone(), plan.limit_share.to_bits(), fall_line.clone()));
    }
    Ok((fall_line, cells.len(), false))
}

/// The seeds a choice walks a candidate straight up on at a time ([`judge_against`]).
pub const JUDGE_CHUNK_SEEDS: usize = 4;

/// The integer part of a [`Judgement::rank_key`]: what a candidate has to match to be
/// walked to the end in a choice.
pub type RankBound = (usize, usize, usize);

/// A candidate of a choice judged as [`judge_reusing`] judges it, against `pid`'s walks
/// on the same seeds (`plan.pid` unused), but walked only as long as it can still rank
/// as well as `beat` (the best whole judgement so far; `None`: to the end). The walks
/// straight up go [`JUDGE_CHUNK_SEEDS`] seeds at a time, the fine grid one slope at a
/// time from the steepest, and walking stops once the misses of the walks taken (which
/// more walks can only add to) put the rank key past `beat`. Returns the judgement and,
/// if it stopped, the number of walks taken: then the judgement is of those walks alone
/// (no comparison with the PID if it stopped straight up), and its rank key is past
/// `beat`. A whole judgement is [`judge_reusing`]'s with the PID's, to the bit.
pub fn judge_against(
    setup: &Setup,
    policy: &LinearPolicy,
    plan: &Plan,
    known: &mut Known,
    pid: &FallLine,
    beat: Option<RankBound>,
) -> Result<(Judgement, Option<usize>), KinematicsError> {
    let past = |key: RankBound| beat.is_some_and(|b| key > b);
    let straight_up = |f: &FallLine| past((f.walk_misses(), 0, 0));
    let (fall_line, taken, stopped) = fall_line_walks(setup, policy, plan, known, Some(&straight_up))?;
    if stopped {
        return Ok((Judgement { policy: fall_line, pid: None, beyond: None }, Some(taken)));
    }
    let mut judgement = Judgement { policy: fall_line, pid: Some(pid.clone()), beyond: None };
    let misses = judgement.fall_line_misses();
    let Some(walks) = plan.beyond.as_ref() else { return Ok((judgement, None)) };
    if past((misses, 0, 0)) {
        return Ok((judgement, Some(taken)));
    }
    let stop = |b: &Beyond| past((misses, b.misses(), b.unsteady_slopes()));
    let (beyond, stopped) = beyond_unless(setup, policy, walks, Some(&stop))?;
    judgement.beyond = Some(beyond);
    Ok((judgement, stopped.map(|n| taken + n)))
}

/// [`pid_fall_line`], taking the walks from `known` when it has them for these gains and
/// seeds, and adding them to it when not.
pub fn pid_fall_line_reusing(
    setup: &Setup,
    gains: &PidConfig,
    seeds: &[u64],
    known: &mut Known,
) -> Result<FallLine, KinematicsError> {
    if let Some((_, _, f)) = known.pid.iter().find(|(g, s, _)| g == gains && s == seeds) {
        return Ok(f.clone());
    }
    let f = pid_fall_line(setup, gains, seeds)?;
    known.pid.push((gains.clone(), seeds.to_vec(), f.clone()));
    Ok(f)
}

/// Walks the PID with `gains` straight up the claim slopes on sensor `seeds` and judges
/// the walks (the same as [`judge`]'s PID walks on those seeds).
pub fn pid_fall_line(setup: &Setup, gains: &PidConfig, seeds: &[u64]) -> Result<FallLine, KinematicsError> {
    let controllers = grid::controllers(None, Some(gains.clone()), false);
    let cells = walk_straight_up(setup, &controllers, seeds)?;
    Ok(FallLine::of_cells(&cells.iter().collect::<Vec<_>>()))
}

/// One 10 s walk of each of `controllers` straight up each claim slope per sensor seed.
fn walk_straight_up(
    setup: &Setup,
    controllers: &[(String, ControllerFactory)],
    seeds: &[u64],
) -> Result<Vec<Cell>, KinematicsError> {
    let slopes: Vec<f64> = ATTITUDE.iter().map(|c| c.slope_deg).collect();
    let grid = Grid::nominal(controllers, &slopes, &[0.0], WALK_S, seeds, TerrainKind::Plane);
    grid::run(&setup.robot, &setup.sim, &grid)
}

/// Walks `policy` on the walks beyond the paper of `walks` and judges them.
pub fn beyond(setup: &Setup, policy: &LinearPolicy, walks: &BeyondWalks) -> Result<Beyond, KinematicsError> {
    Ok(beyond_unless(setup, policy, walks, None)?.0)
}

/// [`beyond`]; with `stop`, the fine grid walked one slope at a time from the steepest,
/// stopping as soon as `stop` says so of the judgement of the walks taken (its fine grid
/// only the slopes walked). Returns the judgement and, if it stopped, how many walks it
/// took.
fn beyond_unless(
    setup: &Setup,
    policy: &LinearPolicy,
    walks: &BeyondWalks,
    stop: Option<&dyn Fn(&Beyond) -> bool>,
) -> Result<(Beyond, Option<usize>), KinematicsError> {
    let controllers = grid::controllers(Some(policy.clone()), None, false);
    let walk = |slopes: &[f64], headings: &[f64], seeds: &[u64], terrain| {
        let grid = Grid::nominal(&controllers, slopes, headings, walks.seconds, seeds, terrain);
        grid::run(&setup.robot, &setup.sim, &grid)
    };
    let coarse = walk(&walks.coarse.0, &walks.coarse.1, &[walks.grid_seed], TerrainKind::Plane)?;
    let hills = walk(&[0.0], &[0.0], &walks.hills_seeds, TerrainKind::Hills)?;
    let first_look = coarse.iter().chain(&hills).all(Cell::passed);
    fn all(v: &[Cell]) -> Vec<&Cell> {
        v.iter().collect()
    }
    if walks.fine_after_coarse && !first_look {
        let mut b = Beyond::of_cells(walks, &all(&coarse), &[], &all(&hills));
        b.fine = Passed { passed: 0, walks: walks.fine.0.len() * walks.fine.1.len() };
        b.fine_worst_deg = walks.fine.0.iter().map(|&s| (s, None)).collect();
        return Ok((b, None));
    }
    let Some(stop) = stop else {
        let fine = walk(&walks.fine.0, &walks.fine.1, &[walks.grid_seed], TerrainKind::Plane)?;
        return Ok((Beyond::of_cells(walks, &all(&coarse), &all(&fine), &all(&hills)), None));
    };
    // The steepest slopes first: where a walk fails or rocks past its limit if any does.
    // The judgement counts and takes maxima per slope, so the order leaves it as it is.
    let mut fine: Vec<Cell> = Vec::new();
    let mut order: Vec<f64> = walks.fine.0.clone();
    order.sort_by(|a, b| b.abs().total_cmp(&a.abs()));
    for (k, slope) in order.iter().enumerate() {
        fine.extend(walk(&[*slope], &walks.fine.1, &[walks.grid_seed], TerrainKind::Plane)?);
        if k + 1 < order.len() {
            let mut b = Beyond::of_cells(walks, &all(&coarse), &all(&fine), &all(&hills));
            b.fine_worst_deg.retain(|(s, _)| order[..=k].contains(s));
            if stop(&b) {
                return Ok((b, Some(coarse.len() + hills.len() + fine.len())));
            }
        }
    }
    Ok((Beyond::of_cells(walks, &all(&coarse), &all(&fine), &all(&hills)), None))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_required_walks_follow_the_share() {
        assert_eq!(ATTITUDE[0].required(20), 19);
        assert_eq!(ATTITUDE[0].required(10), 10);
        assert_eq!(ATTITUDE[0].required(40), 38);
        assert_eq!(ATTITUDE[1].required(20), 20);
        assert_eq!(steady_limit_deg(7.0), 3.5);
        assert_eq!(steady_limit_deg(9.0), 5.0);
        assert_eq!(limit_at_deg(0.0), 2.0);
        assert_eq!(limit_at_deg(-11.0), 3.5);
        assert!((limit_at_deg(8.0) - 2.75).abs() < 1e-12);
    }

    fn walk(slope_deg: f64, largest_dev_deg: f64) -> Metrics {
        Metrics {
            terrain: "plane".into(),
            slope_deg,
            heading_deg: 0.0,
            controller: "policy".into(),
            seed: 1,
            seconds: 10.0,
            distance_m: 2.5,
            speed_mps: 0.28,
            lateral_drift_m: 0.05,
            yaw_drift_deg: 0.0,
            max_roll_dev_deg: largest_dev_deg,
            max_pitch_dev_deg: 0.5 * largest_dev_deg,
            rms_roll_dev_deg: 0.5,
            rms_pitch_dev_deg: 0.5,
            fell: false,
            fall_time_s: None,
            ending: crate::eval::Ending::Completed,
            outcome: crate::eval::WalkOutcome::Completed,
            metrics_from_s: 1.0,
            max_loop_gap_mm: 0.0,
            slope_roll_err_deg: 0.0,
            slope_pitch_err_deg: 0.0,
            slope_max_err_deg: 0.0,
            total_reward: 2500.0,
            control_steps: 500,
            walked_s: 10.0,
            realtime_factor: 1.0,
            physics_steps_per_s: 1.0,
            cross_slope_steps: 0,
            tracking: None,
            path: None,
        }
    }

    #[test]
    fn a_choice_with_a_margin_counts_the_walks_close_to_a_limit_as_missed() {
        // Up 5° (limit 2°): 1.7° is within 90% of it, 1.9° within the limit but not 90%,
        // 2.1° over it; up 11° (limit 3.5°) every walk at 3.0°, within 90% (3.15°).
        let five = [walk(5.0, 1.7), walk(5.0, 1.9), walk(5.0, 2.1)];
        let eleven = [walk(11.0, 3.0), walk(11.0, 3.0), walk(11.0, 3.0)];
        let at = |share: f64| FallLine {
            slopes: vec![
                SlopeWalks::of_sharing(ATTITUDE[0], &five, share),
                SlopeWalks::of_sharing(ATTITUDE[1], &eleven, share),
            ],
        };
        let (limit, margin) = (at(1.0), at(0.9));
        assert_eq!((limit.slopes[0].within, limit.slopes[0].near_limit), (2, 0));
        assert_eq!((margin.slopes[0].within, margin.slopes[0].near_limit), (2, 1));
        assert_eq!(margin.slopes[1].near_limit, 0);
        assert_eq!(limit.misses(), 1);
        assert_eq!(margin.misses(), 2);
        // The claims themselves do not move with the choice's margin.
        assert_eq!(limit.limits_met(), margin.limits_met());
        assert_eq!(SlopeWalks::of(ATTITUDE[0], &five), limit.slopes[0]);
    }

    #[test]
    fn misses_on_some_claim_slopes_count_only_their_walks_speed_and_pid() {
        // Up 5°: one walk over 2°; up 11°: every walk within but too slow, and with less
        // reward than the PID's (steadier, slower).
        let five = [walk(5.0, 1.5), walk(5.0, 2.1)];
        let slow = |d: f64| Metrics { speed_mps: 0.15, total_reward: 2400.0, ..walk(11.0, d) };
        let eleven = [slow(3.0), slow(3.0)];
        let policy =
            FallLine { slopes: vec![SlopeWalks::of(ATTITUDE[0], &five), SlopeWalks::of(ATTITUDE[1], &eleven)] };
        let pid = FallLine {
            slopes: vec![
                SlopeWalks::of(ATTITUDE[0], &vec![Metrics { total_reward: 2450.0, ..walk(5.0, 2.5) }; 2]),
                SlopeWalks::of(ATTITUDE[1], &[walk(11.0, 4.0), walk(11.0, 4.0)]),
            ],
        };
        let j = Judgement { policy, pid: Some(pid), beyond: None };
        assert!(!j.policy.fast_enough());
        // 5°: one walk, better than the PID there; 11°: two slow walks, and worse than the PID.
        assert_eq!(j.fall_line_misses_on(&[5.0]), 1);
        assert_eq!(j.fall_line_misses_on(&[11.0]), 3);
        assert_eq!(j.fall_line_misses_on(&CLAIM_SLOPES), j.fall_line_misses());
        assert_eq!(j.fall_line_misses_on(&[]), 0);
    }

    #[test]
    fn the_config_knows_the_claim_slopes() {
        assert_eq!(crate::config::CLAIM_SLOPES_DEG, CLAIM_SLOPES);
    }
}
