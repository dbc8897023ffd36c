//! The browser pages: a replay of one walk in 3-D (`spotdog eval --replay walk.html`), one
//! self-contained HTML file that opens offline, and the live drive page (`spotdog drive`,
//! [`drive`]). Both draw with three.js (vendored in `assets/web/`, MIT, built from the npm
//! package by `assets/web/three-build/`) and share the scene code in
//! `assets/web/view.js`.
//!
//! A frame is one control step as a flat array of numbers (the layout in [`FRAME_LAYOUT`],
//! read by `view.js`): time, the trunk's pose, the attitude against the slope, the foot
//! contacts and the six joints of each leg's five-bar in world coordinates.

pub mod drive;

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::config::RobotConfig;
use crate::env::StepInfo;
use crate::gait::LEGS;
use crate::sim::robot::leg_point_in_body;
use crate::sim::terrain::{Terrain, TerrainKind};

/// three.js, minified (MIT; `assets/web/three-LICENSE.txt`).
const THREE_JS: &str = include_str!("../../assets/web/three.min.js");
/// three.js's licence, carried inside every page that embeds it.
const THREE_LICENSE: &str = include_str!("../../assets/web/three-LICENSE.txt");
/// The scene, the robot's meshes, the cameras and the charts, shared by both pages.
const VIEW_JS: &str = include_str!("../../assets/web/view.js");
const REPLAY_HTML: &str = include_str!("../../assets/web/replay.html");
const DRIVE_HTML: &str = include_str!("../../assets/web/drive.html");

/// What each frame's numbers are, in order (`legs` is 4 legs × 6 joints × xyz).
pub const FRAME_LAYOUT: &str = "t_s, x_m, y_m, z_m, qx, qy, qz, qw, roll_deg, slope_roll_deg, pitch_deg, \
                                slope_pitch_deg, contact_FL, contact_FR, contact_RL, contact_RR, legs (A F B E C D per leg, m)";

/// Spacing of the terrain's height samples in a page (m).
const TERRAIN_CELL_M: f64 = 0.05;
/// At most this many height samples per page: longer walks get a coarser grid.
const TERRAIN_MAX_SAMPLES: usize = 160_000;

/// The six joints of each leg's five-bar (A, F, B, E, C, D: the hips, the knees, the
/// coupler joint and the foot) in world coordinates, from one step's servo angles; `None`
/// for a leg whose angles close no loop.
pub fn leg_joints_world(robot: &RobotConfig, s: &StepInfo) -> [Option<[Vector3<f64>; 6]>; LEGS] {
    let Ok(five_bar) = robot.five_bar() else { return [None; LEGS] };
    std::array::from_fn(|i| {
        let pose = five_bar.forward(s.servo_angles[i]).ok()?;
        let w = |p| s.body.position_m + s.body.rotation * leg_point_in_body(robot, i, p);
        Some([w(pose.a), w(pose.f), w(pose.b), w(pose.e), w(pose.c), w(pose.d)])
    })
}

/// Appends `v` with `decimals` places, trailing zeros dropped (`-0` as `0`).
fn push_num(out: &mut String, v: f64, decimals: usize) {
    if !v.is_finite() {
        out.push('0');
        return;
    }
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    out.push_str(&s);
}

/// One step as the pages' frame array ([`FRAME_LAYOUT`]).
pub fn frame_json(robot: &RobotConfig, s: &StepInfo, out: &mut String) {
    let p = s.body.position_m;
    let q = s.body.rotation.quaternion();
    out.push('[');
    push_num(out, s.time_s, 3);
    for v in [p.x, p.y, p.z] {
        out.push(',');
        push_num(out, v, 4);
    }
    for v in [q.i, q.j, q.k, q.w] {
        out.push(',');
        push_num(out, v, 5);
    }
    for v in [s.true_euler.roll_rad, s.true_slope_rad.0, s.true_euler.pitch_rad, s.true_slope_rad.1] {
        out.push(',');
        push_num(out, v.to_degrees(), 2);
    }
    for c in s.contacts {
        out.push_str(if c { ",1" } else { ",0" });
    }
    for leg in leg_joints_world(robot, s) {
        // A leg that closes no loop is drawn folded into its hip.
        let joints = leg.unwrap_or([p; 6]);
        for j in joints {
            for v in [j.x, j.y, j.z] {
                out.push(',');
                push_num(out, v, 4);
            }
        }
    }
    out.push(']');
}

