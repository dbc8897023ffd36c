//! The command line's types: every subcommand, flag and value parser (clap), and what
//! each resolves to (the library's requests, configs, policies, controllers); `main.rs`
//! makes one library call of them.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::{Parser, Subcommand, ValueEnum};
use spotdog::env::Scenario;
use spotdog::eval::{Controller, OpenLoop, PolicyController};
use spotdog::grid::ControllerFactory;
use spotdog::sim::terrain::{MAX_SLOPE_DEG, TerrainKind};

/// Train and evaluate a slope-adaptive trot gait for the Spot Dog quadruped.
#[derive(Debug, Parser)]
#[command(name = "spotdog", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train a policy with ARS over the staged curriculum of a run file.
    Train(TrainArgs),
    /// Walk the robot on a slope for a while and report how it went.
    Eval(Box<EvalArgs>),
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
    /// Drive the robot live: serve a page on 127.0.0.1 that runs the simulation in real
    /// time, shows it in 3-D and takes the keyboard or a gamepad; Ctrl-C or closing the
    /// page ends it.
    Drive(DriveArgs),
}

#[derive(Debug, clap::Args)]
pub struct DriveArgs {
    /// The port to serve the page on (0: any free port, printed).
    #[arg(long, default_value_t = 8787)]
    pub port: u16,
    /// The address to listen on: loopback unless --allow-remote.
    #[arg(long, default_value = "127.0.0.1")]
    pub address: std::net::IpAddr,
    /// Listen on an address other machines can reach (the page has no password: anyone
    /// who can reach it can drive the robot).
    #[arg(long)]
    pub allow_remote: bool,
    /// The controller the robot starts with (the page can change it).
    #[arg(long, value_enum, default_value_t = ControllerArg::Policy)]
    pub controller: ControllerArg,
    /// A trained policy file (default: the shipped policies/spotdog.toml, built in).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// PID gains (default: the built-in configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pub pid: Option<PathBuf>,
    /// A run file naming the robot and sim configs, or a run directory's config.toml
    /// (default: the config.toml of the run the --policy file belongs to, if the policy was
    /// trained with it; else the built-in configs/).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The terrain it starts on.
    #[arg(long, value_enum, default_value_t = TerrainArg::Plane)]
    pub terrain: TerrainArg,
    /// The slope it starts on (degrees, within ±45).
    #[arg(long, default_value_t = 0.0, value_parser = parse_slope, allow_negative_numbers = true)]
    pub slope: f64,
    /// The heading it starts at (degrees from the fall line).
    #[arg(long, default_value_t = 0.0, value_parser = parse_heading, allow_negative_numbers = true)]
    pub heading: f64,
    /// Seed of the sensor noise (and of the hills).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// End after this many seconds (default: run until Ctrl-C or the page is closed).
    #[arg(long, value_parser = parse_seconds, allow_negative_numbers = true)]
    pub seconds: Option<f64>,
}

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The run file every recipe starts from (default: the built-in configs/train.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Training seeds: seeds and ranges, comma-separated (e.g. 1-8).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds)]
    pub seeds: Seeds,
    /// A key of the resolved config and the values to try, e.g. ars.step_size=0.01,0.02
    /// (repeat for a grid; keys as in a run directory's config.toml: ars.noise,
    /// sim.reward.w_pitch, robot.gait.frequency_hz, stage.1.iterations).
    #[arg(long = "set", value_name = "KEY=V1,V2,...", value_parser = spotdog::sweep::parse_set)]
    pub sets: Vec<spotdog::sweep::Override>,
    /// Override the total number of iterations of every run.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub iterations: Option<u64>,
    /// The sweep folder: OUT/<recipe>/seed-<seed>/ per run, OUT/summary.md and .csv
    /// (default: runs/sweep-<timestamp>). Runs already there are resumed.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Sensor seeds the claims are judged over (one 10 s walk per seed on 5° and 11°).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = spotdog::claims::DEFAULT_SEEDS)]
    pub claim_seeds: Seeds,
    /// PID gains of the baseline each run's policy is compared with (default: the built-in
    /// configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pub pid: Option<PathBuf>,
    /// Judge only the paper's claims: skip the slope × heading grids and the hills walks
    /// (116 more 10 s walks per run).
    #[arg(long)]
    pub paper_only: bool,
    /// Worker threads (per rank under MPI; default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
}

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The policy to export (default: the shipped policies/spotdog.toml).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// A run file naming the robot and sim configs, or a run directory's config.toml: the
    /// geometry, gait, estimator and calibration come from it (default: the config.toml of
    /// the run the policy file belongs to, if the policy was trained with it; else the
    /// built-in configs/).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The folder to write (new, empty, or an earlier export, which is replaced).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Write the built-in train.toml, robot.toml, sim.toml, pid.toml and smoke.toml into
    /// a folder (refusing to overwrite), to edit and pass to `train --config`.
    Dump {
        /// The folder to write into (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
pub struct SelectArgs {
    /// The run directory (its config.toml and history/).
    #[arg(long, value_name = "DIR")]
    pub run: PathBuf,
    /// Slopes to walk straight up (degrees, comma-separated).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_slope, value_delimiter = ',', allow_negative_numbers = true, default_values_t = spotdog::claims::ATTITUDE.map(|c| c.slope_deg))]
    pub slopes: Vec<f64>,
    /// Largest max(roll, pitch) deviation allowed on each slope, worst over the seeds
    /// (degrees, one per slope; default the paper's limits on its two slopes).
    #[arg(long, value_name = "DEG,DEG,...", value_delimiter = ',', default_values_t = spotdog::claims::ATTITUDE.map(|c| c.limit_deg))]
    pub limits: Vec<f64>,
    /// Sensor-noise seeds, one walk each per slope: seeds and ranges, comma-separated
    /// (keep them apart from the seeds you report on: `spotdog report` and the results
    /// tables use 1-20 and 1-40).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = spotdog::claims::HELD_OUT_SEEDS)]
    pub seeds: Seeds,
    /// How long each walk is (seconds; metrics from second 1).
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds, allow_negative_numbers = true)]
    pub seconds: f64,
    /// Consider iterations from this one on.
    #[arg(long, default_value_t = 0)]
    pub from: usize,
    /// Consider iterations up to this one (default: the last).
    #[arg(long)]
    pub to: Option<usize>,
    /// Also require, of a candidate within the limits, every walk of the report's two
    /// slope × heading grids (3, 7, 11° × every 45° and 1…11° by 2° × every 30°, the first
    /// of --seeds) and a walk on hills per seed of --seeds to pass (complete, ≥ 1 m
    /// forward, heading within 20°).
    #[arg(long)]
    pub any_heading: bool,
    /// Where to write the chosen policy (default: RUN/policy_selected.toml).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
}

