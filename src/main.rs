//! The `spotdog` command line: parse, resolve, one library call, print.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::anyhow;
use clap::Parser;
use spotdog::cluster::Cluster;
use spotdog::config::Setup;
use spotdog::{eval, grid, policy, select, sweep, train};

mod cli;
#[macro_use]
mod show;
use cli::*;

fn run_report(args: &ReportArgs) -> anyhow::Result<()> {
    let files = match &args.sweep {
        Some(dir) => spotdog::report::sweep_report(dir, &args.out)?,
        None => {
            let policy_path =
                args.policy.clone().or_else(|| args.run.as_ref().map(|r| spotdog::rundir::RunDir::new(r).shipped()));
            let (setup, source) = cli::walk_setup(args.config.as_deref(), policy_path.as_deref())?;
            let (policy, prov) = policy::load_or_shipped(policy_path.as_deref())?;
            let name = policy::describe(policy_path.as_deref(), &policy, &prov);
            let pid = spotdog::pid::PidConfig::load_or_builtin(args.pid.as_deref())?;
            let beyond = spotdog::claims::BeyondWalks::default();
            let request = spotdog::report::Request {
                setup: &setup,
                policy: spotdog::report::NamedPolicy { policy: &policy, name: &name },
                pid: &pid,
                out: &args.out,
                setup_source: &source.describe(),
                run_dir: args.run.as_deref(),
                claim_seeds: &args.seeds.0,
                beyond: (!args.paper_only).then_some(&beyond),
            };
            spotdog::report::report(&request)?.files
        }
    };
    files.iter().for_each(|f| outln!("wrote {}", f.display()));
    Ok(())
}

fn run_config_dump(out: &std::path::Path) -> anyhow::Result<()> {
    for f in spotdog::config::dump(out)? {
        outln!("wrote {}", f.display());
    }
    outln!(
        "train from them with `spotdog train --config {}` (robot.toml and sim.toml are found beside it)",
        out.join("train.toml").display()
    );
    Ok(())
}

fn run_grid(args: &EvalArgs, setup: &Setup) -> anyhow::Result<()> {
    let (slopes, headings, terrain) = args.grid_walks()?;
    let conditions = grid::parse_conditions(&args.conditions).map_err(anyhow::Error::msg)?;
    let seeds = args.grid_seeds.as_ref().map_or_else(|| vec![args.seed], |s| s.0.clone());
    let controllers = args.grid_controllers()?;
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
    let (cells, table) = grid::run_into(&setup.robot, &setup.sim, &walks, &args.out)?;
    out!("{table}");
    let (n, secs) = (cells.len(), started.elapsed().as_secs_f64());
    outln!(
        "{n} walks of {:.0} s in {secs:.1} s; written {}/grid.txt, grid.csv, grid.json",
        args.seconds,
        args.out.display()
    );
    if terrain == spotdog::sim::terrain::TerrainKind::Plane {
        show::grid_repeats(&slopes, &headings).iter().for_each(|l| outln!("{l}"));
    }
    Ok(())
}

