//! `spotdog sweep`: a grid of whole training runs — recipes (config keys set to values)
//! × training seeds — each in its own run directory, judged on the results table's claims,
//! and summarised per run and per recipe.
//!
//! The runs are jobs of a [`Cluster`]: alone they share this process's threads (several
//! runs at once, each spreading its rollouts over the same threads); under MPI each rank
//! trains the runs j ≡ rank (mod K). A run that a finished or interrupted sweep left behind
//! is resumed (or, finished, just judged), so a sweep can be restarted.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::claims::{self, Judgement};
use crate::cluster::{Cluster, Wire};
use crate::config::{self, Setup};
use crate::io::write_files;
use crate::policy;
use crate::train;

/// One `--set KEY=V1,V2,…`: a key of the resolved config (dotted, array items by index,
/// e.g. `ars.step_size`, `sim.reward.w_pitch`, `stage.1.iterations`) and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key.
    pub key: String,
    /// The values, as TOML (a bare word that is not TOML is a string).
    pub values: Vec<String>,
}

/// Parses `KEY=V1,V2,…`.
pub fn parse_set(text: &str) -> Result<Override, String> {
    let allowed = "--set takes KEY=VALUE[,VALUE…], e.g. ars.step_size=0.01,0.02 or sim.reward.w_pitch=2";
    let (key, values) = text.split_once('=').ok_or_else(|| format!("`{text}` has no `=`: {allowed}"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!("`{text}`: `{key}` is not a dotted key: {allowed}"));
    }
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().any(String::is_empty) {
        return Err(format!("`{text}` has an empty value: {allowed}"));
    }
    Ok(Override { key: key.to_string(), values })
}

/// A sweep that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A recipe's config is not valid.
    #[error("recipe {recipe}: {message}")]
    Recipe {
        /// The recipe.
        recipe: String,
        /// What is wrong.
        message: String,
    },
    /// Runs failed.
    #[error("{0}")]
    Runs(String),
    /// The summary could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// One recipe: a name (its overrides, or `base`) and its config.
#[derive(Debug, Clone)]
pub struct Recipe {
    /// `key=value+key=value`, or `base` without overrides.
    pub name: String,
    /// The config.
    pub setup: Setup,
}

fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node: &mut toml::Value = match table.get_mut(parts[0]) {
        Some(v) => v,
        None => {
            let keys: Vec<&String> = table.keys().collect();
            return Err(format!("`{}` is not a section or key of the config (it has {keys:?})", parts[0]));
        }
    };
    for (i, part) in parts.iter().enumerate().skip(1) {
        let last = i + 1 == parts.len();
        let here = parts[..i].join(".");
        node = match node {
            toml::Value::Table(t) if last => {
                t.insert(part.to_string(), value);
                return Ok(());
            }
            toml::Value::Table(t) => {
                if !t.contains_key(*part) {
                    return Err(format!("`{here}` has no `{part}` (it has {:?})", t.keys().collect::<Vec<_>>()));
                }
                match t.get_mut(*part) {
                    Some(v) => v,
                    None => return Err(format!("`{here}` has no `{part}`")),
                }
            }
            toml::Value::Array(a) => {
                let n = a.len();
                let idx: usize =
                    part.parse().map_err(|_| format!("`{here}` is a list: index it by number (0 to {})", n - 1))?;
                let item = a.get_mut(idx).ok_or_else(|| format!("`{here}` has {n} items: {idx} is not one"))?;
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
            _ => return Err(format!("`{here}` is a value, not a section")),
        };
    }
    Err(format!("`{key}` names a section, not a value"))
}

