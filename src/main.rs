//! The `spotdog` command line: parse, load, call the library, print.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand, ValueEnum};
use spotdog::cluster::Cluster;
use spotdog::config::Setup;
use spotdog::env::Scenario;
use spotdog::eval::{self, Controller, OpenLoop};
use spotdog::policy::{self, PolicyController};
use spotdog::sim::terrain::{MAX_SLOPE_DEG, TerrainKind};
use spotdog::train::{self, LogRow, TrainSummaryView};

/// `println!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! outln {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*), true) };
}

/// `print!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*), false) };
}

/// Train and evaluate a slope-adaptive trot gait for the Spot Dog quadruped.
#[derive(Debug, Parser)]
#[command(name = "spotdog", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train a policy with ARS over the staged curriculum of a run file.
    Train(TrainArgs),
    /// Walk the robot on a slope for a while and report how it went.
    Eval(EvalArgs),
    /// Redraw the reward curve of a run (RUN_DIR/reward.png and .svg).
    Plot {
        /// The run directory.
        run_dir: PathBuf,
    },
    /// Walk the policy, PID and open loop; draw the paper's figures and write a report.
    Report(ReportArgs),
    /// The built-in configs: `spotdog config dump --out DIR` writes them for editing.
    #[command(subcommand)]
    Config(ConfigCommand),
    /// Choose the policy to ship from a run: walk every iteration's policy (RUN/history/)
    /// on held-out sensor seeds and keep the steadiest one within the deviation limits.
    Select(SelectArgs),
    /// Write the on-board controller (estimator, policy, trot generator, IK) as a portable
    /// C99 library with an example program, for the real robot.
    Export(ExportArgs),
    /// Train a grid of runs (recipes from --set × seeds), each in its own run directory,
    /// judge each best policy on the results table's claims, and summarise per recipe.
    Sweep(SweepArgs),
}

#[derive(Debug, clap::Args)]
struct SweepArgs {
    /// The run file every recipe starts from (default: the built-in configs/train.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Training seeds: seeds and ranges, comma-separated (e.g. 1-8).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds)]
    seeds: Seeds,
    /// A key of the resolved config and the values to try, e.g. ars.step_size=0.01,0.02
    /// (repeat for a grid; keys as in a run directory's config.toml: ars.noise,
    /// sim.reward.w_pitch, robot.gait.frequency_hz, stage.1.iterations).
    #[arg(long = "set", value_name = "KEY=V1,V2,...", value_parser = spotdog::sweep::parse_set)]
    sets: Vec<spotdog::sweep::Override>,
    /// Override the total number of iterations of every run.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    iterations: Option<u64>,
    /// The sweep folder: OUT/<recipe>/seed-<seed>/ per run, OUT/summary.md and .csv
    /// (default: runs/sweep-<timestamp>). Runs already there are resumed.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Sensor seeds the claims are judged over (one 10 s walk per seed on 5° and 11°).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = spotdog::report::DEFAULT_CLAIM_SEEDS)]
    claim_seeds: Seeds,
    /// Worker threads (per rank under MPI; default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
}

