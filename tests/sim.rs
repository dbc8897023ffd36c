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
