//! Augmented Random Search, V1-t (paper Algorithm 1) and V2-t, independent of the robot.
//!
//! One iteration: draw N directions δ_k ~ N(0, I) from a counter-based generator keyed on
//! (seed, iteration, k); roll out θ ± νδ_k (in parallel, results kept in direction order);
//! rank the directions by max(r+, r−) (or, with [`Rank::Spread`], by |r+ − r−|) with a
//! stable sort (ties by index); take the top b;
//! σ_R is the standard deviation of those 2b returns; θ += α/(b·σ_R) Σ (r+ − r−) δ_k.
//! Nothing depends on which thread (or MPI rank, see [`Cluster`]) ran which rollout, so
//! the result is bit-identical whatever the thread and rank count.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::cluster::{Cluster, Wire};
use crate::config::Rank;

/// The score `rank` ranks a direction by (higher first).
fn score(rank: Rank, r_plus: f64, r_minus: f64) -> f64 {
    match rank {
        Rank::Max => r_plus.max(r_minus),
        Rank::Spread => (r_plus - r_minus).abs(),
    }
}

/// The perturbation δ of direction `k` at iteration `iteration` (dimension `dim`): a pure
/// function of (seed, iteration, k), so any rollout can be reproduced from three integers.
pub fn perturbation(seed: u64, iteration: u64, k: u64, dim: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(iteration.wrapping_mul(1 << 20).wrapping_add(k));
    (0..dim).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// A uniform integer in [0, n) keyed on (seed, iteration, k, salt): used to pick the
/// terrain and sensor seed of a direction's rollouts.
pub fn keyed_index(seed: u64, iteration: u64, k: u64, salt: u64, n: usize) -> usize {
    (keyed_u64(seed, iteration, k, salt) % n.max(1) as u64) as usize
}

/// A 64-bit value keyed on (seed, iteration, k, salt) (SplitMix64 finaliser chain).
pub fn keyed_u64(seed: u64, iteration: u64, k: u64, salt: u64) -> u64 {
    let mut x = seed;
    for v in [iteration, k, salt] {
        x = splitmix(x ^ splitmix(v.wrapping_add(0x9e37_79b9_7f4a_7c15)));
    }
    x
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// What one iteration's rollouts returned, and the update it made.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationStats {
    /// r+ per direction.
    pub returns_plus: Vec<f64>,
    /// r− per direction.
    pub returns_minus: Vec<f64>,
    /// Mean of all 2N returns.
    pub mean: f64,
    /// Largest return.
    pub max: f64,
    /// Smallest return.
    pub min: f64,
    /// σ_R over the 2b selected returns.
    pub sigma_r: f64,
    /// ‖Δθ‖ of the update (0 when σ_R was degenerate).
    pub update_norm: f64,
}

/// The ARS update of `theta` from the directions' perturbations and returns (V1-t rule).
/// Returns (σ_R, ‖Δθ‖). When the selected returns are all equal (σ_R ≈ 0) there is no
/// information, and `theta` is left unchanged.
pub fn update(
    theta: &mut [f64],
    deltas: &[Vec<f64>],
    r_plus: &[f64],
    r_minus: &[f64],
    step_size: f64,
    top: usize,
    rank: Rank,
) -> (f64, f64) {
    let n = deltas.len();
    let top = top.clamp(1, n.max(1));
    let mut order: Vec<usize> = (0..n).collect();
    let score = |k: usize| score(rank, r_plus[k], r_minus[k]);
    // Stable: equal scores keep index order.
    order.sort_by(|&a, &b| score(b).total_cmp(&score(a)));
    let chosen = &order[..top.min(n)];
    let selected: Vec<f64> = chosen.iter().flat_map(|&k| [r_plus[k], r_minus[k]]).collect();
    let mean = selected.iter().sum::<f64>() / selected.len().max(1) as f64;
    let var = selected.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / selected.len().max(1) as f64;
    let sigma = var.sqrt();
    if sigma.is_nan() || sigma <= 1e-12 * (1.0 + mean.abs()) {
        return (sigma, 0.0);
    }
    let scale = step_size / (top as f64 * sigma);
    let mut step = vec![0.0; theta.len()];
    for &k in chosen {
        let w = scale * (r_plus[k] - r_minus[k]);
        for (s, d) in step.iter_mut().zip(&deltas[k]) {
            *s += w * d;
        }
    }
    let norm = step.iter().map(|s| s * s).sum::<f64>().sqrt();
    for (t, s) in theta.iter_mut().zip(&step) {
        *t += s;
    }
    (sigma, norm)
}

/// Runs `rollout(k, sign)` for every direction k < n and sign ∈ {+1, −1} in parallel on
/// `cluster` (rollout 2k + 1 for the minus side); the results come back as (plus, minus) in
/// direction order.
pub fn run_directions<T, F>(cluster: &Cluster, n: usize, rollout: F) -> Vec<(T, T)>
where
    T: Wire + Send,
    F: Fn(usize, f64) -> T + Sync,
{
    let mut flat = cluster.map(2 * n, |j| rollout(j / 2, if j % 2 == 0 { 1.0 } else { -1.0 })).into_iter();
    let mut pairs = Vec::with_capacity(n);
    while let (Some(p), Some(m)) = (flat.next(), flat.next()) {
        pairs.push((p, m));
    }
    pairs
}

/// The settings of one ARS iteration.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Run seed: with `iteration` and the direction index it keys every perturbation.
    pub seed: u64,
    /// 0-based index of the update being made.
    pub iteration: u64,
    /// Directions N (2N rollouts).
    pub directions: usize,
    /// Top directions b used in the update.
    pub top: usize,
    /// How the top b are picked.
    pub rank: Rank,
    /// Step size α.
    pub step_size: f64,
    /// Exploration noise ν.
    pub noise: f64,
    /// The parameters explored and updated (`None`: all); the others are left exactly as
    /// they are. The perturbations are drawn in full either way, then masked, so a mask
    /// changes nothing else.
    pub mask: Option<&'a [bool]>,
    /// Mirror-symmetric search: parameter k's partner and sign (see
    /// [`crate::policy::LinearPolicy::mirror_pairs`]). Each drawn δ is replaced by
    /// (δ + sign·δ[partner]) / √2 — still N(0, 1) in every entry, with the partners tied —
    /// so from a symmetric θ every perturbed and updated θ is symmetric too. Applied
    /// before the mask.
    pub mirror: Option<&'a [(usize, f64)]>,
}