#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The policy to report on (default: with --run the policy the run ships, its
    /// policy_selected.toml or else policy_best.toml; without, the shipped policies/spotdog.toml).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// A run directory: its reward curve goes in the report too.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
    /// Where to write the figures and report.md.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// PID gains (default: the built-in configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pub pid: Option<PathBuf>,
    /// A run file naming the robot and sim configs, or a run directory's config.toml
    /// (default: the config.toml of the run the policy reported on belongs to, if the policy
    /// was trained with it; else the built-in configs/).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Sensor-noise seeds the claims are judged over, one 10 s walk per seed, slope and
    /// controller: seeds and ranges, comma-separated (e.g. 1-40 or 101-120).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = spotdog::claims::DEFAULT_SEEDS)]
    pub seeds: Seeds,
    /// Only the paper's figures and claims: skip the slope × heading grids and the hills
    /// walks (about 350 more 10 s walks).
    #[arg(long)]
    pub paper_only: bool,
    /// Summarise a sweep folder instead (what `spotdog sweep --out DIR` wrote): the claims
    /// and walks passed per run, their spread per recipe and a figure of them.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["policy", "run", "pid", "config", "paper_only"])]
    pub sweep: Option<PathBuf>,
}

/// A list of sensor seeds from the command line (`1-20`, `101,103,110-115`).
#[derive(Debug, Clone)]
pub struct Seeds(pub Vec<u64>);

pub fn parse_seeds(s: &str) -> Result<Seeds, String> {
    spotdog::seeds::parse_seeds(s).map(Seeds)
}

