//! The paper's figures and a Markdown report: the reward curve of a run (Fig. 3), roll
//! and pitch on 0° (raw IMU, estimate, truth; Fig. 4), roll and pitch on 5° and on the 11°
//! ramp (policy, PID, truth; Figs. 5–6), and the distance of the centre of mass over 10 s
//! on 5° and 11° (Figs. 7–8); beyond the paper, the slope × heading grids (pass counts and
//! a heat map of the largest deviation) and walks on hills.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::claims::{BeyondWalks, WALK_S};
use crate::config::Setup;
use crate::env::{Scenario, StepInfo};
use crate::eval::PolicyController;
use crate::eval::{self, Controller, Metrics, OpenLoop};
use crate::grid::{self, Condition, ControllerFactory};
use crate::pid::{Pid, PidConfig};
use crate::plot::{self, HeatPanel, Panel, PlotError, Series};
use crate::policy::LinearPolicy;
use crate::rundir::RunDir;
use crate::seeds::seeds_label;
use crate::sim::terrain::TerrainKind;

/// Something that went wrong while making figures or the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A figure.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// A run's log.
    #[error("{0}")]
    Log(String),
    /// The robot could not be built.
    #[error("cannot build the robot: {0}")]
    Robot(#[from] crate::kinematics::KinematicsError),
    /// No seeds to judge the claims over.
    #[error("the claims need at least one sensor seed")]
    NoSeeds,
    /// A sweep folder's summary is missing or unreadable.
    #[error("{0}")]
    Sweep(String),
}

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
    Ok(plot::figure(&run_dir.join("reward"), &[panel])?)
}

fn walk(
    setup: &Setup,
    terrain: TerrainKind,
    slope_deg: f64,
    controller: &mut dyn Controller,
) -> Result<(Metrics, Vec<StepInfo>), ReportError> {
    walk_seeded(setup, terrain, slope_deg, controller, 1)
}

fn walk_seeded(
    setup: &Setup,
    terrain: TerrainKind,
    slope_deg: f64,
    controller: &mut dyn Controller,
    seed: u64,
) -> Result<(Metrics, Vec<StepInfo>), ReportError> {
    let scenario = Scenario { terrain, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed };
    let out = eval::evaluate(&setup.robot, &setup.sim, scenario, WALK_S, controller, true)?;
    Ok((out.metrics, out.trace))
}

fn line(name: &str, trace: &[StepInfo], color: usize, dashed: bool, f: impl Fn(&StepInfo) -> f64) -> Series {
    Series { name: name.into(), points: trace.iter().map(|s| (s.time_s, f(s))).collect(), color, dashed, faint: false }
}

/// The figures and report produced.
#[derive(Debug, Clone)]
pub struct Report {
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// The metrics table rows: (slope, controller, metrics).
    pub rows: Vec<(String, Metrics)>,
}

