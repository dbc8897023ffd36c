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

use rayon::prelude::*;

use crate::cluster::{Cluster, Wire};
use crate::config::{self, Setup};
use crate::env::Scenario;
use crate::eval;
use crate::eval::PolicyController;
use crate::io::write_atomic;
use crate::policy;
use crate::sim::terrain::TerrainKind;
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

/// How a run's best policy does on the results table's claims over the claim seeds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Claims {
    /// Walks per slope.
    pub walks: usize,
    /// 5° walks completed with max(roll, pitch) deviation within 2°.
    pub within_5deg: usize,
    /// 11° walks completed within 3.5°.
    pub within_11deg: usize,
    /// Largest deviation on 5° (deg).
    pub worst_5deg: f64,
    /// Largest deviation on 11° (deg).
    pub worst_11deg: f64,
    /// Walks (both slopes) with lateral drift under 5% of the distance.
    pub drift_ok: usize,
    /// Mean speed on 11° (m/s).
    pub speed_11deg_mps: f64,
}

/// What one run of a sweep gave.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Its recipe.
    pub recipe: String,
    /// Its training seed.
    pub seed: u64,
    /// Its run directory.
    pub dir: String,
    /// The evaluation reward after the last iteration.
    pub final_eval: f64,
    /// The best evaluation reward.
    pub best_eval: f64,
    /// The iteration of the best.
    pub best_iteration: usize,
    /// Its best policy on the claims.
    pub claims: Claims,
}

impl Wire for RunResult {
    fn put(&self, out: &mut Vec<u8>) {
        let c = &self.claims;
        (
            self.recipe.clone(),
            (self.seed, (self.dir.clone(), (self.final_eval, (self.best_eval, self.best_iteration)))),
        )
            .put(out);
        (c.walks, (c.within_5deg, (c.within_11deg, (c.worst_5deg, (c.worst_11deg, (c.drift_ok, c.speed_11deg_mps))))))
            .put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let (recipe, (seed, (dir, (final_eval, (best_eval, best_iteration))))) = Wire::take(input)?;
        let (walks, (within_5deg, (within_11deg, (worst_5deg, (worst_11deg, (drift_ok, speed_11deg_mps)))))) =
            Wire::take(input)?;
        let claims = Claims { walks, within_5deg, within_11deg, worst_5deg, worst_11deg, drift_ok, speed_11deg_mps };
        Some(Self { recipe, seed, dir, final_eval, best_eval, best_iteration, claims })
    }
}

/// The claims of the policy in `file` on this robot: 10 s walks straight up 5° and 11° for
/// every claim seed.
pub fn claims(setup: &Setup, file: &Path, claim_seeds: &[u64]) -> Result<Claims, String> {
    let (policy, _) = policy::load(file).map_err(|e| e.to_string())?;
    let walks: Vec<(f64, eval::Metrics)> = [5.0, 11.0]
        .iter()
        .flat_map(|&s| claim_seeds.iter().map(move |&k| (s, k)))
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(slope, seed)| {
            let sc =
                Scenario { terrain: TerrainKind::Plane, slope_rad: f64::to_radians(slope), heading_rad: 0.0, seed };
            let mut c = PolicyController { policy: policy.clone() };
            eval::evaluate(&setup.robot, &setup.sim, sc, 10.0, &mut c, false).map(|o| (slope, o.metrics))
        })
        .collect::<Result<_, _>>()
        .map_err(|e| format!("cannot build the robot: {e}"))?;
    let on = |s: f64| walks.iter().filter(move |(x, _)| *x == s).map(|(_, m)| m);
    let within = |s: f64, limit: f64| on(s).filter(|m| m.completed() && m.largest_dev_deg() <= limit).count();
    let worst = |s: f64| on(s).map(eval::Metrics::largest_dev_deg).fold(0.0, f64::max);
    let n11 = on(11.0).count().max(1) as f64;
    Ok(Claims {
        walks: claim_seeds.len(),
        within_5deg: within(5.0, 2.0),
        within_11deg: within(11.0, 3.5),
        worst_5deg: worst(5.0),
        worst_11deg: worst(11.0),
        drift_ok: walks.iter().filter(|(_, m)| m.drift_pct() < 5.0).count(),
        speed_11deg_mps: on(11.0).map(|m| m.speed_mps).sum::<f64>() / n11,
    })
}

