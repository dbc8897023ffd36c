//! The shipped policy (`policies/spotdog.toml`, built into the binary): it parses, it is
//! the file on disk, it comes from the default config, and it walks 10 s up 11° without
//! falling, forward and straight. (The policies beside it are checked to parse with the
//! configs they were trained with.)

use spotdog::config::{RobotConfig, SimConfig};
use spotdog::env::Scenario;
use spotdog::eval;
use spotdog::eval::PolicyController;
use spotdog::policy;
use spotdog::sim::terrain::TerrainKind;

#[test]
fn the_built_in_policy_is_the_file_on_disk() {
    let (built_in, prov) = policy::shipped();
    let (on_disk, _) = policy::load(std::path::Path::new("policies/spotdog.toml")).unwrap();
    assert_eq!(built_in, on_disk);
    assert!(prov.eval_reward.is_some_and(|r| r.is_finite()), "{prov:?}");
    // It is the default run's: a change to the default configs that changes what a run
    // does needs a new policy (or this test tells).
    assert_eq!(prov.config_hash, spotdog::config::Setup::builtin().hash(), "the shipped policy is stale");
}

#[test]
fn the_shipped_policy_walks_ten_seconds_up_eleven_degrees() {
    let (robot, sim) = (RobotConfig::default_robot(), SimConfig::default_sim());
    let (p, _) = policy::shipped();
    let scenario = Scenario { terrain: TerrainKind::Plane, slope_rad: 11f64.to_radians(), heading_rad: 0.0, seed: 1 };
    let m = eval::evaluate(&robot, &sim, scenario, 10.0, &mut PolicyController { policy: p }, false).unwrap().metrics;
    assert!(m.completed(), "{m:?}");
    assert!(m.speed_mps >= 0.2, "speed {} m/s up 11°", m.speed_mps);
    // Straight: the heading holds and the sideways drift stays under 5% of the distance.
    assert!(m.yaw_drift_deg.abs() < 5.0, "yaw drift {}°", m.yaw_drift_deg);
    assert!(m.lateral_drift_m.abs() < 0.05 * m.distance_m, "drift {} m over {} m", m.lateral_drift_m, m.distance_m);
    assert!(m.max_roll_dev_deg.max(m.max_pitch_dev_deg) <= 3.5, "{m:?}");
}

#[test]
fn the_other_shipped_policies_parse_with_their_configs() {
    for name in ["spotdog_wide", "spotdog_paper", "spotdog_cross_slope"] {
        let dir = std::path::Path::new("policies");
        let (p, prov) = policy::load(&dir.join(format!("{name}.toml"))).unwrap();
        assert!(p.normalizer.is_some() && prov.algorithm == "v2-t", "{prov:?}");
        let setup = spotdog::config::Setup::load_resolved(&dir.join(format!("{name}.config.toml"))).unwrap();
        assert_eq!(prov.config_hash, setup.hash(), "{name}: the config beside it is not the one it was trained with");
    }
}

#[test]
fn the_cross_slope_policy_comes_from_its_config_and_reads_the_cross_slope_observation() {
    let (p, prov) = policy::load(std::path::Path::new("policies/spotdog_cross_slope.toml")).unwrap();
    assert_eq!(p.layout, spotdog::obs::ObsLayout::CrossSlope);
    let setup = spotdog::config::Setup::load(std::path::Path::new("configs/train_cross_slope.toml")).unwrap();
    assert_eq!(setup.ars.observation, spotdog::obs::ObsLayout::CrossSlope);
    assert_eq!(prov.config_hash, setup.hash(), "configs/train_cross_slope.toml no longer trains it");
    // `spotdog export` and the CLI find its resolved config beside it.
    let beside =
        spotdog::train::trained_config(std::path::Path::new("policies/spotdog_cross_slope.toml"), &prov.config_hash);
    assert_eq!(beside.map(|s| s.hash()), Some(prov.config_hash.clone()));
    // Its first stages train only the paper's components: they are the default run's.
    let paper: Vec<String> = spotdog::obs::ObsLayout::Paper.names().iter().map(|s| s.to_string()).collect();
    let default = spotdog::config::Setup::builtin();
    assert_eq!(setup.stage[0].train_observations, paper);
    assert_eq!(setup.stage[0].slopes_deg, default.stage[0].slopes_deg);
    assert_eq!(setup.stage[0].iterations, default.stage[0].iterations);
}
