//! Cost of the pure-math layer per physics step: five-bar IK per call, FK per call, and
//! the trot generator per leg per step (with and without the IK to servo targets).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use spotdog::config::RobotConfig;
use spotdog::gait::{ActionMap, TrotGenerator};
use spotdog::kinematics::Point2;

fn benches(c: &mut Criterion) {
    let robot = RobotConfig::default_robot();
    let leg = robot.five_bar().unwrap();
    let stance = robot.stance_foot();
    // Targets spread over the gait envelope so branch prediction sees real variety.
    let targets: Vec<Point2> = (0..64)
        .map(|i| {
            let a = i as f64 * 0.1;
            Point2::new(stance.x_m + 0.035 * a.cos(), stance.z_m + 0.01 * a.sin().abs())
        })
        .collect();
    c.bench_function("ik_per_call", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(leg.inverse(black_box(targets[i])))
        })
    });
    let joints: Vec<_> = targets.iter().map(|p| leg.inverse(*p).unwrap()).collect();
    c.bench_function("fk_per_call", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(leg.forward(black_box(joints[i])))
        })
    });
    let dt_s = 1.0 / 250.0;
    let mut tg = TrotGenerator::new(&robot.gait, stance);
    tg.set_params(ActionMap::new(&robot.gait).map(&[0.3; 12]).unwrap());
    // One call advances all four legs: divide the median by 4 for the per-leg figure.
    c.bench_function("trajectory_4_legs_per_step", |b| b.iter(|| black_box(tg.advance(black_box(dt_s)))));
    c.bench_function("trajectory_and_ik_4_legs_per_step", |b| {
        b.iter(|| {
            tg.advance(black_box(dt_s));
            black_box(tg.servo_targets(&leg))
        })
    });
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
