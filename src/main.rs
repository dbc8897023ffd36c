//! The `spotdog` command line: parse, load, call the library, print.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use spotdog::config::Setup;
use spotdog::env::Scenario;
use spotdog::eval::{self, OpenLoop};
use spotdog::sim::terrain::{MAX_SLOPE_DEG, TerrainKind};

/// Train and evaluate a slope-adaptive trot gait for the Spot Dog quadruped.
#[derive(Debug, Parser)]
#[command(name = "spotdog", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Walk the robot on a slope for a while and report how it went.
    Eval(EvalArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ControllerArg {
    /// The fixed nominal trot (zero action).
    OpenLoop,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TerrainArg {
    /// One incline of the given slope and heading.
    Plane,
    /// Flat run-up, incline, crest and plateau (paper Fig. 6).
    Ramp,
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
    /// What chooses the actions.
    #[arg(long, value_enum, default_value_t = ControllerArg::OpenLoop)]
    controller: ControllerArg,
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
    finite(s, "the heading is an angle in degrees, e.g. 0, 45, 90 or 180")
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    let what = "the duration must be more than 0 and at most 3600 seconds";
    let v = finite(s, what)?;
    if !(v > 0.0 && v <= 3600.0) {
        return Err(format!("{v} s: {what}"));
    }
    Ok(v)
}

fn run_eval(args: &EvalArgs) -> Result<(), String> {
    let setup = match &args.config {
        Some(path) => Setup::load(path).map_err(|e| e.to_string())?,
        None => Setup::builtin(),
    };
    let scenario = Scenario {
        terrain: match args.terrain {
            TerrainArg::Plane => TerrainKind::Plane,
            TerrainArg::Ramp => TerrainKind::Ramp,
        },
        slope_rad: args.slope.to_radians(),
        heading_rad: args.heading.to_radians(),
        seed: args.seed,
    };
    let mut controller = match args.controller {
        ControllerArg::OpenLoop => OpenLoop,
    };
    let outcome =
        eval::evaluate(&setup.robot, &setup.sim, scenario, args.seconds, &mut controller, args.trace.is_some())
            .map_err(|e| format!("cannot build the robot: {e}"))?;
    if let Some(path) = &args.trace {
        let bytes = eval::trace_csv(&outcome.trace).map_err(|e| format!("cannot format the trace: {e}"))?;
        spotdog::io::write_atomic(path, &bytes).map_err(|e| e.to_string())?;
    }
    if args.json {
        let json = serde_json::to_string(&outcome.metrics).map_err(|e| format!("cannot format the metrics: {e}"))?;
        println!("{json}");
    } else {
        println!("{}", eval::summary(&outcome.metrics));
        if let Some(path) = &args.trace {
            println!("  trace         {} ({} rows)", path.display(), outcome.trace.len());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Eval(args) => run_eval(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("spotdog: {e}");
            ExitCode::from(2)
        }
    }
}
