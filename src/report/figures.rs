//! The paper's figures from a run's log and a report's walks: the reward curve (Fig. 3),
//! roll and pitch on 0° (raw IMU, estimate, truth; Fig. 4), roll and pitch on 5° and on
//! the 11° ramp (policy, PID, truth; Figs. 5–6), and the distance of the centre of mass
//! over 10 s on 5° and 11° (Figs. 7–8).

use std::path::{Path, PathBuf};

use super::{ReportError, line, walk};
use crate::config::Setup;
use crate::env::{Scenario, StepInfo};
use crate::eval::{self, Metrics};
use crate::grid::ControllerFactory;
use crate::plot::{self, Panel, Series};
use crate::rundir::RunDir;
use crate::sim::terrain::TerrainKind;

/// The evaluation columns of a run's `log.csv`.
struct RunLog {
    /// (iteration, mean evaluation reward) per row.
    mean: Vec<(f64, f64)>,
    /// (slope name, (iteration, reward) per row) per evaluation slope.
    per_slope: Vec<(String, Vec<(f64, f64)>)>,
    /// (iteration, label) where each stage starts.
    stages: Vec<(f64, String)>,
}

fn read_log(run_dir: &Path) -> Result<RunLog, ReportError> {
    let read = RunDir::new(run_dir).read_log().map_err(ReportError::Log)?;
    let mut log = RunLog {
        mean: Vec::new(),
        per_slope: read.slopes.iter().map(|name| (name.clone(), Vec::new())).collect(),
        stages: Vec::new(),
    };
    let mut last_stage = String::new();
    for row in &read.rows {
        let x = row.iteration as f64;
        log.mean.push((x, row.eval_mean));
        for (v, (_, points)) in row.eval_per_slope.iter().zip(&mut log.per_slope) {
            points.push((x, *v));
        }
        if row.stage != last_stage {
            log.stages.push((x, format!(" {}", row.stage)));
            last_stage = row.stage.clone();
        }
    }
    Ok(log)
}

/// Draws the reward curve of the run in `run_dir` (from its `log.csv`) into
/// `run_dir/reward.png` and `.svg`.
pub fn reward_curve(run_dir: &Path) -> Result<[PathBuf; 2], ReportError> {
    reward_curve_into(run_dir, &run_dir.join("reward"))
}

/// Draws the reward curve of the run in `run_dir` into `base.png` and `base.svg`.
fn reward_curve_into(run_dir: &Path, base: &Path) -> Result<[PathBuf; 2], ReportError> {
    let RunLog { mean: mean_pts, per_slope, stages: markers } = read_log(run_dir)?;
    let mut series: Vec<Series> = per_slope
        .into_iter()
        .enumerate()
        .map(|(k, (name, points))| Series {
            name: format!("{name}°"),
            points,
            color: k + 1,
            dashed: true,
            faint: false,
        })
        .collect();
    series.insert(
        0,
        Series {
            name: "mean of the evaluation slopes".into(),
            points: mean_pts,
            color: 0,
            dashed: false,
            faint: false,
        },
    );
    let panel = Panel {
        title: "Evaluation reward during training (paper Fig. 3)".into(),
        integer_x: true,
        x_label: "ARS iteration".into(),
        y_label: match crate::config::Setup::load_resolved(&RunDir::new(run_dir).config()) {
            Ok(s) => format!(
                "reward per {:.0} s walk (sum of {} steps)",
                s.eval.episode_steps as f64 * s.sim.control_dt_s(),
                s.eval.episode_steps
            ),
            Err(_) => "reward per evaluation walk (sum)".into(),
        },
        series,
        markers,
        ..Default::default()
    };
    Ok(plot::figure(base, &[panel])?)
}

/// (first, best, iteration of the best) evaluation reward of the run in `run_dir`.
pub fn reward_rise(run_dir: &Path) -> Result<(f64, f64, usize), ReportError> {
    let log = read_log(run_dir)?;
    let first = log.mean[0].1;
    let (it, best) = log.mean.iter().fold((0.0, f64::NEG_INFINITY), |b, &p| if p.1 > b.1 { p } else { b });
    Ok((first, best, it as usize))
}

