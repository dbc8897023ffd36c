//! The run's own choice of policy: which iterations a stage judges, the judgement of each
//! on the held-out walks of `[choose]`, and `choose.csv`.

use std::path::Path;

use super::TrainError;
use crate::claims::{self, Judgement};
use crate::cluster::Cluster;
use crate::config::{Judge, Setup};
use crate::io::write_atomic;
use crate::pid::PidConfig;
use crate::policy::{self, LinearPolicy};
use crate::rundir::RunDir;

/// The first iteration (0-based update index) of stage `si`.
pub(super) fn stage_start(setup: &Setup, si: usize) -> usize {
    setup.stage[..si].iter().map(|s| s.iterations).sum()
}

/// The index of the stage named `name` before stage `si` (a `start_from`'s).
pub(super) fn earlier_stage(setup: &Setup, si: usize, name: &str) -> Option<usize> {
    (0..si).find(|&s| setup.stage[s].name == name)
}

/// The policies (by iteration: the policy after that many updates) stage `si` has judged:
/// every `choose_every` (absent: `[choose] every`) iterations into the stage, and its last.
pub(super) fn judged_in(setup: &Setup, si: usize) -> Vec<(usize, Judge)> {
    let (Some(c), judge) = (&setup.choose, setup.stage[si].choose) else { return Vec::new() };
    if judge == Judge::None {
        return Vec::new();
    }
    every_into(setup, si, c).into_iter().map(|i| (i, judge)).collect()
}

/// The iterations of stage `si` every `choose_every` (absent: `[choose] every`) into it,
/// and its last.
pub(super) fn every_into(setup: &Setup, si: usize, c: &crate::config::ChooseConfig) -> Vec<usize> {
    let (start, end) = (stage_start(setup, si), stage_start(setup, si) + setup.stage[si].iterations);
    let every = setup.stage[si].choose_every.unwrap_or(c.every).max(1);
    let mut its: Vec<usize> = (start + every..=end).step_by(every).collect();
    if its.last() != Some(&end) {
        its.push(end);
    }
    its
}

/// The policies the last stage before `si` that judges has judged: a stage that starts
/// from the chosen policy continues from that stage's choice, the one the run would ship
/// had it ended there. (Not from the best of every earlier stage: a policy judged on the
/// fall line alone would tie with a later one that kept the fall line and passed the walks
/// across, and a tie goes to the earlier.)
///
/// With it, the candidates of every earlier stage that judges alike, back to one that
/// judges otherwise: attempts at the same stage (`start_from`) are chosen among together.
pub(super) fn judged_before(setup: &Setup, si: usize) -> Vec<(usize, Judge)> {
    (0..si).rev().find(|&s| !judged_in(setup, s).is_empty()).map_or_else(Vec::new, |s| judged_with(setup, s))
}

/// The candidates of stage `si` (a judging one) and of every earlier stage that judges
/// as it does, back to the first that judges otherwise, in iteration order.
pub(super) fn judged_with(setup: &Setup, si: usize) -> Vec<(usize, Judge)> {
    let judge = setup.stage[si].choose;
    let first =
        (0..si).rev().find(|&s| !matches!(setup.stage[s].choose, Judge::None) && setup.stage[s].choose != judge);
    (first.map_or(0, |f| f + 1)..=si)
        .filter(|&s| setup.stage[s].choose == judge)
        .flat_map(|s| judged_in(setup, s))
        .collect()
}

/// The best of the candidates (iterations of the run's `history/`, each with how it is
/// judged; see [`Judgement::rank_key`], a tie goes to the earlier), on every rank: rank 0
/// walks them on the held-out walks of `[choose]` and writes every judgement to
/// `choose.csv`. `known` keeps the walks straight up that later candidates can take as
/// they are ([`claims::Known`]). With `ranked_on` (claim slopes, deg), the best by the
/// misses on those slopes' walks first ([`Judgement::fall_line_misses_on`]), every
/// candidate walked to the end.
pub(super) fn choose_on(
    setup: &Setup,
    dir: &Path,
    candidates: &[(usize, Judge)],
    cluster: &Cluster,
    known: &mut claims::Known,
    ranked_on: &[f64],
) -> Result<(usize, LinearPolicy, Judgement), TrainError> {
    let root = cluster.is_root();
    let mine = if root { Some(choose(setup, dir, candidates, cluster, known, ranked_on)) } else { None };
    let shared: Option<(usize, LinearPolicy)> =
        cluster.share(root.then(|| mine.as_ref().and_then(|r| r.as_ref().ok()).map(|(i, p, _)| (*i, p.clone()))));
    match (mine, shared) {
        (Some(result), _) => result,
        (None, Some((iteration, policy))) => Ok((iteration, policy, Judgement::default())),
        (None, None) => Err(TrainError::Walk("rank 0 could not choose a policy".into())),
    }
}

