//! The run's own choice among the iterations of a steering stage (`choose_steered`): every
//! candidate walks the same held-out steered walks — turns in place on 5°, turns at
//! ±30°/s on 5° and 11°, straight walks at a slow speed on 11°, a heading held across 11°
//! and the square on hills — and the run ships the one that falls least and turns in
//! place all the way round most often, then follows best: the sum of its median speed and
//! yaw-rate errors while turning, its median speed error walking straight, its median
//! largest heading error and its median largest cross-track error, each as a share of
//! what the steering should keep it within (0.03 m/s, 5°/s, 0.03 m/s, 5°, 0.15 m). The
//! straight walks keep a candidate from buying its turns' speed with a speed it walks too
//! fast at every command. The candidates are walked
//! latest first, each kind of walk in turn, and one stops as soon as it ranks below the
//! best walked to the end (the walks it skips could only add to its misses and errors), so
//! the choice is the one walking them all would make. Such a stage trains only
//! columns that read zero unsteered, so every candidate walks every unsteered walk (the
//! claims, the grids, the hills) alike, to the bit: only the steering decides.

use std::path::Path;

use rayon::prelude::*;

use super::TrainError;
use crate::cluster::Cluster;
use crate::config::Setup;
use crate::env::Scenario;
use crate::eval::{self, PolicyController};
use crate::io::write_atomic;
use crate::policy::{self, LinearPolicy};
use crate::rundir::RunDir;
use crate::sim::terrain::TerrainKind;
use crate::steer::{Command, Schedule, Waypoints};

/// The turn in place: this slope (deg), yaw rate (deg/s) and length (s, more than a full
/// turn at that rate), on this many of the held-out sensor seeds.
const IN_PLACE: (f64, f64, f64, usize) = (5.0, 30.0, 14.0, 8);
/// The turns while walking: this speed (m/s) and yaw rate (deg/s, either way) for this
/// long (s), on these slopes (deg) at these headings (deg off the fall line), on the first
/// held-out sensor seed.
const TURN: (f64, f64, f64) = (0.15, 30.0, 10.0);
const TURN_SLOPES_DEG: [f64; 2] = [5.0, 11.0];
const TURN_HEADINGS_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];
/// The straight walks: this speed (m/s, well below the gait's own, where the speed
/// command reads most) for this long (s) on this slope (deg) at the turns' headings, on
/// the first held-out sensor seed.
const STRAIGHT: (f64, f64, f64) = (0.1, 10.0, 11.0);
/// The scales of the tracking score: the speed (m/s) and yaw-rate (deg/s) errors a
/// steered walk should stay within.
const SPEED_SCALE_MPS: f64 = 0.03;
const YAW_RATE_SCALE_DEG_S: f64 = 5.0;
/// The heading hold: across this slope (deg) at these headings (deg) at this speed (m/s)
/// for this long (s), on this many held-out sensor seeds; the scale of its largest
/// heading error (deg).
const HOLD: (f64, [f64; 2], f64, f64, usize, f64) = (11.0, [90.0, 270.0], 0.25, 30.0, 2, 5.0);
/// The square on hills (this many of `[choose] hills_seeds`) at this speed (m/s); the
/// scale of its largest cross-track error (m).
const SQUARE: (usize, f64, f64) = (2, 0.2, 0.15);

/// How one candidate did on the held-out steered walks (on those it walked: a candidate
/// stops once it cannot rank as well as the best one walked to the end).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct SteeredJudgement {
    /// Walks that fell (of all of them).
    pub falls: usize,
    /// Turns in place that did not go all the way round (fell, or turned under 360°).
    pub short_turns: usize,
    /// Median over the turns while walking of the RMS speed error (m/s).
    pub speed_err_mps: Option<f64>,
    /// Median over the turns while walking of the RMS yaw-rate error (deg/s).
    pub yaw_rate_err_deg_s: Option<f64>,
    /// Median over the straight walks of the RMS speed error (m/s).
    pub straight_speed_err_mps: Option<f64>,
    /// Median over the heading holds of the largest heading error (deg).
    pub heading_err_deg: Option<f64>,
    /// Median over the squares of the largest cross-track error (m; infinite for one not
    /// finished).
    pub cross_track_m: Option<f64>,
    /// Walks taken.
    pub walks: usize,
    /// True when it stopped before walking every kind of walk.
    pub stopped: bool,
}

