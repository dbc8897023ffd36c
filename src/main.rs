//! The `spotdog` command line: parse, load, call the library, print.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::anyhow;
use clap::Parser;
use spotdog::cluster::Cluster;
use spotdog::config::Setup;
use spotdog::env::Scenario;
use spotdog::eval::PolicyController;
use spotdog::eval::{self, Controller, OpenLoop};
use spotdog::policy;
use spotdog::sim::terrain::TerrainKind;
use spotdog::train::{self, LogRow, TrainSummaryView};

mod cli;
use cli::*;

/// `println!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! outln {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*), true) };
}

/// `print!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*), false) };
}

fn run_report(args: &ReportArgs) -> anyhow::Result<()> {
    if let Some(dir) = &args.sweep {
        for f in spotdog::report::sweep_report(dir, &args.out)? {
            outln!("wrote {}", f.display());
        }
        return Ok(());
    }
    let setup = match &args.config {
        Some(path) => Setup::load(path)?,
        None => Setup::builtin(),
    };
    let policy_path = match (&args.policy, &args.run) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(run)) => Some(spotdog::rundir::RunDir::new(run).best()),
        (None, None) => None,
    };
    let (policy, prov) = policy::load_or_shipped(policy_path.as_deref())?;
    let policy_name = policy::describe(policy_path.as_deref(), &policy, &prov);
    let pid = match &args.pid {
        Some(path) => spotdog::pid::PidConfig::load(path)?,
        None => spotdog::pid::PidConfig::builtin(),
    };
    let beyond = spotdog::claims::BeyondWalks::default();
    let beyond = (!args.paper_only).then_some(&beyond);
    let r = spotdog::report::report(
        &setup,
        spotdog::report::NamedPolicy { policy: &policy, name: &policy_name },
        &pid,
        &args.out,
        args.run.as_deref(),
        &args.seeds.0,
        beyond,
    )?;
    for f in &r.files {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

/// `spotdog config dump`: the built-in configs as files, never over an existing one.
fn run_config_dump(out: &Path) -> anyhow::Result<()> {
    let files = [
        ("train.toml", spotdog::config::DEFAULT_TRAIN_TOML),
        ("robot.toml", spotdog::config::DEFAULT_ROBOT_TOML),
        ("sim.toml", spotdog::config::DEFAULT_SIM_TOML),
        ("pid.toml", spotdog::pid::DEFAULT_PID_TOML),
        ("smoke.toml", spotdog::config::DEFAULT_SMOKE_TOML),
    ];
    if let Some((name, _)) = files.iter().find(|(name, _)| out.join(name).exists()) {
        return Err(anyhow!(
            "{} already exists: nothing written; choose an empty folder for --out",
            out.join(name).display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| anyhow!("cannot create {}: {e}", out.display()))?;
    for (name, text) in files {
        spotdog::io::write_atomic(&out.join(name), text.as_bytes())?;
        outln!("wrote {}", out.join(name).display());
    }
    outln!(
        "train from them with `spotdog train --config {}` (robot.toml and sim.toml are found beside it)",
        out.join("train.toml").display()
    );
    Ok(())
}

fn load_pid(path: Option<&Path>) -> anyhow::Result<spotdog::pid::PidConfig> {
    match path {
        Some(path) => spotdog::pid::PidConfig::load(path).map_err(anyhow::Error::msg),
        None => Ok(spotdog::pid::PidConfig::builtin()),
    }
}

/// `--conditions`: names of [`Condition::ALL`], or `all`; nominal when none are given.
fn parse_conditions(names: &[String]) -> anyhow::Result<Vec<spotdog::grid::Condition>> {
    use spotdog::grid::Condition;
    if names.is_empty() {
        return Ok(vec![Condition::Nominal]);
    }
    if names.iter().any(|n| n == "all") {
        return Ok(Condition::ALL.to_vec());
    }
    names.iter().map(|n| Condition::parse(n.trim()).map_err(|e| anyhow!("--conditions: {e}, or `all`"))).collect()
}

fn run_grid(args: &EvalArgs, setup: &Setup) -> anyhow::Result<()> {
    use spotdog::grid;
    let slopes = if args.grid_slopes.is_empty() { grid::default_slopes_deg() } else { args.grid_slopes.clone() };
    let headings =
        if args.grid_headings.is_empty() { grid::default_headings_deg() } else { args.grid_headings.clone() };
    let conditions = parse_conditions(&args.conditions)?;
    let terrain = match args.terrain {
        TerrainArg::Plane => TerrainKind::Plane,
        TerrainArg::Hills => TerrainKind::Hills,
        TerrainArg::Ramp => {
            anyhow::bail!("--grid walks a plane or hills (--terrain plane or hills); walk the ramp without --grid");
        }
    };
    let seeds = args.grid_seeds.as_ref().map_or_else(|| vec![args.seed], |s| s.0.clone());
    // With --controller, only that one; otherwise the policy, the PID and the open loop.
    let wanted = |c: ControllerArg| args.controller.is_none_or(|k| k == c);
    let policy = match wanted(ControllerArg::Policy) {
        true => Some(policy::load_or_shipped(args.policy.as_deref())?.0),
        false => None,
    };
    let pid = if wanted(ControllerArg::Pid) { Some(load_pid(args.pid.as_deref())?) } else { None };
    let controllers = grid::controllers(policy, pid, wanted(ControllerArg::OpenLoop));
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
    let cells = grid::run(&setup.robot, &setup.sim, &walks).map_err(|e| anyhow!("cannot build the robot: {e}"))?;
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow!("cannot create {}: {e}", args.out.display()))?;
    let csv = grid::csv(&cells).map_err(|e| anyhow!("cannot format the grid: {e}"))?;
    spotdog::io::write_atomic(&args.out.join("grid.csv"), &csv)?;
    let json = serde_json::to_string_pretty(&cells).map_err(|e| anyhow!("cannot format the grid: {e}"))?;
    spotdog::io::write_atomic(&args.out.join("grid.json"), json.as_bytes())?;
    let table = grid::text_table(&cells, &slopes, &headings);
    spotdog::io::write_atomic(&args.out.join("grid.txt"), table.as_bytes())?;
    out!("{table}");
    outln!(
        "{} walks of {:.0} s in {:.1} s; written {}/grid.txt, grid.csv, grid.json",
        cells.len(),
        args.seconds,
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    let repeats = grid::mirrored_cells(&slopes, &headings);
    if terrain == TerrainKind::Plane && repeats > 0 {
        outln!(
            "note: on a plane −s° at heading h is the same walk as s° at h + 180°: {repeats} of the {} slope × heading cells repeat another, so {} situations",
            slopes.len() * headings.len(),
            slopes.len() * headings.len() - repeats
        );
    }
    Ok(())
}

fn run_eval(args: &EvalArgs) -> anyhow::Result<()> {
    let setup = match &args.config {
        Some(path) => Setup::load(path)?,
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
        let mut controller = spotdog::onboard::ExternalProgram::spawn(program)?;
        let name = format!("onboard {}", program.display());
        let outcome = eval::evaluate_onboard(
            &setup.robot,
            &setup.sim,
            scenario,
            args.seconds,
            &name,
            &mut controller,
            args.trace.is_some() || args.animate.is_some(),
        )?;
        return finish_eval(args, &setup, scenario, &outcome);
    }
    let kind = args.controller.unwrap_or(ControllerArg::Policy);
    let mut controller: Box<dyn Controller> = match kind {
        ControllerArg::OpenLoop => Box::new(OpenLoop),
        ControllerArg::Policy => {
            let (policy, _) = policy::load_or_shipped(args.policy.as_deref())?;
            Box::new(PolicyController { policy })
        }
        ControllerArg::Pid => Box::new(spotdog::pid::Pid::new(load_pid(args.pid.as_deref())?)),
    };
    let keep_trace = args.trace.is_some() || args.animate.is_some();
    let outcome = eval::evaluate(&setup.robot, &setup.sim, scenario, args.seconds, controller.as_mut(), keep_trace)
        .map_err(|e| anyhow!("cannot build the robot: {e}"))?;
    finish_eval(args, &setup, scenario, &outcome)
}

fn run_export(args: &ExportArgs) -> anyhow::Result<()> {
    let (policy, provenance) = policy::load_or_shipped(args.policy.as_deref())?;
    let setup = match (&args.config, &args.policy) {
        (Some(path), _) => Setup::load(path)?,
        // A policy of a run directory: the config it was trained with.
        (None, Some(file)) => match train::trained_config(file, &provenance.config_hash) {
            Some(setup) => {
                outln!("spotdog export: the config of {} (the run the policy comes from)", file.display());
                setup
            }
            None => Setup::builtin(),
        },
        (None, None) => Setup::builtin(),
    };
    let source = match &args.policy {
        Some(p) => format!("{}", p.display()),
        None => "the shipped policies/spotdog.toml".to_string(),
    };
    let done = spotdog::export::export(&setup, &policy, &provenance, &source, &args.out)?;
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

fn finish_eval(args: &EvalArgs, setup: &Setup, scenario: Scenario, outcome: &eval::Outcome) -> anyhow::Result<()> {
    if let Some(path) = &args.trace {
        let bytes = eval::trace_csv(&outcome.trace).map_err(|e| anyhow!("cannot format the trace: {e}"))?;
        spotdog::io::write_atomic(path, &bytes)?;
    }
    if let Some(path) = &args.animate {
        let terrain = spotdog::sim::terrain::Terrain::new(
            scenario.terrain,
            scenario.slope_rad,
            scenario.heading_rad,
            scenario.seed,
            &setup.sim.terrain,
        );
        spotdog::replay::animate(path, &setup.robot, &terrain, &outcome.trace)?;
    }
    if args.json {
        let json = serde_json::to_string(&outcome.metrics).map_err(|e| anyhow!("cannot format the metrics: {e}"))?;
        outln!("{json}");
    } else {
        outln!("{}", eval::summary(&outcome.metrics));
        if let Some(path) = &args.trace {
            outln!("  trace         {} ({} rows)", path.display(), outcome.trace.len());
        }
    }
    Ok(())
}

/// The ranks of the MPI job this process is in (with the `mpi` feature), else this
/// process alone.
fn cluster() -> anyhow::Result<Cluster> {
    #[cfg(feature = "mpi")]
    {
        Cluster::mpi().ok_or_else(|| anyhow!("cannot initialise MPI"))
    }
    #[cfg(not(feature = "mpi"))]
    {
        Ok(Cluster::local())
    }
}

/// Runs `f` on the cluster with `threads` worker threads (per rank); under MPI an error
/// on one rank ends the whole job, never a hang.
fn on_cluster(threads: Option<u64>, f: impl FnOnce(&Cluster) -> anyhow::Result<ExitCode>) -> anyhow::Result<ExitCode> {
    let cluster = cluster()?.with_pool(train_pool(threads)?);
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

/// A rank other than 0 of an MPI training job: takes rank 0's resolved config and walks
/// its share of every iteration; rank 0 owns the run directory and the terminal.
fn run_train_worker(cluster: &Cluster) -> anyhow::Result<ExitCode> {
    let text: String = cluster.share(None);
    let setup: Setup = spotdog::config::from_toml_str(&text, Path::new("the config rank 0 resolved"))?;
    let never = AtomicBool::new(false);
    train::run_on(&setup, Path::new(""), &never, &mut |_, _| {}, cluster)?;
    Ok(ExitCode::SUCCESS)
}

fn run_sweep(args: &SweepArgs, cluster: &Cluster) -> anyhow::Result<()> {
    let root = cluster.is_root();
    // Rank 0 reads the config and names the folder; every rank builds the same recipes.
    let shared: Option<(String, String)> = if root {
        let base = match &args.config {
            Some(path) => Setup::load(path)?,
            None => Setup::builtin(),
        };
        let out = args.out.clone().unwrap_or_else(|| {
            let t = spotdog::rundir::timestamped("runs");
            let name = t.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            PathBuf::from(format!("runs/sweep-{name}"))
        });
        Some((base.to_toml(), out.display().to_string()))
    } else {
        None
    };
    let (text, out) = cluster.share(shared);
    let out = PathBuf::from(out);
    let mut base: Setup = spotdog::config::from_toml_str(&text, Path::new("the sweep's base config"))?;
    if let Some(n) = args.iterations {
        let mut t = base.settings();
        t.set_total_iterations(n as usize);
        base.set_settings(t);
    }
    let recipes = spotdog::sweep::recipes(&base, &args.sets)?;
    let seeds = &args.seeds.0;
    if root {
        std::fs::create_dir_all(&out).map_err(|e| anyhow!("cannot create {}: {e}", out.display()))?;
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
        Ok(r) => {
            let p = &r.judgement.policy.slopes;
            outln!(
                "  {} seed {}: ships {} (iteration {}); 5° within 2° {}/{}, 11° within 3.5° {}/{}{}; every claim: {}",
                r.recipe,
                r.seed,
                r.shipped,
                r.shipped_iteration,
                p[0].within,
                p[0].walks,
                p[1].within,
                p[1].walks,
                r.judgement
                    .beyond
                    .as_ref()
                    .map_or_else(String::new, |b| format!(", coarse {} fine {} hills {}", b.coarse, b.fine, b.hills)),
                if r.judgement.meets_claims() { "yes" } else { "no" }
            )
        }
        Err(e) => eprintln!("spotdog sweep: {e}"),
    };
    let pid = load_pid(args.pid.as_deref())?;
    let spec = spotdog::sweep::JudgeSpec { claim_seeds: args.claim_seeds.0.clone(), pid, beyond: !args.paper_only };
    let results = spotdog::sweep::sweep(&recipes, seeds, &out, &spec, cluster, &on_done)?;
    if root {
        let [csv, json, md] = spotdog::sweep::write_summary(&out, &results, &args.claim_seeds.0)?;
        outln!("{}", spotdog::sweep::recipe_table(&results));
        outln!("summary: {}, {} and {}", md.display(), csv.display(), json.display());
    }
    Ok(())
}

/// Trains; the exit code is 130 when Ctrl-C stopped the run early (after a checkpoint).
fn run_train(args: &TrainArgs, cluster: &Cluster) -> anyhow::Result<ExitCode> {
    if !cluster.is_root() {
        return run_train_worker(cluster);
    }
    let (setup, dir) = match &args.resume {
        Some(dir) => {
            let (setup, extended) = train::resume_setup(dir, args.iterations.map(|n| n as usize))?;
            if let Some(before) = extended {
                outln!(
                    "spotdog train: {} extended from {before} to {} iterations (its last stage is longer)",
                    dir.display(),
                    setup.settings().total_iterations()
                );
            }
            (setup, dir.clone())
        }
        None => {
            let mut setup = match &args.config {
                Some(path) => Setup::load(path)?,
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
            let dir = args.out.clone().unwrap_or_else(|| spotdog::rundir::timestamped("runs"));
            train::start(&setup, &dir)?;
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
    let summary = train::run_on(&setup, &dir, &stop, &mut on_row, cluster)?;
    if let Some(b) = &bar {
        if summary.interrupted { b.abandon() } else { b.finish() }
    }
    print_train_summary(&summary, &dir);
    if let Some((iteration, j)) = &summary.chosen {
        let p = &j.policy.slopes;
        outln!(
            "chosen to ship on held-out walks: iteration {iteration} (5° within 2° {}/{}, 11° within 3.5° {}/{}{}) -> {}; every judgement in {}",
            p[0].within,
            p[0].walks,
            p[1].within,
            p[1].walks,
            j.beyond
                .as_ref()
                .map_or_else(String::new, |b| format!(", coarse {} fine {} hills {}", b.coarse, b.fine, b.hills)),
            spotdog::rundir::RunDir::new(&dir).selected().display(),
            spotdog::rundir::RunDir::new(&dir).choose_csv().display()
        );
    }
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

fn run_select(args: &SelectArgs) -> anyhow::Result<()> {
    use spotdog::select;
    let config = spotdog::rundir::RunDir::new(&args.run).config();
    if !config.exists() {
        return Err(anyhow!("{} is not a run directory: it has no config.toml", args.run.display()));
    }
    let setup = Setup::load_resolved(&config)?;
    let spec = select::SelectSpec {
        slopes_deg: args.slopes.clone(),
        limits_deg: args.limits.clone(),
        seeds: args.seeds.0.clone(),
        seconds: args.seconds,
        max_drift_pct: select::DEFAULT_MAX_DRIFT_PCT,
        any_heading: args.any_heading.then(|| select::AnyHeading::report(&args.seeds.0)),
    };
    let candidates: Vec<_> = select::history(&args.run)?
        .into_iter()
        .filter(|(it, _)| *it >= args.from && args.to.is_none_or(|to| *it <= to))
        .collect();
    if candidates.is_empty() {
        let to = args.to.map_or_else(|| "the last".to_string(), |t| t.to_string());
        return Err(anyhow!("--from {} --to {to}: {} has no iteration in that range", args.from, args.run.display()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.map_or(0, |t| t as usize))
        .build()
        .map_err(|e| anyhow!("cannot start the worker threads: {e}"))?;
    let started = std::time::Instant::now();
    let judged = pool.install(|| select::judge(&setup, &candidates, &spec))?;
    let csv_path = args.run.join(spotdog::rundir::SELECT_CSV);
    spotdog::io::write_atomic(&csv_path, select::csv(&spec, &judged).as_bytes())?;
    let ranked = select::rank(&judged);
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
        return Err(anyhow!(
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
    let bytes = std::fs::read(&best.path).map_err(|e| anyhow!("cannot read {}: {e}", best.path.display()))?;
    spotdog::io::write_atomic(&out, &bytes)?;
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
            .map_err(anyhow::Error::from),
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