/// Walks the grids and hills of `walks` with the policy, PID and open loop; draws the
/// heat map and the hills figure into `out`; returns the report's Markdown section.
fn beyond_the_paper(
    setup: &Setup,
    policy: &LinearPolicy,
    pid: &PidConfig,
    out: &Path,
    walks: &BeyondWalks,
    files: &mut Vec<PathBuf>,
) -> Result<String, ReportError> {
    let names = ["policy", "pid", "open-loop"];
    let controllers: Vec<(String, ControllerFactory)> = {
        let (p, q) = (policy.clone(), pid.clone());
        vec![
            (names[0].into(), Box::new(move || Box::new(PolicyController { policy: p.clone() }))),
            (names[1].into(), Box::new(move || Box::new(Pid::new(q.clone())))),
            (names[2].into(), Box::new(|| Box::new(OpenLoop))),
        ]
    };
    let run = |slopes: &[f64], headings: &[f64], seeds: &[u64], terrain| {
        grid::run(
            &setup.robot,
            &setup.sim,
            &grid::Grid {
                controllers: &controllers,
                conditions: &[Condition::Nominal],
                slopes_deg: slopes,
                headings_deg: headings,
                seconds: WALK_S,
                seeds,
                terrain,
            },
        )
    };
    let coarse = run(&walks.coarse.0, &walks.coarse.1, &[walks.grid_seed], TerrainKind::Plane)?;
    let fine = run(&walks.fine.0, &walks.fine.1, &[walks.grid_seed], TerrainKind::Plane)?;
    let hills = run(&[0.0], &[0.0], &walks.hills_seeds, TerrainKind::Hills)?;
    let dev = |m: &Metrics| m.max_roll_dev_deg.max(m.max_pitch_dev_deg);
    let count = |cells: &[grid::Cell], name: &str| {
        let mine: Vec<&grid::Cell> = cells.iter().filter(|c| c.controller == name).collect();
        format!("{}/{}", mine.iter().filter(|c| c.passed).count(), mine.len())
    };
    let label = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ");
    let mut s = String::from("## Beyond the paper: every heading, and hills\n\n");
    s += &format!(
        "A walk passes when it completes 10 s without falling, goes at least {} m forward after the first second and holds its heading within {}°. Plane walks use sensor seed 1; on hills each seed is also a different field (slope 0, the `[terrain.hills]` of the sim config).\n\n",
        grid::PASS_DISTANCE_M,
        grid::PASS_YAW_DRIFT_DEG
    );
    s += "| walks | policy | PID | open loop |\n|---|---|---|---|\n";
    for (what, cells) in [
        (format!("coarse grid: slopes {}° × headings {}°", label(&walks.coarse.0), label(&walks.coarse.1)), &coarse),
        (format!("fine grid: slopes {}° × headings {}°", label(&walks.fine.0), label(&walks.fine.1)), &fine),
        (format!("hills, seeds {}", seeds_label(&walks.hills_seeds)), &hills),
    ] {
        s += &format!(
            "| {what} | {} | {} | {} |\n",
            count(cells, names[0]),
            count(cells, names[1]),
            count(cells, names[2])
        );
    }
    s += "\nWalks of the coarse grid and on hills that did not pass (slope°/heading°, or hills seed: what happened; the fine grid is the heat map below):\n\n";
    for name in names {
        let failed: Vec<String> = coarse
            .iter()
            .chain(&hills)
            .filter(|c| c.controller == name && !c.passed)
            .map(|c| {
                let m = &c.metrics;
                let place = if m.terrain == "hills" {
                    format!("hills {}", c.seed)
                } else {
                    format!("{}°/{}°", c.slope_deg, c.heading_deg)
                };
                let what = if !c.completed {
                    format!("fell at {:.1} s", m.fall_time_s.unwrap_or(m.walked_s))
                } else if m.yaw_drift_deg.abs() > grid::PASS_YAW_DRIFT_DEG {
                    format!("turned {:+.0}°", m.yaw_drift_deg)
                } else {
                    format!("{:.2} m", m.distance_m)
                };
                format!("{place}: {what}")
            })
            .collect();
        s += &format!("- {name}: {}\n", if failed.is_empty() { "none".to_string() } else { failed.join("; ") });
    }
    // The heat map of the fine grid: rows are slopes, columns headings.
    let (slopes, headings) = (&walks.fine.0, &walks.fine.1);
    let panels: Vec<HeatPanel> = names
        .iter()
        .map(|name| HeatPanel {
            title: format!("{name}: {} passed; largest roll/pitch dev (°)", count(&fine, name)),
            columns: headings.iter().map(|h| format!("{h}")).collect(),
            x_label: "heading from the uphill fall line (°)".into(),
            rows: slopes.iter().map(|v| format!("{v:+}")).collect(),
            y_label: "slope (°)".into(),
            cells: slopes
                .iter()
                .map(|sl| {
                    headings
                        .iter()
                        .map(|h| {
                            fine.iter()
                                .find(|c| c.controller == *name && c.slope_deg == *sl && c.heading_deg == *h)
                                .map(|c| (if c.completed { dev(&c.metrics) } else { f64::NAN }, c.passed))
                        })
                        .collect()
                })
                .collect(),
            scale_max: 10.0,
        })
        .collect();
    files.extend(plot::heatmaps(&out.join("fig_heading_grid"), &panels)?);
    s += "\n![heading grid](fig_heading_grid.png)\n\nEach cell: the largest roll or pitch deviation from the slope after the first second (green 0°, red 10° or more); a black frame marks a walk that did not pass, – one that fell.\n\n";

    // Hills, seed of the first hills walk: the path seen from above and the deviation.
    if let Some(&seed) = walks.hills_seeds.first() {
        let mut traces = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let mut c: Box<dyn Controller> = (controllers[k].1)();
            let scenario = Scenario { terrain: TerrainKind::Hills, slope_rad: 0.0, heading_rad: 0.0, seed };
            let o = eval::evaluate(&setup.robot, &setup.sim, scenario, WALK_S, c.as_mut(), true)?;
            traces.push((name.to_string(), o.trace));
        }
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
            markers: vec![],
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
            markers: vec![],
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
            markers: vec![],
            ..Default::default()
        };
        files.extend(plot::figure(&out.join("fig_hills"), &[path, roll, slope])?);
        s += "![hills](fig_hills.png)\n\n";
    }
    Ok(s)
}

