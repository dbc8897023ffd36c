//! The physics world: the robot stands still on flat ground and on 11° in its standing
//! pose, and the ramp is flat before its incline.

use spotdog::config::{RobotConfig, SimConfig};
use spotdog::env::Scenario;
use spotdog::eval::{self, OpenLoop};
use spotdog::sim::World;
use spotdog::sim::terrain::{Terrain, TerrainKind};

fn plane(slope_deg: f64) -> Scenario {
    Scenario { terrain: TerrainKind::Plane, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed: 1 }
}

fn defaults() -> (RobotConfig, SimConfig) {
    (RobotConfig::default_robot(), SimConfig::default_sim())
}

/// Stands the robot for 5 s on `slope_deg` and returns (body drift, worst foot slip,
/// worst loop gap), all in metres, measured after a 0.2 s settle.
fn stand(slope_deg: f64) -> (f64, f64, f64) {
    let (robot, sim) = defaults();
    let terrain = Terrain::new(TerrainKind::Plane, slope_deg.to_radians(), 0.0, 0, &sim.terrain);
    let mut world = World::new(&robot, &sim, terrain).unwrap();
    let stand = [world.robot.stand_angles(); 4];
    for _ in 0..50 {
        world.step(&stand);
    }
    let body0 = world.body_state().position_m;
    let feet0 = world.robot.foot_positions(&world.physics);
    let mut gap: f64 = 0.0;
    for _ in 0..(5.0 / world.dt_s()) as usize {
        world.step(&stand);
        gap = gap.max(world.max_loop_gap_m());
    }
    let drift = (world.body_state().position_m - body0).norm();
    let feet1 = world.robot.foot_positions(&world.physics);
    let slip = (0..4).map(|i| (feet1[i] - feet0[i]).norm()).fold(0.0, f64::max);
    (drift, slip, gap)
}

#[test]
fn robot_stands_still_on_flat_ground() {
    let (drift, slip, gap) = stand(0.0);
    assert!(drift < 5e-3, "body drifted {drift} m in 5 s");
    assert!(slip < 2e-3, "a foot slipped {slip} m");
    assert!(gap < 1e-3, "loop gap {gap} m");
}

#[test]
fn robot_stands_still_on_eleven_degrees() {
    let (drift, slip, gap) = stand(11.0);
    assert!(drift < 5e-3, "body drifted {drift} m in 5 s");
    assert!(slip < 2e-3, "a foot slipped {slip} m");
    assert!(gap < 1e-3, "loop gap {gap} m");
}

#[test]
fn standing_pose_is_the_kinematic_standing_pose() {
    let (robot, sim) = defaults();
    let world = World::new(&robot, &sim, Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain)).unwrap();
    let q = world.robot.joint_angles(&world.physics);
    let stand = robot.five_bar().unwrap().inverse(robot.stance_foot()).unwrap();
    for j in q {
        assert!((j.theta1_rad - stand.theta1_rad).abs() < 1e-5 && (j.theta2_rad - stand.theta2_rad).abs() < 1e-5);
    }
    // The feet rest on the ground: their lowest points are at the surface.
    for p in world.robot.foot_positions(&world.physics) {
        assert!((p.z - robot.leg.foot_radius_m).abs() < 1e-5, "foot centre at {} m", p.z);
    }
}

#[test]
fn ramp_walk_starts_flat_and_meets_the_incline() {
    let (robot, sim) = defaults();
    let scenario = Scenario { terrain: TerrainKind::Ramp, ..plane(11.0) };
    let out = eval::evaluate(&robot, &sim, scenario, 10.0, &mut OpenLoop, true).unwrap();
    let first = out.trace.first().unwrap();
    assert!(first.true_slope_rad.1.abs() < 1e-9, "the run-up is flat");
    let steepest = out.trace.iter().map(|s| -s.true_slope_rad.1).fold(f64::MIN, f64::max);
    assert!(steepest > 10f64.to_radians(), "the robot never reached the incline");
    let heights: Vec<f64> = out.trace.iter().map(|s| s.body.position_m.z).collect();
    assert!(heights.last().unwrap() - heights[0] > 0.02, "it did not climb");
}

