//! The report's steering section: a command grid (speeds × yaw rates × slopes ×
//! headings), each walk steered by one command for 10 s, the policy beside the PID given
//! the same commands through the same gait.

use rayon::prelude::*;

use super::ReportError;
use crate::claims::WALK_S;
use crate::config::Setup;
use crate::env::Scenario;
use crate::eval::{self, Metrics};
use crate::grid::ControllerFactory;
use crate::sim::terrain::TerrainKind;
use crate::steer::{Command, Schedule};

/// The command grid's speeds (m/s), yaw rates (deg/s), slopes (deg) and headings (deg).
pub const SPEEDS_MPS: [f64; 3] = [0.1, 0.2, 0.3];
/// Yaw rates of the grid (deg/s, left +).
pub const RATES_DEG_S: [f64; 3] = [-30.0, 0.0, 30.0];
/// Slopes of the grid (deg).
pub const SLOPES_DEG: [f64; 3] = [0.0, 5.0, 11.0];
/// Headings of the grid (deg from the fall line).
pub const HEADINGS_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// The section: one row per command and slope, the mean over the headings of each
/// controller's RMS speed and yaw-rate errors, and its falls (sensor seed `seed`).
pub fn section(setup: &Setup, controllers: &[(String, ControllerFactory)], seed: u64) -> Result<String, ReportError> {
    let mut cells = Vec::new();
    for &v in &SPEEDS_MPS {
        for &w in &RATES_DEG_S {
            for &s in &SLOPES_DEG {
                for &h in &HEADINGS_DEG {
                    for c in 0..controllers.len() {
                        cells.push((v, w, s, h, c));
                    }
                }
            }
        }
    }
    // Each walk is its own world: the result does not depend on the order or the threads.
    let walked: Vec<Metrics> = cells
        .par_iter()
        .map(|&(v, w, s, h, c)| {
            let scenario =
                Scenario { terrain: TerrainKind::Plane, slope_rad: s.to_radians(), heading_rad: h.to_radians(), seed };
            let schedule = Schedule(vec![(0.0, Command::Velocity { speed_mps: v, yaw_rate_rad_s: w.to_radians() })]);
            let mut controller = (controllers[c].1)();
            eval::evaluate_steered(&setup.robot, &setup.sim, scenario, WALK_S, controller.as_mut(), &schedule, false)
                .map(|o| o.metrics)
        })
        .collect::<Result<_, _>>()?;
    let mut out = format!(
        "## Steering\n\nEach walk {WALK_S} s on a plane steered by one command (`spotdog eval --speed V --turn-rate R`), sensor seed {seed}; each cell the mean over headings {} of the RMS errors after the first {} s (speed and yaw rate over a gait cycle), and the walks that fell.\n\n",
        HEADINGS_DEG.map(|h| format!("{h}°")).join(", "),
        eval::SETTLE_S
    );
    out += "| speed | yaw rate | slope |";
    for (name, _) in controllers {
        out += &format!(" {name}: speed error (m/s) | {name}: yaw-rate error (°/s) | {name}: falls |");
    }
    out += "\n|---|---|---|";
    out += &"---|---|---|".repeat(controllers.len());
    out += "\n";
    let per_cell = HEADINGS_DEG.len() * controllers.len();
    for (k, chunk) in walked.chunks(per_cell).enumerate() {
        let (v, w, s, _, _) = cells[k * per_cell];
        out += &format!("| {v:.2} m/s | {w:+.0}°/s | {s:.0}° |");
        for c in 0..controllers.len() {
            let mine: Vec<&Metrics> = chunk.iter().skip(c).step_by(controllers.len()).collect();
            let mean = |f: &dyn Fn(&Metrics) -> f64| mine.iter().map(|m| f(m)).sum::<f64>() / mine.len() as f64;
            let speed = mean(&|m| m.tracking.as_ref().map_or(f64::NAN, |t| t.speed_rms_err_mps));
            let rate = mean(&|m| m.tracking.as_ref().map_or(f64::NAN, |t| t.yaw_rate_rms_err_deg_s));
            let falls = mine.iter().filter(|m| m.fell).count();
            out += &format!(" {speed:.3} | {rate:.1} | {falls}/{} |", mine.len());
        }
        out += "\n";
    }
    out += "\n";
    Ok(out)
}