fn choose(
    setup: &Setup,
    dir: &Path,
    candidates: &[(usize, Judge)],
    cluster: &Cluster,
    known: &mut claims::Known,
    ranked_on: &[f64],
) -> Result<(usize, LinearPolicy, Judgement), TrainError> {
    let Some(c) = &setup.choose else {
        return Err(TrainError::RunDir("no [choose] section: nothing to choose with".into()));
    };
    let run = RunDir::new(dir);
    let mut judged: Vec<Judged> = Vec::new();
    // The PID walks the same held-out walks once a run; a candidate no better than it misses.
    let pid = cluster.install(|| claims::pid_fall_line_reusing(setup, &PidConfig::builtin(), &c.seed_list(), known))?;
    // Candidates that differ only in the cross-slope columns (a stage that trains those
    // alone) walk straight up alike: those walks are taken once. The latest first (they
    // are mostly the better), each walked only as long as it can still match the best
    // whole judgement so far, which is then the choice it would have been had every
    // candidate been walked to the end.
    let mut beat: Option<claims::RankBound> = None;
    for &(iteration, judge) in candidates.iter().rev() {
        let (policy, _) = policy::load(&run.history(iteration))?;
        let plan = claims::Plan {
            seeds: c.seed_list(),
            limit_share: c.limit_share,
            pid: None,
            beyond: (judge == Judge::AnyHeading).then(|| claims::BeyondWalks {
                fine_after_coarse: true,
                ..claims::BeyondWalks::on_seeds(c.grid_seed, &c.hills_list())
            }),
        };
        let (judgement, stopped) =
            cluster.install(|| claims::judge_against(setup, &policy, &plan, known, &pid, beat))?;
        // (A bound on the whole judgement says nothing of the rank on some slopes alone.)
        if stopped.is_none() && ranked_on.is_empty() {
            let (m, b, u, _) = judgement.rank_key();
            beat = Some(beat.map_or((m, b, u), |k| k.min((m, b, u))));
        }
        judged.push(Judged { iteration, judge, policy, judgement, stopped });
    }
    judged.sort_by_key(|j| j.iteration);
    write_atomic(&run.choose_csv(), with_earlier_rows(&run.choose_csv(), &choose_csv(&judged)).as_bytes())?;
    // The lowest rank key (after the misses on `ranked_on`); a tie goes to the earlier
    // iteration.
    let key = |j: &Judgement| (j.fall_line_misses_on(ranked_on), j.rank_key());
    let best = judged.into_iter().filter(|j| j.stopped.is_none()).reduce(|a, b| {
        if key(&b.judgement).partial_cmp(&key(&a.judgement)) == Some(std::cmp::Ordering::Less) { b } else { a }
    });
    best.map(|j| (j.iteration, j.policy, j.judgement))
        .ok_or_else(|| TrainError::RunDir("no policy to choose from".into()))
}

/// One candidate of a choice, judged: `stopped` is the number of walks taken when it was
/// not walked to the end (it could no longer rank as well as the best).
struct Judged {
    iteration: usize,
    judge: Judge,
    policy: LinearPolicy,
    judgement: Judgement,
    stopped: Option<usize>,
}