/// δ projected on the mirror-symmetric parameters: (δ[k] + sign·δ[partner]) / √2.
pub fn mirrored(d: &[f64], pairs: &[(usize, f64)]) -> Vec<f64> {
    d.iter().zip(pairs).map(|(x, &(p, sign))| (x + sign * d[p]) * std::f64::consts::FRAC_1_SQRT_2).collect()
}

/// One whole ARS iteration on a parameter vector: perturb, roll out in parallel on
/// `cluster` (the closure gets the perturbed parameters and the direction index and
/// returns the return and anything else the caller wants back from the rollout), update.
/// The extras come back as (plus, minus) in direction order. A failed rollout fails the
/// iteration with its message, and `theta` is left unchanged.
pub fn iterate<T, F>(
    theta: &mut [f64],
    step: &Step,
    cluster: &Cluster,
    rollout: F,
) -> Result<(IterationStats, Vec<(T, T)>), String>
where
    T: Wire + Send,
    F: Fn(&[f64], usize) -> Result<(f64, T), String> + Sync,
{
    let deltas: Vec<Vec<f64>> = (0..step.directions)
        .map(|k| {
            let mut d = perturbation(step.seed, step.iteration, k as u64, theta.len());
            if let Some(pairs) = step.mirror {
                d = mirrored(&d, pairs);
            }
            if let Some(mask) = step.mask {
                for (d, &keep) in d.iter_mut().zip(mask) {
                    if !keep {
                        *d = 0.0;
                    }
                }
            }
            d
        })
        .collect();
    let base: &[f64] = theta;
    let noise = step.noise;
    let results = run_directions(cluster, step.directions, |k, sign| {
        let p: Vec<f64> = base.iter().zip(&deltas[k]).map(|(t, d)| t + sign * noise * d).collect();
        rollout(&p, k)
    });
    let mut r_plus = Vec::with_capacity(step.directions);
    let mut r_minus = Vec::with_capacity(step.directions);
    let mut extras = Vec::with_capacity(step.directions);
    for (p, m) in results {
        let ((rp, xp), (rm, xm)) = (p?, m?);
        r_plus.push(rp);
        r_minus.push(rm);
        extras.push((xp, xm));
    }
    let (sigma_r, update_norm) = update(theta, &deltas, &r_plus, &r_minus, step.step_size, step.top, step.rank);
    Ok((stats(r_plus, r_minus, sigma_r, update_norm), extras))
}

