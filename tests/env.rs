//! The environment: the open-loop trot walks and does not fall on 11°, the slope estimate
//! is right, the observation comes from the sensors, episodes replay bit for bit, a push
//! shoves, the lateral term pays, and bad numbers end an episode instead of crashing it.

use spotdog::config::{EstimatorKind, RobotConfig, SimConfig};
use spotdog::env::{Env, Scenario, Termination};
use spotdog::eval::{self, OpenLoop};
use spotdog::sim::terrain::TerrainKind;

fn plane(slope_deg: f64) -> Scenario {
    Scenario { terrain: TerrainKind::Plane, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed: 1 }
}

fn defaults() -> (RobotConfig, SimConfig) {
    (RobotConfig::default_robot(), SimConfig::default_sim())
}

#[test]
fn open_loop_trot_walks_forward_and_straight_on_flat_ground() {
    let (robot, sim) = defaults();
    let m = eval::evaluate(&robot, &sim, plane(0.0), 10.0, &mut OpenLoop, false).unwrap().metrics;
    assert!(!m.fell, "fell: {m:?}");
    assert!(m.speed_mps >= 0.1, "speed {} m/s", m.speed_mps);
    assert!(m.distance_m >= 0.9, "distance {} m", m.distance_m);
    assert!(m.yaw_drift_deg.abs() < 10.0, "yaw drift {}°", m.yaw_drift_deg);
    assert!(m.lateral_drift_m.abs() < 0.2, "lateral drift {} m", m.lateral_drift_m);
    // The 3 Hz trot loads the knee closures harder than standing: gaps stay under 2 mm
    // (1.5 mm measured at pgs_iterations = 14).
    assert!(m.max_loop_gap_mm < 2.0, "loop gap {} mm", m.max_loop_gap_mm);
}

#[test]
fn open_loop_trot_climbs_eleven_degrees_without_falling() {
    let (robot, sim) = defaults();
    let m = eval::evaluate(&robot, &sim, plane(11.0), 10.0, &mut OpenLoop, false).unwrap().metrics;
    assert!(!m.fell, "fell: {m:?}");
    assert_eq!(m.ending, spotdog::eval::Ending::Completed);
    assert!(m.distance_m > 0.2, "it should still make progress uphill: {} m", m.distance_m);
    assert!(m.max_loop_gap_mm < 2.0, "loop gap {} mm", m.max_loop_gap_mm);
}

#[test]
fn slope_estimate_is_within_one_and_a_half_degrees_while_trotting() {
    let (robot, sim) = defaults();
    for slope in [0.0, 5.0, 11.0] {
        // The PID baseline holds the heading (the open loop may turn on 11°, and the slope
        // seen from a turning trunk is a moving target).
        let mut pid = spotdog::pid::Pid::new(spotdog::pid::PidConfig::builtin());
        let out = eval::evaluate(&robot, &sim, plane(slope), 6.0, &mut pid, true).unwrap();
        assert!(
            out.metrics.slope_max_err_deg < 1.5,
            "{slope}°: largest slope error {}°",
            out.metrics.slope_max_err_deg
        );
        // And it really estimates the slope (this is not a zero that happens to fit 0°): the
        // mean estimate over the last second is within 1°.
        let last: Vec<f64> = out.trace.iter().rev().take(50).map(|s| s.est_slope_rad.1).collect();
        let mean = last.iter().sum::<f64>() / last.len() as f64;
        assert!((mean + slope.to_radians()).abs() < 1f64.to_radians(), "{slope}°: mean estimate {mean} rad");
    }
}

#[test]
fn observation_comes_from_sensors_unless_ground_truth_is_asked_for() {
    let (robot, mut sim) = defaults();
    let mut env = Env::new(&robot, &sim, plane(5.0)).unwrap();
    let s = env.step(&[0.0; 12]);
    let truth = s.info.true_euler;
    // With sensor noise and a filter, the observed attitude is not the truth to the bit.
    assert_ne!(s.obs[7], truth.pitch_rad);
    assert!((s.obs[7] - truth.pitch_rad).abs() < 2f64.to_radians());
    sim.estimator.estimator = EstimatorKind::GroundTruth;
    let mut env = Env::new(&robot, &sim, plane(5.0)).unwrap();
    let s = env.step(&[0.0; 12]);
    assert_eq!(s.obs[7], s.info.true_euler.pitch_rad);
    assert_eq!((s.obs[9], s.obs[10]), s.info.true_slope_rad);
}