fn run_eval(args: &EvalArgs) -> anyhow::Result<()> {
    let (setup, source) = cli::walk_setup(args.config.as_deref(), args.policy.as_deref())?;
    if args.grid {
        if let Some(note) = source.note().filter(|_| !args.json) {
            outln!("spotdog eval: the robot and world of {note}");
        }
        return run_grid(args, &setup);
    }
    let scenario = args.scenario();
    let schedule = args.schedule(&setup.robot.gait);
    if args.figure.is_some() && schedule.is_none() {
        anyhow::bail!(
            "--figure draws how a steered walk followed its commands: add --speed, --turn-rate, --heading-hold or --commands"
        );
    }
    let keep_trace = args.trace.is_some() || args.animate.is_some() || args.replay.is_some() || args.figure.is_some();
    let outcome = match &args.onboard {
        Some(program) => {
            let mut controller = spotdog::onboard::ExternalProgram::spawn(program)?;
            let name = format!("onboard {}", program.display());
            eval::evaluate_onboard(
                &setup.robot,
                &setup.sim,
                scenario,
                args.seconds,
                (&name, &mut controller),
                schedule.as_ref(),
                keep_trace,
            )?
        }
        None => {
            let mut controller = args.controller()?;
            match (&schedule, &args.waypoints) {
                (Some(s), Some(w)) => {
                    let speed = s.at(0.0).map_or(0.3, |c| c.speed_mps());
                    // Long enough for the path, or --seconds if that is longer.
                    let seconds = args.seconds.max(w.walk_seconds(speed));
                    eval::evaluate_waypoints(
                        &setup.robot,
                        &setup.sim,
                        scenario,
                        seconds,
                        controller.as_mut(),
                        (w, speed),
                        (eval::PathEnd::AtTimeLimit, keep_trace),
                    )
                }
                (Some(s), None) => eval::evaluate_steered(
                    &setup.robot,
                    &setup.sim,
                    scenario,
                    args.seconds,
                    controller.as_mut(),
                    s,
                    keep_trace,
                ),
                (None, _) => {
                    eval::evaluate(&setup.robot, &setup.sim, scenario, args.seconds, controller.as_mut(), keep_trace)
                }
            }
            .map_err(|e| anyhow!("cannot build the robot: {e}"))?
        }
    };
    // The trace, the animation and the replay page together, or (a failure on the way) none.
    spotdog::io::all_or_nothing(|| -> anyhow::Result<()> {
        if let Some(path) = &args.trace {
            spotdog::io::write_atomic(
                path,
                &eval::trace_csv(&outcome.trace).map_err(|e| anyhow!("cannot format the trace: {e}"))?,
            )?;
        }
        if let Some(path) = &args.animate {
            spotdog::replay::animate_walk(path, &setup, scenario, &outcome.trace)?;
        }
        if let Some(path) = &args.figure {
            spotdog::plot::figure(
                &path.with_extension(""),
                &eval::tracking_panels(
                    &outcome.trace,
                    1.0 / setup.robot.gait.frequency_hz,
                    setup.sim.control_dt_s(),
                    args.waypoints.as_ref(),
                ),
            )?;
        }
        if let Some(path) = &args.replay {
            let info = spotdog::web::ReplayInfo::of(&outcome.metrics);
            spotdog::web::write_replay(path, &setup, scenario, &outcome.trace, &info)?;
        }
        Ok(())
    })?;
    if args.json {
        if let spotdog::train::SetupSource::NotTrainedWith(_) = source {
            eprintln!("spotdog eval: note: the robot and world of {}", source.describe());
        }
        outln!("{}", serde_json::to_string(&outcome.metrics).map_err(|e| anyhow!("cannot format the metrics: {e}"))?);
    } else {
        outln!("{}", eval::summary(&outcome.metrics));
        if let Some(note) = source.note() {
            outln!("  config        {note}");
        }
        if let Some(path) = &args.trace {
            outln!("  trace         {} ({} rows)", path.display(), outcome.trace.len());
        }
        if let Some(path) = &args.replay {
            outln!("  replay        {} (open it in a browser)", path.display());
        }
    }
    Ok(())
}

fn run_drive(args: &cli::DriveArgs) -> anyhow::Result<()> {
    use spotdog::web::drive::{ControllerKind, DriveOptions, Scene};
    if !args.address.is_loopback() && !args.allow_remote {
        anyhow::bail!(
            "--address {} can be reached from other machines, and the page has no password: add --allow-remote to serve it there anyway, or leave --address out for 127.0.0.1",
            args.address
        );
    }
    let (setup, source) = cli::walk_setup(args.config.as_deref(), args.policy.as_deref())?;
    if let Some(note) = source.note() {
        outln!("spotdog drive: the robot and world of {note}");
    }
    let policy = spotdog::policy::load_or_shipped(args.policy.as_deref())?.0;
    let pid = spotdog::pid::PidConfig::load_or_builtin(args.pid.as_deref())?;
    let controller = match args.controller {
        cli::ControllerArg::Policy => ControllerKind::Policy,
        cli::ControllerArg::Pid => ControllerKind::Pid,
        cli::ControllerArg::OpenLoop => ControllerKind::OpenLoop,
    };
    let scene = Scene {
        terrain: args.terrain.into(),
        slope_rad: args.slope.to_radians(),
        heading_rad: args.heading.to_radians(),
        controller,
        seed: args.seed,
    };
    let opts = DriveOptions {
        address: std::net::SocketAddr::new(args.address, args.port),
        setup,
        policy,
        pid,
        scene,
        seconds: args.seconds,
    };
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupted);
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).map_err(|e| anyhow!("cannot catch Ctrl-C: {e}"))?;
    let summary = spotdog::web::drive::drive(&opts, &interrupted, &mut |addr| {
        outln!("spotdog drive: open http://{addr}/ in a browser (Ctrl-C or closing the page ends it)");
    })?;
    // Over the time the robot walked: a fall's pause before the restart is no lag.
    let walking_s = summary.wall_s - summary.paused_s;
    let rtf = if walking_s > 0.0 { summary.simulated_s / walking_s } else { 0.0 };
    let load = if walking_s > 0.0 { 100.0 * summary.busy_s / walking_s } else { 0.0 };
    outln!(
        "spotdog drive: ended by {}: {:.1} s simulated in {:.1} s of walking (real-time factor {rtf:.3}; the simulation used {load:.1}% of one core; {} steps ran late; {:.1} s waiting to start again after falls)",
        summary.ended_by,
        summary.simulated_s,
        walking_s,
        summary.late_steps,
        summary.paused_s
    );
    Ok(())
}

