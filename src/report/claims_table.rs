//! The claims table of a report: the paper's claims ([`crate::claims`]) beside what the
//! policy and the PID did over the same seeds' walks. A limit must hold in the share of
//! walks its claim asks (the worst is shown, with how many walks are within it), drift,
//! speed and reward are means, and "better" compares the means over the same seeds (with
//! the paired difference and its standard error, and how many seeds each wins).

use super::ReportError;
use crate::claims::{self, ATTITUDE, AttitudeClaim, SlopeWalks, WALK_S};
use crate::config::Setup;
use crate::eval::Metrics;
use crate::grid::{self, ControllerFactory, Grid};
use crate::sim::terrain::TerrainKind;

/// The walks of one claim slope: the policy's and the PID's, by seed.
struct Pair<'a> {
    claim: AttitudeClaim,
    policy: &'a [Metrics],
    pid: &'a [Metrics],
}

/// Walks `controllers` (the policy, then the PID) straight up every claim slope with each
/// of `seeds` and tabulates the claims; `rise` is the run's (first, best, iteration of the
/// best) evaluation reward, if a run was given.
pub fn walk(
    setup: &Setup,
    controllers: &[(String, ControllerFactory)],
    seeds: &[u64],
    rise: Option<(f64, f64, usize)>,
) -> Result<String, ReportError> {
    let slopes: Vec<f64> = ATTITUDE.iter().map(|c| c.slope_deg).collect();
    let cells = grid::run(
        &setup.robot,
        &setup.sim,
        &Grid::nominal(controllers, &slopes, &[0.0], WALK_S, seeds, TerrainKind::Plane),
    )?;
    let of = |name: &str, slope: f64| -> Vec<Metrics> {
        cells.iter().filter(|c| c.controller == name && c.slope_deg == slope).map(|c| c.metrics.clone()).collect()
    };
    let walks: Vec<(Vec<Metrics>, Vec<Metrics>)> =
        slopes.iter().map(|&s| (of(&controllers[0].0, s), of(&controllers[1].0, s))).collect();
    let pairs: Vec<Pair> =
        ATTITUDE.iter().zip(&walks).map(|(&claim, (p, q))| Pair { claim, policy: p, pid: q }).collect();
    Ok(table(&pairs, rise))
}

fn yes(ok: bool) -> &'static str {
    if ok { "yes" } else { "**no**" }
}

fn mean(ms: &[Metrics], f: &dyn Fn(&Metrics) -> f64) -> f64 {
    ms.iter().map(f).sum::<f64>() / ms.len().max(1) as f64
}

fn table(pairs: &[Pair], rise: Option<(f64, f64, usize)>) -> String {
    let mut s =
        String::from("| claim | paper / target | ARS policy | PID | met by the policy |\n|---|---|---|---|---|\n");
    for p in pairs {
        s += &limit_row(p);
    }
    for p in pairs {
        s += &drift_row(p);
    }
    s += &speed_row(&pairs[pairs.len() - 1]);
    for p in pairs {
        s += &better_rows(p);
    }
    s += &rise_row(rise);
    s
}

fn limit_row(p: &Pair) -> String {
    let (a, b) = (SlopeWalks::of(p.claim, p.policy), SlopeWalks::of(p.claim, p.pid));
    let (n, slope, limit) = (a.walks, p.claim.slope_deg, p.claim.limit_deg);
    let asked = match p.claim.required(n) {
        k if k == n => format!("within {limit}°"),
        k => format!("within {limit}° ({k} of {n} walks)"),
    };
    format!(
        "| max roll / pitch deviation, {slope}° up (worst of {n}; walks within) | {asked} | {:.2}° / {:.2}°; {}/{n} | {:.2}° / {:.2}°; {}/{n} | {} |\n",
        a.worst_roll_deg,
        a.worst_pitch_deg,
        a.within,
        b.worst_roll_deg,
        b.worst_pitch_deg,
        b.within,
        yes(a.limit_met())
    )
}

fn drift_row(p: &Pair) -> String {
    let (a, b) = (SlopeWalks::of(p.claim, p.policy), SlopeWalks::of(p.claim, p.pid));
    format!(
        "| straight: lateral drift, {}° up (worst of {}) | < {}% of the distance | {:.1}% of {:.2} m | {:.1}% of {:.2} m | {} |\n",
        p.claim.slope_deg,
        a.walks,
        claims::MAX_DRIFT_PCT,
        a.worst_drift_pct,
        a.mean_distance_m,
        b.worst_drift_pct,
        b.mean_distance_m,
        yes(a.straight())
    )
}

fn speed_row(p: &Pair) -> String {
    let (a, b) = (SlopeWalks::of(p.claim, p.policy), SlopeWalks::of(p.claim, p.pid));
    format!(
        "| forward speed, {}° up (mean of {}) | ≥ {} m/s | {:.3} m/s | {:.3} m/s | {} |\n",
        p.claim.slope_deg,
        a.walks,
        claims::MIN_SPEED_MPS,
        a.mean_speed_mps,
        b.mean_speed_mps,
        yes(a.fast_enough())
    )
}

fn better_rows(p: &Pair) -> String {
    let (a, b) = (SlopeWalks::of(p.claim, p.policy), SlopeWalks::of(p.claim, p.pid));
    let (n, slope) = (a.walks, p.claim.slope_deg);
    let dev = Metrics::largest_dev_deg;
    let lower = p.policy.iter().zip(p.pid).filter(|(x, y)| dev(x) < dev(y)).count();
    let reward = |m: &Metrics| m.total_reward;
    format!(
        "| ARS better than PID, {slope}° up: largest deviation; walk reward (means of {n}; seeds with the lower deviation) | lower; higher | {:.2}°; {:.1}; {lower}/{n} | {:.2}°; {:.1}; {}/{n} | {} |\n\
         | ARS − PID, {slope}° up: largest deviation; walk reward (mean paired difference ± s.e. over {n} seeds) | < 0; > 0 | {}°; {} | – | – |\n",
        a.mean_dev_deg,
        mean(p.policy, &reward),
        b.mean_dev_deg,
        mean(p.pid, &reward),
        n - lower,
        yes(a.better_than(&b)),
        paired(p.policy, p.pid, &dev, 2),
        paired(p.policy, p.pid, &reward, 1)
    )
}

fn rise_row(rise: Option<(f64, f64, usize)>) -> String {
    let target = claims::REWARD_RISE_PCT;
    match rise {
        Some((first, best, it)) => {
            let pct = 100.0 * (best - first) / first.abs().max(1e-9);
            format!(
                "| evaluation reward during training | up by more than {target}% | {first:.1} → {best:.1} (first reached at iteration {it}): {pct:+.0}% | – | {} |\n",
                yes(pct > target)
            )
        }
        None => format!(
            "| evaluation reward during training | up by more than {target}% | (no run given: `--run DIR`) | – | – |\n"
        ),
    }
}

/// The mean of `f(a) − f(b)` over the pairs of `p` and `q` (by seed) ± its standard error
/// (omitted for a single pair), with `digits` decimals.
fn paired(p: &[Metrics], q: &[Metrics], f: &dyn Fn(&Metrics) -> f64, digits: usize) -> String {
    let d: Vec<f64> = p.iter().zip(q).map(|(a, b)| f(a) - f(b)).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n.max(1.0);
    if d.len() < 2 {
        return format!("{mean:+.digits$}");
    }
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    format!("{mean:+.digits$} ± {:.digits$}", (var / n).sqrt())
}
