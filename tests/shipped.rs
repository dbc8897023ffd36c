//! The shipped policy (`policies/spotdog.toml`, built into the binary): it parses, it is
//! the file on disk, it comes from the default config, and it walks 10 s up 11° without
//! falling, forward and straight. (The policies beside it are checked to parse with the
//! configs they were trained with.)

use spotdog::config::{RobotConfig, SimConfig};
use spotdog::env::Scenario;
use spotdog::eval;
use spotdog::eval::PolicyController;
use spotdog::pid::PidConfig;
use spotdog::policy::{self, LinearPolicy};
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
    // Steady: sensor seed 1 is one of the two walks in 20 over the paper's 3.5° (3.61°).
    assert!(m.max_roll_dev_deg.max(m.max_pitch_dev_deg) <= 3.7, "{m:?}");
}

#[test]
fn the_shipped_policy_walks_across_and_obliquely_up_eleven_degrees_holding_its_heading() {
    // Straight across 11°, the walk the paper-only policy fails (it slides back down), and
    // 30° and 45° off straight up to its weaker side, where iterations of the same recipe
    // trained longer slide back.
    let (robot, sim) = (RobotConfig::default_robot(), SimConfig::default_sim());
    let (p, _) = policy::shipped();
    for heading_deg in [90.0f64, 315.0, 330.0] {
        let scenario = Scenario {
            terrain: TerrainKind::Plane,
            slope_rad: 11f64.to_radians(),
            heading_rad: heading_deg.to_radians(),
            seed: 1,
        };
        let controller = &mut PolicyController { policy: p.clone() };
        let m = eval::evaluate(&robot, &sim, scenario, 10.0, controller, false).unwrap().metrics;
        assert!(spotdog::grid::passes(&m), "heading {heading_deg}°: {m:?}");
    }
}

#[test]
fn the_other_shipped_policies_parse_with_their_configs() {
    for name in ["spotdog_wide", "spotdog_paper", "spotdog_fall_line"] {
        let dir = std::path::Path::new("policies");
        let (p, prov) = policy::load(&dir.join(format!("{name}.toml"))).unwrap();
        assert!(p.normalizer.is_some() && prov.algorithm == "v2-t", "{prov:?}");
        let setup = spotdog::config::Setup::load_resolved(&dir.join(format!("{name}.config.toml"))).unwrap();
        assert_eq!(prov.config_hash, setup.hash(), "{name}: the config beside it is not the one it was trained with");
    }
}

#[test]
fn the_shipped_policy_treats_left_and_right_alike_and_its_cross_slope_columns_leave_the_fall_line_alone() {
    // The default run searches only mirror-symmetric policies (`ars.mirror`), and its
    // third stage trains only the cross-slope columns, whose components stay exactly zero
    // near the fall line: up the fall line the shipped policy walks as its paper block
    // alone, to the bit. (Its fourth stage's command columns read zero on any walk that is
    // not steered: the next test.)
    let (shipped, _) = policy::shipped();
    assert_eq!(shipped.layout, spotdog::obs::ObsLayout::Turn);
    let theta = shipped.flat();
    for (k, (partner, sign)) in shipped.mirror_pairs().into_iter().enumerate() {
        assert_eq!(theta[k], sign * theta[partner], "parameter {k} and its mirror image {partner}");
    }
    assert!(theta[132..].iter().any(|v| *v != 0.0), "the cross-slope columns are trained");
    let mut paper_block = shipped.clone();
    let mut zeroed = theta.clone();
    zeroed[132..].iter_mut().for_each(|v| *v = 0.0);
    paper_block.set_flat(&zeroed);
    let (robot, sim) = (RobotConfig::default_robot(), SimConfig::default_sim());
    for (slope_deg, seed) in [(5.0f64, 20), (11.0, 3)] {
        let scenario =
            Scenario { terrain: TerrainKind::Plane, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed };
        let walk = |p: &policy::LinearPolicy| {
            let mut m =
                eval::evaluate(&robot, &sim, scenario, 10.0, &mut PolicyController { policy: p.clone() }, false)
                    .unwrap()
                    .metrics;
            (m.realtime_factor, m.physics_steps_per_s) = (0.0, 0.0);
            m
        };
        let straight_up = walk(&shipped);
        assert_eq!(straight_up, walk(&paper_block), "{slope_deg}° seed {seed}");
        assert_eq!(straight_up.cross_slope_steps, 0, "{slope_deg}° seed {seed}: read a cross slope");
    }
    // The two see a walk that reads no cross slope alike; across the slope they do not.
    assert_eq!(shipped.fall_line(), paper_block.fall_line());
    assert_ne!(shipped.unsteered(), paper_block.unsteered());
    let across = Scenario { terrain: TerrainKind::Plane, slope_rad: 11f64.to_radians(), heading_rad: 1.2, seed: 3 };
    let m = eval::evaluate(&robot, &sim, across, 4.0, &mut PolicyController { policy: shipped.clone() }, false)
        .unwrap()
        .metrics;
    assert!(m.cross_slope_steps > m.control_steps / 2, "{} of {} steps", m.cross_slope_steps, m.control_steps);
}

