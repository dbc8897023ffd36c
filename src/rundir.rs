//! The run directory that `spotdog train` writes and `resume`, `plot`, `report`, `select`
//! and `sweep` read: its file names, and its log, in one place.
//!
//! ```text
//! RUN/config.toml                 the resolved config (robot, sim, training)
//! RUN/log.csv                     one row per iteration (LogRow), 0 = the initial policy
//! RUN/policy_latest.toml          the policy after the last iteration (the commit point)
//! RUN/policy_best.toml            the best evaluation so far (a tie: the later iteration)
//! RUN/history/iteration_NNNN.toml the policy after every iteration
//! RUN/reward.png, reward.svg      the reward curve (spotdog plot)
//! RUN/select.csv                  spotdog select's judgement
//! ```

use std::path::{Path, PathBuf};

use crate::io::{WriteError, write_atomic};

/// The resolved config.
pub const CONFIG: &str = "config.toml";
/// The training log.
pub const LOG: &str = "log.csv";
/// The latest policy.
pub const LATEST: &str = "policy_latest.toml";
/// The best policy.
pub const BEST: &str = "policy_best.toml";
/// The folder with every iteration's policy.
pub const HISTORY: &str = "history";
/// `spotdog select`'s judgement.
pub const SELECT_CSV: &str = "select.csv";
/// Where `spotdog select` puts its choice by default.
pub const SELECTED: &str = "policy_selected.toml";
/// The judgements of the run's own choice (`[choose]`).
pub const CHOOSE_CSV: &str = "choose.csv";
/// Every judgement of a steered choice (`choose_steered`), one row per candidate.
pub const CHOOSE_STEERED_CSV: &str = "choose_steered.csv";

/// A run directory (which need not exist yet).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// The run directory at `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }
    /// Its folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// True when it holds a run (its `config.toml` exists).
    pub fn holds_run(&self) -> bool {
        self.config().exists()
    }
    /// `config.toml`.
    pub fn config(&self) -> PathBuf {
        self.path.join(CONFIG)
    }
    /// `log.csv`.
    pub fn log(&self) -> PathBuf {
        self.path.join(LOG)
    }
    /// `policy_latest.toml`.
    pub fn latest(&self) -> PathBuf {
        self.path.join(LATEST)
    }
    /// `policy_best.toml`.
    pub fn best(&self) -> PathBuf {
        self.path.join(BEST)
    }

    /// `policy_selected.toml`: the policy the run (or `spotdog select`) chose to ship.
    pub fn selected(&self) -> PathBuf {
        self.path.join(SELECTED)
    }

    /// The file the run ships: [`Self::selected`] when it is there, else [`Self::best`].
    pub fn shipped(&self) -> PathBuf {
        if self.selected().exists() { self.selected() } else { self.best() }
    }

    /// `choose.csv`: every judgement of the run's own choice.
    pub fn choose_csv(&self) -> PathBuf {
        self.path.join(CHOOSE_CSV)
    }

    /// `choose_steered.csv`: the judgements of the steered choice.
    pub fn choose_steered_csv(&self) -> PathBuf {
        self.path.join(CHOOSE_STEERED_CSV)
    }
    /// `history/`.
    pub fn history_dir(&self) -> PathBuf {
        self.path.join(HISTORY)
    }
    /// The policy after iteration `iteration` (0 = the initial one).
    pub fn history(&self, iteration: usize) -> PathBuf {
        self.history_dir().join(format!("iteration_{iteration:04}.toml"))
    }

    /// The history files, by iteration.
    pub fn history_files(&self) -> Result<Vec<(usize, PathBuf)>, String> {
        let dir = self.history_dir();
        let entries = std::fs::read_dir(&dir).map_err(|e| {
            format!(
                "cannot read {}: {e} (a run directory of `spotdog train` keeps one policy per iteration there)",
                dir.display()
            )
        })?;
        let mut out = Vec::new();
        for entry in entries {
            let path = entry.map_err(|e| format!("cannot read {}: {e}", dir.display()))?.path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            if let Some(it) = name.strip_prefix("iteration_").and_then(|n| n.strip_suffix(".toml"))
                && let Ok(it) = it.parse::<usize>()
            {
                out.push((it, path));
            }
        }
        if out.is_empty() {
            return Err(format!("{} holds no iteration_NNNN.toml policies", dir.display()));
        }
        out.sort();
        Ok(out)
    }

    /// Writes `log.csv` (atomically): a header, then one row per entry of `rows`;
    /// `slopes_deg` names the per-slope evaluation columns. (The rows go through the csv
    /// crate field by field: serde's derive cannot spread the per-slope vector over
    /// columns named by the config.)
    pub fn write_log(&self, slopes_deg: &[f64], rows: &[LogRow]) -> Result<(), WriteError> {
        let path = self.log();
        let err = |e: csv::Error| WriteError { path: path.clone(), source: std::io::Error::other(e) };
        let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
        w.write_record(header(slopes_deg)).map_err(err)?;
        for r in rows {
            w.write_record(r.fields()).map_err(err)?;
        }
        let bytes = w.into_inner().map_err(|e| WriteError { path: path.clone(), source: e.into_error() })?;
        write_atomic(&path, &bytes)
    }

    /// Reads `log.csv`: its per-slope column names and its rows.
    pub fn read_log(&self) -> Result<Log, String> {
        let path = self.log();
        let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut r = csv::ReaderBuilder::new().from_reader(&bytes[..]);
        let head = r.headers().map_err(|e| format!("{}: {e}", path.display()))?.clone();
        let names: Vec<&str> = head.iter().collect();
        let slopes: Vec<String> = names
            .iter()
            .filter_map(|h| h.strip_prefix("eval_").and_then(|s| s.strip_suffix("deg")).map(String::from))
            .collect();
        if names != header_of(&slopes) {
            return Err(format!(
                "{}: its header is not a spotdog training log's ({})",
                path.display(),
                header_of(&slopes).join(",")
            ));
        }
        let mut rows = Vec::new();
        for (i, record) in r.records().enumerate() {
            let line = i + 2;
            let record = record.map_err(|e| format!("{} line {line}: {e}", path.display()))?;
            let row = LogRow::parse(&record, slopes.len()).ok_or_else(|| {
                format!(
                    "{} line {line}: not a log row: {}",
                    path.display(),
                    record.iter().collect::<Vec<_>>().join(",")
                )
            })?;
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(format!("{} has no rows", path.display()));
        }
        Ok(Log { slopes, rows })
    }
}

