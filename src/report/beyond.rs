//! The report beyond the paper: the slope × heading grids (pass counts and a heat map of
//! the largest deviation) and walks on hills, for the policy, the PID and the open loop.

use std::path::{Path, PathBuf};

use super::{ReportError, line};
use crate::claims::BeyondWalks;
use crate::config::Setup;
use crate::env::{Scenario, StepInfo};
use crate::eval::{self, Metrics};
use crate::grid::{self, Cell, ControllerFactory, Grid, PASS_DISTANCE_M, PASS_YAW_DRIFT_DEG};
use crate::plot::{self, HeatPanel, Panel, Series};
use crate::seeds::seeds_label;
use crate::sim::terrain::TerrainKind;

/// The walks of the section, per set.
struct Walked {
    coarse: Vec<Cell>,
    fine: Vec<Cell>,
    hills: Vec<Cell>,
}

/// Walks the grids and hills of `walks` with `controllers`; draws the heat map and the
/// hills figure into `out` (adding them to `files`); returns the report's Markdown section.
pub fn section(
    setup: &Setup,
    controllers: &[(String, ControllerFactory)],
    out: &Path,
    walks: &BeyondWalks,
    files: &mut Vec<PathBuf>,
) -> Result<String, ReportError> {
    let run = |slopes: &[f64], headings: &[f64], seeds: &[u64], terrain| {
        grid::run(
            &setup.robot,
            &setup.sim,
            &Grid::nominal(controllers, slopes, headings, walks.seconds, seeds, terrain),
        )
    };
    let w = Walked {
        coarse: run(&walks.coarse.0, &walks.coarse.1, &[walks.grid_seed], TerrainKind::Plane)?,
        fine: run(&walks.fine.0, &walks.fine.1, &[walks.grid_seed], TerrainKind::Plane)?,
        hills: run(&[0.0], &[0.0], &walks.hills_seeds, TerrainKind::Hills)?,
    };
    let names: Vec<&str> = controllers.iter().map(|(n, _)| n.as_str()).collect();
    let mut s = counts_table(walks, &w, &names);
    s += &failures(&w, &names);
    files.extend(heat_map(out, walks, &w.fine, &names)?);
    s += "\n![heading grid](fig_heading_grid.png)\n\nEach cell: the largest roll or pitch deviation from the slope after the first second (green 0°, red 10° or more); a black frame marks a walk that did not pass, – one that fell.\n\n";
    if let Some(&seed) = walks.hills_seeds.first() {
        files.extend(hills_figure(setup, controllers, out, seed, walks.seconds)?);
        s += "![hills](fig_hills.png)\n\n";
    }
    Ok(s)
}

/// `passed/walks` of controller `name` among `cells`.
fn count(cells: &[Cell], name: &str) -> String {
    let mine: Vec<&Cell> = cells.iter().filter(|c| c.controller == name).collect();
    format!("{}/{}", mine.iter().filter(|c| c.passed()).count(), mine.len())
}

fn counts_table(walks: &BeyondWalks, w: &Walked, names: &[&str]) -> String {
    let label = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ");
    let mut s = String::from("## Beyond the paper: every heading, and hills\n\n");
    s += &format!(
        "A walk passes when it completes {} s without falling, goes at least {PASS_DISTANCE_M} m forward after the first second and holds its heading within {PASS_YAW_DRIFT_DEG}°. Plane walks use sensor seed {}; on hills each seed is also a different field (slope 0, the `[terrain.hills]` of the sim config).\n\n",
        walks.seconds, walks.grid_seed
    );
    s += "| walks | policy | PID | open loop |\n|---|---|---|---|\n";
    for (what, cells) in [
        (format!("coarse grid: slopes {}° × headings {}°", label(&walks.coarse.0), label(&walks.coarse.1)), &w.coarse),
        (format!("fine grid: slopes {}° × headings {}°", label(&walks.fine.0), label(&walks.fine.1)), &w.fine),
        (format!("hills, seeds {}", seeds_label(&walks.hills_seeds)), &w.hills),
    ] {
        let counts: Vec<String> = names.iter().map(|n| count(cells, n)).collect();
        s += &format!("| {what} | {} |\n", counts.join(" | "));
    }
    s
}