#[test]
fn a_candidate_that_differs_only_across_the_slope_is_judged_straight_up_on_the_walks_already_taken() {
    // A choice among a stage's candidates that train only the cross-slope columns walks
    // the claims straight up once: the others would walk them alike, to the bit.
    use spotdog::claims::{self, Known, Plan};
    let setup = spotdog::config::Setup::builtin();
    let (shipped, _) = policy::shipped();
    let plan = |beyond: bool| Plan {
        seeds: vec![101, 102],
        limit_share: 0.9,
        pid: None,
        beyond: beyond.then(|| claims::BeyondWalks {
            coarse: (vec![11.0], vec![0.0, 90.0]),
            fine: (vec![], vec![]),
            hills_seeds: vec![101],
            ..claims::BeyondWalks::default()
        }),
    };
    let mut known = Known::default();
    let first = claims::judge_reusing(&setup, &shipped, &plan(true), &mut known).unwrap();
    assert_eq!(known.len(), 1);
    assert_eq!(first, claims::judge(&setup, &shipped, &plan(true)).unwrap());
    // The cross-slope columns halved: the same walks straight up, taken from `known`; the
    // walks across are its own.
    let mut across = shipped.clone();
    let mut theta = across.flat();
    theta[132..180].iter_mut().for_each(|v| *v *= 0.5);
    across.set_flat(&theta);
    let reused = claims::judge_reusing(&setup, &across, &plan(true), &mut known).unwrap();
    assert_eq!(known.len(), 1);
    assert_eq!(reused, claims::judge(&setup, &across, &plan(true)).unwrap());
    assert_ne!(reused.beyond, first.beyond, "the walks across are walked again");
    // Other seeds, or another paper block, are walked.
    let other = Plan { seeds: vec![103], ..plan(false) };
    claims::judge_reusing(&setup, &across, &other, &mut known).unwrap();
    assert_eq!(known.len(), 2);
    theta[0] += 0.05;
    across.set_flat(&theta);
    let moved = claims::judge_reusing(&setup, &across, &plan(false), &mut known).unwrap();
    assert_eq!(known.len(), 3);
    assert_ne!(moved.policy, first.policy);
}

#[test]
fn a_choice_stops_walking_a_candidate_that_can_no_longer_win_and_judges_the_others_whole() {
    // A choice walks its candidates only as long as they can still rank as well as the
    // best whole judgement so far; walked to the end, a judgement is the plain one.
    use spotdog::claims::{self, Judgement, Known, Plan};
    let setup = spotdog::config::Setup::builtin();
    let (shipped, _) = policy::shipped();
    let plan = Plan {
        seeds: (101..=108).collect(),
        limit_share: 0.9,
        pid: None,
        beyond: Some(claims::BeyondWalks {
            coarse: (vec![7.0], vec![0.0]),
            // Across 11° the shipped policy rocks past the 5° steadiness limit.
            fine: (vec![3.0, 11.0], vec![90.0]),
            grid_seed: 101,
            hills_seeds: vec![101],
            ..claims::BeyondWalks::default()
        }),
    };
    let pid = claims::pid_fall_line(&setup, &PidConfig::builtin(), &plan.seeds).unwrap();
    let fresh = |beat| claims::judge_against(&setup, &shipped, &plan, &mut Known::default(), &pid, beat).unwrap();
    let (whole, stopped) = fresh(None);
    assert_eq!(stopped, None);
    assert_eq!(whole, Judgement { pid: Some(pid.clone()), ..claims::judge(&setup, &shipped, &plan).unwrap() });
    let (m, b, u, _) = whole.rank_key();
    assert!(u >= 1, "11° across is unsteady: {:?}", whole.beyond);
    // As good as the best so far: walked to the end.
    assert_eq!(fresh(Some((m, b, u))), (whole.clone(), None));
    // One steady slope fewer than the best: the fine grid stops after 11°, its first slope.
    let (cut, taken) = fresh(Some((m, b, u - 1)));
    assert_eq!(taken, Some(16 + 1 + 1 + 1), "16 walks straight up, the coarse grid, the hills, 11° across");
    let fine = cut.beyond.as_ref().unwrap();
    assert_eq!((fine.fine.walks, fine.fine_worst_deg.len()), (1, 1));
    let (cm, cb, cu, _) = cut.rank_key();
    assert!((cm, cb, cu) > (m, b, u - 1), "{:?}", cut.rank_key());
    // The open loop misses walks straight up from the first seeds on: against a best
    // without a miss it stops after the first four seeds (both slopes), before the PID.
    let open_loop = LinearPolicy::zeros_with(setup.ars.observation, true);
    let (first, taken) =
        claims::judge_against(&setup, &open_loop, &plan, &mut Known::default(), &pid, Some((0, 0, 0))).unwrap();
    assert_eq!(taken, Some(2 * claims::JUDGE_CHUNK_SEEDS));
    assert!(first.rank_key().0 > 0 && first.pid.is_none() && first.beyond.is_none());
    // The PID's walks, kept in `known` after the first call, judge as walked afresh.
    let mut known = Known::default();
    let again = claims::pid_fall_line_reusing(&setup, &PidConfig::builtin(), &plan.seeds, &mut known).unwrap();
    assert_eq!(again, pid);
    assert_eq!(claims::pid_fall_line_reusing(&setup, &PidConfig::builtin(), &plan.seeds, &mut known).unwrap(), pid);
}