/// Draws the run's reward curve into `out` as `fig3_reward.png` and `.svg` (the run
/// folder is only read).
pub fn reward_curve_in_report(run_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    Ok(reward_curve_into(run_dir, &out.join("fig3_reward"))?.into())
}

/// Fig. 4: the policy on 0°, roll and pitch from the raw IMU, the estimate and the truth.
pub fn attitude_on_flat(setup: &Setup, policy: &ControllerFactory, out: &Path) -> Result<[PathBuf; 2], ReportError> {
    let (_, t0) = walk(setup, TerrainKind::Plane, 0.0, policy().as_mut())?;
    let raw = "raw IMU (accelerometer tilt; pale, off the scale at times)";
    let panel = |what: &str,
                 unit: &str,
                 raw_f: fn(&StepInfo) -> f64,
                 est: fn(&StepInfo) -> f64,
                 truth: fn(&StepInfo) -> f64| {
        Panel {
            title: format!("{what} on a 0° slope (paper Fig. 4)"),
            x_label: "time (s)".into(),
            y_label: unit.into(),
            series: vec![
                Series { faint: true, ..line(raw, &t0, 0, false, raw_f) },
                line("estimate (Mahony + leg odometry)", &t0, 1, false, est),
                line("truth", &t0, 2, true, truth),
            ],
            ..Default::default()
        }
    };
    let fig4 = [
        panel(
            "Roll",
            "roll (°)",
            |s| s.raw_imu_rad.0.to_degrees(),
            |s| s.est_euler.roll_rad.to_degrees(),
            |s| s.true_euler.roll_rad.to_degrees(),
        ),
        panel(
            "Pitch",
            "pitch (°, nose down +)",
            |s| s.raw_imu_rad.1.to_degrees(),
            |s| s.est_euler.pitch_rad.to_degrees(),
            |s| s.true_euler.pitch_rad.to_degrees(),
        ),
    ];
    Ok(plot::figure(&out.join("fig4_attitude_0deg"), &fig4)?)
}

/// The walks of Figs. 5–8 (sensor seed 1): each controller straight up 5° and 11°, and
/// the policy and the PID on the 11° ramp.
pub struct PaperWalks {
    /// Names of the controllers, in order.
    names: Vec<String>,
    /// Per controller, up 5°.
    on5: Vec<(Metrics, Vec<StepInfo>)>,
    /// Per controller, up 11°.
    on11: Vec<(Metrics, Vec<StepInfo>)>,
    /// The first two controllers on the ramp.
    ramp: Vec<(Metrics, Vec<StepInfo>)>,
}

impl PaperWalks {
    /// Walks them (`controllers`: the policy, the PID, then any others).
    pub fn walk(setup: &Setup, controllers: &[(String, ControllerFactory)]) -> Result<Self, ReportError> {
        let on = |terrain, slope, cs: &[(String, ControllerFactory)]| -> Result<Vec<_>, ReportError> {
            cs.iter().map(|(_, c)| walk(setup, terrain, slope, c().as_mut())).collect()
        };
        Ok(Self {
            names: controllers.iter().map(|(n, _)| n.clone()).collect(),
            on5: on(TerrainKind::Plane, 5.0, controllers)?,
            on11: on(TerrainKind::Plane, 11.0, controllers)?,
            ramp: on(TerrainKind::Ramp, 11.0, &controllers[..2])?,
        })
    }

    /// The rows of the report's table of every walk: (terrain, metrics).
    pub fn rows(&self) -> Vec<(String, Metrics)> {
        [(&self.on5, "5° plane"), (&self.on11, "11° plane"), (&self.ramp, "11° ramp")]
            .into_iter()
            .flat_map(|(walks, label)| walks.iter().map(move |(m, _)| (label.to_string(), m.clone())))
            .collect()
    }