/// `folder/YYYYMMDD-HHMMSS` for now (UTC): the default name of a new run directory.
pub fn timestamped(folder: &str) -> PathBuf {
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
    Path::new(folder).join(format!("{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60))
}

/// A training log as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The evaluation slopes' column names (`5`, `11`, … as in `eval_5deg`).
    pub slopes: Vec<String>,
    /// The rows, in file order.
    pub rows: Vec<LogRow>,
}

/// One row of `log.csv`: one iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRow {
    /// Iteration (0 = the initial policy, before any update).
    pub iteration: usize,
    /// Curriculum stage name.
    pub stage: String,
    /// Mean of the iteration's 2N rollout returns (NaN, an empty field, at iteration 0).
    pub rollout_mean: f64,
    /// Largest rollout return.
    pub rollout_max: f64,
    /// Smallest rollout return.
    pub rollout_min: f64,
    /// σ_R of the update.
    pub sigma_r: f64,
    /// ‖Δθ‖ of the update.
    pub update_norm: f64,
    /// Mean evaluation return over the evaluation slopes.
    pub eval_mean: f64,
    /// Evaluation return per slope, in the order of `eval.slopes_deg`.
    pub eval_per_slope: Vec<f64>,
    /// Mean distance walked in the evaluation walks (m).
    pub eval_distance_m: f64,
    /// Evaluation walks that fell.
    pub eval_falls: usize,
    /// Control steps of the rollouts and evaluations so far (an evaluation kept from the
    /// iteration before, as a stage that trains only the command columns keeps it, counts
    /// as walked again, so a resumed run logs the same).
    pub env_steps: u64,
    /// Wall time so far (s).
    pub elapsed_s: f64,
}

fn header_of(slopes: &[String]) -> Vec<String> {
    let mut h: Vec<String> =
        ["iteration", "stage", "rollout_mean", "rollout_max", "rollout_min", "sigma_r", "update_norm", "eval_mean"]
            .map(String::from)
            .to_vec();
    h.extend(slopes.iter().map(|s| format!("eval_{s}deg")));
    h.extend(["eval_distance_m", "eval_falls", "env_steps", "elapsed_s"].map(String::from));
    h
}

fn header(slopes_deg: &[f64]) -> Vec<String> {
    header_of(&slopes_deg.iter().map(|s| format!("{s}")).collect::<Vec<_>>())
}

/// A number for the log: empty when there is none (iteration 0 has no rollouts).
fn field(x: f64) -> String {
    if x.is_nan() { String::new() } else { format!("{x}") }
}