/// The policy a report walks, and the line that names it in `report.md`.
#[derive(Debug, Clone, Copy)]
pub struct NamedPolicy<'a> {
    /// The policy.
    pub policy: &'a LinearPolicy,
    /// Where it came from (e.g. [`crate::policy::describe`]).
    pub name: &'a str,
}

/// Walks the policy, the PID baseline and the open loop, draws Figs. 4–8 into `out` and
/// writes `out/report.md` with the metrics table beside the paper's claims, each claim
/// judged over one 10 s walk per seed of `claim_seeds` (the figures walk seed 1).
pub fn report(
    setup: &Setup,
    named: NamedPolicy,
    pid: &PidConfig,
    out: &Path,
    run_dir: Option<&Path>,
    claim_seeds: &[u64],
    beyond: Option<&BeyondWalks>,
) -> Result<Report, ReportError> {
    let (policy, policy_name) = (named.policy, named.name);
    if claim_seeds.is_empty() {
        return Err(ReportError::NoSeeds);
    }
    std::fs::create_dir_all(out).map_err(|e| ReportError::Log(format!("cannot create {}: {e}", out.display())))?;
    let mut files = Vec::new();
    let pol = || PolicyController { policy: policy.clone() };
    let deg = f64::to_degrees;

    // Fig. 4: 0°, the policy; raw IMU vs estimate vs truth.
    let (_, t0) = walk(setup, TerrainKind::Plane, 0.0, &mut pol())?;
    let fig4 = [
        Panel {
            title: "Roll on a 0° slope (paper Fig. 4)".into(),
            x_label: "time (s)".into(),
            y_label: "roll (°)".into(),
            series: vec![
                Series {
                    faint: true,
                    ..line("raw IMU (accelerometer tilt; pale, off the scale at times)", &t0, 0, false, |s| {
                        deg(s.raw_imu_rad.0)
                    })
                },
                line("estimate (Mahony + leg odometry)", &t0, 1, false, |s| deg(s.est_euler.roll_rad)),
                line("truth", &t0, 2, true, |s| deg(s.true_euler.roll_rad)),
            ],
            markers: vec![],
            ..Default::default()
        },
        Panel {
            title: "Pitch on a 0° slope (paper Fig. 4)".into(),
            x_label: "time (s)".into(),
            y_label: "pitch (°, nose down +)".into(),
            series: vec![
                Series {
                    faint: true,
                    ..line("raw IMU (accelerometer tilt; pale, off the scale at times)", &t0, 0, false, |s| {
                        deg(s.raw_imu_rad.1)
                    })
                },
                line("estimate (Mahony + leg odometry)", &t0, 1, false, |s| deg(s.est_euler.pitch_rad)),
                line("truth", &t0, 2, true, |s| deg(s.true_euler.pitch_rad)),
            ],
            markers: vec![],
            ..Default::default()
        },
    ];
    files.extend(plot::figure(&out.join("fig4_attitude_0deg"), &fig4)?);

    // The walks: policy, PID and open loop on 5° and 11°; policy and PID on the ramp.
    let three = |terrain, slope| -> Result<Vec<(Metrics, Vec<StepInfo>)>, ReportError> {
        Ok(vec![
            walk(setup, terrain, slope, &mut pol())?,
            walk(setup, terrain, slope, &mut Pid::new(pid.clone()))?,
            walk(setup, terrain, slope, &mut OpenLoop)?,
        ])
    };
    let w5 = three(TerrainKind::Plane, 5.0)?;
    let w11 = three(TerrainKind::Plane, 11.0)?;
    let ramp = vec![
        walk(setup, TerrainKind::Ramp, 11.0, &mut pol())?,
        walk(setup, TerrainKind::Ramp, 11.0, &mut Pid::new(pid.clone()))?,
    ];
    let first_second = Some((eval::WARMUP_S, " first second: not in the metrics".to_string()));
    for (walks, fig, title) in [
        (&w5, "fig5_attitude_5deg", "a 5° slope (paper Fig. 5)"),
        (&ramp, "fig6_attitude_11deg_ramp", "the 11° ramp: run-up, incline, crest (paper Fig. 6)"),
    ] {
        let (tp, tq) = (&walks[0].1, &walks[1].1);
        let panels = [
            Panel {
                title: format!("Roll on {title}"),
                x_label: "time (s)".into(),
                y_label: "roll (°)".into(),
                series: vec![
                    line("ARS policy", tp, 0, false, |s| deg(s.true_euler.roll_rad)),
                    line("PID", tq, 1, false, |s| deg(s.true_euler.roll_rad)),
                    line("slope under the body (truth)", tp, 2, true, |s| deg(s.true_slope_rad.0)),
                ],
                markers: vec![],
                shade_until: first_second.clone(),
                ..Default::default()
            },
            Panel {
                title: format!("Pitch on {title}"),
                x_label: "time (s)".into(),
                y_label: "pitch (°, nose down +)".into(),
                series: vec![
                    line("ARS policy", tp, 0, false, |s| deg(s.true_euler.pitch_rad)),
                    line("PID", tq, 1, false, |s| deg(s.true_euler.pitch_rad)),
                    line("slope under the body (truth)", tp, 2, true, |s| deg(s.true_slope_rad.1)),
                ],
                markers: vec![],
                shade_until: first_second.clone(),
                ..Default::default()
            },
        ];
        files.extend(plot::figure(&out.join(fig), &panels)?);
    }
    for (walks, slope, fig, n) in [(&w5, 5.0, "fig7_distance_5deg", 7), (&w11, 11.0, "fig8_distance_11deg", 8)] {
        let series = walks
            .iter()
            .zip(["ARS policy", "PID", "open loop"])
            .enumerate()
            .map(|(k, ((_, t), label))| {
                let start = t.first().map(|s| s.body.position_m).unwrap_or_default();
                line(label, t, k, false, move |s| (s.body.position_m - start).x)
            })
            .collect();
        let panel = Panel {
            title: format!("Distance of the centre of mass on a {slope}° slope (paper Fig. {n})"),
            x_label: "time (s)".into(),
            y_label: "forward distance, horizontal (m)".into(),
            series,
            markers: vec![],
            ..Default::default()
        };
        files.extend(plot::figure(&out.join(fig), &[panel])?);
    }
    let rise = match run_dir {
        Some(dir) => Some(reward_rise(dir)?),
        None => None,
    };
    // The claims over `claim_seeds`: one 10 s walk is chaotic enough that its largest
    // deviation moves by a degree with the seed, so a comparison of two controllers needs
    // many walks. (Seed 1's walks repeat the figures' walks exactly; walking them again
    // keeps this simple.)
    let seeds = |slope: f64| -> Result<[Vec<Metrics>; 2], ReportError> {
        let jobs: Vec<(bool, u64)> = claim_seeds.iter().flat_map(|&seed| [(true, seed), (false, seed)]).collect();
        let walks = jobs
            .par_iter()
            .map(|&(is_policy, seed)| {
                let mut c: Box<dyn Controller> =
                    if is_policy { Box::new(pol()) } else { Box::new(Pid::new(pid.clone())) };
                Ok(walk_seeded(setup, TerrainKind::Plane, slope, c.as_mut(), seed)?.0)
            })
            .collect::<Result<Vec<Metrics>, ReportError>>()?;
        let (mut p, mut q) = (Vec::new(), Vec::new());
        for (m, &(is_policy, _)) in walks.into_iter().zip(&jobs) {
            if is_policy { p.push(m) } else { q.push(m) }
        }
        Ok([p, q])
    };
    let [p5, q5] = seeds(5.0)?;
    let [p11, q11] = seeds(11.0)?;
    let claims = claims_table(&p5, &q5, &p11, &q11, rise);
    let mut rows = Vec::new();
    for (walks, label) in [(&w5, "5° plane"), (&w11, "11° plane"), (&ramp, "11° ramp")] {
        for (m, _) in walks.iter() {
            rows.push((label.to_string(), m.clone()));
        }
    }
    if let Some(dir) = run_dir {
        let [png, svg] = reward_curve(dir)?;
        for (src, name) in [(png, "fig3_reward.png"), (svg, "fig3_reward.svg")] {
            let dst = out.join(name);
            std::fs::copy(&src, &dst).map_err(|e| ReportError::Log(format!("cannot copy {}: {e}", src.display())))?;
            files.push(dst);
        }
    }
    let section = match beyond {
        Some(w) => beyond_the_paper(setup, policy, pid, out, w, &mut files)?,
        None => String::new(),
    };
    let md = markdown(policy_name, &claims, &section, &rows, &files, out, claim_seeds);
    let md_path = out.join("report.md");
    crate::io::write_atomic(&md_path, md.as_bytes())?;
    files.push(md_path);
    Ok(Report { files, rows })
}