#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// The run file (robot, sim, ARS and curriculum; default: the built-in
    /// configs/train.toml, which `spotdog config dump` writes out for editing).
    #[arg(long, conflicts_with = "resume")]
    pub config: Option<PathBuf>,
    /// The run directory to create (default: runs/<timestamp>).
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory; it ends bit-identical to an uninterrupted run.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Override the seed of the run file.
    #[arg(long, conflicts_with = "resume")]
    pub seed: Option<u64>,
    /// Worker threads for the rollouts (default: all cores). Does not change the result.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Override the total number of iterations (the curriculum is cut or its last stage
    /// extended).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub iterations: Option<u64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// The fixed nominal trot (zero action).
    OpenLoop,
    /// A trained linear policy (`--policy FILE`, or the shipped one).
    Policy,
    /// The PID posture baseline (gains in configs/pid.toml, or `--pid FILE`).
    Pid,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TerrainArg {
    /// One incline of the given slope and heading.
    Plane,
    /// Flat run-up, incline, crest and plateau (paper Fig. 6).
    Ramp,
    /// Smooth random hills (seeded by --seed; shape in the sim config's [terrain.hills])
    /// on top of the incline of --slope and --heading.
    Hills,
}

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// Slope of the incline (degrees; negative walks downhill), within ±45.
    #[arg(long, default_value_t = 0.0, value_parser = parse_slope, allow_negative_numbers = true)]
    pub slope: f64,
    /// Walking direction relative to the uphill fall line (degrees): 0 straight up, 90
    /// across with the uphill side on the right, 180 straight down.
    #[arg(long, default_value_t = 0.0, value_parser = parse_heading, allow_negative_numbers = true)]
    pub heading: f64,
    /// Terrain shape.
    #[arg(long, value_enum, default_value_t = TerrainArg::Plane)]
    pub terrain: TerrainArg,
    /// How long to walk (seconds, more than 0 and at most 3600).
    #[arg(long, default_value_t = 10.0, value_parser = parse_seconds, allow_negative_numbers = true)]
    pub seconds: f64,
    /// What chooses the actions (default: `policy`, the shipped one unless --policy;
    /// with --grid, all three unless this names one).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// A trained policy file (policy_best.toml of a run; default: the shipped
    /// policies/spotdog.toml, built in).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// Walk the policy with this `turn_attenuation` instead of its file's (0 to 1): while
    /// it turns, its answer to everything but the command is scaled by max(0, 1 − this ×
    /// |yaw rate| / 0.5 rad/s). Walks that do not turn are the same.
    #[arg(long, value_name = "K", conflicts_with = "onboard")]
    pub turn_attenuation: Option<f64>,
    /// Fade the policy's `turn_attenuation` with the estimated slope, to none on this
    /// slope (degrees, 0 to 90; 0 = no fade), instead of its file's
    /// `turn_attenuation_fade_rad`.
    #[arg(long = "turn-attenuation-fade", value_name = "DEG", conflicts_with = "onboard")]
    pub turn_attenuation_fade_deg: Option<f64>,
    /// Walk with an exported controller instead: PROGRAM is the example program built
    /// from `spotdog export` (`make` in the export folder), driven over its line protocol
    /// at the physics rate; --speed, --turn-rate, --heading-hold and --commands steer it
    /// through the same protocol.
    #[arg(long, value_name = "PROGRAM", conflicts_with_all = ["controller", "policy", "grid"])]
    pub onboard: Option<PathBuf>,
    /// PID gains for `--controller pid` (default: the built-in configs/pid.toml).
    #[arg(long, value_name = "FILE")]
    pub pid: Option<PathBuf>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A run file naming the robot and sim configs, or a run directory's config.toml
    /// (default: the config.toml of the run the --policy file belongs to, if the policy was
    /// trained with it; else the built-in configs/).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Print exactly one JSON object with the metrics instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Write one CSV row per control step to this file.
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Draw the walk (side and top view of the body and linkages) as an animated GIF.
    #[arg(long, value_name = "FILE.gif")]
    pub animate: Option<PathBuf>,
    /// Steer the walk: this forward speed (m/s, from the robot file's [steer] min to max;
    /// default with --turn-rate or --heading-hold: the gait's own speed).
    #[arg(long, value_name = "M/S", allow_negative_numbers = true, value_parser = parse_speed, conflicts_with_all = ["commands", "grid"])]
    pub speed: Option<f64>,
    /// Steer the walk: this yaw rate (deg/s, left +).
    #[arg(long, value_name = "DEG/S", allow_negative_numbers = true, value_parser = parse_rate, conflicts_with_all = ["commands", "heading_hold", "grid"])]
    pub turn_rate: Option<f64>,
    /// Steer the walk: turn to this heading and hold it (deg from the start direction,
    /// left +), with the estimated yaw. A steered walk starts with a stand that calibrates
    /// the gyro (the robot file's [steer] gyro_calibration_s).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = parse_heading, conflicts_with_all = ["commands", "grid"])]
    pub heading_hold: Option<f64>,
    /// Steer the walk by a schedule: TIME:SPEED,RATE entries separated by `;` (s, m/s,
    /// deg/s; RATE as hDEG holds a heading), e.g. "0:0.25,0;3:0.15,30;6:0,h90".
    #[arg(long, value_name = "SCHEDULE", value_parser = parse_schedule, conflicts_with_all = ["grid"])]
    pub commands: Option<spotdog::steer::Schedule>,
    /// Walk a path: `square` (1.5 m sides), `eight` (two 0.75 m circles) or X,Y points
    /// (m, from the start; x ahead, y left) separated by `;`, at --speed (default the
    /// gait's own), to the last point, then holding its place there: twice the path's time
    /// at that speed plus 10 s in all (or --seconds, if longer).
    #[arg(long, value_name = "PATH", value_parser = parse_waypoints, conflicts_with_all = ["commands", "turn_rate", "heading_hold", "onboard", "grid"])]
    pub waypoints: Option<spotdog::steer::Waypoints>,
    /// For a steered walk: draw commanded against actual speed and yaw rate, and the path
    /// from above (FILE.png and FILE.svg).
    #[arg(long, value_name = "FILE.png")]
    pub figure: Option<PathBuf>,
    /// Write the walk as a 3-D replay page: one HTML file that opens offline in a browser
    /// (the robot's links and feet on the terrain, a time slider, the attitude and foot
    /// contacts beside it).
    #[arg(long, value_name = "FILE.html")]
    pub replay: Option<PathBuf>,
    /// Walk a grid of slopes × headings with the policy, PID and open loop,
    /// in parallel; print a table and write grid.csv and grid.json to --out.
    #[arg(long, conflicts_with_all = ["trace", "animate", "replay"])]
    pub grid: bool,
    /// Slopes of the grid (degrees, comma-separated, e.g. `--grid-slopes -11,0,11`;
    /// default -15 to 15 by 2).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_slope, value_delimiter = ',', allow_hyphen_values = true, requires = "grid")]
    pub grid_slopes: Vec<f64>,
    /// Headings of the grid (degrees, comma-separated; default 0,45,90,180).
    #[arg(long, value_name = "DEG,DEG,...", value_parser = parse_heading, value_delimiter = ',', allow_negative_numbers = true, requires = "grid")]
    pub grid_headings: Vec<f64>,
    /// Sensor seeds of the grid (on hills also the field's seed), each cell walked with
    /// each: seeds and ranges, comma-separated, e.g. 1-20 (default: --seed).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, requires = "grid")]
    pub grid_seeds: Option<Seeds>,
    /// Conditions to walk the grid under (comma-separated; `all` for the first seven,
    /// `servo` for nominal and the hobby-servo ones): nominal, imu-x2, friction-0.5,
    /// friction-1.0, payload+20%, torque-20%, push-5N; servo-50hz, deadband-4us,
    /// latency-10ms, backlash-0.5deg, battery-0.3ohm, analog-servo, digital-servo
    /// (default: nominal).
    #[arg(long, value_name = "NAME,NAME,...", value_delimiter = ',', requires = "grid")]
    pub conditions: Vec<String>,
    /// Folder for the grid's CSV and JSON.
    #[arg(long, value_name = "DIR", default_value = "grid", requires = "grid")]
    pub out: PathBuf,
}