fn run_export(args: &ExportArgs) -> anyhow::Result<()> {
    let (policy, provenance) = policy::load_or_shipped(args.policy.as_deref())?;
    let (setup, from) =
        spotdog::train::resolve_setup(args.config.as_deref(), args.policy.as_deref().map(|p| (p, &provenance)), true)?;
    let source = args
        .policy
        .as_ref()
        .map_or_else(|| "the shipped policies/spotdog.toml".to_string(), |p| p.display().to_string());
    if matches!(from, spotdog::train::SetupSource::Trained(_)) {
        outln!("spotdog export: the config of {source} (the run the policy comes from)");
    }
    let done = spotdog::export::export(&setup, &policy, &provenance, &source, &args.out)?;
    show::exported(&source, &done).iter().for_each(|l| outln!("{l}"));
    Ok(())
}

/// Runs `f` on the ranks of the MPI job this process is in (with the `mpi` feature; else
/// this process alone) with `threads` worker threads per rank; under MPI an error on one
/// rank ends the whole job, never a hang.
fn on_cluster(threads: Option<u64>, f: impl FnOnce(&Cluster) -> anyhow::Result<ExitCode>) -> anyhow::Result<ExitCode> {
    #[cfg(feature = "mpi")]
    let cluster = Cluster::mpi().ok_or_else(|| anyhow!("cannot initialise MPI"))?;
    #[cfg(not(feature = "mpi"))]
    let cluster = Cluster::local();
    let cluster = cluster.with_pool(train_pool(threads)?);
    let result = f(&cluster);
    if let Err(e) = &result {
        cluster.abort_on_error(&e.to_string());
    }
    result
}

fn train_pool(threads: Option<u64>) -> anyhow::Result<rayon::ThreadPool> {
    let threads = threads
        .map(|t| t as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))
}

fn run_sweep(args: &SweepArgs, cluster: &Cluster) -> anyhow::Result<()> {
    let root = cluster.is_root();
    let base = match root {
        true => Some((Setup::load_or_builtin(args.config.as_deref())?, args.out_dir())),
        false => None,
    };
    let (recipes, out) = sweep::plan(base, &args.sets, args.iterations.map(|n| n as usize), cluster)?;
    if root {
        outln!(
            "spotdog sweep: {} -> {} ({})",
            show::runs(recipes.len(), args.seeds.0.len()),
            out.display(),
            show::threads(cluster)
        );
    }
    let pid = spotdog::pid::PidConfig::load_or_builtin(args.pid.as_deref())?;
    let spec = sweep::JudgeSpec { claim_seeds: args.claim_seeds.0.clone(), pid, beyond: !args.paper_only };
    let on_done = |r: &Result<sweep::RunResult, String>| match r {
        Ok(r) => outln!("{}", show::sweep_run(r)),
        Err(e) => eprintln!("spotdog sweep: {e}"),
    };
    let results = sweep::sweep(&recipes, &args.seeds.0, &out, &spec, cluster, &on_done)?;
    if root {
        let [csv, json, md] = sweep::write_summary(&out, &results, &args.claim_seeds.0)?;
        outln!("{}", sweep::recipe_table(&results));
        outln!("summary: {}, {} and {}", md.display(), csv.display(), json.display());
    }
    Ok(())
}