#[test]
fn the_shipped_policys_command_columns_are_trained_and_leave_unsteered_walks_alone() {
    // The default run's last stage trains only the four command columns, and the run
    // ships its steered choice with the turn's answer to a steady slope pitch cancelled in
    // one of the two turn columns; all six read zero unless the walk is steered: every
    // unsteered walk is the across stage's choice's, to the bit, and a steered one is not.
    let (shipped, _) = policy::shipped();
    let theta = shipped.flat();
    assert!(theta[180..228].iter().any(|v| *v != 0.0), "the command columns are trained");
    let mut choice = shipped.clone();
    let mut zeroed = theta.clone();
    zeroed[180..].iter_mut().for_each(|v| *v = 0.0);
    choice.set_flat(&zeroed);
    let mut cancelled = choice.clone();
    assert!(cancelled.cancel_turn_slope_pitch());
    let turn = (spotdog::obs::TURN_DIM - 2, spotdog::obs::TURN_DIM - 1);
    for a in 0..12 {
        assert_eq!(shipped.w[a][turn.0], 0.0, "command_turn_t, action {a}");
        assert_eq!(shipped.w[a][turn.1].to_bits(), cancelled.w[a][turn.1].to_bits(), "the cancellation, action {a}");
    }
    let (robot, sim) = (RobotConfig::default_robot(), SimConfig::default_sim());
    let walk = |p: &policy::LinearPolicy, terrain, heading_deg: f64, steer: bool| {
        let scenario =
            Scenario { terrain, slope_rad: 11f64.to_radians(), heading_rad: heading_deg.to_radians(), seed: 2 };
        let c = &mut PolicyController { policy: p.clone() };
        let schedule = spotdog::steer::Schedule::parse("0:0.15,30").unwrap();
        let mut m = if steer {
            eval::evaluate_steered(&robot, &sim, scenario, 6.0, c, &schedule, false)
        } else {
            eval::evaluate(&robot, &sim, scenario, 6.0, c, false)
        }
        .unwrap()
        .metrics;
        (m.realtime_factor, m.physics_steps_per_s) = (0.0, 0.0);
        m
    };
    for (terrain, heading_deg) in [(TerrainKind::Plane, 90.0), (TerrainKind::Hills, 0.0)] {
        assert_eq!(walk(&shipped, terrain, heading_deg, false), walk(&choice, terrain, heading_deg, false));
    }
    assert_ne!(walk(&shipped, TerrainKind::Plane, 90.0, true), walk(&choice, TerrainKind::Plane, 90.0, true));
}

#[test]
fn the_shipped_policy_walks_up_eleven_degrees_on_analog_and_digital_hobby_servos() {
    use spotdog::grid::Condition;
    let (p, _) = policy::shipped();
    for c in [Condition::AnalogServo, Condition::DigitalServo] {
        let (robot, sim) = c.apply(&RobotConfig::default_robot(), &SimConfig::default_sim(), 10.0);
        let scenario =
            Scenario { terrain: TerrainKind::Plane, slope_rad: 11f64.to_radians(), heading_rad: 0.0, seed: 1 };
        let m = eval::evaluate(&robot, &sim, scenario, 10.0, &mut PolicyController { policy: p.clone() }, false)
            .unwrap()
            .metrics;
        assert!(!m.fell && m.distance_m > 1.5, "{}: {m:?}", c.name());
        assert!(m.max_roll_dev_deg.max(m.max_pitch_dev_deg) < 5.0, "{}: {m:?}", c.name());
    }
}