/// Trains (or resumes, or just reads if finished) one run and judges its best policy.
fn run_one(recipe: &Recipe, seed: u64, dir: &Path, claim_seeds: &[u64]) -> Result<RunResult, String> {
    let mut setup = recipe.setup.clone();
    let mut t = setup.settings();
    t.seed = seed;
    setup.set_settings(t);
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
    let claims = claims(&setup, &run.best(), claim_seeds).map_err(|e| format!("{name}: {e}"))?;
    Ok(RunResult {
        recipe: recipe.name.clone(),
        seed,
        dir: dir.display().to_string(),
        final_eval: last.map_or(f64::NAN, |r| r.eval_mean),
        best_eval: best.map_or(f64::NAN, |r| r.eval_mean),
        best_iteration: summary.best_iteration,
        claims,
    })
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
    claim_seeds: &[u64],
    cluster: &Cluster,
    on_done: &(dyn Fn(&Result<RunResult, String>) + Sync),
) -> Result<Vec<RunResult>, SweepError> {
    let jobs: Vec<(usize, u64)> = (0..recipes.len()).flat_map(|r| seeds.iter().map(move |&s| (r, s))).collect();
    let results = cluster.map(jobs.len(), |j| {
        let (r, seed) = jobs[j];
        let result = run_one(&recipes[r], seed, &run_dir(out, &recipes[r].name, seed), claim_seeds);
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

/// The per-recipe table (mean ± standard deviation over the seeds) as Markdown.
pub fn recipe_table(results: &[RunResult]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.recipe.as_str()) {
            names.push(&r.recipe);
        }
    }
    let mut s = String::from(
        "| recipe | runs | best eval | final eval | 5° within 2° | 11° within 3.5° | worst 5° | worst 11° | drift < 5% | 11° speed |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for name in names {
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.recipe == name).collect();
        let f = |g: &dyn Fn(&RunResult) -> f64| {
            let (m, sd) = mean_sd(&rs.iter().map(|r| g(r)).collect::<Vec<_>>());
            format!("{m:.2} ± {sd:.2}")
        };
        let walks = rs.first().map_or(0, |r| r.claims.walks);
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} of {walks} | {} of {walks} | {}° | {}° | {} of {} | {} m/s |",
            rs.len(),
            f(&|r| r.best_eval),
            f(&|r| r.final_eval),
            f(&|r| r.claims.within_5deg as f64),
            f(&|r| r.claims.within_11deg as f64),
            f(&|r| r.claims.worst_5deg),
            f(&|r| r.claims.worst_11deg),
            f(&|r| r.claims.drift_ok as f64),
            2 * walks,
            f(&|r| r.claims.speed_11deg_mps),
        );
    }
    s
}

/// Writes `out/summary.csv` (one row per run) and `out/summary.md` (the runs and the
/// per-recipe table); returns their paths.
pub fn write_summary(out: &Path, results: &[RunResult], claim_seeds: &[u64]) -> Result<[PathBuf; 2], SweepError> {
    let mut csv = String::from(
        "recipe,seed,run_dir,best_eval,best_iteration,final_eval,walks,within_2deg_on_5deg,within_3.5deg_on_11deg,worst_5deg,worst_11deg,drift_under_5pct,speed_11deg_mps\n",
    );
    let mut runs = String::from(
        "| recipe | seed | best eval (iteration) | final eval | 5° within 2° | 11° within 3.5° | worst 5° | worst 11° | drift < 5% | 11° speed |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let c = &r.claims;
        let _ = writeln!(
            csv,
            "\"{}\",{},\"{}\",{},{},{},{},{},{},{},{},{},{}",
            r.recipe,
            r.seed,
            r.dir,
            r.best_eval,
            r.best_iteration,
            r.final_eval,
            c.walks,
            c.within_5deg,
            c.within_11deg,
            c.worst_5deg,
            c.worst_11deg,
            c.drift_ok,
            c.speed_11deg_mps
        );
        let _ = writeln!(
            runs,
            "| {} | {} | {:.1} ({}) | {:.1} | {}/{} | {}/{} | {:.2}° | {:.2}° | {}/{} | {:.3} m/s |",
            r.recipe,
            r.seed,
            r.best_eval,
            r.best_iteration,
            r.final_eval,
            c.within_5deg,
            c.walks,
            c.within_11deg,
            c.walks,
            c.worst_5deg,
            c.worst_11deg,
            c.drift_ok,
            2 * c.walks,
            c.speed_11deg_mps
        );
    }
    let md = format!(
        "# Sweep\n\nClaims: the best policy of each run, 10 s straight up 5° and 11° for sensor seeds {}.\n\n\
         ## Per recipe (mean ± standard deviation over the training seeds)\n\n{}\n## Per run\n\n{runs}",
        crate::report::seeds_label(claim_seeds),
        recipe_table(results)
    );
    let (csv_path, md_path) = (out.join("summary.csv"), out.join("summary.md"));
    write_atomic(&csv_path, csv.as_bytes())?;
    write_atomic(&md_path, md.as_bytes())?;
    Ok([csv_path, md_path])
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
}