fn toml_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(text.to_string())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Every combination of the overrides' values applied to `base`, validated.
pub fn recipes(base: &Setup, sets: &[Override]) -> Result<Vec<Recipe>, SweepError> {
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for o in sets {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                o.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((o.key.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|c| {
            let name = if c.is_empty() {
                "base".to_string()
            } else {
                c.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join("+")
            };
            let fail = |message: String| SweepError::Recipe { recipe: name.clone(), message };
            let mut table: toml::Table = toml::from_str(&base.to_toml()).map_err(|e| fail(e.to_string()))?;
            for (k, v) in &c {
                set_key(&mut table, k, toml_value(v)).map_err(|m| fail(format!("--set {k}={v}: {m}")))?;
            }
            let text = toml::to_string(&table).map_err(|e| fail(e.to_string()))?;
            let setup: Setup = config::from_toml_str(&text, Path::new(&format!("the config of recipe {name}")))
                .map_err(|e| fail(e.to_string()))?;
            Ok(Recipe { name, setup })
        })
        .collect()
}

/// What one run of a sweep gave.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// Its recipe.
    pub recipe: String,
    /// Its training seed.
    pub seed: u64,
    /// Its run directory.
    pub dir: String,
    /// The file the run wrote to ship: `policy_selected.toml` when it chose one itself
    /// (`[choose]`), else `policy_best.toml`.
    pub shipped: String,
    /// The iteration of the shipped policy.
    pub shipped_iteration: usize,
    /// The evaluation reward after the last iteration.
    pub final_eval: f64,
    /// The best evaluation reward.
    pub best_eval: f64,
    /// The iteration of the best.
    pub best_iteration: usize,
    /// Training time of the run (s, the log's last row).
    pub train_s: f64,
    /// The shipped policy judged: the claims over the claim seeds, beside the PID, and
    /// (unless the sweep is paper-only) the walks beyond the paper.
    pub judgement: Judgement,
}

impl Wire for RunResult {
    fn put(&self, out: &mut Vec<u8>) {
        serde_json::to_string(self).unwrap_or_default().put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        serde_json::from_str(&String::take(input)?).ok()
    }
}

/// How a sweep judges each run's shipped policy.
#[derive(Debug, Clone, PartialEq)]
pub struct JudgeSpec {
    /// Sensor seeds of the claim walks.
    pub claim_seeds: Vec<u64>,
    /// The PID the claims compare with.
    pub pid: crate::pid::PidConfig,
    /// Also the walks beyond the paper (the report's grids and hills).
    pub beyond: bool,
}

/// Judges the policy in `file` on `setup`'s robot: the claim walks (and the PID's), and
/// the walks beyond the paper if asked.
pub fn judge_file(setup: &Setup, file: &Path, spec: &JudgeSpec) -> Result<Judgement, String> {
    let (policy, _) = policy::load(file).map_err(|e| e.to_string())?;
    let plan = claims::Plan {
        seeds: spec.claim_seeds.clone(),
        limit_share: 1.0,
        pid: Some(spec.pid.clone()),
        beyond: spec.beyond.then(claims::BeyondWalks::default),
    };
    claims::judge(setup, &policy, &plan).map_err(|e| format!("cannot build the robot: {e}"))
}

/// Trains (or resumes, or just reads if finished) one run and judges the policy it ships.
fn run_one(recipe: &Recipe, seed: u64, dir: &Path, spec: &JudgeSpec) -> Result<RunResult, String> {
    let setup = recipe.setup.clone().overridden(Some(seed), None);
    let name = format!("{} seed {seed}", recipe.name);
    let run = crate::rundir::RunDir::new(dir);
    if run.holds_run() {
        let there = Setup::load_resolved(&run.config()).map_err(|e| format!("{name}: {e}"))?;
        if there.hash() != setup.hash() {
            return Err(format!(
                "{name}: {} holds a run of another config (hash {}, this recipe's is {}): remove it or choose another --out",
                dir.display(),
                there.hash(),
                setup.hash()
            ));
        }
    } else {
        train::start(&setup, dir).map_err(|e| format!("{name}: {e}"))?;
    }
    let never = AtomicBool::new(false);
    let summary =
        train::run_on(&setup, dir, &never, &mut |_, _| {}, &Cluster::local()).map_err(|e| format!("{name}: {e}"))?;
    let best = summary.log.iter().find(|r| r.iteration == summary.best_iteration);
    let last = summary.log.last();
    let shipped = run.shipped();
    let (_, prov) = policy::load(&shipped).map_err(|e| format!("{name}: {e}"))?;
    let judgement = judge_file(&setup, &shipped, spec).map_err(|e| format!("{name}: {e}"))?;
    Ok(RunResult {
        recipe: recipe.name.clone(),
        seed,
        dir: dir.display().to_string(),
        shipped: shipped.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        shipped_iteration: prov.iteration,
        final_eval: last.map_or(f64::NAN, |r| r.eval_mean),
        best_eval: best.map_or(f64::NAN, |r| r.eval_mean),
        best_iteration: summary.best_iteration,
        // To the millisecond, as the log keeps it (a finished run read back says the same).
        train_s: last.map_or(f64::NAN, |r| (r.elapsed_s * 1000.0).round() / 1000.0),
        judgement,
    })
}

/// The recipes and the folder of a sweep, the same on every rank: rank 0 passes its base
/// config and folder (the other ranks `None`), every rank then builds the same recipes
/// from it (with `iterations`, if given, as every run's total); rank 0 makes the folder.
pub fn plan(
    root: Option<(Setup, PathBuf)>,
    sets: &[Override],
    iterations: Option<usize>,
    cluster: &Cluster,
) -> Result<(Vec<Recipe>, PathBuf), SweepError> {
    let shared = root.as_ref().map(|(base, out)| (base.to_toml(), out.display().to_string()));
    let (text, out) = cluster.share(shared);
    let fail = |message: String| SweepError::Recipe { recipe: "base".into(), message };
    let base: Setup = config::from_toml_str::<Setup>(&text, Path::new("the sweep's base config"))
        .map_err(|e| fail(e.to_string()))?
        .overridden(None, iterations);
    let out = PathBuf::from(out);
    if cluster.is_root() {
        crate::io::create_dir_all(&out)?;
    }
    Ok((recipes(&base, sets)?, out))
}

/// The run directory of `recipe` and `seed` under `out`.
pub fn run_dir(out: &Path, recipe: &str, seed: u64) -> PathBuf {
    out.join(recipe).join(format!("seed-{seed}"))
}

/// Trains every recipe × seed into `out/<recipe>/seed-<seed>` on `cluster` and returns
/// the results in recipe, seed order (on every rank). `on_done` sees each run as it ends
/// on this rank.
pub fn sweep(
    recipes: &[Recipe],
    seeds: &[u64],
    out: &Path,
    spec: &JudgeSpec,
    cluster: &Cluster,
    on_done: &(dyn Fn(&Result<RunResult, String>) + Sync),
) -> Result<Vec<RunResult>, SweepError> {
    let jobs: Vec<(usize, u64)> = (0..recipes.len()).flat_map(|r| seeds.iter().map(move |&s| (r, s))).collect();
    let results = cluster.map(jobs.len(), |j| {
        let (r, seed) = jobs[j];
        let result = run_one(&recipes[r], seed, &run_dir(out, &recipes[r].name, seed), spec);
        on_done(&result);
        result
    });
    let failed: Vec<String> = results.iter().filter_map(|r| r.as_ref().err().cloned()).collect();
    if !failed.is_empty() {
        return Err(SweepError::Runs(format!("{} of {} runs failed: {}", failed.len(), jobs.len(), failed.join("; "))));
    }
    Ok(results.into_iter().filter_map(Result::ok).collect())
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len().max(1) as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// (mean, sd, worst) of `xs`, where `worst` picks the worse of two values. An infinite
/// value (a deviation of a walk that did not complete) is left out of the mean and said
/// apart, so that one run's failure does not read as `inf ± NaN`.
fn spread(xs: &[f64], worst: fn(f64, f64) -> f64) -> String {
    let finite: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let failed = xs.len() - finite.len();
    if finite.is_empty() && failed > 0 {
        return "– (a walk did not complete in every run)".to_string();
    }
    let (m, sd) = mean_sd(&finite);
    let w = finite.iter().copied().reduce(worst).unwrap_or(f64::NAN);
    match failed {
        0 => format!("{m:.2} ± {sd:.2} ({w:.2})"),
        n => format!("{m:.2} ± {sd:.2} ({w:.2}) over {} runs; a walk did not complete in {n}", finite.len()),
    }
}

/// The largest deviation of the fine grid in each band of [`claims::STEADY`] (deg;
/// infinite when a walk there did not complete), or `None` without the walks.
pub fn fine_worst(j: &Judgement) -> Option<[f64; claims::STEADY.len()]> {
    let b = j.beyond.as_ref()?;
    Some(std::array::from_fn(|band| {
        b.fine_worst_deg
            .iter()
            .filter(|(s, _)| claims::steady_band(*s) == band)
            .map(|(_, d)| d.unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max)
    }))
}

/// The bands of [`claims::STEADY`] in words: `≤ 7°`, `over 7°`.
pub fn band_labels() -> Vec<String> {
    let s = &claims::STEADY;
    (0..s.len()).map(|i| s[i].label(i.checked_sub(1).map(|j| &s[j]))).collect()
}

/// The claims straight up in words, `5° within 2°`, for table headers.
fn claim_labels() -> Vec<String> {
    claims::ATTITUDE.iter().map(claims::AttitudeClaim::label).collect()
}

fn deg(x: f64) -> String {
    if x.is_finite() { format!("{x:.2}°") } else { "fell".into() }
}

/// One row per run as Markdown: what the policy it ships does on every claim.
pub fn runs_table(results: &[RunResult]) -> String {
    let [c5, c11] = claims::ATTITUDE.map(|c| c.slope_deg);
    let [l5, l11] = [&claim_labels()[0], &claim_labels()[1]];
    let bands = band_labels().join(" / ");
    let mut s = format!(
        "| recipe | seed | shipped (iteration) | {l5} | {l11} | worst {c5}° / {c11}° | worst drift | {c11}° speed | better than PID ({c5}° / {c11}°) | coarse / fine / hills | fine grid worst {bands} | every claim |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let j = &r.judgement;
        let [p5, p11] = [&j.policy.slopes[0], &j.policy.slopes[1]];
        let vs = |k: usize| match &j.pid {
            Some(q) => {
                if j.policy.slopes[k].better_than(&q.slopes[k]) {
                    "yes"
                } else {
                    "no"
                }
            }
            None => "–",
        };
        let beyond = j.beyond.as_ref().map_or_else(|| "–".into(), |b| format!("{}, {}, {}", b.coarse, b.fine, b.hills));
        let fine = fine_worst(j).map_or_else(|| "–".into(), |f| f.map(deg).join(" / "));
        let _ = writeln!(
            s,
            "| {} | {} | {} ({}) | {}/{} | {}/{} | {:.2}° / {:.2}° | {:.1}% | {:.3} m/s | {} / {} | {beyond} | {fine} | {} |",
            r.recipe,
            r.seed,
            r.shipped,
            r.shipped_iteration,
            p5.within,
            p5.walks,
            p11.within,
            p11.walks,
            p5.worst_dev_deg(),
            p11.worst_dev_deg(),
            p5.worst_drift_pct.max(p11.worst_drift_pct),
            p11.mean_speed_mps,
            vs(0),
            vs(1),
            if j.meets_claims() { "**yes**" } else { "no" },
        );
    }
    s
}

/// The per-recipe table as Markdown: how many runs meet every claim, and the spread of
/// each figure over the seeds (mean ± standard deviation, and the worst run).
pub fn recipe_table(results: &[RunResult]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.recipe.as_str()) {
            names.push(&r.recipe);
        }
    }
    let [c5, c11] = claims::ATTITUDE.map(|c| c.slope_deg);
    let [l5, l11] = [&claim_labels()[0], &claim_labels()[1]];
    let [b0, b1] = [&band_labels()[0], &band_labels()[1]];
    let mut s = format!(
        "| recipe | runs | every claim | {l5} | {l11} | worst {c5}° (°) | worst {c11}° (°) | worst drift (%) | better than PID | coarse passed | fine passed | hills passed | fine worst {b0} (°) | fine worst {b1} (°) | training (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for name in names {
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.recipe == name).collect();
        let col = |g: &dyn Fn(&RunResult) -> f64, worst: fn(f64, f64) -> f64| {
            spread(&rs.iter().map(|r| g(r)).collect::<Vec<_>>(), worst)
        };
        let beyond = |g: fn(&claims::Beyond) -> claims::Passed| {
            if rs.iter().all(|r| r.judgement.beyond.is_some()) {
                col(&|r| r.judgement.beyond.as_ref().map_or(f64::NAN, |b| g(b).passed as f64), f64::min)
            } else {
                "–".into()
            }
        };
        let fine = |band: usize| {
            if rs.iter().all(|r| r.judgement.beyond.is_some()) {
                col(&|r| fine_worst(&r.judgement).map_or(f64::NAN, |f| f[band]), f64::max)
            } else {
                "–".into()
            }
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {} of {} | {} | {} | {} | {} | {} | {} of {} | {} | {} | {} | {} | {} | {} |",
            rs.len(),
            rs.iter().filter(|r| r.judgement.meets_claims()).count(),
            rs.len(),
            col(&|r| r.judgement.policy.slopes[0].within as f64, f64::min),
            col(&|r| r.judgement.policy.slopes[1].within as f64, f64::min),
            col(&|r| r.judgement.policy.slopes[0].worst_dev_deg(), f64::max),
            col(&|r| r.judgement.policy.slopes[1].worst_dev_deg(), f64::max),
            col(&|r| r.judgement.policy.slopes.iter().map(|x| x.worst_drift_pct).fold(0.0, f64::max), f64::max),
            rs.iter().filter(|r| r.judgement.beats_pid()).count(),
            rs.len(),
            beyond(|b| b.coarse),
            beyond(|b| b.fine),
            beyond(|b| b.hills),
            fine(0),
            fine(1),
            col(&|r| r.train_s, f64::max),
        );
    }
    s
}

