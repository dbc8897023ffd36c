//! The paper's figures and a Markdown report: the reward curve of a run (Fig. 3), roll
//! and pitch on 0° (raw IMU, estimate, truth; Fig. 4), roll and pitch on 5° and on the 11°
//! ramp (policy, PID, truth; Figs. 5–6), and the distance of the centre of mass over 10 s
//! on 5° and 11° (Figs. 7–8); the claims table over many seeds; beyond the paper, the
//! slope × heading grids (pass counts and a heat map of the largest deviation) and walks
//! on hills; and the report of a whole sweep.
//!
//! In parts: [`figures`] (the paper's figures), [`claims_table`] (the claims beside the
//! PID), [`beyond`] (every heading and hills), [`steering`] (the command grid),
//! [`markdown`] (`report.md`) and [`sweep`] (a sweep folder).

pub mod beyond;
pub mod claims_table;
pub mod figures;
pub mod markdown;
pub mod steering;
pub mod sweep;

use std::path::{Path, PathBuf};

pub use figures::{reward_curve, reward_rise};
pub use sweep::sweep_report;

use crate::claims::{BeyondWalks, WALK_S};
use crate::config::Setup;
use crate::env::{Scenario, StepInfo};
use crate::eval::{self, Controller, Metrics};
use crate::grid;
use crate::pid::PidConfig;
use crate::plot::{PlotError, Series};
use crate::policy::LinearPolicy;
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

/// One 10 s walk of `controller` straight up `slope_deg` of `terrain` (sensor seed 1),
/// with its trace.
fn walk(
    setup: &Setup,
    terrain: TerrainKind,
    slope_deg: f64,
    controller: &mut dyn Controller,
) -> Result<(Metrics, Vec<StepInfo>), ReportError> {
    let scenario = Scenario { terrain, slope_rad: slope_deg.to_radians(), heading_rad: 0.0, seed: 1 };
    let out = eval::evaluate(&setup.robot, &setup.sim, scenario, WALK_S, controller, true)?;
    Ok((out.metrics, out.trace))
}

/// A line of `f` over a walk's trace, against time.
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

/// The policy a report walks, and the line that names it in `report.md`.
#[derive(Debug, Clone, Copy)]
pub struct NamedPolicy<'a> {
    /// The policy.
    pub policy: &'a LinearPolicy,
    /// Where it came from (e.g. [`crate::policy::describe`]).
    pub name: &'a str,
}

/// What a report walks and where it writes.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The robot and world.
    pub setup: &'a Setup,
    /// The policy.
    pub policy: NamedPolicy<'a>,
    /// The PID baseline's gains.
    pub pid: &'a PidConfig,
    /// The folder for the figures and `report.md`.
    pub out: &'a Path,
    /// Where `setup` came from, in words ([`crate::train::SetupSource::describe`]).
    pub setup_source: &'a str,
    /// A run directory whose reward curve goes in too.
    pub run_dir: Option<&'a Path>,
    /// The sensor seeds the claims are judged over.
    pub claim_seeds: &'a [u64],
    /// The walks beyond the paper, if any.
    pub beyond: Option<&'a BeyondWalks>,
}

/// Walks the policy, the PID baseline and the open loop, draws Figs. 4–8 into `out` and
/// writes `out/report.md` with the metrics table beside the paper's claims, each claim
/// judged over one 10 s walk per seed of `claim_seeds` (the figures walk seed 1).
pub fn report(r: &Request) -> Result<Report, ReportError> {
    if r.claim_seeds.is_empty() {
        return Err(ReportError::NoSeeds);
    }
    // Every figure and report.md land together at the end, or none does.
    crate::io::all_or_nothing(|| report_files(r))
}

fn report_files(r: &Request) -> Result<Report, ReportError> {
    let out = r.out;
    // The controllers, in the order of every table: policy, PID, open loop.
    let controllers = grid::controllers(Some(r.policy.policy.clone()), Some(r.pid.clone()), true);
    let mut files = Vec::new();
    files.extend(figures::attitude_on_flat(r.setup, &controllers[0].1, out)?);
    let walks = figures::PaperWalks::walk(r.setup, &controllers)?;
    files.extend(walks.draw(out)?);
    files.extend(walks.replays(r.setup, out)?);
    let rise = r.run_dir.map(reward_rise).transpose()?;
    let claims = claims_table::walk(r.setup, &controllers[..2], r.claim_seeds, rise)?;
    if let Some(dir) = r.run_dir {
        files.extend(figures::reward_curve_in_report(dir, out)?);
    }
    let section = match r.beyond {
        Some(w) => {
            beyond::section(r.setup, &controllers, out, w, &mut files)?
                + &steering::section(r.setup, &controllers[..2], w.grid_seed)?
        }
        None => String::new(),
    };
    let rows = walks.rows();
    let md = markdown::report_md((r.policy.name, r.setup_source), &claims, &section, &rows, &files, out, r.claim_seeds);
    let md_path = out.join("report.md");
    crate::io::write_atomic(&md_path, md.as_bytes())?;
    files.push(md_path);
    Ok(Report { files, rows })
}