/// The walks of the coarse grid and on hills that did not pass, per controller.
fn failures(w: &Walked, names: &[&str]) -> String {
    let mut s = String::from(
        "\nWalks of the coarse grid and on hills that did not pass (slope°/heading°, or hills seed: what happened; the fine grid is the heat map below):\n\n",
    );
    for name in names {
        let failed: Vec<String> = w
            .coarse
            .iter()
            .chain(&w.hills)
            .filter(|c| c.controller == *name && !c.passed())
            .map(|c| {
                let m = &c.metrics;
                let place = if m.terrain == "hills" {
                    format!("hills {}", c.seed)
                } else {
                    format!("{}°/{}°", c.slope_deg, c.heading_deg)
                };
                let what = if !c.completed() {
                    format!("fell at {:.1} s", m.fall_time_s.unwrap_or(m.walked_s))
                } else if m.yaw_drift_deg.abs() > PASS_YAW_DRIFT_DEG {
                    format!("turned {:+.0}°", m.yaw_drift_deg)
                } else {
                    format!("{:.2} m", m.distance_m)
                };
                format!("{place}: {what}")
            })
            .collect();
        s += &format!("- {name}: {}\n", if failed.is_empty() { "none".to_string() } else { failed.join("; ") });
    }
    s
}

/// The heat map of the fine grid: rows are slopes, columns headings, one panel per
/// controller.
fn heat_map(out: &Path, walks: &BeyondWalks, fine: &[Cell], names: &[&str]) -> Result<[PathBuf; 2], ReportError> {
    let (slopes, headings) = (&walks.fine.0, &walks.fine.1);
    let cell = |name: &str, sl: f64, h: f64| {
        fine.iter()
            .find(|c| c.controller == name && c.slope_deg == sl && c.heading_deg == h)
            .map(|c| (if c.completed() { Metrics::largest_dev_deg(&c.metrics) } else { f64::NAN }, c.passed()))
    };
    let panels: Vec<HeatPanel> = names
        .iter()
        .map(|name| HeatPanel {
            title: format!("{name}: {} passed; largest roll/pitch dev (°)", count(fine, name)),
            columns: headings.iter().map(|h| format!("{h}")).collect(),
            x_label: "heading from the uphill fall line (°)".into(),
            rows: slopes.iter().map(|v| format!("{v:+}")).collect(),
            y_label: "slope (°)".into(),
            cells: slopes.iter().map(|&sl| headings.iter().map(|&h| cell(name, sl, h)).collect()).collect(),
            scale_max: 10.0,
        })
        .collect();
    Ok(plot::heatmaps(&out.join("fig_heading_grid"), &panels)?)
}

/// Hills, one field: the path seen from above, the roll deviation and the support plane.
fn hills_figure(
    setup: &Setup,
    controllers: &[(String, ControllerFactory)],
    out: &Path,
    seed: u64,
    seconds: f64,
) -> Result<[PathBuf; 2], ReportError> {
    let scenario = Scenario { terrain: TerrainKind::Hills, slope_rad: 0.0, heading_rad: 0.0, seed };
    let traces: Vec<(String, Vec<StepInfo>)> = controllers
        .iter()
        .map(|(name, c)| {
            let o = eval::evaluate(&setup.robot, &setup.sim, scenario, seconds, c().as_mut(), true)?;
            Ok((name.clone(), o.trace))
        })
        .collect::<Result<_, ReportError>>()?;
    let deg = f64::to_degrees;
    let path = Panel {
        title: format!("Hills (seed {seed}): the path from above, starting at the origin walking along +x"),
        x_label: "x (m)".into(),
        y_label: "y (m, left +)".into(),
        series: traces
            .iter()
            .enumerate()
            .map(|(k, (name, t))| Series {
                name: name.clone(),
                points: t.iter().map(|s| (s.body.position_m.x, s.body.position_m.y)).collect(),
                color: k,
                dashed: false,
                faint: false,
            })
            .collect(),
        ..Default::default()
    };
    let roll = Panel {
        title: format!("Hills (seed {seed}): roll of the trunk minus roll of the support plane under it"),
        x_label: "time (s)".into(),
        y_label: "roll deviation (°)".into(),
        series: traces
            .iter()
            .enumerate()
            .map(|(k, (name, t))| line(name, t, k, false, |s| deg(s.roll_dev_rad)))
            .collect(),
        ..Default::default()
    };
    let slope = Panel {
        title: format!("Hills (seed {seed}): the support plane under the policy's trunk"),
        x_label: "time (s)".into(),
        y_label: "slope (°)".into(),
        series: vec![
            line("slope roll", &traces[0].1, 0, false, |s| deg(s.true_slope_rad.0)),
            line("slope pitch (nose down +)", &traces[0].1, 1, false, |s| deg(s.true_slope_rad.1)),
        ],
        ..Default::default()
    };
    Ok(plot::figure(&out.join("fig_hills"), &[path, roll, slope])?)
}
