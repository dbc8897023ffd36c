//! Development probe: when in its cycle does each foot touch the ground (open-loop trot,
//! flat ground)? Prints, per tenth of the gait phase of FL, how often each foot is loaded.
use spotdog::config::{RobotConfig, SimConfig};
use spotdog::gait::TrotGenerator;
use spotdog::sim::World;
use spotdog::sim::terrain::{Terrain, TerrainKind};

fn main() {
    let robot = RobotConfig::default_robot();
    let sim = SimConfig::default_sim();
    let mut world = World::new(&robot, &sim, Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain)).unwrap();
    let mut tg = TrotGenerator::new(&robot.gait, robot.stance_foot());
    let leg = *world.robot.five_bar();
    let dt = world.dt_s();
    let mut bins = [[0u32; 20]; 4];
    let mut counts = [0u32; 20];
    let mut pitch_sum = [0.0f64; 20];
    let mut zfoot = [[0.0f64; 20]; 4];
    for k in 0..2500 {
        tg.advance(dt);
        if let Ok(t) = tg.servo_targets(&leg) {
            world.step(&t);
        }
        if k < 250 {
            continue;
        }
        let b = ((tg.phase() * 20.0) as usize).min(19);
        counts[b] += 1;
        pitch_sum[b] += world.body_state().euler().pitch_rad.to_degrees();
        for (i, p) in world.robot.foot_positions(&world.physics).iter().enumerate() {
            zfoot[i][b] += (p.z - robot.leg.foot_radius_m) * 1e3;
        }
        for (i, c) in world.foot_contacts(1.0).iter().enumerate() {
            if *c {
                bins[i][b] += 1;
            }
        }
    }
    for (i, name) in ["FL", "FR", "RL", "RR"].iter().enumerate() {
        let row: Vec<String> =
            (0..20).map(|b| format!("{:3.0}", 100.0 * bins[i][b] as f64 / counts[b].max(1) as f64)).collect();
        println!("{name} contact % by FL phase (0.05 bins): {}", row.join(" "));
        let z: Vec<String> = (0..20).map(|b| format!("{:3.0}", zfoot[i][b] / counts[b].max(1) as f64)).collect();
        println!("{name} foot height mm:                  {}", z.join(" "));
    }
    let p: Vec<String> = (0..20).map(|b| format!("{:4.1}", pitch_sum[b] / counts[b].max(1) as f64)).collect();
    println!("body pitch deg (+ = nose down): {}", p.join(" "));
}