impl SteeredJudgement {
    /// Lower is better: falls and short turns in place first, then the errors as shares
    /// of their scales. Of a candidate that stopped, a lower bound of what the rest of the
    /// walks would have made it: they can only add misses and errors.
    pub fn rank_key(&self) -> (usize, f64) {
        let share = |v: Option<f64>, scale: f64| v.map_or(0.0, |v| v / scale);
        (
            self.falls + self.short_turns,
            share(self.speed_err_mps, SPEED_SCALE_MPS)
                + share(self.yaw_rate_err_deg_s, YAW_RATE_SCALE_DEG_S)
                + share(self.straight_speed_err_mps, SPEED_SCALE_MPS)
                + share(self.heading_err_deg, HOLD.5)
                + share(self.cross_track_m, SQUARE.2),
        )
    }
}

/// What a held-out steered walk is; a candidate walks them kind by kind in this order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    InPlace,
    Turn,
    Straight,
    Hold,
    Square,
}

const ORDER: [Kind; 5] = [Kind::InPlace, Kind::Turn, Kind::Straight, Kind::Hold, Kind::Square];

/// One held-out steered walk: what it is, the scenario, how long (s) and the command.
type Walk = (Kind, Scenario, f64, Command);

fn plane(slope_deg: f64, heading_deg: f64, seed: u64) -> Scenario {
    Scenario {
        terrain: TerrainKind::Plane,
        slope_rad: slope_deg.to_radians(),
        heading_rad: heading_deg.to_radians(),
        seed,
    }
}

