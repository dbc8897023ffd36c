//! The physics world's speed: physics steps/s of one world at the default settings,
//! environment control steps/s, world construction + reset, and two worlds on two rayon
//! threads (compare with one world: the parallel speed-up).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spotdog::config::{RobotConfig, SimConfig};
use spotdog::env::{Env, Scenario};
use spotdog::gait::TrotGenerator;
use spotdog::sim::World;
use spotdog::sim::terrain::{Terrain, TerrainKind};

fn scenario(slope_deg: f64) -> Scenario {
    Scenario { terrain: TerrainKind::Plane, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed: 7 }
}

/// 250 physics steps (1 s) of a trotting robot, straight on the world (no sensors).
fn walk_world(robot: &RobotConfig, sim: &SimConfig, steps: usize) -> f64 {
    let terrain = Terrain::new(TerrainKind::Plane, 0.0, 0.0, 0, &sim.terrain);
    let mut world = World::new(robot, sim, terrain).unwrap();
    let mut tg = TrotGenerator::new(&robot.gait, robot.stance_foot());
    let leg = *world.robot.five_bar();
    let dt = world.dt_s();
    for _ in 0..steps {
        tg.advance(dt);
        let targets = tg.servo_targets(&leg).unwrap();
        world.step(&targets);
    }
    world.body_state().position_m.x
}

/// One 100-step (2 s) open-loop episode through the environment.
fn episode(robot: &RobotConfig, sim: &SimConfig, steps: usize) -> f64 {
    let mut env = Env::new(robot, sim, scenario(0.0)).unwrap();
    let mut total = 0.0;
    for _ in 0..steps {
        total += env.step(&[0.0; 12]).reward;
    }
    total
}

fn benches(c: &mut Criterion) {
    let robot = RobotConfig::default_robot();
    let sim = SimConfig::default_sim();
    let mut g = c.benchmark_group("world");
    g.sample_size(20);
    // Throughput = physics steps (the default world, 250 Hz): elements/s = steps/s.
    g.throughput(criterion::Throughput::Elements(1000));
    g.bench_function("physics_1000_steps_one_world", |b| b.iter(|| black_box(walk_world(&robot, &sim, 1000))));
    g.throughput(criterion::Throughput::Elements(2000));
    g.bench_function("physics_1000_steps_two_worlds_two_threads", |b| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        b.iter(|| {
            pool.install(|| {
                let (a, b) = rayon::join(|| walk_world(&robot, &sim, 1000), || walk_world(&robot, &sim, 1000));
                black_box(a + b)
            })
        })
    });
    g.throughput(criterion::Throughput::Elements(200));
    g.bench_function("env_200_control_steps", |b| b.iter(|| black_box(episode(&robot, &sim, 200))));
    g.throughput(criterion::Throughput::Elements(1));
    g.bench_function("world_construction", |b| {
        let terrain = Terrain::new(TerrainKind::Plane, 11f64.to_radians(), 0.0, 0, &sim.terrain);
        b.iter(|| black_box(World::new(&robot, &sim, terrain).unwrap().steps()))
    });
    g.bench_function("env_reset_with_settle", |b| {
        b.iter(|| black_box(Env::new(&robot, &sim, scenario(11.0)).unwrap().control_steps()))
    });
    g.finish();
}

criterion_group!(world, benches);
criterion_main!(world);
