//! The evaluation grid: every controller walked on every slope × heading, in parallel,
//! as a text table, CSV and JSON.

use rayon::prelude::*;
use serde::Serialize;

use crate::config::{RobotConfig, SimConfig};
use crate::env::Scenario;
use crate::eval::{self, Controller, Metrics};
use crate::kinematics::KinematicsError;
use crate::sim::terrain::TerrainKind;

/// A controller that can be cloned for every walk of the grid.
pub type ControllerFactory = Box<dyn Fn() -> Box<dyn Controller> + Sync>;

/// One cell of the grid.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// The controller's name.
    pub controller: String,
    /// Slope (deg).
    pub slope_deg: f64,
    /// Heading (deg).
    pub heading_deg: f64,
    /// Walked the whole time without falling.
    pub completed: bool,
    /// All metrics of the walk.
    pub metrics: Metrics,
}

/// The default slopes: −15° to +15° by 2°.
pub fn default_slopes_deg() -> Vec<f64> {
    (0..16).map(|i| -15.0 + 2.0 * i as f64).collect()
}

/// The default headings: up the fall line, diagonally, across, down.
pub fn default_headings_deg() -> Vec<f64> {
    vec![0.0, 45.0, 90.0, 180.0]
}

/// Walks every controller on every slope × heading (plane terrain) for `seconds`.
pub fn run(
    robot: &RobotConfig,
    sim: &SimConfig,
    controllers: &[(String, ControllerFactory)],
    slopes_deg: &[f64],
    headings_deg: &[f64],
    seconds: f64,
    seed: u64,
) -> Result<Vec<Cell>, KinematicsError> {
    let jobs: Vec<(usize, f64, f64)> = (0..controllers.len())
        .flat_map(|c| slopes_deg.iter().flat_map(move |&s| headings_deg.iter().map(move |&h| (c, s, h))))
        .collect();
    jobs.par_iter()
        .map(|&(c, slope, heading)| {
            let scenario = Scenario {
                terrain: TerrainKind::Plane,
                slope_rad: slope.to_radians(),
                heading_rad: heading.to_radians(),
                seed,
            };
            let mut controller = (controllers[c].1)();
            let m = eval::evaluate(robot, sim, scenario, seconds, controller.as_mut(), false)?.metrics;
            Ok(Cell {
                controller: controllers[c].0.clone(),
                slope_deg: slope,
                heading_deg: heading,
                completed: !m.fell && m.ending == "completed",
                metrics: m,
            })
        })
        .collect()
}

/// A text table per controller: rows are slopes, columns headings; a cell is the
/// distance walked after the first second, or where it fell.
pub fn text_table(cells: &[Cell], slopes_deg: &[f64], headings_deg: &[f64]) -> String {
    let mut out = String::new();
    let mut names: Vec<&str> = Vec::new();
    for c in cells {
        if !names.contains(&c.controller.as_str()) {
            names.push(&c.controller);
        }
    }
    for name in names {
        let mine: Vec<&Cell> = cells.iter().filter(|c| c.controller == name).collect();
        let walked = mine.iter().filter(|c| c.completed).count();
        out += &format!(
            "{name}: walked the whole time in {walked} of {} walks (cell: metres forward after 1 s, or FELL at s)\n",
            mine.len()
        );
        out += "  slope  ";
        for h in headings_deg {
            out += &format!("| heading {:>5.0}° ", h);
        }
        out += "\n";
        for s in slopes_deg {
            out += &format!("  {:>+5.0}° ", s);
            for h in headings_deg {
                let cell = mine.iter().find(|c| c.slope_deg == *s && c.heading_deg == *h);
                let text = match cell {
                    Some(c) if c.completed => format!("{:>7.2} m", c.metrics.distance_m),
                    Some(c) => format!("FELL {:>4.1} s", c.metrics.fall_time_s.unwrap_or(c.metrics.walked_s)),
                    None => "-".to_string(),
                };
                out += &format!("| {text:>14} ");
            }
            out += "\n";
        }
        out += "\n";
    }
    out
}

/// The grid as CSV: one row per walk.
pub fn csv(cells: &[Cell]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "controller",
        "slope_deg",
        "heading_deg",
        "completed",
        "distance_m",
        "speed_mps",
        "lateral_drift_m",
        "yaw_drift_deg",
        "max_roll_dev_deg",
        "max_pitch_dev_deg",
        "rms_roll_dev_deg",
        "rms_pitch_dev_deg",
        "fall_time_s",
        "total_reward",
    ])?;
    for c in cells {
        let m = &c.metrics;
        w.write_record([
            c.controller.clone(),
            format!("{}", c.slope_deg),
            format!("{}", c.heading_deg),
            c.completed.to_string(),
            format!("{:.4}", m.distance_m),
            format!("{:.4}", m.speed_mps),
            format!("{:.4}", m.lateral_drift_m),
            format!("{:.3}", m.yaw_drift_deg),
            format!("{:.3}", m.max_roll_dev_deg),
            format!("{:.3}", m.max_pitch_dev_deg),
            format!("{:.3}", m.rms_roll_dev_deg),
            format!("{:.3}", m.rms_pitch_dev_deg),
            m.fall_time_s.map(|t| format!("{t:.2}")).unwrap_or_default(),
            format!("{:.2}", m.total_reward),
        ])?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}