pub fn finite(s: &str, what: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number; {what}"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite number; {what}"));
    }
    Ok(v)
}

pub fn parse_speed(s: &str) -> Result<f64, String> {
    let what = "a forward speed in m/s, e.g. 0.2 (negative walks backwards)";
    let v = finite(s, what)?;
    if v.abs() > 2.0 {
        return Err(format!("{v} m/s: {what}, within ±2"));
    }
    Ok(v)
}

pub fn parse_rate(s: &str) -> Result<f64, String> {
    let what = "a yaw rate in deg/s, e.g. 20 (left +)";
    let v = finite(s, what)?;
    if v.abs() > 360.0 {
        return Err(format!("{v} deg/s: {what}, within ±360"));
    }
    Ok(v)
}

pub fn parse_waypoints(s: &str) -> Result<spotdog::steer::Waypoints, String> {
    spotdog::steer::Waypoints::parse(s)
}

pub fn parse_schedule(s: &str) -> Result<spotdog::steer::Schedule, String> {
    spotdog::steer::Schedule::parse(s)
}

pub fn parse_slope(s: &str) -> Result<f64, String> {
    let what = format!("the slope must be between -{MAX_SLOPE_DEG} and {MAX_SLOPE_DEG} degrees");
    let v = finite(s, &what)?;
    if v.abs() > MAX_SLOPE_DEG {
        return Err(format!("{v}° is too steep: {what}"));
    }
    Ok(v)
}

