//! The report of a sweep folder: each run's claims and walks passed, their spread per
//! recipe, and a figure of them.

use std::path::{Path, PathBuf};

use super::ReportError;
use crate::claims::{self, ATTITUDE, Beyond, Passed, STEADY};
use crate::plot::{self, Panel, Series};
use crate::sweep::{self, RunResult};

/// Reads the `summary.json` that `spotdog sweep` wrote into `sweep_dir`.
pub fn read_summary(sweep_dir: &Path) -> Result<Vec<RunResult>, ReportError> {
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
    Ok(results)
}

/// Summarises the sweep in `sweep_dir` (its `summary.json`, written by `spotdog sweep`)
/// into `out`: `report.md` with the per-recipe spread and the per-run claims, and a figure
/// of each run's largest deviations and walks passed (`fig_sweep.png`, `.svg`).
pub fn sweep_report(sweep_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let results = read_summary(sweep_dir)?;
    crate::io::all_or_nothing(|| sweep_report_files(sweep_dir, out, &results))
}

fn sweep_report_files(sweep_dir: &Path, out: &Path, results: &[RunResult]) -> Result<Vec<PathBuf>, ReportError> {
    let mut files: Vec<PathBuf> = plot::figure(&out.join("fig_sweep"), &panels(results))?.into();
    let every = results.iter().filter(|r| r.judgement.meets_claims()).count();
    let md = format!(
        "# spotdog sweep report\n\nThe sweep in `{}`: {} runs, {every} of which ship a policy that meets every claim ({}). Each run's shipped policy is judged on {} s walks straight up the claim slopes (the sweep's `--claim-seeds`), beside the PID on the same walks, and on the walks beyond the paper (the coarse and fine slope × heading grids on sensor seed 1, hills 1–20).\n\n## Per recipe (mean ± standard deviation over the training seeds; the worst run in brackets)\n\n{}\n## Per run\n\n{}\n![sweep](fig_sweep.png)\n",
        sweep_dir.display(),
        results.len(),
        claims::every_claim_in_words(results[0].judgement.policy.slopes.first().map_or(0, |s| s.walks)),
        claims::WALK_S,
        sweep::recipe_table(results),
        sweep::runs_table(results)
    );
    let md_path = out.join("report.md");
    crate::io::write_atomic(&md_path, md.as_bytes())?;
    files.push(md_path);
    Ok(files)
}

/// One set of the walks beyond the paper.
type Pick = fn(&Beyond) -> Passed;

/// The recipes of `results`, in order of first appearance.
fn recipes(results: &[RunResult]) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.recipe.as_str()) {
            names.push(&r.recipe);
        }
    }
    names
}

/// One panel of the largest deviations per training seed beside their limits, one of
/// the walks within the limits or passed (%).
fn panels(results: &[RunResult]) -> [Panel; 2] {
    let names = recipes(results);
    let (mut dev, mut passed) = (Vec::new(), Vec::new());
    for (k, recipe) in names.iter().enumerate() {
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.recipe == *recipe).collect();
        let named = |what: String| if names.len() == 1 { what } else { format!("{what} ({recipe})") };
        let series = |name: String, color: usize, f: &dyn Fn(&RunResult) -> Option<f64>| Series {
            name: named(name),
            points: rs.iter().filter_map(|r| f(r).map(|y| (r.seed as f64, y))).collect(),
            color,
            dashed: k > 0,
            faint: false,
        };
        let pct = |p: usize, n: usize| 100.0 * p as f64 / n.max(1) as f64;
        for (i, c) in ATTITUDE.iter().enumerate() {
            let slope = move |r: &RunResult| r.judgement.policy.slopes.get(i).copied();
            dev.push(series(format!("{}° up", c.slope_deg), i, &|r| slope(r).map(|s| s.worst_dev_deg())));
            passed.push(series(c.label(), i, &|r| slope(r).map(|s| pct(s.within, s.walks))));
        }
        for (band, label) in sweep::band_labels().into_iter().enumerate() {
            let worst = move |r: &RunResult| sweep::fine_worst(&r.judgement).map(|f| f[band]);
            dev.push(series(format!("fine grid {label}"), ATTITUDE.len() + band, &worst));
        }
        let sets: [(&str, Pick); 3] =
            [("coarse grid", |b| b.coarse), ("fine grid", |b| b.fine), ("hills", |b| b.hills)];
        for (i, (what, g)) in sets.into_iter().enumerate() {
            let share = move |r: &RunResult| r.judgement.beyond.as_ref().map(|b| pct(g(b).passed, g(b).walks));
            passed.push(series(what.to_string(), ATTITUDE.len() + i, &share));
        }
    }
    dev.extend(limit_lines(results));
    [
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
    ]
}

/// Dashed lines at the claims' limits across the seeds walked.
fn limit_lines(results: &[RunResult]) -> Vec<Series> {
    let seeds = results.iter().map(|r| r.seed as f64);
    let (x0, x1) = (seeds.clone().fold(f64::MAX, f64::min), seeds.fold(f64::MIN, f64::max));
    let line = |name: String, y: f64, color: usize| Series {
        name,
        points: vec![(x0, y), (x1, y)],
        color,
        dashed: true,
        faint: false,
    };
    let attitude = ATTITUDE
        .iter()
        .enumerate()
        .map(|(i, c)| line(format!("limit {}° ({}° up)", c.limit_deg, c.slope_deg), c.limit_deg, i));
    let labels = sweep::band_labels();
    let steady =
        STEADY.iter().zip(labels).enumerate().map(|(i, (b, label))| {
            line(format!("limit {}° (grid {label})", b.limit_deg), b.limit_deg, ATTITUDE.len() + i)
        });
    attitude.chain(steady).collect()
}