/// (first, best, iteration of the best) evaluation reward of the run in `run_dir`.
pub fn reward_rise(run_dir: &Path) -> Result<(f64, f64, usize), ReportError> {
    let log = read_log(run_dir)?;
    let first = log.mean[0].1;
    let (it, best) = log.mean.iter().fold((0.0, f64::NEG_INFINITY), |b, &p| if p.1 > b.1 { p } else { b });
    Ok((first, best, it as usize))
}

/// The paper's claims (and the targets) beside what the policy and the PID did,
/// each over the same seeds' walks: a limit must hold in every walk (the worst is shown,
/// with how many walks are within it), drift, speed and reward are means, and "better"
/// compares the means over the same seeds (with the paired difference and its standard
/// error, and how many seeds each wins).
fn claims_table(
    p5: &[Metrics],
    q5: &[Metrics],
    p11: &[Metrics],
    q11: &[Metrics],
    rise: Option<(f64, f64, usize)>,
) -> String {
    let yes = |ok: bool| if ok { "yes" } else { "**no**" };
    let n = p5.len();
    let mean = |ms: &[Metrics], f: &dyn Fn(&Metrics) -> f64| ms.iter().map(f).sum::<f64>() / ms.len().max(1) as f64;
    let worst = |ms: &[Metrics], f: &dyn Fn(&Metrics) -> f64| ms.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let count = |ms: &[Metrics], ok: &dyn Fn(&Metrics) -> bool| ms.iter().filter(|m| ok(m)).count();
    let roll = |m: &Metrics| m.max_roll_dev_deg;
    let pitch = |m: &Metrics| m.max_pitch_dev_deg;
    let dev = Metrics::largest_dev_deg;
    let drift = Metrics::drift_pct;
    let dist = |m: &Metrics| m.distance_m;
    let speed = |m: &Metrics| m.speed_mps;
    let reward = |m: &Metrics| m.total_reward;
    let all_walked = |ms: &[Metrics]| ms.iter().all(Metrics::completed);
    let mut s =
        String::from("| claim | paper / target | ARS policy | PID | met by the policy |\n|---|---|---|---|---|\n");
    for (p, q, slope, limit) in [(p5, q5, 5, 2.0), (p11, q11, 11, 3.5)] {
        let within = |m: &Metrics| m.completed() && dev(m) <= limit;
        s += &format!(
            "| max roll / pitch deviation, {slope}° up (worst of {n}; walks within) | within {limit}° | {:.2}° / {:.2}°; {}/{n} | {:.2}° / {:.2}°; {}/{n} | {} |\n",
            worst(p, &roll),
            worst(p, &pitch),
            count(p, &within),
            worst(q, &roll),
            worst(q, &pitch),
            count(q, &within),
            yes(count(p, &within) == n)
        );
    }
    for (p, q, slope) in [(p5, q5, 5), (p11, q11, 11)] {
        let straight = |m: &Metrics| m.completed() && drift(m) < 5.0;
        s += &format!(
            "| straight: lateral drift, {slope}° up (worst of {n}) | < 5% of the distance | {:.1}% of {:.2} m | {:.1}% of {:.2} m | {} |\n",
            worst(p, &drift),
            mean(p, &dist),
            worst(q, &drift),
            mean(q, &dist),
            yes(count(p, &straight) == n)
        );
    }
    s += &format!(
        "| forward speed, 11° up (mean of {n}) | ≥ 0.2 m/s | {:.3} m/s | {:.3} m/s | {} |\n",
        mean(p11, &speed),
        mean(q11, &speed),
        yes(all_walked(p11) && p11.iter().all(|m| m.speed_mps >= 0.2))
    );
    for (p, q, slope) in [(p5, q5, 5), (p11, q11, 11)] {
        let lower = p.iter().zip(q).filter(|(a, b)| dev(a) < dev(b)).count();
        s += &format!(
            "| ARS better than PID, {slope}° up: largest deviation; walk reward (means of {n}; seeds with the lower deviation) | lower; higher | {:.2}°; {:.1}; {lower}/{n} | {:.2}°; {:.1}; {}/{n} | {} |\n",
            mean(p, &dev),
            mean(p, &reward),
            mean(q, &dev),
            mean(q, &reward),
            n - lower,
            yes(all_walked(p) && mean(p, &dev) < mean(q, &dev) && mean(p, &reward) > mean(q, &reward))
        );
        s += &format!(
            "| ARS − PID, {slope}° up: largest deviation; walk reward (mean paired difference ± s.e. over {n} seeds) | < 0; > 0 | {}°; {} | – | – |\n",
            paired(p, q, &dev, 2),
            paired(p, q, &reward, 1)
        );
    }
    match rise {
        Some((first, best, it)) => {
            let pct = 100.0 * (best - first) / first.abs().max(1e-9);
            s += &format!(
                "| evaluation reward during training | up by more than 70% | {first:.1} → {best:.1} (first reached at iteration {it}): {pct:+.0}% | – | {} |\n",
                yes(pct > 70.0)
            );
        }
        None => {
            s += "| evaluation reward during training | up by more than 70% | (no run given: `--run DIR`) | – | – |\n"
        }
    }
    s
}