#[derive(Debug, clap::Args)]
struct ExportArgs {
    /// The policy to export (default: the shipped policies/spotdog.toml).
    #[arg(long, value_name = "FILE")]
    policy: Option<PathBuf>,
    /// A run file naming the robot and sim configs (default: the built-in configs/): the
    /// geometry, gait, estimator and calibration come from it.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The folder to write (new, empty, or an earlier export, which is replaced).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Debug, Subcommand)]
enum ConfigCommand {
    /// Write the built-in train.toml, robot.toml, sim.toml, pid.toml and smoke.toml into
    /// a folder (refusing to overwrite), to edit and pass to `train --config`.
    Dump {
        /// The folder to write into (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
struct SelectArgs {
    /// The run directory (its config.toml and history/).
    #[arg(long, value_name = "DIR")]
    run: PathBuf,
    /// Slopes to walk straight up (degrees, comma-separated).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_slope, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [5.0, 11.0])]
    slopes: Vec<f64>,
    /// Largest max(roll, pitch) deviation allowed on each slope, worst over the seeds
    /// (degrees, one per slope; the paper's 2° on 5° and 3.5° on 11°).
    #[arg(long, value_name = "DEG,DEG,...", value_delimiter = ',', default_values_t = [2.0, 3.5])]
    limits: Vec<f64>,
    /// Sensor-noise seeds, one walk each per slope: seeds and ranges, comma-separated
    /// (keep them apart from the seeds you report on: `spotdog report` and the results
    /// tables use 1-20 and 1-40).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = "101-110")]
    seeds: Seeds,
    /// How long each walk is (seconds; metrics from second 1).
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: f64,
    /// Consider iterations from this one on.
    #[arg(long, default_value_t = 0)]
    from: usize,
    /// Consider iterations up to this one (default: the last).
    #[arg(long)]
    to: Option<usize>,
    /// Also require, of a candidate within the limits, every walk of the slope × heading
    /// grid (−11, −7, −3, 3, 7, 11° × 0, 45, 90, 135, 180°, the first of --seeds) and a walk
    /// on hills per seed of --seeds to pass (complete, ≥ 1 m forward, heading within 20°).
    #[arg(long)]
    any_heading: bool,
    /// Where to write the chosen policy (default: RUN/policy_selected.toml).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
}

#[derive(Debug, clap::Args)]
struct ReportArgs {
    /// The policy to report on (default: the run's policy_best.toml with --run, else the
    /// shipped policies/spotdog.toml).
    #[arg(long, value_name = "FILE")]
    policy: Option<PathBuf>,
    /// A run directory: its reward curve goes in the report too.
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    /// Where to write the figures and report.md.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// PID gains (default: the built-in configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pid: Option<PathBuf>,
    /// A run file naming the robot and sim configs (default: the built-in configs/).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Sensor-noise seeds the claims are judged over, one 10 s walk per seed, slope and
    /// controller: seeds and ranges, comma-separated (e.g. 1-40 or 101-120).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = spotdog::report::DEFAULT_CLAIM_SEEDS)]
    seeds: Seeds,
    /// Only the paper's figures and claims: skip the slope × heading grids and the hills
    /// walks (about 600 more 10 s walks).
    #[arg(long)]
    paper_only: bool,
}

/// A list of sensor seeds from the command line (`1-20`, `101,103,110-115`).
#[derive(Debug, Clone)]
struct Seeds(Vec<u64>);

fn parse_seeds(s: &str) -> Result<Seeds, String> {
    spotdog::report::parse_seeds(s).map(Seeds)
}

#[derive(Debug, clap::Args)]
struct TrainArgs {
    /// The run file (robot, sim, ARS and curriculum; default: the built-in
    /// configs/train.toml, which `spotdog config dump` writes out for editing).
    #[arg(long, conflicts_with = "resume")]
    config: Option<PathBuf>,
    /// The run directory to create (default: runs/<timestamp>).
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Continue the run in this directory; it ends bit-identical to an uninterrupted run.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Override the seed of the run file.
    #[arg(long, conflicts_with = "resume")]
    seed: Option<u64>,
    /// Worker threads for the rollouts (default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    threads: Option<u64>,
    /// Override the total number of iterations (the curriculum is cut or its last stage
    /// extended).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    iterations: Option<u64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ControllerArg {
    /// The fixed nominal trot (zero action).
    OpenLoop,
    /// A trained linear policy (`--policy FILE`, or the shipped one).
    Policy,
    /// The PID posture baseline (gains in configs/pid.toml, or `--pid FILE`).
    Pid,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TerrainArg {
    /// One incline of the given slope and heading.
    Plane,
    /// Flat run-up, incline, crest and plateau (paper Fig. 6).
    Ramp,
    /// Smooth random hills (seeded by --seed; shape in the sim config's [terrain.hills])
    /// on top of the incline of --slope and --heading.
    Hills,
}

#[derive(Debug, clap::Args)]
struct EvalArgs {
    /// Slope of the incline (degrees; negative walks downhill), within ±45.
    #[arg(long, default_value_t = 0.0, value_parser = parse_slope, allow_negative_numbers = true)]
    slope: f64,
    /// Walking direction relative to the uphill fall line (degrees): 0 straight up, 90
    /// across with the uphill side on the right, 180 straight down.
    #[arg(long, default_value_t = 0.0, value_parser = parse_heading, allow_negative_numbers = true)]
    heading: f64,
    /// Terrain shape.
    #[arg(long, value_enum, default_value_t = TerrainArg::Plane)]
    terrain: TerrainArg,
    /// How long to walk (seconds, more than 0 and at most 3600).
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds, allow_negative_numbers = true)]
    seconds: f64,
    /// What chooses the actions (default: `policy`, the shipped one unless --policy;
    /// with --grid, all three unless this names one).
    #[arg(long, value_enum)]
    controller: Option<ControllerArg>,
    /// A trained policy file (policy_best.toml of a run; default: the shipped
    /// policies/spotdog.toml, built in).
    #[arg(long, value_name = "FILE")]
    policy: Option<PathBuf>,
    /// Walk with an exported controller instead: PROGRAM is the example program built
    /// from `spotdog export` (`make` in the export folder), driven over its line protocol
    /// at the physics rate.
    #[arg(long, value_name = "PROGRAM", conflicts_with_all = ["controller", "policy", "grid"])]
    onboard: Option<PathBuf>,
    /// PID gains for `--controller pid` (default: the built-in configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pid: Option<PathBuf>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A run file naming the robot and sim configs (default: the built-in configs/).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print exactly one JSON object with the metrics instead of the summary.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per control step to this file.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// Draw the walk (side and top view of the body and linkages) as an animated GIF.
    #[arg(long, value_name = "FILE.gif")]
    animate: Option<PathBuf>,
    /// Walk a grid of slopes × headings with the policy, PID and open loop,
    /// in parallel; print a table and write grid.csv and grid.json to --out.
    #[arg(long, conflicts_with_all = ["trace", "animate"])]
    grid: bool,
    /// Slopes of the grid (degrees, comma-separated, e.g. `--grid-slopes -11,0,11`;
    /// default -15 to 15 by 2).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_slope, value_delimiter = ',', allow_hyphen_values = true, requires = "grid")]
    grid_slopes: Vec<f64>,
    /// Headings of the grid (degrees, comma-separated; default 0,45,90,180).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_heading, value_delimiter = ',', allow_negative_numbers = true, requires = "grid")]
    grid_headings: Vec<f64>,
    /// Sensor seeds of the grid (on hills also the field's seed), each cell walked with
    /// each: seeds and ranges, comma-separated, e.g. 1-20 (default: --seed).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, requires = "grid")]
    grid_seeds: Option<Seeds>,
    /// Conditions to walk the grid under (comma-separated, or `all`): nominal, imu-x2,
    /// friction-0.5, friction-1.0, payload+20%, torque-20%, push-5N (default: nominal).
    #[arg(long, value_name = "NAME,NAME,...", value_delimiter = ',', requires = "grid")]
    conditions: Vec<String>,
    /// Folder for the grid's CSV and JSON.
    #[arg(long, value_name = "DIR", default_value = "grid", requires = "grid")]
    out: PathBuf,
}

fn finite(s: &str, what: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number; {what}"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite number; {what}"));
    }
    Ok(v)
}