pub fn parse_heading(s: &str) -> Result<f64, String> {
    let what = "the heading is an angle in degrees between -360 and 360, e.g. 0, 45, 90 or 180";
    let v = finite(s, what)?;
    if !(-360.0..=360.0).contains(&v) {
        return Err(format!("{v}°: {what}"));
    }
    Ok(v)
}

pub fn parse_seconds(s: &str) -> Result<f64, String> {
    let what = "the duration must be more than 0 and at most 3600 seconds";
    let v = finite(s, what)?;
    if !(v > 0.0 && v <= 3600.0) {
        return Err(format!("{v} s: {what}"));
    }
    Ok(v)
}

impl From<TerrainArg> for TerrainKind {
    fn from(t: TerrainArg) -> Self {
        match t {
            TerrainArg::Plane => TerrainKind::Plane,
            TerrainArg::Ramp => TerrainKind::Ramp,
            TerrainArg::Hills => TerrainKind::Hills,
        }
    }
}

impl EvalArgs {
    /// The walk asked for.
    /// The command schedule of a steered walk (`--commands`, or `--speed`, `--turn-rate`
    /// and `--heading-hold` held the whole walk), `None` for a walk on the gait alone.
    pub fn schedule(&self, gait: &spotdog::gait::GaitConfig) -> Option<spotdog::steer::Schedule> {
        use spotdog::steer::{Command, Schedule};
        if let Some(s) = &self.commands {
            return Some(s.clone());
        }
        if self.speed.is_none() && self.turn_rate.is_none() && self.heading_hold.is_none() && self.waypoints.is_none() {
            return None;
        }
        // The gait's own speed: a stance foot moves a step length in duty / f seconds.
        let own = gait.own_speed_mps();
        let speed_mps = self.speed.unwrap_or(own);
        let command = match self.heading_hold {
            Some(h) => Command::Heading { speed_mps, heading_rad: h.to_radians() },
            None => Command::Velocity { speed_mps, yaw_rate_rad_s: self.turn_rate.unwrap_or(0.0).to_radians() },
        };
        Some(Schedule(vec![(0.0, command)]))
    }

    pub fn scenario(&self) -> Scenario {
        Scenario {
            terrain: self.terrain.into(),
            slope_rad: self.slope.to_radians(),
            heading_rad: self.heading.to_radians(),
            seed: self.seed,
        }
    }

    /// The controller of one walk (`--controller`, default the policy: `--policy` or the
    /// shipped one).
    pub fn controller(&self) -> anyhow::Result<Box<dyn Controller>> {
        let controller = self.controller.unwrap_or(ControllerArg::Policy);
        if controller != ControllerArg::Policy {
            let name = controller.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
            for (given, flag) in [
                (self.turn_attenuation.is_some(), "--turn-attenuation"),
                (self.turn_attenuation_fade_deg.is_some(), "--turn-attenuation-fade"),
            ] {
                if given {
                    anyhow::bail!("{flag} is the policy's: it cannot go with --controller {name}");
                }
            }
        }
        Ok(match controller {
            ControllerArg::OpenLoop => Box::new(OpenLoop),
            ControllerArg::Policy => Box::new(PolicyController { policy: self.policy()? }),
            ControllerArg::Pid => Box::new(spotdog::pid::Pid::new(self.pid()?)),
        })
    }