/// The mean of `f(a) − f(b)` over the pairs of `p` and `q` (by seed) ± its standard error
/// (omitted for a single pair), with `digits` decimals.
fn paired(p: &[Metrics], q: &[Metrics], f: &dyn Fn(&Metrics) -> f64, digits: usize) -> String {
    let d: Vec<f64> = p.iter().zip(q).map(|(a, b)| f(a) - f(b)).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n.max(1.0);
    if d.len() < 2 {
        return format!("{mean:+.digits$}");
    }
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    format!("{mean:+.digits$} ± {:.digits$}", (var / n).sqrt())
}

fn markdown(
    policy_name: &str,
    claims: &str,
    beyond: &str,
    rows: &[(String, Metrics)],
    files: &[PathBuf],
    out: &Path,
    seeds: &[u64],
) -> String {
    let mut s = String::from("# spotdog report\n\n");
    s += &format!("The policy walked: {policy_name}.\n\n");
    s += "## The paper's claims\n\n";
    s += claims;
    s += &format!(
        "\nEach claim is judged over {} 10 s walks per slope and controller (sensor seeds {}; the figures and the table below walk seed 1). A deviation is the largest over seconds 1–10 of a walk; a limit is met when every walk is within it; 'better' needs both a lower mean largest deviation and a higher mean reward; ± is one standard error of the mean paired difference.\n\n## Every walk\n\n",
        seeds.len(),
        seeds_label(seeds)
    );
    s += "All walks are 10 s with the default sensor noise (seed 1); metrics after the first second.\n\n";
    s += "| terrain | controller | outcome | distance (m) | speed (m/s) | lateral drift (m) | yaw drift (°) | max roll dev (°) | max pitch dev (°) | rms roll / pitch dev (°) |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (t, m) in rows {
        s += &format!(
            "| {t} | {} | {} | {:.2} | {:.3} | {:+.3} | {:+.1} | {:.2} | {:.2} | {:.2} / {:.2} |\n",
            m.controller,
            m.outcome,
            m.distance_m,
            m.speed_mps,
            m.lateral_drift_m,
            m.yaw_drift_deg,
            m.max_roll_dev_deg,
            m.max_pitch_dev_deg,
            m.rms_roll_dev_deg,
            m.rms_pitch_dev_deg
        );
    }
    s += "\n";
    s += beyond;
    s += "## Figures\n\n";
    let in_section = |f: &&PathBuf| beyond.contains(&*f.file_name().unwrap_or_default().to_string_lossy());
    for f in files.iter().filter(|f| f.extension().is_some_and(|e| e == "png")).filter(|f| !in_section(f)) {
        let rel = f.strip_prefix(out).unwrap_or(f);
        s += &format!("![{}]({})\n\n", rel.display(), rel.display());
    }
    s
}

