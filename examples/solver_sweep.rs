//! Physics settings sweep (a development tool): for several substep / PGS / stabilisation
//! settings, the speed, the largest loop gap and the heading change of a 10 s open-loop trot on
//! flat ground, and the drift, foot slip and loop gap of a robot standing 5 s on 11°.
//! `cargo run --release --example solver_sweep`
use spotdog::config::{RobotConfig, SimConfig};
use spotdog::gait::TrotGenerator;
use spotdog::sim::World;
use spotdog::sim::terrain::{Terrain, TerrainKind};

fn main() {
    let robot = RobotConfig::default_robot();
    let base = SimConfig::default_sim();
    for (sub, pgs, stab) in
        [(1, 4, 1), (1, 6, 1), (1, 8, 1), (1, 12, 1), (1, 14, 1), (1, 16, 1), (2, 4, 1), (2, 8, 1), (1, 8, 2)]
    {
        let mut sim = base.clone();
        sim.physics.substeps = sub;
        sim.physics.pgs_iterations = pgs;
        sim.physics.stabilization_iterations = stab;
        // Walk 10 s on flat.
        let mut world = World::new(&robot, &sim, Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain)).unwrap();
        let mut tg = TrotGenerator::new(&robot.gait, robot.stance_foot());
        let leg = *world.robot.five_bar();
        let dt = world.dt_s();
        let t0 = std::time::Instant::now();
        let mut gap: f64 = 0.0;
        let mut yaw1 = 0.0;
        for k in 0..2500 {
            if k == 250 {
                yaw1 = world.body_state().euler().yaw_rad.to_degrees();
            }
            tg.advance(dt);
            let targets = tg.servo_targets(&leg).unwrap();
            world.step(&targets);
            gap = gap.max(world.max_loop_gap_m());
        }
        let rate = 2500.0 / t0.elapsed().as_secs_f64();
        let b = world.body_state();
        let yaw = b.euler().yaw_rad.to_degrees();
        // Stand 5 s on 11°.
        let t11 = Terrain::new(TerrainKind::Plane, 11f64.to_radians(), 0.0, 0, &sim.terrain);
        let mut w2 = World::new(&robot, &sim, t11).unwrap();
        let stand = [w2.robot.stand_angles(); 4];
        for _ in 0..50 {
            w2.step(&stand);
        }
        let p0 = w2.body_state().position_m;
        let f0 = w2.robot.foot_positions(&w2.physics);
        let mut gap2: f64 = 0.0;
        for _ in 0..1250 {
            w2.step(&stand);
            gap2 = gap2.max(w2.max_loop_gap_m());
        }
        let drift = (w2.body_state().position_m - p0).norm();
        let f1 = w2.robot.foot_positions(&w2.physics);
        let slip = (0..4).map(|i| (f1[i] - f0[i]).norm()).fold(0.0, f64::max);
        println!(
            "sub {sub} pgs {pgs} stab {stab}: {rate:.0} steps/s, walk x {:.3} m yaw@1s {yaw1:.1} yaw@10s {yaw:.1} deg gap {:.2} mm | stand11 drift {:.2} mm slip {:.2} mm gap {:.3} mm",
            b.position_m.x,
            gap * 1e3,
            drift * 1e3,
            slip * 1e3,
            gap2 * 1e3
        );
    }
}