/// Trains; the exit code is 130 when Ctrl-C stopped the run early (after a checkpoint).
fn run_train(args: &TrainArgs, cluster: &Cluster) -> anyhow::Result<ExitCode> {
    let prepared = if cluster.is_root() { Some(train::prepare(&args.request())?) } else { None };
    if let Some(p) = &prepared {
        if let Some(before) = p.extended_from {
            let total = p.setup.settings().total_iterations();
            outln!(
                "spotdog train: {} extended from {before} to {total} iterations (its last stage is longer)",
                p.dir.display()
            );
        }
        outln!("{}", show::train_header(args.source(), p, cluster));
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    // A second Ctrl-C after the first is the default handler's job: ignore errors
    // installing ours (e.g. in a test harness that already has one).
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nspotdog: stopping after this iteration's checkpoint (Ctrl-C again to quit now)");
    });
    let total = prepared.as_ref().map_or(0, |p| p.setup.settings().total_iterations());
    let bar = (std::io::stdout().is_terminal() && prepared.is_some()).then(|| show::progress_bar(total));
    let mut on_row = |r: &train::LogRow, v: &train::TrainSummaryView| {
        let (msg, line) = show::train_row(r, v);
        match &bar {
            Some(b) => {
                b.set_position(r.iteration as u64);
                b.set_message(msg);
            }
            None => outln!("{line}"),
        }
    };
    let Some(summary) = train::launch(prepared.as_ref(), &stop, &mut on_row, cluster)? else {
        return Ok(ExitCode::SUCCESS);
    };
    if let Some(b) = &bar {
        if summary.interrupted { b.abandon() } else { b.finish() }
    }
    show::train_summary(&summary).iter().for_each(|l| outln!("{l}"));
    if let Some(line) = show::mpi_traffic(&summary, cluster) {
        outln!("{line}");
    }
    match spotdog::report::reward_curve(&summary.run_dir) {
        Ok([png, _]) => outln!("reward curve: {}", png.display()),
        Err(e) => eprintln!(
            "spotdog: the run is saved, but {e}; draw the reward curve later with `spotdog plot {}`",
            summary.run_dir.display()
        ),
    }
    Ok(if summary.interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
}

fn run_select(args: &SelectArgs) -> anyhow::Result<()> {
    let req = args.request();
    let started = std::time::Instant::now();
    let done = train_pool(args.threads)?.install(|| select::run(&req))?;
    outln!("{}", show::select_header(&req.spec, done.judged.len(), started.elapsed().as_secs_f64()));
    for c in select::rank(&done.judged).iter().take(10) {
        outln!("  {}", show::candidate(c));
    }
    let Some((iteration, out)) = &done.chosen else {
        return Err(anyhow!("{}", show::nothing_selected(&req, &done)));
    };
    let score = done.judged.iter().find(|c| c.iteration == *iteration).map_or(f64::NAN, |c| c.score_deg);
    outln!(
        "chosen: iteration {iteration} (score {score:.2}°) → {}; every candidate in {}",
        out.display(),
        done.csv.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = |r: anyhow::Result<()>| r.map(|()| ExitCode::SUCCESS);
    let result = match &cli.command {
        Command::Train(args) => on_cluster(args.threads, |c| run_train(args, c)),
        Command::Eval(args) => done(run_eval(args)),
        Command::Plot { run_dir } => done(
            spotdog::report::reward_curve(run_dir)
                .map(|[png, svg]| outln!("wrote {} and {}", png.display(), svg.display()))
                .map_err(anyhow::Error::from),
        ),
        Command::Report(args) => done(run_report(args)),
        Command::Config(ConfigCommand::Dump { out }) => done(run_config_dump(out)),
        Command::Select(args) => done(run_select(args)),
        Command::Export(args) => done(run_export(args)),
        Command::Sweep(args) => on_cluster(args.threads, |c| done(run_sweep(args, c))),
        Command::Drive(args) => done(run_drive(args)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("spotdog: {e}");
            ExitCode::from(2)
        }
    }
}
