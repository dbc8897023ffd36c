//! Steering: the shipped policy walks at a commanded speed, turns at a commanded rate
//! (in place too) and holds a heading across a slope.

mod common;

use spotdog::config::Setup;
use spotdog::env::Scenario;
use spotdog::eval::{self, Metrics, PolicyController};
use spotdog::policy;
use spotdog::sim::terrain::TerrainKind;
use spotdog::steer::{Command, Schedule};

fn steered(slope_deg: f64, heading_deg: f64, seconds: f64, schedule: &Schedule) -> Metrics {
    steered_on(&Setup::builtin(), slope_deg, heading_deg, seconds, schedule)
}

fn steered_on(setup: &Setup, slope_deg: f64, heading_deg: f64, seconds: f64, schedule: &Schedule) -> Metrics {
    let scenario = Scenario {
        terrain: TerrainKind::Plane,
        slope_rad: slope_deg.to_radians(),
        heading_rad: heading_deg.to_radians(),
        seed: 1,
    };
    let mut c = PolicyController { policy: policy::shipped().0 };
    eval::evaluate_steered(&setup.robot, &setup.sim, scenario, seconds, &mut c, schedule, false).unwrap().metrics
}

fn velocity(speed_mps: f64, yaw_rate_deg_s: f64) -> Schedule {
    Schedule(vec![(0.0, Command::Velocity { speed_mps, yaw_rate_rad_s: yaw_rate_deg_s.to_radians() })])
}

#[test]
fn it_walks_at_the_commanded_speed() {
    for speed in [0.1, 0.2, 0.3] {
        let m = steered(0.0, 0.0, 6.0, &velocity(speed, 0.0));
        let t = m.tracking.clone().unwrap();
        assert!(t.speed_rms_err_mps < 0.03, "{speed} m/s: rms error {} m/s", t.speed_rms_err_mps);
        assert!(t.yaw_rate_rms_err_deg_s < 2.0, "{speed} m/s: yaw rate error {}°/s", t.yaw_rate_rms_err_deg_s);
        assert!((m.speed_mps - speed).abs() < 0.04, "{speed} m/s: walked {} m/s", m.speed_mps);
    }
}

#[test]
fn it_keeps_the_commanded_speed_up_and_down_a_steep_slope() {
    // The feet slip downhill in stance: without the slope feed-forward the shipped policy
    // walked 0.06 m/s up and 0.15 m/s down 11° at 0.1 m/s commanded.
    for heading in [0.0, 180.0] {
        let m = steered(11.0, heading, 8.0, &velocity(0.1, 0.0));
        let t = m.tracking.clone().unwrap();
        assert!(!m.fell, "{heading}°: {}", m.outcome);
        assert!(t.speed_rms_err_mps < 0.025, "{heading}°: rms error {} m/s", t.speed_rms_err_mps);
    }
    // Off, the uphill walk is that much slower.
    let mut setup = Setup::builtin();
    setup.robot.steer.slope_speed_mps_per_rad = 0.0;
    let off = steered_on(&setup, 11.0, 0.0, 8.0, &velocity(0.1, 0.0));
    assert!(off.tracking.unwrap().speed_rms_err_mps > 0.03, "without the feed-forward");
}

#[test]
fn it_turns_a_full_circle_in_place() {
    let m = steered(0.0, 0.0, 14.0, &velocity(0.0, 30.0));
    let t = m.tracking.clone().unwrap();
    assert!(!m.fell, "{}", m.outcome);
    assert!(t.turned_deg > 360.0, "turned {}°", t.turned_deg);
    assert!(t.yaw_rate_rms_err_deg_s < 5.0, "yaw rate error {}°/s", t.yaw_rate_rms_err_deg_s);
    assert!(m.distance_m.abs() < 0.3, "in place: {} m", m.distance_m);
}

#[test]
fn heading_hold_keeps_a_traverse_straight() {
    // Across 11°, the slope on the right: without a command the walk turns.
    let hold = Schedule(vec![(0.0, Command::Heading { speed_mps: 0.25, heading_rad: 0.0 })]);
    let m = steered(11.0, 90.0, 20.0, &hold);
    let t = m.tracking.clone().unwrap();
    assert!(m.completed(), "{}", m.outcome);
    assert!(t.heading_max_err_deg.unwrap() < 5.0, "heading error max {:?}°", t.heading_max_err_deg);
    // A turn to a new heading, then holding it.
    let turn = Schedule(vec![(0.0, Command::Heading { speed_mps: 0.2, heading_rad: 90f64.to_radians() })]);
    let m = steered(0.0, 0.0, 8.0, &turn);
    let t = m.tracking.clone().unwrap();
    assert!((t.turned_deg - 90.0).abs() < 5.0, "turned {}°", t.turned_deg);
}