fn walks(seeds: &[u64], hills: &[u64]) -> Vec<Walk> {
    let (slope, rate, seconds, n) = IN_PLACE;
    let spin = Command::Velocity { speed_mps: 0.0, yaw_rate_rad_s: rate.to_radians() };
    let mut out: Vec<Walk> =
        seeds.iter().take(n).map(|&k| (Kind::InPlace, plane(slope, 0.0, k), seconds, spin)).collect();
    let Some(&first) = seeds.first() else { return out };
    let (speed, rate, seconds) = TURN;
    for slope in TURN_SLOPES_DEG {
        for heading in TURN_HEADINGS_DEG {
            for sign in [-1.0, 1.0] {
                let c = Command::Velocity { speed_mps: speed, yaw_rate_rad_s: (sign * rate).to_radians() };
                out.push((Kind::Turn, plane(slope, heading, first), seconds, c));
            }
        }
    }
    let (speed, seconds, slope) = STRAIGHT;
    for heading in TURN_HEADINGS_DEG {
        let c = Command::Velocity { speed_mps: speed, yaw_rate_rad_s: 0.0 };
        out.push((Kind::Straight, plane(slope, heading, first), seconds, c));
    }
    let (slope, headings, speed, seconds, n, _) = HOLD;
    for &seed in seeds.iter().take(n) {
        for heading in headings {
            let c = Command::Heading { speed_mps: speed, heading_rad: 0.0 };
            out.push((Kind::Hold, plane(slope, heading, seed), seconds, c));
        }
    }
    let square_s = Waypoints::square().walk_seconds(SQUARE.1);
    for &field in hills.iter().take(SQUARE.0) {
        let s = Scenario { terrain: TerrainKind::Hills, slope_rad: 0.0, heading_rad: 0.0, seed: field };
        out.push((Kind::Square, s, square_s, Command::Heading { speed_mps: SQUARE.1, heading_rad: 0.0 }));
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// What one held-out steered walk measured: fell, the turn (deg, either way), the speed
/// (m/s) and yaw-rate (deg/s) errors, the largest heading error (deg) and the largest
/// cross-track error (m; infinite when the path was not finished).
type Measured = (bool, f64, f64, f64, f64, f64);

fn walk(
    setup: &Setup,
    policy: &LinearPolicy,
    &(kind, scenario, seconds, command): &Walk,
) -> Result<Measured, TrainError> {
    let mut controller = PolicyController { policy: policy.clone() };
    let (robot, sim) = (&setup.robot, &setup.sim);
    let outcome = if kind == Kind::Square {
        let path = (&Waypoints::square(), command.speed_mps());
        // Only the path is judged: the walk ends at its last point.
        eval::evaluate_waypoints(
            robot,
            sim,
            scenario,
            seconds,
            &mut controller,
            path,
            (eval::PathEnd::AtLastPoint, false),
        )
    } else {
        let schedule = Schedule(vec![(0.0, command)]);
        eval::evaluate_steered(robot, sim, scenario, seconds, &mut controller, &schedule, false)
    };
    let m = outcome.map_err(|e| TrainError::Walk(format!("a held-out steered walk: {e}")))?.metrics;
    // Every step of these walks is steered, so each has its tracking.
    let t = m.tracking.as_ref();
    let path = m
        .path
        .as_ref()
        .map_or(f64::INFINITY, |p| if p.reached == p.waypoints { p.cross_track_max_m } else { f64::INFINITY });
    Ok((
        m.fell,
        t.map_or(0.0, |t| t.turned_deg.abs()),
        t.map_or(0.0, |t| t.speed_rms_err_mps),
        t.map_or(0.0, |t| t.yaw_rate_rms_err_deg_s),
        t.and_then(|t| t.heading_max_err_deg).unwrap_or(f64::INFINITY),
        path,
    ))
}

/// Walks `policy` on the held-out steered walks (sensor seeds `seeds`, hills fields
/// `hills`), kind by kind, and judges it; with `best`, the rank key of the best candidate
/// walked to the end so far, it stops as soon as it ranks below that (a tie is not below:
/// it goes to the earlier iteration, and candidates are walked latest first).
pub(super) fn judge(
    setup: &Setup,
    policy: &LinearPolicy,
    (seeds, hills): (&[u64], &[u64]),
    best: Option<(usize, f64)>,
) -> Result<SteeredJudgement, TrainError> {
    let walks = walks(seeds, hills);
    let mut j = SteeredJudgement::default();
    let kinds: Vec<Kind> = ORDER.into_iter().filter(|&k| walks.iter().any(|w| w.0 == k)).collect();
    for (n, &kind) in kinds.iter().enumerate() {
        let group: Vec<&Walk> = walks.iter().filter(|w| w.0 == kind).collect();
        let r: Vec<Measured> = group.par_iter().map(|w| walk(setup, policy, w)).collect::<Result<_, TrainError>>()?;
        j.walks += r.len();
        j.falls += r.iter().filter(|r| r.0).count();
        let med = |f: fn(&Measured) -> f64| Some(median(r.iter().map(f).collect()));
        match kind {
            Kind::InPlace => j.short_turns = r.iter().filter(|r| r.0 || r.1 < 360.0).count(),
            Kind::Turn => (j.speed_err_mps, j.yaw_rate_err_deg_s) = (med(|r| r.2), med(|r| r.3)),
            Kind::Straight => j.straight_speed_err_mps = med(|r| r.2),
            Kind::Hold => j.heading_err_deg = med(|r| r.4),
            Kind::Square => j.cross_track_m = med(|r| r.5),
        }
        let below = best.is_some_and(|b| j.rank_key() > b);
        if below && n + 1 < kinds.len() {
            j.stopped = true;
            break;
        }
    }
    Ok(j)
}

/// The best of the candidate iterations of the run's `history/` on the held-out steered
/// walks (a tie goes to the earlier), on every rank: rank 0 walks them and writes every
/// judgement to `choose_steered.csv`.
pub(super) fn choose_steered(
    setup: &Setup,
    dir: &Path,
    candidates: &[usize],
    cluster: &Cluster,
) -> Result<(usize, LinearPolicy), TrainError> {
    let root = cluster.is_root();
    let mine = if root { Some(choose(setup, dir, candidates, cluster)) } else { None };
    let shared: Option<(usize, LinearPolicy)> =
        cluster.share(root.then(|| mine.as_ref().and_then(|r| r.as_ref().ok()).cloned()));
    match (mine, shared) {
        (Some(result), _) => result,
        (None, Some(chosen)) => Ok(chosen),
        (None, None) => Err(TrainError::Walk("rank 0 could not choose a steered policy".into())),
    }
}

fn choose(
    setup: &Setup,
    dir: &Path,
    candidates: &[usize],
    cluster: &Cluster,
) -> Result<(usize, LinearPolicy), TrainError> {
    let (seeds, hills) = setup.choose.as_ref().map(|c| (c.seed_list(), c.hills_list())).unwrap_or_default();
    if seeds.is_empty() {
        return Err(TrainError::RunDir("choose_steered needs [choose] seeds to walk".into()));
    }
    let run = RunDir::new(dir);
    // Latest first, each against the best walked to the end so far (a tie to the earlier).
    let mut judged: Vec<(usize, LinearPolicy, SteeredJudgement)> = Vec::new();
    let mut best: Option<usize> = None;
    // A stage that cancels the turn's answer to a steady slope pitch in its candidates
    // judges and ships them so (the steered choice is the last stage's).
    let cancel = setup.stage.last().is_some_and(|s| s.cancel_turn_slope_pitch == crate::config::TurnCancel::Candidates);
    for &iteration in candidates.iter().rev() {
        let (mut policy, _) = policy::load(&run.history(iteration))?;
        if cancel {
            policy.cancel_turn_slope_pitch();
        }
        let bound = best.map(|b| judged[b].2.rank_key());
        let j = cluster.install(|| judge(setup, &policy, (&seeds, &hills), bound))?;
        let wins = bound.is_none_or(|b| j.rank_key() <= b);
        if !j.stopped && wins {
            best = Some(judged.len());
        }
        judged.push((iteration, policy, j));
    }
    let Some(best) = best else {
        return Err(TrainError::RunDir("no steered policy to choose from".into()));
    };
    let (iteration, policy, _) = judged[best].clone();
    judged.reverse();
    write_atomic(&run.choose_steered_csv(), csv(&judged).as_bytes())?;
    Ok((iteration, policy))
}

fn csv(judged: &[(usize, LinearPolicy, SteeredJudgement)]) -> String {
    let mut out = String::from(
        "iteration,walks,misses,falls,short_turns_in_place,speed_err_mps,yaw_rate_err_deg_s,straight_speed_err_mps,heading_err_deg,cross_track_m,score,stopped_after_walks\n",
    );
    let or_blank = |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
    for (iteration, _, j) in judged {
        let (misses, score) = j.rank_key();
        out += &format!(
            "{iteration},{},{misses},{},{},{},{},{},{},{},{score:.4},{}\n",
            j.walks,
            j.falls,
            j.short_turns,
            or_blank(j.speed_err_mps, 4),
            or_blank(j.yaw_rate_err_deg_s, 2),
            or_blank(j.straight_speed_err_mps, 4),
            or_blank(j.heading_err_deg, 2),
            or_blank(j.cross_track_m, 3),
            if j.stopped { j.walks.to_string() } else { String::new() },
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_held_out_steered_walks_turn_in_place_turn_both_ways_hold_a_heading_and_walk_the_square() {
        let w = walks(&[101, 102, 103, 104, 105, 106, 107, 108, 109, 110], &[101]);
        let n = |k: Kind| w.iter().filter(|x| x.0 == k).count();
        assert_eq!(n(Kind::InPlace), IN_PLACE.3);
        assert_eq!(n(Kind::Turn), 2 * TURN_SLOPES_DEG.len() * TURN_HEADINGS_DEG.len());
        assert_eq!(n(Kind::Straight), TURN_HEADINGS_DEG.len());
        assert!(w.iter().filter(|x| x.0 == Kind::Straight).all(|x| x.3.speed_mps() == STRAIGHT.0));
        assert_eq!((n(Kind::Hold), n(Kind::Square)), (2 * HOLD.4, 1));
        assert!(w.iter().all(|x| x.1.seed >= 101));
        // Fewer seeds than the turns in place ask for: as many as there are.
        assert_eq!(walks(&[7], &[]).iter().filter(|x| x.0 == Kind::InPlace).count(), 1);
        // A fall ranks below any tracking error.
        let fell = SteeredJudgement { falls: 1, ..Default::default() };
        let slow = SteeredJudgement { speed_err_mps: Some(1.0), yaw_rate_err_deg_s: Some(50.0), ..Default::default() };
        assert!(slow.rank_key() < fell.rank_key());
        // A candidate that stopped ranks by what it walked: the rest could only add.
        let more = SteeredJudgement { heading_err_deg: Some(2.0), cross_track_m: Some(0.1), ..slow };
        assert!(slow.rank_key() < more.rank_key());
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), 2.5);
    }
}