/// Heights of `terrain` on a grid over `[x0, x1] × [y0, y1]` (m), as the pages' terrain
/// object: origin, spacing, counts and heights row by row (x fastest).
pub fn terrain_json(terrain: &Terrain, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> String {
    let (w, h) = ((x1 - x0).max(0.1), (y1 - y0).max(0.1));
    let cell = TERRAIN_CELL_M.max((w * h / TERRAIN_MAX_SAMPLES as f64).sqrt());
    let nx = (w / cell).ceil() as usize + 1;
    let ny = (h / cell).ceil() as usize + 1;
    let kind = match terrain.kind {
        TerrainKind::Plane => "plane",
        TerrainKind::Ramp => "ramp",
        TerrainKind::Hills => "hills",
    };
    let mut out = format!("{{\"kind\":\"{kind}\",\"x0\":");
    push_num(&mut out, x0, 4);
    out.push_str(",\"y0\":");
    push_num(&mut out, y0, 4);
    out.push_str(",\"cell\":");
    push_num(&mut out, cell, 5);
    let _ = write!(out, ",\"nx\":{nx},\"ny\":{ny},\"h\":[");
    for j in 0..ny {
        for i in 0..nx {
            if i + j > 0 {
                out.push(',');
            }
            push_num(&mut out, terrain.height_at(x0 + i as f64 * cell, y0 + j as f64 * cell), 4);
        }
    }
    out.push_str("]}");
    out
}

/// The robot's dimensions the pages draw (m).
fn robot_json(robot: &RobotConfig) -> String {
    let b = &robot.body;
    let mut out = String::from("{\"body\":[");
    for (k, v) in [b.length_m, b.width_m, b.height_m].into_iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        push_num(&mut out, v, 4);
    }
    out.push_str("],\"legs\":[\"FL\",\"FR\",\"RL\",\"RR\"]}");
    out
}

/// Makes `text` safe inside a `<script>` element (no `</` can close it early).
fn script_safe(text: &str) -> String {
    text.replace("</", "<\\/")
}

/// Escapes `text` for HTML.
fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Fills a page template: three.js (with its licence), the shared view and `data`. The
/// template is read once, so text put in never gets filled again.
fn page(template: &str, title: &str, data: &str) -> String {
    let license = format!("/*! three.js r{}\n{}*/", three_revision(), THREE_LICENSE.replace("*/", "* /"));
    let mut out = String::with_capacity(template.len() + THREE_JS.len() + VIEW_JS.len() + data.len() + 2048);
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let Some(len) = rest[start..].find("}}") else { break };
        out.push_str(&rest[..start]);
        match &rest[start + 2..start + len] {
            "TITLE" => out.push_str(&html_escape(title)),
            "THREE" => {
                out.push_str(&license);
                out.push('\n');
                out.push_str(&script_safe(THREE_JS));
            }
            "VIEW" => out.push_str(&script_safe(VIEW_JS)),
            "DATA" => out.push_str(&script_safe(data)),
            other => {
                out.push_str("{{");
                out.push_str(other);
                out.push_str("}}");
            }
        }
        rest = &rest[start + len + 2..];
    }
    out.push_str(rest);
    out
}

/// The vendored three.js's revision (from its build's package file).
fn three_revision() -> &'static str {
    const PACKAGE: &str = include_str!("../../assets/web/three-build/package.json");
    PACKAGE
        .split("\"three\": \"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .and_then(|v| v.split('.').nth(1))
        .unwrap_or("?")
}