/// The sweep's summary file names under its folder.
pub const SUMMARY_JSON: &str = "summary.json";

/// Writes `out/summary.csv` (one row per run), `out/summary.json` (every judgement, what
/// `spotdog report --sweep` reads) and `out/summary.md` (the per-recipe and per-run
/// tables); returns their paths.
pub fn write_summary(out: &Path, results: &[RunResult], claim_seeds: &[u64]) -> Result<[PathBuf; 3], SweepError> {
    let [c5, c11] = claims::ATTITUDE.map(|c| c.slope_deg);
    let [w5, w11] = claims::ATTITUDE.map(|c| c.column());
    let b = claims::STEADY[0].up_to_deg;
    let mut csv = format!(
        "recipe,seed,run_dir,shipped,shipped_iteration,best_eval,best_iteration,final_eval,train_s,walks,{w5},{w11},worst_{c5}deg,worst_{c11}deg,worst_drift_pct,speed_{c11}deg_mps,better_than_pid,coarse_passed,fine_passed,hills_passed,fine_worst_to_{b}deg,fine_worst_over_{b}deg,every_claim\n",
    );
    for r in results {
        let j = &r.judgement;
        let [p5, p11] = [&j.policy.slopes[0], &j.policy.slopes[1]];
        let b = j.beyond.as_ref();
        let passed = |g: fn(&claims::Beyond) -> claims::Passed| b.map(|b| g(b).passed.to_string()).unwrap_or_default();
        let fine = fine_worst(j);
        let _ = writeln!(
            csv,
            "\"{}\",{},\"{}\",{},{},{},{},{},{:.1},{},{},{},{:.4},{:.4},{:.3},{:.4},{},{},{},{},{},{},{}",
            r.recipe,
            r.seed,
            r.dir,
            r.shipped,
            r.shipped_iteration,
            r.best_eval,
            r.best_iteration,
            r.final_eval,
            r.train_s,
            p5.walks,
            p5.within,
            p11.within,
            p5.worst_dev_deg(),
            p11.worst_dev_deg(),
            p5.worst_drift_pct.max(p11.worst_drift_pct),
            p11.mean_speed_mps,
            j.beats_pid(),
            passed(|b| b.coarse),
            passed(|b| b.fine),
            passed(|b| b.hills),
            fine.map(|f| format!("{:.4}", f[0])).unwrap_or_default(),
            fine.map(|f| format!("{:.4}", f[1])).unwrap_or_default(),
            j.meets_claims(),
        );
    }
    let md = format!(
        "# Sweep\n\nEach run's shipped policy (the one it wrote to ship: `policy_selected.toml` when the run chose one on held-out walks, else `policy_best.toml`), {}-s walks straight up {c5}° and {c11}° for sensor seeds {}, beside the PID on the same walks; and the walks beyond the paper (coarse and fine slope × heading grids on sensor seed 1, hills 1–20). \"Every claim\": {}.\n\n\
         ## Per recipe (mean ± standard deviation over the training seeds; the worst run in brackets)\n\n{}\n## Per run\n\n{}",
        claims::WALK_S,
        crate::seeds::seeds_label(claim_seeds),
        claims::every_claim_in_words(claim_seeds.len()),
        recipe_table(results),
        runs_table(results)
    );
    let json = serde_json::to_string_pretty(results).unwrap_or_default();
    let paths = [out.join("summary.csv"), out.join(SUMMARY_JSON), out.join("summary.md")];
    // The three together, or (a failure on the way) none.
    write_files(&[
        (paths[0].clone(), csv.into_bytes()),
        (paths[1].clone(), json.into_bytes()),
        (paths[2].clone(), md.into_bytes()),
    ])?;
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_make_every_combination_and_name_bad_keys() {
        let base = Setup::builtin();
        let sets = [parse_set("ars.step_size=0.01,0.02").unwrap(), parse_set("stage.1.iterations=3").unwrap()];
        let rs = recipes(&base, &sets).unwrap();
        assert_eq!(rs.len(), 2);
        assert_eq!(rs[1].name, "ars.step_size=0.02+stage.1.iterations=3");
        assert_eq!(rs[1].setup.ars.step_size, 0.02);
        assert_eq!(rs[1].setup.stage[1].iterations, 3);
        let err = recipes(&base, &[parse_set("ars.stepsize=0.1").unwrap()]).unwrap_err().to_string();
        assert!(err.contains("stepsize"), "{err}");
        let err = recipes(&base, &[parse_set("ars.step_size=-1").unwrap()]).unwrap_err().to_string();
        assert!(err.contains("ars.step_size") && err.contains("-1"), "{err}");
        let err = recipes(&base, &[parse_set("stage.9.iterations=3").unwrap()]).unwrap_err().to_string();
        assert!(err.contains("is not one"), "{err}");
        assert!(parse_set("ars.step_size").is_err());
        assert!(parse_set("ars.step_size=0.1,").is_err());
    }

    #[test]
    fn a_walk_that_did_not_complete_is_said_apart_from_the_spread() {
        assert_eq!(spread(&[3.0, 5.0], f64::max), "4.00 ± 1.41 (5.00)");
        assert_eq!(
            spread(&[3.0, f64::INFINITY, 5.0], f64::max),
            "4.00 ± 1.41 (5.00) over 2 runs; a walk did not complete in 1"
        );
        assert_eq!(spread(&[f64::INFINITY], f64::max), "– (a walk did not complete in every run)");
    }
}
