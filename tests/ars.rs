//! Augmented Random Search: it finds a known optimum, a mask trains only what it names,
//! and a mirror-symmetric search trains a policy that treats left and right alike.

mod common;

use common::{smoke, train_in};
use spotdog::ars;
use spotdog::cluster::Cluster;
use spotdog::config::Algorithm;
use spotdog::policy;

/// One step of the toy problems below: 8 directions, the top 4, α = ν = 0.05.
fn step_on_toy(iteration: u64, mask: Option<&[bool]>) -> ars::Step<'_> {
    ars::Step {
        seed: 5,
        iteration,
        directions: 8,
        top: 4,
        rank: spotdog::config::Rank::Max,
        step_size: 0.05,
        noise: 0.05,
        mask,
        mirror: None,
    }
}

#[test]
fn ars_converges_on_a_quadratic_with_a_known_optimum() {
    let optimum: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
    let reward = |theta: &[f64]| -theta.iter().zip(&optimum).map(|(t, o)| (t - o).powi(2)).sum::<f64>();
    let mut theta = vec![0.0; 20];
    let start = -reward(&theta);
    for it in 0..300 {
        let step = step_on_toy(it, None);
        ars::iterate(&mut theta, &step, &Cluster::local(), |p, _| Ok((reward(p), ()))).unwrap();
    }
    let end = -reward(&theta);
    assert!(end < 0.01 * start, "squared distance to the optimum went from {start} to {end}");
}

#[test]
fn ars_with_a_mask_trains_only_the_unmasked_parameters() {
    let optimum: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
    let reward = |theta: &[f64]| -theta.iter().zip(&optimum).map(|(t, o)| (t - o).powi(2)).sum::<f64>();
    let mask: Vec<bool> = (0..20).map(|i| i % 3 == 0).collect();
    let start: Vec<f64> = (0..20).map(|i| 0.1 * i as f64).collect();
    let mut theta = start.clone();
    for it in 0..300 {
        let step = step_on_toy(it, Some(&mask[..]));
        ars::iterate(&mut theta, &step, &Cluster::local(), |p, _| {
            // Every rollout sees the frozen parameters exactly as they were.
            for i in (0..20).filter(|i| !mask[*i]) {
                assert_eq!(p[i].to_bits(), start[i].to_bits());
            }
            Ok((reward(p), ()))
        })
        .unwrap();
    }
    let trained_gap = |th: &[f64]| (0..20).filter(|i| mask[*i]).map(|i| (th[i] - optimum[i]).powi(2)).sum::<f64>();
    assert!(
        trained_gap(&theta) < 0.02 * trained_gap(&start),
        "the trained parameters went from {} to {} off the optimum",
        trained_gap(&start),
        trained_gap(&theta)
    );
    for i in (0..20).filter(|i| !mask[*i]) {
        assert_eq!(theta[i].to_bits(), start[i].to_bits(), "frozen parameter {i} moved");
    }
}

#[test]
fn a_mirrored_run_treats_left_and_right_alike() {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    setup.ars.mirror = true;
    let dir = tempfile::tempdir().unwrap();
    train_in(&setup, dir.path(), 2, None);
    let (p, _) = policy::load(&dir.path().join("policy_latest.toml")).unwrap();
    let theta = p.flat();
    assert!(theta.iter().any(|v| *v != 0.0), "the run trained");
    // Every parameter is its mirror partner's, signed, to the bit.
    for (k, (partner, sign)) in p.mirror_pairs().into_iter().enumerate() {
        assert_eq!(theta[k].to_bits(), (sign * theta[partner]).to_bits(), "parameter {k}");
    }
    // The normaliser saw every state and its mirror image: the components that change
    // sign have no mean.
    let n = p.normalizer.as_ref().unwrap();
    for i in 0..spotdog::obs::PAPER_DIM {
        if spotdog::obs::OBS_MIRROR_SIGN[i] < 0.0 {
            assert!(n.mean[i].abs() < 1e-9 * n.std(i), "component {i}: mean {}", n.mean[i]);
        }
    }
    // So the policy answers a mirrored state with the mirrored action.
    let s: [f64; spotdog::obs::OBS_DIM] = std::array::from_fn(|i| 0.01 * (i as f64 + 1.0) * (-1f64).powi(i as i32));
    let mirrored: [f64; spotdog::obs::OBS_DIM] = std::array::from_fn(|i| s[i] * spotdog::obs::OBS_MIRROR_SIGN[i]);
    let (a, b) = (p.act(&s), p.act(&mirrored));
    for (i, ai) in a.iter().enumerate() {
        let bj = b[spotdog::gait::mirror_action(i)];
        assert!((ai - bj).abs() < 1e-9 * (1.0 + ai.abs()), "action {i}: {ai} against {bj}");
    }
    // Without mirror, the same run is not symmetric.
    setup.ars.mirror = false;
    let plain = tempfile::tempdir().unwrap();
    train_in(&setup, plain.path(), 2, None);
    let (q, _) = policy::load(&plain.path().join("policy_latest.toml")).unwrap();
    let t = q.flat();
    assert!(q.mirror_pairs().into_iter().enumerate().any(|(k, (j, s))| t[k] != s * t[j]));
}