/// Summarises the sweep in `sweep_dir` (its `summary.json`, written by `spotdog sweep`)
/// into `out`: `report.md` with the per-recipe spread and the per-run claims, and a figure
/// of each run's largest deviations and walks passed (`fig_sweep.png`, `.svg`).
pub fn sweep_report(sweep_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    use crate::sweep::{self, RunResult};
    let path = sweep_dir.join(sweep::SUMMARY_JSON);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        ReportError::Sweep(format!(
            "cannot read {}: {e} (a sweep folder holds it once `spotdog sweep --out {}` has finished)",
            path.display(),
            sweep_dir.display()
        ))
    })?;
    let results: Vec<RunResult> = serde_json::from_str(&text)
        .map_err(|e| ReportError::Sweep(format!("{} is not a sweep summary: {e}", path.display())))?;
    if results.is_empty() {
        return Err(ReportError::Sweep(format!("{} lists no runs", path.display())));
    }
    std::fs::create_dir_all(out).map_err(|e| ReportError::Log(format!("cannot create {}: {e}", out.display())))?;
    let mut files = Vec::new();
    let seed_x = |r: &RunResult| r.seed as f64;
    let mut recipes: Vec<&str> = Vec::new();
    for r in &results {
        if !recipes.contains(&r.recipe.as_str()) {
            recipes.push(&r.recipe);
        }
    }
    let named = |what: &str, recipe: &str| {
        if recipes.len() == 1 { what.to_string() } else { format!("{what} ({recipe})") }
    };
    let mut dev = Vec::new();
    let mut passed = Vec::new();
    for (k, recipe) in recipes.iter().enumerate() {
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.recipe == *recipe).collect();
        let series = |name: String, color: usize, f: &dyn Fn(&RunResult) -> Option<f64>| Series {
            name,
            points: rs.iter().filter_map(|r| f(r).map(|y| (seed_x(r), y))).collect(),
            color,
            dashed: k > 0,
            faint: false,
        };
        let slope = |r: &RunResult, i: usize| r.judgement.policy.slopes.get(i).copied();
        dev.push(series(named("5° up", recipe), 0, &|r| slope(r, 0).map(|s| s.worst_dev_deg())));
        dev.push(series(named("11° up", recipe), 1, &|r| slope(r, 1).map(|s| s.worst_dev_deg())));
        dev.push(series(named("fine grid ≤ 7°", recipe), 2, &|r| sweep::fine_worst(&r.judgement).map(|f| f.0)));
        dev.push(series(named("fine grid 9–11°", recipe), 3, &|r| sweep::fine_worst(&r.judgement).map(|f| f.1)));
        let pct = |p: usize, n: usize| 100.0 * p as f64 / n.max(1) as f64;
        passed.push(series(named("5° within 2°", recipe), 0, &|r| slope(r, 0).map(|s| pct(s.within, s.walks))));
        passed.push(series(named("11° within 3.5°", recipe), 1, &|r| slope(r, 1).map(|s| pct(s.within, s.walks))));
        for (i, (what, g)) in [
            (
                "coarse grid",
                (|b: &crate::claims::Beyond| b.coarse) as fn(&crate::claims::Beyond) -> crate::claims::Passed,
            ),
            ("fine grid", |b| b.fine),
            ("hills", |b| b.hills),
        ]
        .into_iter()
        .enumerate()
        {
            passed.push(series(named(what, recipe), 2 + i, &|r| {
                r.judgement.beyond.as_ref().map(|b| pct(g(b).passed, g(b).walks))
            }));
        }
    }
    let seeds: Vec<f64> = results.iter().map(seed_x).collect();
    let (x0, x1) = (seeds.iter().copied().fold(f64::MAX, f64::min), seeds.iter().copied().fold(f64::MIN, f64::max));
    for (limit, color, name) in
        [(2.0, 0, "limit 2° (5° up)"), (3.5, 1, "limit 3.5° (11° up; grid ≤ 7°)"), (5.0, 3, "limit 5° (grid 9–11°)")]
    {
        dev.push(Series {
            name: name.into(),
            points: vec![(x0, limit), (x1, limit)],
            color,
            dashed: true,
            faint: false,
        });
    }
    let panels = [
        Panel {
            title: "Each run's shipped policy: the largest roll/pitch deviation (worst walk)".into(),
            x_label: "training seed".into(),
            y_label: "largest deviation (°)".into(),
            series: dev,
            integer_x: true,
            ..Default::default()
        },
        Panel {
            title: "Each run's shipped policy: walks within the limit, or passed".into(),
            x_label: "training seed".into(),
            y_label: "walks (%)".into(),
            series: passed,
            integer_x: true,
            ..Default::default()
        },
    ];
    files.extend(plot::figure(&out.join("fig_sweep"), &panels)?);
    let runs = results.len();
    let every = results.iter().filter(|r| r.judgement.meets_claims()).count();
    let md = format!(
        "# spotdog sweep report\n\nThe sweep in `{}`: {runs} runs, {every} of which ship a policy that meets every claim. Each run's shipped policy is judged on 10 s walks straight up 5° and 11° (sensor seeds of the sweep's `--claim-seeds`), beside the PID on the same walks, and on the walks beyond the paper (the coarse and fine slope × heading grids on sensor seed 1, hills 1–20).\n\n## Per recipe (mean ± standard deviation over the training seeds; the worst run in brackets)\n\n{}\n## Per run\n\n{}\n![sweep](fig_sweep.png)\n",
        sweep_dir.display(),
        sweep::recipe_table(&results),
        sweep::runs_table(&results)
    );
    let md_path = out.join("report.md");
    crate::io::write_atomic(&md_path, md.as_bytes())?;
    files.push(md_path);
    Ok(files)
}