/// Summary statistics of one iteration.
pub fn stats(returns_plus: Vec<f64>, returns_minus: Vec<f64>, sigma_r: f64, update_norm: f64) -> IterationStats {
    let all: Vec<f64> = returns_plus.iter().chain(&returns_minus).copied().collect();
    let mean = all.iter().sum::<f64>() / all.len().max(1) as f64;
    let max = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = all.iter().copied().fold(f64::INFINITY, f64::min);
    IterationStats { returns_plus, returns_minus, mean, max, min, sigma_r, update_norm }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perturbations_are_keyed_and_standard_normal() {
        assert_eq!(perturbation(1, 2, 3, 50), perturbation(1, 2, 3, 50));
        assert_ne!(perturbation(1, 2, 3, 50), perturbation(1, 2, 4, 50));
        assert_ne!(perturbation(1, 2, 3, 50), perturbation(1, 3, 3, 50));
        assert_ne!(perturbation(1, 2, 3, 50), perturbation(2, 2, 3, 50));
        let v = perturbation(7, 0, 0, 20_000);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean} var {var}");
    }

    #[test]
    fn equal_returns_leave_theta_unchanged() {
        let mut theta = vec![1.0, 2.0];
        let deltas = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let (sigma, norm) = update(&mut theta, &deltas, &[3.0, 3.0], &[3.0, 3.0], 0.1, 2, Rank::Max);
        assert_eq!((sigma, norm), (0.0, 0.0));
        assert_eq!(theta, vec![1.0, 2.0]);
    }

    #[test]
    fn update_follows_the_paper_formula() {
        let mut theta = vec![0.0, 0.0];
        let deltas = vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]];
        // Direction 2 has the lowest max(r+, r−) and is dropped with b = 2.
        let (rp, rm) = ([4.0, 1.0, 0.5], [2.0, 3.0, 0.4]);
        let (sigma, _) = update(&mut theta, &deltas, &rp, &rm, 0.5, 2, Rank::Max);
        let sel = [4.0f64, 2.0, 1.0, 3.0];
        let m = sel.iter().sum::<f64>() / 4.0;
        let s = (sel.iter().map(|r| (r - m).powi(2)).sum::<f64>() / 4.0).sqrt();
        assert!((sigma - s).abs() < 1e-15);
        let k = 0.5 / (2.0 * s);
        assert!((theta[0] - k * 2.0).abs() < 1e-15 && (theta[1] - k * -2.0).abs() < 1e-15, "{theta:?}");
    }

    #[test]
    fn ties_are_broken_by_index() {
        let mut a = vec![0.0; 2];
        let deltas = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        update(&mut a, &deltas, &[1.0, 1.0], &[0.0, 0.5], 1.0, 1, Rank::Max);
        // Both score 1.0; direction 0 wins the tie.
        assert!(a[0] > 0.0 && a[1] == 0.0, "{a:?}");
    }

    #[test]
    fn the_spread_ranking_keeps_the_directions_whose_sides_differ_most() {
        let deltas = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        // Direction 0 walked easy ground (both sides high, alike); direction 1 hard ground
        // where its sign mattered.
        let (rp, rm) = ([10.0, 2.0], [9.9, 5.0]);
        let mut by_max = vec![0.0; 2];
        update(&mut by_max, &deltas, &rp, &rm, 1.0, 1, Rank::Max);
        assert!(by_max[0] > 0.0 && by_max[1] == 0.0, "{by_max:?}");
        let mut by_spread = vec![0.0; 2];
        update(&mut by_spread, &deltas, &rp, &rm, 1.0, 1, Rank::Spread);
        // Away from the side that did worse.
        assert!(by_spread[0] == 0.0 && by_spread[1] < 0.0, "{by_spread:?}");
    }
}
