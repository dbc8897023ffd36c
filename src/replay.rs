//! The animated replay: a side view and a top view of the body and the four five-bar
//! linkages on the terrain, one GIF frame every other control step (25 frames/s).

use std::path::Path;

use nalgebra::Vector3;
use plotters::prelude::*;

use crate::config::RobotConfig;
use crate::env::StepInfo;
use crate::plot::PlotError;
use crate::sim::robot::leg_point_in_body;
use crate::sim::terrain::Terrain;

/// Frame size (px): side view above, top view below.
pub const FRAME: (u32, u32) = (720, 720);

/// Half-width of the view that follows the robot (m).
const VIEW_M: f64 = 0.35;

/// The links of a leg as world-frame segments, from one step's servo angles.
fn leg_segments(robot: &RobotConfig, s: &StepInfo) -> Vec<(usize, [Vector3<f64>; 2])> {
    let Ok(five_bar) = robot.five_bar() else { return Vec::new() };
    let mut out = Vec::new();
    for (i, q) in s.servo_angles.iter().enumerate() {
        let Ok(pose) = five_bar.forward(*q) else { continue };
        let w = |p| s.body.position_m + s.body.rotation * leg_point_in_body(robot, i, p);
        let (a, f, b, e, c, d) = (w(pose.a), w(pose.f), w(pose.b), w(pose.e), w(pose.c), w(pose.d));
        out.extend([[a, f], [a, b], [b, c], [c, d], [f, e], [e, c]].map(|seg| (i, seg)));
    }
    out
}

/// FL and RL are on the left.
fn is_left(leg: usize) -> bool {
    crate::gait::LEG_NAMES.get(leg).is_some_and(|n| n.ends_with('L'))
}

/// Left legs red, right legs green; in the side view (seen from the left) the right legs
/// are behind, so paler.
fn leg_style(leg: usize, side_view: bool) -> ShapeStyle {
    if is_left(leg) {
        ShapeStyle::from(&RGBColor(214, 39, 40)).stroke_width(2)
    } else if side_view {
        ShapeStyle::from(&RGBColor(44, 160, 44).mix(0.55)).stroke_width(2)
    } else {
        ShapeStyle::from(&RGBColor(44, 160, 44)).stroke_width(2)
    }
}

/// The feet in world coordinates (from the servo angles).
fn feet(robot: &RobotConfig, s: &StepInfo) -> Vec<Vector3<f64>> {
    let Ok(five_bar) = robot.five_bar() else { return Vec::new() };
    s.servo_angles
        .iter()
        .enumerate()
        .filter_map(|(i, q)| {
            five_bar
                .forward(*q)
                .ok()
                .map(|pose| s.body.position_m + s.body.rotation * leg_point_in_body(robot, i, pose.d))
        })
        .collect()
}

/// The body box's twelve edges in world coordinates.
fn body_edges(robot: &RobotConfig, s: &StepInfo) -> Vec<[Vector3<f64>; 2]> {
    let b = &robot.body;
    let (hx, hy, hz) = (b.length_m / 2.0, b.width_m / 2.0, b.height_m / 2.0);
    let corner = |i: usize| {
        let v = Vector3::new(
            if i & 1 == 0 { -hx } else { hx },
            if i & 2 == 0 { -hy } else { hy },
            if i & 4 == 0 { -hz } else { hz },
        );
        s.body.position_m + s.body.rotation * v
    };
    let mut out = Vec::new();
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                out.push([corner(i), corner(i | bit)]);
            }
        }
    }
    out
}

/// Draws the walk of `trace` on the terrain of `scenario` (as `setup` builds it) into the
/// GIF at `path` ([`animate`]).
pub fn animate_walk(
    path: &Path,
    setup: &crate::config::Setup,
    scenario: crate::env::Scenario,
    trace: &[StepInfo],
) -> Result<(), PlotError> {
    let terrain =
        Terrain::new(scenario.terrain, scenario.slope_rad, scenario.heading_rad, scenario.seed, &setup.sim.terrain);
    animate(path, &setup.robot, &terrain, trace)
}

/// Writes the walk in `trace` as an animated GIF (drawn in memory, then written whole).
pub fn animate(path: &Path, robot: &RobotConfig, terrain: &Terrain, trace: &[StepInfo]) -> Result<(), PlotError> {
    crate::plot::register_font();
    let err = |message: String| PlotError::Draw { path: path.to_path_buf(), message };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty() && !d.is_dir()) {
        return Err(err(format!("the folder {} does not exist: create it or choose another path", dir.display())));
    }
    let (w, h) = (FRAME.0 as u16, FRAME.1 as u16);
    let mut bytes = Vec::new();
    {
        let gif_err = |e: gif::EncodingError| err(format!("cannot encode the GIF: {e}"));
        let mut encoder = gif::Encoder::new(&mut bytes, w, h, &[]).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        let mut rgb = vec![0u8; FRAME.0 as usize * FRAME.1 as usize * 3];
        for s in trace.iter().step_by(2) {
            draw_frame(&BitMapBackend::with_buffer(&mut rgb, FRAME).into_drawing_area(), robot, terrain, s)
                .map_err(err)?;
            let mut frame = gif::Frame::from_rgb_speed(w, h, &rgb, 10);
            frame.delay = 4; // centiseconds: 25 frames/s
            encoder.write_frame(&frame).map_err(gif_err)?;
        }
    }
    Ok(crate::io::write_atomic(path, &bytes)?)
}

fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    robot: &RobotConfig,
    terrain: &Terrain,
    s: &StepInfo,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (side, top) = root.split_vertically(FRAME.1 / 2);
    draw_side(&side, robot, terrain, s)?;
    draw_top(&top, robot, s)?;
    root.present().map_err(e)
}

/// The side view: x forward, z up, following the robot, with the ground under each
/// side's feet.
fn draw_side<DB: DrawingBackend>(
    side: &DrawingArea<DB, plotters::coord::Shift>,
    robot: &RobotConfig,
    terrain: &Terrain,
    s: &StepInfo,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let p = s.body.position_m;
    let legs = leg_segments(robot, s);
    let body = body_edges(robot, s);
    // Body and slope in the same convention (the slope as a body lying on it would have
    // it): roll left side up +, pitch nose down +, so walking uphill both pitches are −.
    let title = format!(
        "t = {:.2} s   x = {:.2} m   roll {:+.1}° (slope {:+.1}°)   pitch {:+.1}° (slope {:+.1}°; nose down +)",
        s.time_s,
        p.x,
        s.true_euler.roll_rad.to_degrees(),
        s.true_slope_rad.0.to_degrees(),
        s.true_euler.pitch_rad.to_degrees(),
        s.true_slope_rad.1.to_degrees()
    );
    // Side view: x forward, z up, following the robot.
    let mut chart = ChartBuilder::on(side)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        // Equal scales on both axes: the panel is about 2.2 times as wide as tall.
        .build_cartesian_2d(p.x - VIEW_M..p.x + VIEW_M, p.z - 0.2..p.z + 0.12)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (m), side view")
        .y_desc("z (m)")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    // The ground under each side's feet (they differ across a slope), along x at the
    // mean y of that side's two feet: the right side is behind, pale.
    let foot = feet(robot, s);
    for (left, color) in [(false, RGBColor(120, 90, 60).mix(0.45)), (true, RGBColor(120, 90, 60).mix(1.0))] {
        let ys: Vec<f64> = foot.iter().enumerate().filter(|(i, _)| is_left(*i) == left).map(|(_, d)| d.y).collect();
        let y = if ys.is_empty() { p.y } else { ys.iter().sum::<f64>() / ys.len() as f64 };
        let ground: Vec<(f64, f64)> = (0..=60)
            .map(|k| p.x - VIEW_M + 2.0 * VIEW_M * k as f64 / 60.0)
            .map(|x| (x, terrain.height_at(x, y)))
            .collect();
        chart.draw_series(LineSeries::new(ground, ShapeStyle::from(&color).stroke_width(3))).map_err(e)?;
    }
    let body_style = ShapeStyle::from(&RGBColor(31, 119, 180)).stroke_width(2);
    // Right legs first: they are behind.
    for (leg, [a, b]) in legs.iter().filter(|(l, _)| !is_left(*l)).chain(legs.iter().filter(|(l, _)| is_left(*l))) {
        chart.draw_series(LineSeries::new([(a.x, a.z), (b.x, b.z)], leg_style(*leg, true))).map_err(e)?;
    }
    for [a, b] in &body {
        chart.draw_series(LineSeries::new([(a.x, a.z), (b.x, b.z)], body_style)).map_err(e)?;
    }
    Ok(())
}

/// The top view: x forward, y left, the feet black in contact.
fn draw_top<DB: DrawingBackend>(
    top: &DrawingArea<DB, plotters::coord::Shift>,
    robot: &RobotConfig,
    s: &StepInfo,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let p = s.body.position_m;
    let legs = leg_segments(robot, s);
    let body = body_edges(robot, s);
    let body_style = ShapeStyle::from(&RGBColor(31, 119, 180)).stroke_width(2);
    // Top view: x forward, y left.
    let mut chart = ChartBuilder::on(top)
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(p.x - VIEW_M..p.x + VIEW_M, p.y - 0.16..p.y + 0.16)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (m), top view")
        .y_desc("y (m)")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    for [a, b] in &body {
        chart.draw_series(LineSeries::new([(a.x, a.y), (b.x, b.y)], body_style)).map_err(e)?;
    }
    for (leg, [a, b]) in &legs {
        chart.draw_series(LineSeries::new([(a.x, a.y), (b.x, b.y)], leg_style(*leg, false))).map_err(e)?;
    }
    for (i, d) in feet(robot, s).iter().enumerate() {
        let color = if s.contacts[i] { BLACK } else { RGBColor(170, 170, 170) };
        chart.draw_series(std::iter::once(Circle::new((d.x, d.y), 4, color.filled()))).map_err(e)?;
    }
    Ok(())
}