impl LogRow {
    fn fields(&self) -> Vec<String> {
        let mut v = vec![
            self.iteration.to_string(),
            self.stage.clone(),
            field(self.rollout_mean),
            field(self.rollout_max),
            field(self.rollout_min),
            field(self.sigma_r),
            format!("{}", self.update_norm),
            format!("{}", self.eval_mean),
        ];
        v.extend(self.eval_per_slope.iter().map(|x| format!("{x}")));
        v.extend([
            format!("{}", self.eval_distance_m),
            self.eval_falls.to_string(),
            self.env_steps.to_string(),
            format!("{:.3}", self.elapsed_s),
        ]);
        v
    }

    fn parse(f: &csv::StringRecord, n_slopes: usize) -> Option<Self> {
        if f.len() != 12 + n_slopes {
            return None;
        }
        let num = |i: usize| f.get(i)?.parse::<f64>().ok();
        // The rollout columns are empty on iteration 0 (and "NaN" in logs of older versions).
        let rollout = |i: usize| if f.get(i)?.is_empty() { Some(f64::NAN) } else { num(i) };
        Some(Self {
            iteration: f.get(0)?.parse().ok()?,
            stage: f.get(1)?.to_string(),
            rollout_mean: rollout(2)?,
            rollout_max: rollout(3)?,
            rollout_min: rollout(4)?,
            sigma_r: rollout(5)?,
            update_norm: num(6)?,
            eval_mean: num(7)?,
            eval_per_slope: (0..n_slopes).map(|i| num(8 + i)).collect::<Option<Vec<_>>>()?,
            eval_distance_m: num(8 + n_slopes)?,
            eval_falls: f.get(9 + n_slopes)?.parse().ok()?,
            env_steps: f.get(10 + n_slopes)?.parse().ok()?,
            elapsed_s: num(11 + n_slopes)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(iteration: usize, stage: &str) -> LogRow {
        LogRow {
            iteration,
            stage: stage.into(),
            rollout_mean: if iteration == 0 { f64::NAN } else { 1.5 },
            rollout_max: if iteration == 0 { f64::NAN } else { 2.0 },
            rollout_min: if iteration == 0 { f64::NAN } else { 1.0 },
            sigma_r: if iteration == 0 { f64::NAN } else { 0.25 },
            update_norm: 0.125,
            eval_mean: 229.8629234129449,
            eval_per_slope: vec![234.5440779980531, 225.1817688278367],
            eval_distance_m: 0.10664921378878138,
            eval_falls: 0,
            env_steps: 100,
            elapsed_s: 0.0183,
        }
    }

    #[test]
    fn the_log_reads_back_what_was_written_and_keeps_its_format() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::new(dir.path());
        let rows = vec![row(0, "gentle"), row(1, "a, stage with a comma")];
        run.write_log(&[5.0, 11.0], &rows).unwrap();
        let text = std::fs::read_to_string(run.log()).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "iteration,stage,rollout_mean,rollout_max,rollout_min,sigma_r,update_norm,eval_mean,eval_5deg,eval_11deg,eval_distance_m,eval_falls,env_steps,elapsed_s"
            )
        );
        assert_eq!(
            lines.next(),
            Some(
                "0,gentle,,,,,0.125,229.8629234129449,234.5440779980531,225.1817688278367,0.10664921378878138,0,100,0.018"
            )
        );
        let log = run.read_log().unwrap();
        assert_eq!(log.slopes, ["5", "11"]);
        assert_eq!(log.rows[1].stage, "a, stage with a comma");
        assert!(log.rows[0].rollout_mean.is_nan());
        assert_eq!(log.rows[1].eval_per_slope, rows[1].eval_per_slope);
        assert_eq!(log.rows[1].elapsed_s, 0.018);
    }

    #[test]
    fn a_foreign_or_broken_log_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::new(dir.path());
        std::fs::write(run.log(), "a,b\n1,2\n").unwrap();
        assert!(run.read_log().unwrap_err().contains("not a spotdog training log"));
        run.write_log(&[5.0, 11.0], &[row(0, "s")]).unwrap();
        let mut text = std::fs::read_to_string(run.log()).unwrap();
        text += "1,s,x,,,,0,1,1,1,1,0,1,1\n";
        std::fs::write(run.log(), text).unwrap();
        let err = run.read_log().unwrap_err();
        assert!(err.contains("line 3"), "{err}");
        // Logs of older versions wrote NaN where the rollout fields are now empty.
        std::fs::write(run.log(), "iteration,stage,rollout_mean,rollout_max,rollout_min,sigma_r,update_norm,eval_mean,eval_5deg,eval_distance_m,eval_falls,env_steps,elapsed_s\n0,s,NaN,NaN,NaN,NaN,0,1,1,0.1,0,5,0.1\n").unwrap();
        assert!(run.read_log().unwrap().rows[0].sigma_r.is_nan());
    }
}
