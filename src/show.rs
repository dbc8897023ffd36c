//! What the command line prints: stdout that survives a closed pipe, and the lines each
//! subcommand shows of the library's typed results.

use spotdog::claims::{Judgement, SlopeWalks};
use spotdog::cluster::Cluster;
use spotdog::select::{Candidate, Request as SelectRequest, SelectSpec, Selection};
use spotdog::sweep::RunResult;
use spotdog::train::{LogRow, Prepared, TrainSummary, TrainSummaryView};

/// `println!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! outln {
    ($($arg:tt)*) => { $crate::show::write_stdout(format_args!($($arg)*), true) };
}

/// `print!` that survives a closed pipe (see [`write_stdout`]).
macro_rules! out {
    ($($arg:tt)*) => { $crate::show::write_stdout(format_args!($($arg)*), false) };
}

/// Writes to stdout; a closed pipe (`spotdog eval --json | head -c 100`) ends the program
/// quietly instead of panicking like `print!` does.
pub fn write_stdout(args: std::fmt::Arguments, newline: bool) {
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

/// Each claim with its walks within, e.g. `5° within 2° 19/20`.
pub fn within(slopes: &[SlopeWalks]) -> String {
    slopes.iter().map(|s| format!("{} {}/{}", s.claim.label(), s.within, s.walks)).collect::<Vec<_>>().join(", ")
}

/// The claims and, if walked, the walks beyond the paper of a judgement.
pub fn judgement(j: &Judgement) -> String {
    let beyond = j
        .beyond
        .as_ref()
        .map_or_else(String::new, |b| format!(", coarse {} fine {} hills {}", b.coarse, b.fine, b.hills));
    format!("{}{beyond}", within(&j.policy.slopes))
}

/// One line of a training run's progress.
pub fn train_row(r: &LogRow, v: &TrainSummaryView) -> (String, String) {
    let msg = format!(
        "eval {:.1} (best {:.1} @ {}), {} falls, {:.2} m",
        r.eval_mean, v.best_eval, v.best_iteration, r.eval_falls, r.eval_distance_m
    );
    let rollouts = if r.rollout_mean.is_nan() {
        "   –  (the initial policy)".to_string()
    } else {
        format!("{:.1}", r.rollout_mean)
    };
    let line = format!(
        "iteration {:>4}/{} [{}] rollouts {rollouts}  {msg}  {:.0} s",
        r.iteration, v.total, r.stage, r.elapsed_s
    );
    (msg, line)
}

/// The end of a training run: the reward's rise, the run directory and the policy the run
/// chose to ship, if it chose one.
pub fn train_summary(s: &TrainSummary) -> Vec<String> {
    let mut lines = Vec::new();
    let best = s.log.iter().find(|r| r.iteration == s.best_iteration);
    if let (Some(f), Some(b), Some(l)) = (s.log.first(), best, s.log.last()) {
        let gain = if f.eval_mean.abs() > 0.0 { 100.0 * (b.eval_mean - f.eval_mean) / f.eval_mean.abs() } else { 0.0 };
        lines.push(format!(
            "{} after {} iterations in {:.0} s: eval reward first {:.1}, best {:.1} (iteration {}, {:+.0}%), last {:.1}",
            if s.interrupted { "stopped" } else { "done" },
            l.iteration,
            l.elapsed_s,
            f.eval_mean,
            b.eval_mean,
            b.iteration,
            gain,
            l.eval_mean
        ));
    }
    let dir = spotdog::rundir::RunDir::new(&s.run_dir);
    lines.push(format!(
        "run directory: {} (policy_best.toml, policy_latest.toml, history/, log.csv, config.toml)",
        s.run_dir.display()
    ));
    if let Some((iteration, j)) = &s.chosen {
        let carried = match s.carried_to {
            Some(to) if s.steered_choice => format!(
                ", trained on to iteration {to}, chosen on held-out steered walks (every judgement in {})",
                dir.choose_steered_csv().display()
            ),
            Some(to) => format!(", trained on to iteration {to}"),
            None => String::new(),
        };
        lines.push(format!(
            "chosen to ship on held-out walks: iteration {iteration} ({}){carried} -> {}; every judgement in {}",
            judgement(j),
            dir.selected().display(),
            dir.choose_csv().display()
        ));
    }
    if !s.choice_times.is_empty() {
        let parts: Vec<String> = s
            .choice_times
            .iter()
            .map(|c| {
                let kind = if c.steered { "steered, " } else { "" };
                format!("{:.0} s ({kind}iterations {}-{})", c.seconds, c.iterations.0, c.iterations.1)
            })
            .collect();
        lines.push(format!("the choices on held-out walks took {}; {:.0} s in all", parts.join(", "), s.wall_s));
    }
    lines
}

/// A run of a sweep, as it ends.
pub fn sweep_run(r: &RunResult) -> String {
    format!(
        "  {} seed {}: ships {} (iteration {}); {}; every claim: {}",
        r.recipe,
        r.seed,
        r.shipped,
        r.shipped_iteration,
        judgement(&r.judgement),
        if r.judgement.meets_claims() { "yes" } else { "no" }
    )
}

/// One candidate of `spotdog select`.
pub fn candidate(c: &Candidate) -> String {
    let per = c
        .per_slope
        .iter()
        .map(|s| format!("{}°: {:.2} / {:.2}°", s.claim.slope_deg, s.worst_roll_deg, s.worst_pitch_deg))
        .collect::<Vec<_>>()
        .join("  ");
    let verdict = match (c.passes, c.any_heading) {
        (true, Some((p, n))) => format!("within the limits, every heading and hills ({p}/{n})"),
        (true, None) => "within the limits".to_string(),
        (false, Some((p, n))) => format!("within the limits, but passes {p} of {n} heading and hills walks"),
        (false, None) => "misses a limit".to_string(),
    };
    format!("iteration {:4}  score {:.2}°  {per}  {verdict}", c.iteration, c.score_deg)
}

/// `2 recipes × 4 seeds = 8 runs`.
pub fn runs(recipes: usize, seeds: usize) -> String {
    let s = |n: usize| if n == 1 { "" } else { "s" };
    format!("{recipes} recipe{} × {seeds} seed{} = {} runs", s(recipes), s(seeds), recipes * seeds)
}

/// `2 threads`, with the ranks of an MPI job.
pub fn threads(cluster: &Cluster) -> String {
    let t = cluster.threads();
    let ranks = match cluster.size() {
        1 => String::new(),
        k => format!(" per rank, {k} MPI ranks"),
    };
    format!("{t} thread{}{ranks}", if t == 1 { "" } else { "s" })
}

/// The first line of `spotdog train`: what trains where, and how (a stage that walks its
/// own N, b or rollout length named with them).
pub fn train_header(source: String, p: &Prepared, cluster: &Cluster) -> String {
    let s = &p.setup;
    let own: String = s
        .stage
        .iter()
        .filter(|st| st.directions.is_some() || st.top_directions.is_some() || st.episode_steps.is_some())
        .map(|st| {
            let (n, b, steps) = st.search(&s.ars);
            format!("; {}: N = {n}, b = {b}, {steps} steps", st.name)
        })
        .collect();
    format!(
        "spotdog train: {source} -> {} ({} iterations, N = {}, b = {}, {} steps{own}, {}, seed {}{})",
        p.dir.display(),
        s.settings().total_iterations(),
        s.ars.directions,
        s.ars.top_directions,
        s.ars.episode_steps,
        threads(cluster),
        s.seed,
        if s.randomize.is_some() { ", randomised robot and ground" } else { "" }
    )
}

/// The progress bar of a run of `total` iterations (on a terminal).
pub fn progress_bar(total: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} it  {elapsed_precise} ETA {eta_precise}  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// What rank 0 of an MPI job sent, per iteration (nothing alone).
pub fn mpi_traffic(s: &TrainSummary, cluster: &Cluster) -> Option<String> {
    (cluster.size() > 1).then(|| {
        let done = s.log.last().map_or(0, |r| r.iteration) - s.log.first().map_or(0, |r| r.iteration);
        format!(
            "MPI: rank 0 of {} sent {} bytes of results to the other ranks ({} per iteration)",
            cluster.size(),
            cluster.sent_bytes(),
            cluster.sent_bytes() / done.max(1) as u64
        )
    })
}

/// The first line of `spotdog select`'s answer.
pub fn select_header(spec: &SelectSpec, judged: usize, seconds: f64) -> String {
    let slopes = spec.slopes_deg.iter().map(|s| format!("{s}°")).collect::<Vec<_>>().join(", ");
    format!(
        "walked {judged} policies × {} slopes ({slopes}) × {} seeds in {seconds:.0} s; the best ten (worst roll / pitch per slope, score = mean largest deviation):",
        spec.slopes_deg.len(),
        spec.seeds.len(),
    )
}

/// Why `spotdog select` chose nothing.
pub fn nothing_selected(req: &SelectRequest, done: &Selection) -> String {
    let spec = &req.spec;
    let limits: Vec<String> =
        spec.slopes_deg.iter().zip(&spec.limits_deg).map(|(s, l)| format!("{s}°: {l}°")).collect();
    format!(
        "no iteration of {} meets the limits ({}){}; nothing written but {}",
        req.run.display(),
        limits.join(", "),
        if spec.any_heading { " and passes every heading and hills walk" } else { "" },
        done.csv.display()
    )
}

/// What `spotdog export` wrote, and how to build and try it.
pub fn exported(source: &str, done: &spotdog::export::Exported) -> Vec<String> {
    let dir = done.dir.display();
    let mut lines = vec![
        format!(
            "spotdog export: {source} -> {dir} (policy hash {}, config hash {})",
            done.policy_hash, done.config_hash
        ),
        format!("  wrote {}", spotdog::export::FILES.join(", ")),
    ];
    if let Some(trained) = &done.trained_config_hash {
        lines.push(format!(
            "  note: the policy was trained under config hash {trained}, not this config's {}: check that the robot, gait and estimator are the ones it was trained with",
            done.config_hash
        ));
    }
    lines.push(format!("  build and try it: make -C {dir} && spotdog eval --slope 11 --onboard {dir}/spotdog_example"));
    lines
}

/// The note on a plane grid whose cells repeat one another (none when none do).
pub fn grid_repeats(slopes: &[f64], headings: &[f64]) -> Option<String> {
    let (cells, repeats) = (slopes.len() * headings.len(), spotdog::grid::mirrored_cells(slopes, headings));
    (repeats > 0).then(|| {
        format!(
            "note: on a plane −s° at heading h is the same walk as s° at h + 180°: {repeats} of the {cells} slope × heading cells repeat another, so {} situations",
            cells - repeats
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_train_header_names_a_stage_that_walks_its_own_directions_or_rollouts() {
        let mut setup = spotdog::config::Setup::builtin();
        let prepared = |setup: &spotdog::config::Setup| Prepared {
            setup: setup.clone(),
            dir: std::path::PathBuf::from("runs/x"),
            extended_from: None,
        };
        let plain = train_header("t.toml".into(), &prepared(&setup), &Cluster::local());
        assert!(plain.contains("N = 16, b = 8, 250 steps, "), "{plain}");
        assert!(!plain.contains("; "), "{plain}");
        let name = setup.stage[2].name.clone();
        (setup.stage[2].directions, setup.stage[2].episode_steps) = (Some(32), Some(500));
        let own = train_header("t.toml".into(), &prepared(&setup), &Cluster::local());
        assert!(own.contains(&format!("N = 16, b = 8, 250 steps; {name}: N = 32, b = 8, 500 steps, ")), "{own}");
    }
}