    fn policy(&self) -> anyhow::Result<spotdog::policy::LinearPolicy> {
        let mut policy = spotdog::policy::load_or_shipped(self.policy.as_deref())?.0;
        if let Some(k) = self.turn_attenuation {
            policy.set_turn_attenuation(k).map_err(|e| anyhow::anyhow!("--turn-attenuation {e}"))?;
        }
        if let Some(fade_deg) = self.turn_attenuation_fade_deg {
            let fade_rad = spotdog::obs::turn_attenuation_fade_rad_of_deg(fade_deg)
                .map_err(|allowed| anyhow::anyhow!("--turn-attenuation-fade {fade_deg}: {allowed}"))?;
            policy.set_turn_attenuation_fade(fade_rad).map_err(|e| anyhow::anyhow!("--turn-attenuation-fade {e}"))?;
        }
        Ok(policy)
    }

    fn pid(&self) -> anyhow::Result<spotdog::pid::PidConfig> {
        Ok(spotdog::pid::PidConfig::load_or_builtin(self.pid.as_deref())?)
    }

    /// The grid's controllers: the one `--controller` names, or the policy, the PID and
    /// the open loop.
    pub fn grid_controllers(&self) -> anyhow::Result<Vec<(String, ControllerFactory)>> {
        let wanted = |c: ControllerArg| self.controller.is_none_or(|k| k == c);
        let policy = if wanted(ControllerArg::Policy) { Some(self.policy()?) } else { None };
        let pid = if wanted(ControllerArg::Pid) { Some(self.pid()?) } else { None };
        Ok(spotdog::grid::controllers(policy, pid, wanted(ControllerArg::OpenLoop)))
    }

    /// The grid's slopes, headings and terrain (a plane or hills).
    pub fn grid_walks(&self) -> anyhow::Result<(Vec<f64>, Vec<f64>, TerrainKind)> {
        use spotdog::grid;
        if self.terrain == TerrainArg::Ramp {
            return Err(anyhow!(
                "--grid walks a plane or hills (--terrain plane or hills); walk the ramp without --grid"
            ));
        }
        let or = |v: &Vec<f64>, d: fn() -> Vec<f64>| if v.is_empty() { d() } else { v.clone() };
        Ok((
            or(&self.grid_slopes, grid::default_slopes_deg),
            or(&self.grid_headings, grid::default_headings_deg),
            self.terrain.into(),
        ))
    }
}

impl TrainArgs {
    /// The run asked for.
    pub fn request(&self) -> spotdog::train::Request {
        spotdog::train::Request {
            config: self.config.clone(),
            resume: self.resume.clone(),
            out: self.out.clone(),
            seed: self.seed,
            iterations: self.iterations.map(|n| n as usize),
        }
    }

    /// Where the run's config comes from, in words.
    pub fn source(&self) -> String {
        match (&self.resume, &self.config) {
            (Some(dir), _) => dir.display().to_string(),
            (None, Some(file)) => file.display().to_string(),
            (None, None) => "built-in configs/train.toml".to_string(),
        }
    }
}

impl SweepArgs {
    /// The sweep folder (default `runs/sweep-<timestamp>`).
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            let t = spotdog::rundir::timestamped("runs");
            let name = t.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            PathBuf::from(format!("runs/sweep-{name}"))
        })
    }
}

impl SelectArgs {
    /// The selection asked for.
    pub fn request(&self) -> spotdog::select::Request {
        spotdog::select::Request {
            run: self.run.clone(),
            spec: spotdog::select::SelectSpec {
                slopes_deg: self.slopes.clone(),
                limits_deg: self.limits.clone(),
                seeds: self.seeds.0.clone(),
                seconds: self.seconds,
                any_heading: self.any_heading,
            },
            from: self.from,
            to: self.to,
            out: self.out.clone(),
        }
    }
}

/// The robot and world a command walks `policy` with: `--config`, else the config the
/// policy file was trained with when it is a policy of a run (its folder or the one above
/// `history/`), else the built-in one ([`spotdog::train::resolve_setup`]).
pub fn walk_setup(
    config: Option<&Path>,
    policy: Option<&Path>,
) -> anyhow::Result<(spotdog::config::Setup, spotdog::train::SetupSource)> {
    let provenance = match (config, policy) {
        (None, Some(file)) => Some(spotdog::policy::load(file)?.1),
        _ => None,
    };
    Ok(spotdog::train::resolve_setup(config, policy.zip(provenance.as_ref()), false)?)
}