/// `table` (a `choose.csv` of this choice) after the rows of `file` that judged other
/// iterations (an earlier stage's choice), in iteration order.
fn with_earlier_rows(file: &Path, table: &str) -> String {
    let iteration = |row: &str| row.split(',').next().and_then(|i| i.parse::<usize>().ok());
    let mut lines = table.lines();
    let header = lines.next().unwrap_or_default();
    let mine: Vec<&str> = lines.collect();
    let earlier = std::fs::read_to_string(file).unwrap_or_default();
    let mut rows: Vec<&str> = earlier
        .lines()
        .skip(1)
        .filter(|r| iteration(r).is_some_and(|i| !mine.iter().any(|m| iteration(m) == Some(i))))
        .chain(mine.iter().copied())
        .collect();
    rows.sort_by_key(|r| iteration(r));
    std::iter::once(header).chain(rows).map(|r| format!("{r}\n")).collect()
}

/// The judgements as CSV, one row per candidate (of the walks taken, for one stopped).
fn choose_csv(judged: &[Judged]) -> String {
    let [c5, c11] = claims::ATTITUDE.map(|c| c.slope_deg);
    let [w5, w11] = claims::ATTITUDE.map(|c| c.column());
    let mut out = format!(
        "iteration,judged,fall_line_misses,beyond_misses,unsteady_slopes,score,{w5},{w11},walks,worst_{c5}deg,worst_{c11}deg,worst_drift_pct,speed_{c11}deg_mps,better_than_pid_on_{c5}_{c11}deg,coarse_passed,fine_passed,hills_passed,fine_worst_deg,stopped_after_walks\n",
    );
    for Judged { iteration, judge, judgement: j, stopped, .. } in judged {
        let (m, b, s, score) = j.rank_key();
        let f = &j.policy.slopes;
        let beyond = j.beyond.as_ref();
        let passed = |p: Option<claims::Passed>| p.map(|p| p.to_string()).unwrap_or_default();
        // The fine grid is walked only after the coarse grid and the hills all pass.
        let walked = beyond.is_some_and(|b| b.coarse.all() && b.hills.all());
        out += &format!(
            "{iteration},{},{m},{b},{s},{score:.4},{},{},{},{:.3},{:.3},{:.2},{:.4},{},{},{},{},{},{}\n",
            match judge {
                Judge::None => "none",
                Judge::FallLine => "fall-line",
                Judge::AnyHeading => "any-heading",
            },
            f[0].within,
            f[1].within,
            f[0].walks,
            f[0].worst_dev_deg(),
            f[1].worst_dev_deg(),
            f[0].worst_drift_pct.max(f[1].worst_drift_pct),
            f[1].mean_speed_mps,
            j.pid.as_ref().map_or_else(String::new, |q| {
                let yes =
                    |(a, b): (&claims::SlopeWalks, &claims::SlopeWalks)| if a.better_than(b) { "yes" } else { "no" };
                f.iter().zip(&q.slopes).map(yes).collect::<Vec<_>>().join("/")
            }),
            passed(beyond.map(|b| b.coarse)),
            if walked { passed(beyond.map(|b| b.fine)) } else { "-".into() },
            passed(beyond.map(|b| b.hills)),
            beyond
                .filter(|_| walked)
                .map(|b| {
                    let dev = |d: &Option<f64>| d.map_or_else(|| "fell".to_string(), |d| format!("{d:.2}"));
                    b.fine_worst_deg.iter().map(|(s, d)| format!("{s}:{}", dev(d))).collect::<Vec<_>>().join(" ")
                })
                .unwrap_or_default(),
            stopped.map(|n| n.to_string()).unwrap_or_default(),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_judges_every_choose_every_iterations_when_it_sets_it() {
        let mut setup = Setup::builtin();
        // The default run: the steep stage (iterations 21-50) every 2nd, the across
        // stage (51-80) every 5th, `[choose] every`; without its own setting the steep
        // stage is judged every 5th too.
        let its = |setup: &Setup, si| judged_in(setup, si).into_iter().map(|(i, _)| i).collect::<Vec<_>>();
        assert_eq!(its(&setup, 1), (22..=50).step_by(2).collect::<Vec<_>>());
        setup.stage[1].choose_every = None;
        assert_eq!(its(&setup, 1), vec![25, 30, 35, 40, 45, 50]);
        assert_eq!(its(&setup, 2), vec![55, 60, 65, 70, 75, 80]);
        setup.stage[1].choose_every = Some(7);
        assert_eq!(its(&setup, 1), vec![27, 34, 41, 48, 50]);
    }
}