#[test]
fn same_seed_and_actions_replay_bit_for_bit() {
    let (robot, sim) = defaults();
    let run = |seed| {
        let mut env = Env::new(&robot, &sim, Scenario { seed, ..plane(7.0) }).unwrap();
        let mut out = Vec::new();
        for k in 0..150 {
            let a = [0.3 * ((k as f64) * 0.1).sin(); 12];
            let s = env.step(&a);
            out.push((s.obs, s.reward, s.info.body.position_m));
        }
        out
    };
    let a = run(3);
    let b = run(3);
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.0.map(f64::to_bits) == y.0.map(f64::to_bits)
            && x.1.to_bits() == y.1.to_bits()
            && x.2 == y.2)
    );
    // A different seed changes the sensor noise, hence the observations.
    let c = run(4);
    assert_ne!(a[10].0, c[10].0);
}

#[test]
fn nan_action_ends_the_episode_with_a_flag() {
    let (robot, sim) = defaults();
    let mut env = Env::new(&robot, &sim, plane(0.0)).unwrap();
    let mut a = [0.0; 12];
    a[3] = f64::NAN;
    let s = env.step(&a);
    assert!(s.done);
    assert_eq!(s.termination, Some(Termination::NonFiniteAction));
    assert!(s.reward.is_finite() && s.obs.iter().all(|v| v.is_finite()));
}

#[test]
fn huge_actions_never_produce_nan() {
    let (robot, sim) = defaults();
    let mut env = Env::new(&robot, &sim, plane(11.0)).unwrap();
    for k in 0..100 {
        let sign = if k % 2 == 0 { 1e6 } else { -f64::INFINITY };
        let s = env.step(&[sign; 12]);
        assert!(s.obs.iter().all(|v| v.is_finite()) && s.reward.is_finite());
        assert_ne!(s.termination, Some(Termination::NonFiniteState));
        if s.done {
            break;
        }
    }
}

#[test]
fn a_push_to_the_left_shoves_the_trunk_left_only_while_it_lasts() {
    let (robot, mut sim) = defaults();
    let walk = |sim: &SimConfig| {
        let mut env = Env::new(&robot, sim, plane(0.0)).unwrap();
        let mut y = Vec::new();
        for _ in 0..100 {
            y.push(env.step(&[0.0; 12]).info.body.position_m.y);
        }
        y
    };
    let calm = walk(&sim);
    sim.push = spotdog::config::PushConfig { force_n: 5.0, start_s: 1.0, duration_s: 0.2 };
    let pushed = walk(&sim);
    // Identical before the push (bit for bit), then displaced to the left (+y).
    assert_eq!(calm[..49], pushed[..49]);
    let shove = pushed[70] - calm[70];
    assert!(shove > 0.005, "pushed only {shove} m to the left");
    sim.push.force_n = -5.0;
    let right = walk(&sim);
    assert!(right[70] - calm[70] < -0.005, "a negative force pushes right");
}

#[test]
fn the_lateral_term_pays_up_to_one_per_step_for_staying_on_the_start_line() {
    let (robot, mut sim) = defaults();
    let walk = |sim: &SimConfig| {
        let mut env = Env::new(&robot, sim, plane(0.0)).unwrap();
        (0..100).map(|_| env.step(&[0.0; 12])).map(|s| (s.reward, s.info.body.position_m.y)).collect::<Vec<_>>()
    };
    sim.reward.w_lateral = 0.0; // the paper's five terms
    let paper = walk(&sim);
    sim.reward.w_lateral = 100.0;
    let with = walk(&sim);
    let y0 = with[0].1;
    for ((r0, _), (r1, y)) in paper.iter().zip(&with) {
        // The same walk (the reward does not act on the robot), one more kernel.
        let expected = (-100.0 * (y - y0).powi(2)).exp();
        assert!((r1 - r0 - expected).abs() < 0.02, "extra {} for {} m off the line", r1 - r0, y - y0);
    }
    sim.reward.w_lateral = -1.0;
    assert!(
        spotdog::config::from_toml_str::<SimConfig>(&toml::to_string(&sim).unwrap(), std::path::Path::new("sim.toml"))
            .unwrap_err()
            .to_string()
            .contains("reward.w_lateral")
    );
}
