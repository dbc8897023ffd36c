//! How the PID baseline's gains in configs/pid.toml were chosen (a development tool): a
//! grid over the roll/pitch gains (the same for both loops) and the yaw gain, each setting
//! walked 10 s up 5° and 11° with sensor seeds 101–104 (apart from the seeds the results
//! are reported on, so the baseline's tuning does not fit their noise), ranked by the mean
//! of the larger of max roll and max pitch deviation over seconds 1–10. Walks that fall
//! rank last.
//! `cargo run --release --example pid_tune`
use rayon::prelude::*;
use spotdog::config::{RobotConfig, SimConfig};
use spotdog::env::Scenario;
use spotdog::eval;
use spotdog::pid::{Pid, PidConfig, PidGains};
use spotdog::sim::terrain::TerrainKind;

/// The sensor seeds the gains are tuned on.
const TUNE_SEEDS: [u64; 4] = [101, 102, 103, 104];

/// (score, (kp, ki, kd, yaw kp), per-walk text).
type Ranked = (f64, (f64, f64, f64, f64), String);

fn main() {
    let robot = RobotConfig::default_robot();
    let sim = SimConfig::default_sim();
    let base = PidConfig::builtin();
    let mut settings = Vec::new();
    for kp in [2.0, 4.0, 6.0, 8.0] {
        for ki in [0.0, 3.0] {
            for kd in [0.05, 0.1] {
                for yaw_kp in [3.0, 5.0] {
                    settings.push((kp, ki, kd, yaw_kp));
                }
            }
        }
    }
    let mut ranked: Vec<Ranked> = settings
        .par_iter()
        .map(|&(kp, ki, kd, yaw_kp)| {
            let mut cfg = base.clone();
            let g = PidGains { kp, ki, kd, integral_limit: base.roll.integral_limit };
            cfg.roll = g;
            cfg.pitch = g;
            cfg.yaw.kp = yaw_kp;
            let mut worst = Vec::new();
            let mut text = String::new();
            for slope in [5.0f64, 11.0] {
                for seed in TUNE_SEEDS {
                    let scenario =
                        Scenario { terrain: TerrainKind::Plane, slope_rad: slope.to_radians(), heading_rad: 0.0, seed };
                    let m = match eval::evaluate(&robot, &sim, scenario, 10.0, &mut Pid::new(cfg.clone()), false) {
                        Ok(o) => o.metrics,
                        Err(e) => panic!("the default robot does not build: {e}"),
                    };
                    let dev = if m.fell { 90.0 } else { m.max_roll_dev_deg.max(m.max_pitch_dev_deg) };
                    worst.push(dev);
                    text += &format!(" {slope:>2.0}°/{seed}: {dev:.2}° {:.2} m", m.distance_m);
                }
            }
            (worst.iter().sum::<f64>() / worst.len() as f64, (kp, ki, kd, yaw_kp), text)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("mean max deviation | roll/pitch kp ki kd | yaw kp | per walk (slope/seed: max dev, distance)");
    for (score, (kp, ki, kd, yaw_kp), text) in ranked.iter().take(10) {
        println!("{score:>6.2}° | {kp:>3} {ki:>3} {kd:>4} | {yaw_kp:>3} |{text}");
    }
}