#[test]
fn the_gyro_calibration_takes_a_large_bias_off_the_heading_hold() {
    // A gyro whose zero-rate offset is 25 times the sim config's: calibrated at rest
    // before the walk (the default), the hold on flat ground stays within 5°; without the
    // calibration, the estimated yaw drifts away with the bias and the true heading with it.
    let mut setup = Setup::builtin();
    setup.sim.sensors.gyro_bias_rad_s = 0.05;
    let hold = Schedule(vec![(0.0, Command::Heading { speed_mps: 0.2, heading_rad: 0.0 })]);
    let scenario = Scenario { terrain: TerrainKind::Plane, slope_rad: 0.0, heading_rad: 0.0, seed: 3 };
    let walk = |robot: &spotdog::config::RobotConfig| {
        let mut c = PolicyController { policy: policy::shipped().0 };
        eval::evaluate_steered(robot, &setup.sim, scenario, 15.0, &mut c, &hold, false).unwrap().metrics
    };
    let calibrated = walk(&setup.robot);
    let mut raw = setup.robot.clone();
    raw.steer.gyro_calibration_s = 0.0;
    let uncalibrated = walk(&raw);
    let err = |m: &Metrics| m.tracking.as_ref().and_then(|t| t.heading_max_err_deg).unwrap_or(f64::INFINITY);
    assert!(
        calibrated.completed() && err(&calibrated) < 5.0,
        "calibrated: {}, {}°",
        calibrated.outcome,
        err(&calibrated)
    );
    assert!(err(&uncalibrated) > 10.0, "uncalibrated: {}°, calibrated {}°", err(&uncalibrated), err(&calibrated));
}

#[test]
fn the_command_line_steers_and_names_bad_schedules() {
    let (ok, out, err) = common::spotdog(&["eval", "--seconds", "4", "--speed", "0.15", "--turn-rate", "20"]);
    assert!(ok, "{err}");
    assert!(out.contains("tracking      speed error rms"), "{out}");
    let (ok, json, _) = common::spotdog(&["eval", "--seconds", "4", "--commands", "0:0.2,0;2:0.1,h30", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["tracking"]["heading_max_err_deg"].is_number(), "{json}");
    // An unsteered walk's JSON has no tracking.
    let (_, json, _) = common::spotdog(&["eval", "--seconds", "2", "--json"]);
    assert!(!json.contains("tracking"));
    for (args, needle) in [
        (vec!["eval", "--commands", "0:0.2"], "no `,` between speed and rate"),
        (vec!["eval", "--commands", "2:0.2,0;1:0.1,0"], "grow"),
        (vec!["eval", "--speed", "fast"], "`fast` is not a number"),
        (vec!["eval", "--figure", "/tmp/f.png"], "add --speed"),
        (vec!["eval", "--speed", "0.2", "--grid"], "cannot be used with"),
    ] {
        let (ok, _, err) = common::spotdog(&args);
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(needle), "{args:?}: `{needle}` missing from {err}");
    }
}

#[test]
fn it_walks_a_square_on_hills() {
    let setup = Setup::builtin();
    let scenario = Scenario { terrain: TerrainKind::Hills, slope_rad: 0.0, heading_rad: 0.0, seed: 2 };
    let mut c = PolicyController { policy: policy::shipped().0 };
    let square = spotdog::steer::Waypoints::parse("square").unwrap();
    let mut walk = |end| {
        eval::evaluate_waypoints(&setup.robot, &setup.sim, scenario, 45.0, &mut c, (&square, 0.2), (end, false))
            .unwrap()
            .metrics
    };
    let (m, ended) = (walk(eval::PathEnd::AtTimeLimit), walk(eval::PathEnd::AtLastPoint));
    let p = m.path.clone().unwrap();
    assert_eq!((p.reached, p.waypoints), (4, 4));
    assert!(p.cross_track_max_m < 0.25, "cross-track error max {} m", p.cross_track_max_m);
    assert!(p.cross_track_rms_m < 0.1, "cross-track error rms {} m", p.cross_track_rms_m);
    // Ended at the last point, it is the same walk up to there.
    let finished_s = p.finished_s.unwrap();
    assert!(m.completed() && (m.walked_s - 45.0).abs() < 1e-9, "{m:?}");
    assert!(ended.completed() && ended.walked_s > finished_s && ended.walked_s < finished_s + 0.05, "{ended:?}");
    let at_end = |p: &eval::PathFollowing| eval::PathFollowing { end_offset_m: None, ..p.clone() };
    assert_eq!(ended.path.as_ref().map(at_end), m.path.as_ref().map(at_end));
    // Past the last point it holds its place there (stepping in place alone, it slides
    // downhill), and an ended walk is where it got to the point.
    let held_m = p.end_offset_m.unwrap();
    assert!(held_m < spotdog::steer::HOLD_LEAVE_M + 0.05, "{held_m} m from the last point at the end");
    let arrived_m = ended.path.and_then(|p| p.end_offset_m).unwrap();
    assert!(arrived_m < spotdog::steer::REACHED_M, "{arrived_m} m");
}