/// What a replay page says about its walk (shown in its header).
#[derive(Debug, Clone)]
pub struct ReplayInfo {
    /// The page's title, e.g. `policy, plane 11° at heading 0°, sensor seed 1`.
    pub title: String,
    /// One line of the walk's metrics (as `spotdog eval` prints them).
    pub summary: String,
}

impl ReplayInfo {
    /// The title and summary of a walk measured as `m`.
    pub fn of(m: &crate::eval::Metrics) -> Self {
        let title = format!(
            "{}, {} {:.1}°, heading {:.0}°, sensor seed {}",
            m.controller, m.terrain, m.slope_deg, m.heading_deg, m.seed
        );
        let summary = format!(
            "{}: {:.2} m forward ({:.3} m/s), lateral drift {:+.3} m, yaw drift {:+.1}°; from the slope roll max {:.2}° rms {:.2}°, pitch max {:.2}° rms {:.2}°",
            m.outcome,
            m.distance_m,
            m.speed_mps,
            m.lateral_drift_m,
            m.yaw_drift_deg,
            m.max_roll_dev_deg,
            m.rms_roll_dev_deg,
            m.max_pitch_dev_deg,
            m.rms_pitch_dev_deg
        );
        Self { title, summary }
    }
}

/// The replay page of a walk: `trace` on `terrain`, every control step a frame, the
/// terrain sampled around the path.
pub fn replay_html(robot: &RobotConfig, terrain: &Terrain, trace: &[StepInfo], info: &ReplayInfo) -> String {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in trace {
        let p = s.body.position_m;
        if p.x.is_finite() && p.y.is_finite() {
            (x0, x1, y0, y1) = (x0.min(p.x), x1.max(p.x), y0.min(p.y), y1.max(p.y));
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
    }
    const MARGIN_M: f64 = 1.0;
    let grid = terrain_json(terrain, (x0 - MARGIN_M, x1 + MARGIN_M), (y0 - MARGIN_M, y1 + MARGIN_M));
    let mut data = String::with_capacity(trace.len() * 600 + grid.len() + 256);
    let _ = write!(
        data,
        "{{\"title\":{},\"summary\":{},\"robot\":{},\"terrain\":{grid},\"layout\":{},\"frames\":[",
        json_string(&info.title),
        json_string(&info.summary),
        robot_json(robot),
        json_string(FRAME_LAYOUT)
    );
    for (k, s) in trace.iter().enumerate() {
        if k > 0 {
            data.push(',');
        }
        frame_json(robot, s, &mut data);
    }
    data.push_str("]}");
    page(REPLAY_HTML, &info.title, &data)
}

/// A JSON string literal.
fn json_string(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

/// Writes the replay page of a walk to `path` (whole, or not at all).
pub fn write_replay(
    path: &std::path::Path,
    setup: &crate::config::Setup,
    scenario: crate::env::Scenario,
    trace: &[StepInfo],
    info: &ReplayInfo,
) -> Result<(), crate::io::WriteError> {
    let terrain =
        Terrain::new(scenario.terrain, scenario.slope_rad, scenario.heading_rad, scenario.seed, &setup.sim.terrain);
    crate::io::write_atomic(path, replay_html(&setup.robot, &terrain, trace, info).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_plain() {
        let mut s = String::new();
        for (v, d) in [(1.5, 4), (-0.00001, 4), (2.0, 3), (f64::NAN, 2), (-1.23456, 2)] {
            push_num(&mut s, v, d);
            s.push(' ');
        }
        assert_eq!(s, "1.5 0 2 0 -1.23 ");
    }

    #[test]
    fn nothing_in_the_data_can_close_the_script() {
        assert_eq!(script_safe("a</script>b"), "a<\\/script>b");
        assert!(!script_safe(THREE_JS).contains("</"));
        assert_eq!(three_revision(), "187");
    }
}