/// Steps a standing robot (servos as in `f`) for `steps` with servo A of the front left
/// leg commanded `delta_rad` past its standing angle from the start; returns that joint's
/// angle change after every step (rad).
fn step_response(f: impl FnOnce(&mut RobotConfig), delta_rad: f64, steps: usize) -> Vec<f64> {
    let (mut robot, sim) = defaults();
    f(&mut robot);
    let terrain = Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain);
    let mut world = World::new(&robot, &sim, terrain).unwrap();
    let stand = [world.robot.stand_angles(); 4];
    for _ in 0..50 {
        world.step(&stand);
    }
    let before = world.robot.joint_angles(&world.physics)[0].theta1_rad;
    let mut target = stand;
    target[0].theta1_rad += delta_rad;
    (0..steps)
        .map(|_| {
            world.step(&target);
            world.robot.joint_angles(&world.physics)[0].theta1_rad - before
        })
        .collect()
}

#[test]
fn a_hobby_servo_moves_after_its_frame_and_latency_and_a_sagging_battery_slows_it() {
    let first_move = |r: &[f64]| r.iter().position(|d| d.abs() > 0.005).unwrap_or(r.len());
    let ideal = step_response(|_| {}, 0.1, 40);
    // Latency 20 ms and 50 Hz frames (the first frame is read at once): 5 steps of 4 ms
    // before the motor hears of it.
    let late = step_response(
        |r| {
            r.servo.pulse_hz = 50.0;
            r.servo.latency_s = 0.020;
        },
        0.1,
        40,
    );
    assert!(first_move(&ideal) <= 2, "{ideal:?}");
    assert!(first_move(&late) >= 5 && first_move(&late) <= 8, "{late:?}");
    // Both end at the command.
    for r in [&ideal, &late] {
        assert!((r[39] - 0.1).abs() < 0.02, "{r:?}");
    }
    // A 0.5 rad step takes the servo at its speed limit; a battery of 1 Ω sags under
    // the eight servos' current and slows it.
    let fast = step_response(|_| {}, 0.5, 40);
    let sagging = step_response(|r| r.servo.supply_ohm = 1.0, 0.5, 40);
    let reach = |r: &[f64]| r.iter().position(|d| *d > 0.4).unwrap_or(r.len());
    assert!(reach(&sagging) > reach(&fast), "fast {fast:?}\nsagging {sagging:?}");
}

/// The servo joints' angles off the standing pose (deg) after 2 s standing on flat
/// ground with `backlash_deg` of play, and the trunk's height (m).
fn standing_offsets(backlash_deg: f64) -> (Vec<f64>, f64) {
    let (mut robot, sim) = defaults();
    robot.servo.backlash_deg = backlash_deg;
    let terrain = Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain);
    let mut world = World::new(&robot, &sim, terrain).unwrap();
    let stand = [world.robot.stand_angles(); 4];
    for _ in 0..500 {
        world.step(&stand);
    }
    let q = world.robot.joint_angles(&world.physics);
    let off = q
        .iter()
        .flat_map(|a| [a.theta1_rad - stand[0].theta1_rad, a.theta2_rad - stand[0].theta2_rad])
        .map(f64::to_degrees)
        .collect();
    (off, world.body_state().position_m.z)
}

#[test]
fn with_backlash_the_weight_pushes_every_standing_joint_through_half_the_play() {
    let play_deg = 4.0;
    let (ideal, _) = standing_offsets(0.0);
    let (loose, height_m) = standing_offsets(play_deg);
    // The weight holds every joint against one edge of its play: half of it further
    // than the ideal servo's own give under the same load.
    for (i, (a, b)) in ideal.iter().zip(&loose).enumerate() {
        let extra = (b - a).abs();
        assert!((extra - play_deg / 2.0).abs() < 0.3, "servo {i}: {extra}° ({ideal:?} / {loose:?})");
    }
    assert!(height_m > 0.05, "it sat down: {height_m} m");
}