    /// The policy's three walks (5°, 11°, the 11° ramp) as 3-D replay pages in `out`.
    pub fn replays(&self, setup: &Setup, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
        let mut files = Vec::new();
        for (walks, terrain, slope_deg, name) in [
            (&self.on5, TerrainKind::Plane, 5.0_f64, "replay_policy_5deg.html"),
            (&self.on11, TerrainKind::Plane, 11.0, "replay_policy_11deg.html"),
            (&self.ramp, TerrainKind::Ramp, 11.0, "replay_policy_11deg_ramp.html"),
        ] {
            let Some((metrics, trace)) = walks.first() else { continue };
            let scenario = Scenario { terrain, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed: 1 };
            let path = out.join(name);
            crate::web::write_replay(&path, setup, scenario, trace, &crate::web::ReplayInfo::of(metrics))?;
            files.push(path);
        }
        Ok(files)
    }

    /// Draws Figs. 5–8 into `out`.
    pub fn draw(&self, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
        let mut files = Vec::new();
        for (walks, fig, title) in [
            (&self.on5, "fig5_attitude_5deg", "a 5° slope (paper Fig. 5)"),
            (&self.ramp, "fig6_attitude_11deg_ramp", "the 11° ramp: run-up, incline, crest (paper Fig. 6)"),
        ] {
            files.extend(attitude_figure(&out.join(fig), title, &walks[0].1, &walks[1].1)?);
        }
        for (walks, slope, fig, n) in
            [(&self.on5, 5.0, "fig7_distance_5deg", 7), (&self.on11, 11.0, "fig8_distance_11deg", 8)]
        {
            let series = walks
                .iter()
                .zip(&self.names)
                .enumerate()
                .map(|(k, ((_, t), name))| {
                    let start = t.first().map(|s| s.body.position_m).unwrap_or_default();
                    line(&display_name(name), t, k, false, move |s| (s.body.position_m - start).x)
                })
                .collect();
            let panel = Panel {
                title: format!("Distance of the centre of mass on a {slope}° slope (paper Fig. {n})"),
                x_label: "time (s)".into(),
                y_label: "forward distance, horizontal (m)".into(),
                series,
                ..Default::default()
            };
            files.extend(plot::figure(&out.join(fig), &[panel])?);
        }
        Ok(files)
    }
}

/// A controller's name as the figures' legends give it.
fn display_name(name: &str) -> String {
    match name {
        "policy" => "ARS policy".into(),
        "pid" => "PID".into(),
        "open-loop" => "open loop".into(),
        other => other.into(),
    }
}

/// Roll and pitch of the policy (`tp`) and the PID (`tq`) beside the slope under the body.
fn attitude_figure(base: &Path, title: &str, tp: &[StepInfo], tq: &[StepInfo]) -> Result<[PathBuf; 2], ReportError> {
    let first_second = Some((eval::WARMUP_S, " first second: not in the metrics".to_string()));
    let panel = |what: &str, unit: &str, body: fn(&StepInfo) -> f64, slope: fn(&StepInfo) -> f64| Panel {
        title: format!("{what} on {title}"),
        x_label: "time (s)".into(),
        y_label: unit.into(),
        series: vec![
            line("ARS policy", tp, 0, false, body),
            line("PID", tq, 1, false, body),
            line("slope under the body (truth)", tp, 2, true, slope),
        ],
        shade_until: first_second.clone(),
        ..Default::default()
    };
    let panels = [
        panel("Roll", "roll (°)", |s| s.true_euler.roll_rad.to_degrees(), |s| s.true_slope_rad.0.to_degrees()),
        panel(
            "Pitch",
            "pitch (°, nose down +)",
            |s| s.true_euler.pitch_rad.to_degrees(),
            |s| s.true_slope_rad.1.to_degrees(),
        ),
    ];
    Ok(plot::figure(base, &panels)?)
}