fn parse_slope(s: &str) -> Result<f64, String> {
    let what = format!("the slope must be between -{MAX_SLOPE_DEG} and {MAX_SLOPE_DEG} degrees");
    let v = finite(s, &what)?;
    if v.abs() > MAX_SLOPE_DEG {
        return Err(format!("{v}° is too steep: {what}"));
    }
    Ok(v)
}

fn parse_heading(s: &str) -> Result<f64, String> {
    let what = "the heading is an angle in degrees between -360 and 360, e.g. 0, 45, 90 or 180";
    let v = finite(s, what)?;
    if !(-360.0..=360.0).contains(&v) {
        return Err(format!("{v}°: {what}"));
    }
    Ok(v)
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    let what = "the duration must be more than 0 and at most 3600 seconds";
    let v = finite(s, what)?;
    if !(v > 0.0 && v <= 3600.0) {
        return Err(format!("{v} s: {what}"));
    }
    Ok(v)
}

fn run_report(args: &ReportArgs) -> Result<(), String> {
    let setup = match &args.config {
        Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
        None => Setup::builtin(),
    };
    let policy_path = match (&args.policy, &args.run) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(run)) => Some(spotdog::rundir::RunDir::new(run).best()),
        (None, None) => None,
    };
    let (policy, prov) = policy::load_or_shipped(policy_path.as_deref()).map_err(|e| e.to_string())?;
    let policy_name = policy::describe(policy_path.as_deref(), &policy, &prov);
    let pid = match &args.pid {
        Some(path) => spotdog::pid::PidConfig::load(path).map_err(|e| e.to_string())?,
        None => spotdog::pid::PidConfig::builtin(),
    };
    let beyond = spotdog::report::BeyondWalks::default();
    let beyond = (!args.paper_only).then_some(&beyond);
    let r = spotdog::report::report(
        &setup,
        spotdog::report::NamedPolicy { policy: &policy, name: &policy_name },
        &pid,
        &args.out,
        args.run.as_deref(),
        &args.seeds.0,
        beyond,
    )
    .map_err(|e| e.to_string())?;
    for f in &r.files {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

/// `spotdog config dump`: the built-in configs as files, never over an existing one.
fn run_config_dump(out: &Path) -> Result<(), String> {
    let files = [
        ("train.toml", spotdog::config::DEFAULT_TRAIN_TOML),
        ("robot.toml", spotdog::config::DEFAULT_ROBOT_TOML),
        ("sim.toml", spotdog::config::DEFAULT_SIM_TOML),
        ("pid.toml", spotdog::pid::DEFAULT_PID_TOML),
        ("smoke.toml", spotdog::config::DEFAULT_SMOKE_TOML),
    ];
    if let Some((name, _)) = files.iter().find(|(name, _)| out.join(name).exists()) {
        return Err(format!(
            "{} already exists: nothing written; choose an empty folder for --out",
            out.join(name).display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    for (name, text) in files {
        spotdog::io::write_atomic(&out.join(name), text.as_bytes()).map_err(|e| e.to_string())?;
        outln!("wrote {}", out.join(name).display());
    }
    outln!(
        "train from them with `spotdog train --config {}` (robot.toml and sim.toml are found beside it)",
        out.join("train.toml").display()
    );
    Ok(())
}

fn load_pid(path: Option<&Path>) -> Result<spotdog::pid::PidConfig, String> {
    match path {
        Some(path) => spotdog::pid::PidConfig::load(path).map_err(|e| e.to_string()),
        None => Ok(spotdog::pid::PidConfig::builtin()),
    }
}

/// `--conditions`: names of [`Condition::ALL`], or `all`; nominal when none are given.
fn parse_conditions(names: &[String]) -> Result<Vec<spotdog::grid::Condition>, String> {
    use spotdog::grid::Condition;
    if names.is_empty() {
        return Ok(vec![Condition::Nominal]);
    }
    if names.iter().any(|n| n == "all") {
        return Ok(Condition::ALL.to_vec());
    }
    names.iter().map(|n| Condition::parse(n.trim()).map_err(|e| format!("--conditions: {e}, or `all`"))).collect()
}

fn run_grid(args: &EvalArgs, setup: &Setup) -> Result<(), String> {
    use spotdog::grid::{self, ControllerFactory};
    let slopes = if args.grid_slopes.is_empty() { grid::default_slopes_deg() } else { args.grid_slopes.clone() };
    let headings =
        if args.grid_headings.is_empty() { grid::default_headings_deg() } else { args.grid_headings.clone() };
    let conditions = parse_conditions(&args.conditions)?;
    let terrain = match args.terrain {
        TerrainArg::Plane => TerrainKind::Plane,
        TerrainArg::Hills => TerrainKind::Hills,
        TerrainArg::Ramp => {
            return Err("--grid walks a plane or hills (--terrain plane or hills); walk the ramp without --grid".into());
        }
    };
    let seeds = args.grid_seeds.as_ref().map_or_else(|| vec![args.seed], |s| s.0.clone());
    // With --controller, only that one; otherwise the policy, the PID and the open loop.
    let wanted = |c: ControllerArg| args.controller.is_none_or(|k| k == c);
    let mut controllers: Vec<(String, ControllerFactory)> = Vec::new();
    if wanted(ControllerArg::Policy) {
        let (policy, _) = policy::load_or_shipped(args.policy.as_deref()).map_err(|e| e.to_string())?;
        controllers.push(("policy".into(), Box::new(move || Box::new(PolicyController { policy: policy.clone() }))));
    }
    if wanted(ControllerArg::Pid) {
        let pid = load_pid(args.pid.as_deref())?;
        controllers.push(("pid".into(), Box::new(move || Box::new(spotdog::pid::Pid::new(pid.clone())))));
    }
    if wanted(ControllerArg::OpenLoop) {
        controllers.push(("open-loop".into(), Box::new(|| Box::new(OpenLoop))));
    }
    let started = std::time::Instant::now();
    let walks = grid::Grid {
        controllers: &controllers,
        conditions: &conditions,
        slopes_deg: &slopes,
        headings_deg: &headings,
        seconds: args.seconds,
        seeds: &seeds,
        terrain,
    };
    let cells = grid::run(&setup.robot, &setup.sim, &walks).map_err(|e| format!("cannot build the robot: {e}"))?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let csv = grid::csv(&cells).map_err(|e| format!("cannot format the grid: {e}"))?;
    spotdog::io::write_atomic(&args.out.join("grid.csv"), &csv).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&cells).map_err(|e| format!("cannot format the grid: {e}"))?;
    spotdog::io::write_atomic(&args.out.join("grid.json"), json.as_bytes()).map_err(|e| e.to_string())?;
    let table = grid::text_table(&cells, &slopes, &headings);
    spotdog::io::write_atomic(&args.out.join("grid.txt"), table.as_bytes()).map_err(|e| e.to_string())?;
    out!("{table}");
    outln!(
        "{} walks of {:.0} s in {:.1} s; written {}/grid.txt, grid.csv, grid.json",
        cells.len(),
        args.seconds,
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn run_eval(args: &EvalArgs) -> Result<(), String> {
    let setup = match &args.config {
        Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
        None => Setup::builtin(),
    };
    if args.grid {
        return run_grid(args, &setup);
    }
    let scenario = Scenario {
        terrain: match args.terrain {
            TerrainArg::Plane => TerrainKind::Plane,
            TerrainArg::Ramp => TerrainKind::Ramp,
            TerrainArg::Hills => TerrainKind::Hills,
        },
        slope_rad: args.slope.to_radians(),
        heading_rad: args.heading.to_radians(),
        seed: args.seed,
    };
    if let Some(program) = &args.onboard {
        let mut controller = spotdog::onboard::ExternalProgram::spawn(program).map_err(|e| e.to_string())?;
        let name = format!("onboard {}", program.display());
        let outcome = eval::evaluate_onboard(
            &setup.robot,
            &setup.sim,
            scenario,
            args.seconds,
            &name,
            &mut controller,
            args.trace.is_some() || args.animate.is_some(),
        )
        .map_err(|e| e.to_string())?;
        return finish_eval(args, &setup, scenario, &outcome);
    }
    let kind = args.controller.unwrap_or(ControllerArg::Policy);
    let mut controller: Box<dyn Controller> = match kind {
        ControllerArg::OpenLoop => Box::new(OpenLoop),
        ControllerArg::Policy => {
            let (policy, _) = policy::load_or_shipped(args.policy.as_deref()).map_err(|e| e.to_string())?;
            Box::new(PolicyController { policy })
        }
        ControllerArg::Pid => Box::new(spotdog::pid::Pid::new(load_pid(args.pid.as_deref())?)),
    };
    let keep_trace = args.trace.is_some() || args.animate.is_some();
    let outcome = eval::evaluate(&setup.robot, &setup.sim, scenario, args.seconds, controller.as_mut(), keep_trace)
        .map_err(|e| format!("cannot build the robot: {e}"))?;
    finish_eval(args, &setup, scenario, &outcome)
}

fn run_export(args: &ExportArgs) -> Result<(), String> {
    let setup = match &args.config {
        Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
        None => Setup::builtin(),
    };
    let (policy, provenance) = policy::load_or_shipped(args.policy.as_deref()).map_err(|e| e.to_string())?;
    let source = match &args.policy {
        Some(p) => format!("{}", p.display()),
        None => "the shipped policies/spotdog.toml".to_string(),
    };
    let done = spotdog::export::export(&setup, &policy, &provenance, &source, &args.out).map_err(|e| e.to_string())?;
    outln!(
        "spotdog export: {} -> {} (policy hash {}, config hash {})",
        source,
        done.dir.display(),
        done.policy_hash,
        done.config_hash
    );
    outln!("  wrote {}", spotdog::export::FILES.join(", "));
    if let Some(trained) = &done.trained_config_hash {
        outln!(
            "  note: the policy was trained under config hash {trained}, not this config's {}: check that the robot, gait and estimator are the ones it was trained with",
            done.config_hash
        );
    }
    outln!(
        "  build and try it: make -C {dir} && spotdog eval --slope 11 --onboard {dir}/spotdog_example",
        dir = done.dir.display()
    );
    Ok(())
}

fn finish_eval(args: &EvalArgs, setup: &Setup, scenario: Scenario, outcome: &eval::Outcome) -> Result<(), String> {
    if let Some(path) = &args.trace {
        let bytes = eval::trace_csv(&outcome.trace).map_err(|e| format!("cannot format the trace: {e}"))?;
        spotdog::io::write_atomic(path, &bytes).map_err(|e| e.to_string())?;
    }
    if let Some(path) = &args.animate {
        let terrain = spotdog::sim::terrain::Terrain::new(
            scenario.terrain,
            scenario.slope_rad,
            scenario.heading_rad,
            scenario.seed,
            &setup.sim.terrain,
        );
        spotdog::replay::animate(path, &setup.robot, &terrain, &outcome.trace).map_err(|e| e.to_string())?;
    }
    if args.json {
        let json = serde_json::to_string(&outcome.metrics).map_err(|e| format!("cannot format the metrics: {e}"))?;
        outln!("{json}");
    } else {
        outln!("{}", eval::summary(&outcome.metrics));
        if let Some(path) = &args.trace {
            outln!("  trace         {} ({} rows)", path.display(), outcome.trace.len());
        }
    }
    Ok(())
}

fn timestamp_dir() -> PathBuf {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm), UTC.
    let days = (secs / 86_400) as i64;
    let (z, rem) = (days + 719_468, secs % 86_400);
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    PathBuf::from(format!("runs/{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60))
}

/// The ranks of the MPI job this process is in (with the `mpi` feature), else this
/// process alone.
fn cluster() -> Result<Cluster, String> {
    #[cfg(feature = "mpi")]
    {
        Cluster::mpi().ok_or_else(|| "cannot initialise MPI".to_string())
    }
    #[cfg(not(feature = "mpi"))]
    {
        Ok(Cluster::local())
    }
}

/// Runs `f` on the cluster with `threads` worker threads (per rank); under MPI an error
/// on one rank ends the whole job, never a hang.
fn on_cluster(threads: Option<u64>, f: impl FnOnce(&Cluster) -> Result<ExitCode, String>) -> Result<ExitCode, String> {
    let cluster = cluster()?.with_pool(train_pool(threads)?);
    let result = f(&cluster);
    if let Err(e) = &result {
        cluster.abort_on_error(e);
    }
    result
}

fn train_pool(threads: Option<u64>) -> Result<rayon::ThreadPool, String> {
    let threads = threads
        .map(|t| t as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// A rank other than 0 of an MPI training job: takes rank 0's resolved config and walks
/// its share of every iteration; rank 0 owns the run directory and the terminal.
fn run_train_worker(cluster: &Cluster) -> Result<ExitCode, String> {
    let text: String = cluster.share(None);
    let setup: Setup =
        spotdog::config::from_toml_str(&text, Path::new("the config rank 0 resolved")).map_err(|e| e.to_string())?;
    let never = AtomicBool::new(false);
    train::run_on(&setup, Path::new(""), &never, &mut |_, _| {}, cluster).map_err(|e| e.to_string())?;
    Ok(ExitCode::SUCCESS)
}

fn run_sweep(args: &SweepArgs, cluster: &Cluster) -> Result<(), String> {
    let root = cluster.is_root();
    // Rank 0 reads the config and names the folder; every rank builds the same recipes.
    let shared: Option<(String, String)> = if root {
        let base = match &args.config {
            Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
            None => Setup::builtin(),
        };
        let out = args.out.clone().unwrap_or_else(|| {
            let t = timestamp_dir();
            let name = t.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            PathBuf::from(format!("runs/sweep-{name}"))
        });
        Some((base.to_toml(), out.display().to_string()))
    } else {
        None
    };
    let (text, out) = cluster.share(shared);
    let out = PathBuf::from(out);
    let mut base: Setup =
        spotdog::config::from_toml_str(&text, Path::new("the sweep's base config")).map_err(|e| e.to_string())?;
    if let Some(n) = args.iterations {
        let mut t = base.settings();
        t.set_total_iterations(n as usize);
        base.set_settings(t);
    }
    let recipes = spotdog::sweep::recipes(&base, &args.sets).map_err(|e| e.to_string())?;
    let seeds = &args.seeds.0;
    if root {
        std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        outln!(
            "spotdog sweep: {} recipe{} × {} seed{} = {} runs -> {} ({} thread{}{})",
            recipes.len(),
            if recipes.len() == 1 { "" } else { "s" },
            seeds.len(),
            if seeds.len() == 1 { "" } else { "s" },
            recipes.len() * seeds.len(),
            out.display(),
            cluster.threads(),
            if cluster.threads() == 1 { "" } else { "s" },
            match cluster.size() {
                1 => String::new(),
                k => format!(" per rank, {k} MPI ranks"),
            }
        );
    }
    let on_done = |r: &Result<spotdog::sweep::RunResult, String>| match r {
        Ok(r) => outln!(
            "  {} seed {}: best eval {:.1} at iteration {}; 5° within 2° {}/{}, 11° within 3.5° {}/{}",
            r.recipe,
            r.seed,
            r.best_eval,
            r.best_iteration,
            r.claims.within_5deg,
            r.claims.walks,
            r.claims.within_11deg,
            r.claims.walks
        ),
        Err(e) => eprintln!("spotdog sweep: {e}"),
    };
    let results = spotdog::sweep::sweep(&recipes, seeds, &out, &args.claim_seeds.0, cluster, &on_done)
        .map_err(|e| e.to_string())?;
    if root {
        let [csv, md] =
            spotdog::sweep::write_summary(&out, &results, &args.claim_seeds.0).map_err(|e| e.to_string())?;
        outln!("{}", spotdog::sweep::recipe_table(&results));
        outln!("summary: {} and {}", md.display(), csv.display());
    }
    Ok(())
}

/// Trains; the exit code is 130 when Ctrl-C stopped the run early (after a checkpoint).
fn run_train(args: &TrainArgs, cluster: &Cluster) -> Result<ExitCode, String> {
    if !cluster.is_root() {
        return run_train_worker(cluster);
    }
    let (setup, dir) = match &args.resume {
        Some(dir) => {
            if !spotdog::rundir::RunDir::new(dir).holds_run() {
                return Err(format!(
                    "{} is not a run directory (it has no config.toml): --resume takes a folder that `spotdog train --out` made",
                    dir.display()
                ));
            }
            let mut setup = spotdog::config::Setup::load_resolved(&spotdog::rundir::RunDir::new(dir).config())
                .map_err(|e| e.to_string())?;
            if let Some(n) = args.iterations {
                let now = setup.settings().total_iterations();
                let n = n as usize;
                if n > now {
                    // A longer last stage: the iterations so far stay this run's.
                    setup = train::extend(&setup, dir, n).map_err(|e| e.to_string())?;
                    outln!(
                        "spotdog train: {} extended from {now} to {n} iterations (its last stage is longer)",
                        dir.display()
                    );
                } else if n < now {
                    return Err(format!(
                        "--iterations {n} would cut {} short (it has {now} iterations); a resumed run can only be extended",
                        dir.display()
                    ));
                }
            }
            (setup, dir.clone())
        }
        None => {
            let mut setup = match &args.config {
                Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
                None => Setup::builtin(),
            };
            let mut t = setup.settings();
            if let Some(seed) = args.seed {
                t.seed = seed;
            }
            if let Some(n) = args.iterations {
                t.set_total_iterations(n as usize);
            }
            setup.set_settings(t);
            let dir = args.out.clone().unwrap_or_else(timestamp_dir);
            train::start(&setup, &dir).map_err(|e| e.to_string())?;
            (setup, dir)
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second Ctrl-C after the first is the default handler's job: ignore errors
        // installing ours (e.g. in a test harness that already has one).
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\nspotdog: stopping after this iteration's checkpoint (Ctrl-C again to quit now)");
        });
    }
    let threads = cluster.threads();
    // The other ranks train on exactly this config.
    let _: String = cluster.share(Some(setup.to_toml()));
    let total = setup.settings().total_iterations();
    let ranks = match cluster.size() {
        1 => String::new(),
        k => format!(" per rank, {k} MPI ranks"),
    };
    outln!(
        "spotdog train: {} -> {} ({} iterations, N = {}, b = {}, {} steps, {} thread{}{ranks}, seed {}{})",
        match (&args.resume, &args.config) {
            (Some(dir), _) => dir.display().to_string(),
            (None, Some(file)) => file.display().to_string(),
            (None, None) => "built-in configs/train.toml".to_string(),
        },
        dir.display(),
        total,
        setup.ars.directions,
        setup.ars.top_directions,
        setup.ars.episode_steps,
        threads,
        if threads == 1 { "" } else { "s" },
        setup.seed,
        if setup.randomize.is_some() { ", randomised robot and ground" } else { "" }
    );
    let bar = std::io::stdout().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(total as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} it  {elapsed_precise} ETA {eta_precise}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let mut on_row = |r: &LogRow, v: &TrainSummaryView| {
        let msg = format!(
            "eval {:.1} (best {:.1} @ {}), {} falls, {:.2} m",
            r.eval_mean, v.best_eval, v.best_iteration, r.eval_falls, r.eval_distance_m
        );
        match &bar {
            Some(b) => {
                b.set_position(r.iteration as u64);
                b.set_message(msg);
            }
            None => outln!(
                "iteration {:>4}/{} [{}] rollouts {}  {msg}  {:.0} s",
                r.iteration,
                v.total,
                r.stage,
                if r.rollout_mean.is_nan() {
                    "   –  (the initial policy)".to_string()
                } else {
                    format!("{:.1}", r.rollout_mean)
                },
                r.elapsed_s
            ),
        }
    };
    let summary = train::run_on(&setup, &dir, &stop, &mut on_row, cluster).map_err(|e| e.to_string())?;
    if let Some(b) = &bar {
        if summary.interrupted { b.abandon() } else { b.finish() }
    }
    print_train_summary(&summary, &dir);
    if cluster.size() > 1 {
        let done = summary.log.last().map_or(0, |r| r.iteration) - summary.log.first().map_or(0, |r| r.iteration);
        outln!(
            "MPI: rank 0 of {} sent {} bytes of results to the other ranks ({} per iteration)",
            cluster.size(),
            cluster.sent_bytes(),
            cluster.sent_bytes() / done.max(1) as u64
        );
    }
    match spotdog::report::reward_curve(&dir) {
        Ok([png, _]) => outln!("reward curve: {}", png.display()),
        Err(e) => eprintln!("spotdog: {e}"),
    }
    Ok(if summary.interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
}

fn print_train_summary(s: &train::TrainSummary, dir: &Path) {
    let first = s.log.first();
    let best = s.log.iter().find(|r| r.iteration == s.best_iteration);
    let last = s.log.last();
    if let (Some(f), Some(b), Some(l)) = (first, best, last) {
        let gain = if f.eval_mean.abs() > 0.0 { 100.0 * (b.eval_mean - f.eval_mean) / f.eval_mean.abs() } else { 0.0 };
        outln!(
            "{} after {} iterations in {:.0} s: eval reward first {:.1}, best {:.1} (iteration {}, {:+.0}%), last {:.1}",
            if s.interrupted { "stopped" } else { "done" },
            l.iteration,
            l.elapsed_s,
            f.eval_mean,
            b.eval_mean,
            b.iteration,
            gain,
            l.eval_mean
        );
    }
    outln!("run directory: {} (policy_best.toml, policy_latest.toml, history/, log.csv, config.toml)", dir.display());
}

/// Writes to stdout; a closed pipe (`spotdog eval --json | head -c 100`) ends the program
/// quietly instead of panicking like `print!` does.
fn write_stdout(args: std::fmt::Arguments, newline: bool) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let written = out.write_fmt(args).and_then(|()| if newline { out.write_all(b"\n") } else { Ok(()) });
    if let Err(e) = written.and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("spotdog: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}

fn run_select(args: &SelectArgs) -> Result<(), String> {
    use spotdog::select;
    let config = spotdog::rundir::RunDir::new(&args.run).config();
    if !config.exists() {
        return Err(format!("{} is not a run directory: it has no config.toml", args.run.display()));
    }
    let setup = Setup::load_resolved(&config).map_err(|e| e.to_string())?;
    let spec = select::SelectSpec {
        slopes_deg: args.slopes.clone(),
        limits_deg: args.limits.clone(),
        seeds: args.seeds.0.clone(),
        seconds: args.seconds,
        max_drift_pct: 5.0,
        any_heading: args.any_heading.then(|| select::AnyHeading {
            slopes_deg: vec![-11.0, -7.0, -3.0, 3.0, 7.0, 11.0],
            headings_deg: vec![0.0, 45.0, 90.0, 135.0, 180.0],
            hills_seeds: args.seeds.0.clone(),
        }),
    };
    let candidates: Vec<_> = select::history(&args.run)
        .map_err(|e| e.to_string())?
        .into_iter()
        .filter(|(it, _)| *it >= args.from && args.to.is_none_or(|to| *it <= to))
        .collect();
    if candidates.is_empty() {
        let to = args.to.map_or_else(|| "the last".to_string(), |t| t.to_string());
        return Err(format!("--from {} --to {to}: {} has no iteration in that range", args.from, args.run.display()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.map_or(0, |t| t as usize))
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))?;
    let started = std::time::Instant::now();
    let judged = pool.install(|| select::judge(&setup, &candidates, &spec)).map_err(|e| e.to_string())?;
    let csv_path = args.run.join(spotdog::rundir::SELECT_CSV);
    spotdog::io::write_atomic(&csv_path, select::csv(&spec, &judged).as_bytes()).map_err(|e| e.to_string())?;
    let mut ranked: Vec<&select::Candidate> = judged.iter().collect();
    // Passing first; then, with --any-heading, the most heading and hills walks passed.
    let any_passed = |c: &select::Candidate| c.any_heading.map_or(0, |(p, _)| p + 1);
    ranked.sort_by(|a, b| {
        b.passes.cmp(&a.passes).then(any_passed(b).cmp(&any_passed(a))).then(a.score_deg.total_cmp(&b.score_deg))
    });
    let slopes = spec.slopes_deg.iter().map(|s| format!("{s}°")).collect::<Vec<_>>().join(", ");
    outln!(
        "walked {} policies × {} slopes ({slopes}) × {} seeds in {:.0} s; the best ten (worst roll / pitch per slope, score = mean largest deviation):",
        judged.len(),
        spec.slopes_deg.len(),
        spec.seeds.len(),
        started.elapsed().as_secs_f64()
    );
    for c in ranked.iter().take(10) {
        let per = c
            .per_slope
            .iter()
            .map(|s| format!("{}°: {:.2} / {:.2}°", s.slope_deg, s.worst_roll_deg, s.worst_pitch_deg))
            .collect::<Vec<_>>()
            .join("  ");
        let verdict = match (c.passes, c.any_heading) {
            (true, Some((p, n))) => format!("within the limits, every heading and hills ({p}/{n})"),
            (true, None) => "within the limits".to_string(),
            (false, Some((p, n))) => format!("within the limits, but passes {p} of {n} heading and hills walks"),
            (false, None) => "misses a limit".to_string(),
        };
        outln!("  iteration {:4}  score {:.2}°  {per}  {verdict}", c.iteration, c.score_deg);
    }
    let Some(best) = select::choose(&judged) else {
        return Err(format!(
            "no iteration of {} meets the limits ({}){}; nothing written but {}",
            args.run.display(),
            spec.slopes_deg
                .iter()
                .zip(&spec.limits_deg)
                .map(|(s, l)| format!("{s}°: {l}°"))
                .collect::<Vec<_>>()
                .join(", "),
            if args.any_heading { " and passes every heading and hills walk" } else { "" },
            csv_path.display()
        ));
    };
    let out = args.out.clone().unwrap_or_else(|| args.run.join(spotdog::rundir::SELECTED));
    let bytes = std::fs::read(&best.path).map_err(|e| format!("cannot read {}: {e}", best.path.display()))?;
    spotdog::io::write_atomic(&out, &bytes).map_err(|e| e.to_string())?;
    outln!(
        "chosen: iteration {} (score {:.2}°) → {}; every candidate in {}",
        best.iteration,
        best.score_deg,
        out.display(),
        csv_path.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Train(args) => on_cluster(args.threads, |c| run_train(args, c)),
        Command::Eval(args) => run_eval(args).map(|()| ExitCode::SUCCESS),
        Command::Plot { run_dir } => spotdog::report::reward_curve(run_dir)
            .map(|[png, svg]| {
                outln!("wrote {} and {}", png.display(), svg.display());
                ExitCode::SUCCESS
            })
            .map_err(|e| e.to_string()),
        Command::Report(args) => run_report(args).map(|()| ExitCode::SUCCESS),
        Command::Config(ConfigCommand::Dump { out }) => run_config_dump(out).map(|()| ExitCode::SUCCESS),
        Command::Select(args) => run_select(args).map(|()| ExitCode::SUCCESS),
        Command::Export(args) => run_export(args).map(|()| ExitCode::SUCCESS),
        Command::Sweep(args) => on_cluster(args.threads, |c| run_sweep(args, c).map(|()| ExitCode::SUCCESS)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("spotdog: {e}");
            ExitCode::from(2)
        }
    }
}
