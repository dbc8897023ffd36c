//! Configuration files: serde structs with `deny_unknown_fields`, one loader for all of
//! them, and validation that names the file, the key, the bad value and what is allowed.
//!
//! Units are in the key names (`_m`, `_kg`, `_nm`, `_rad_s`, `_hz`, `_deg`).

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// One thing wrong with a configuration value.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted key, e.g. `leg.l1_m`.
    pub key: String,
    /// The value found, as text.
    pub value: String,
    /// What would be accepted.
    pub allowed: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` = {}: {}", self.key, self.value, self.allowed)
    }
}

/// A configuration that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this kind of config (syntax, unknown or missing
    /// key, wrong type).
    #[error("config file {}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, which names the key and line.
        message: String,
    },
    /// A file named by a run file that is not there.
    #[error(
        "cannot read the {key} file {} named by {} ({key} = {name:?}; paths are relative to the folder of the run file, so copy robot.toml and sim.toml beside it or give their paths): {source}",
        path.display(),
        run_file.display()
    )]
    Named {
        /// `robot` or `sim`.
        key: String,
        /// The value in the run file.
        name: String,
        /// The run file.
        run_file: PathBuf,
        /// The file looked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Values that parse but are not allowed.
    #[error("config file {}: {}", path.display(), problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Everything wrong, in file order.
        problems: Vec<Problem>,
    },
}

impl ConfigError {
    /// The problems of an `Invalid` error (empty for the other kinds).
    pub fn problems(&self) -> &[Problem] {
        match self {
            Self::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

/// Collects validation problems.
#[derive(Debug, Default)]
pub struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    /// Records a problem.
    pub fn fail(&mut self, key: &str, value: impl fmt::Display, allowed: impl Into<String>) {
        self.problems.push(Problem { key: key.to_string(), value: value.to_string(), allowed: allowed.into() });
    }
    /// `value` must be finite and > 0.
    pub fn positive(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value > 0.0) {
            self.fail(key, value, "must be a positive finite number");
        }
    }
    /// `value` must be finite and ≥ 0.
    pub fn non_negative(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value >= 0.0) {
            self.fail(key, value, "must be a finite number ≥ 0");
        }
    }
    /// `value` must be finite and in `[lo, hi]`.
    pub fn within(&mut self, key: &str, value: f64, lo: f64, hi: f64) {
        if !(value.is_finite() && (lo..=hi).contains(&value)) {
            self.fail(key, value, format!("must be between {lo} and {hi}"));
        }
    }
    /// True when nothing has failed so far.
    pub fn is_clean(&self) -> bool {
        self.problems.is_empty()
    }
    fn finish(self, path: &Path) -> Result<(), ConfigError> {
        if self.problems.is_empty() {
            Ok(())
        } else {
            Err(ConfigError::Invalid { path: path.to_path_buf(), problems: self.problems })
        }
    }
}

/// A configuration that can check its own values.
pub trait Validate {
    /// Records every problem in `check`.
    fn validate(&self, check: &mut Checker);
}

/// Parses TOML text as config `T` and validates it; `path` names the source in errors.
pub fn from_toml_str<T: DeserializeOwned + Validate>(text: &str, path: &Path) -> Result<T, ConfigError> {
    let value: T =
        toml::from_str(text).map_err(|e| ConfigError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
    let mut check = Checker::default();
    value.validate(&mut check);
    check.finish(path)?;
    Ok(value)
}

/// Parses one of the config files compiled into the binary (`name` is its path under the
/// repository). They are tested to parse and validate (tests/config.rs, tests/pid.rs), so a
/// failure here is a build defect, not a user error.
pub fn builtin<T: DeserializeOwned + Validate>(text: &str, name: &str) -> T {
    from_toml_str(text, Path::new(name)).unwrap_or_else(|e| panic!("built-in {name} is invalid: {e}"))
}

/// Reads, parses and validates config file `path`.
pub fn load<T: DeserializeOwned + Validate>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io { path: path.to_path_buf(), source })?;
    from_toml_str(&text, path)
}

mod robot;
mod sim;
mod train;

pub use robot::*;
pub use sim::*;
pub use train::*;

/// Leaves an off (zero) optional term out of a resolved config, so that configs written
/// before the term existed keep their hash.
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The built-in PID gains, `configs/pid.toml` (the PID baseline reads them).
pub const DEFAULT_PID_TOML: &str = include_str!("../../configs/pid.toml");

/// Why `spotdog config dump` wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum DumpError {
    /// A file of that name is already there.
    #[error("{} already exists: nothing written; choose an empty folder for --out", .0.display())]
    Exists(PathBuf),
    /// The folder could not be made.
    #[error("cannot create {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// Writes the built-in configs (train, robot, sim, PID and smoke files) into `out`, to
/// edit and train from, never over an existing file; returns the files written.
pub fn dump(out: &Path) -> Result<Vec<PathBuf>, DumpError> {
    let files = [
        ("train.toml", DEFAULT_TRAIN_TOML),
        ("robot.toml", DEFAULT_ROBOT_TOML),
        ("sim.toml", DEFAULT_SIM_TOML),
        ("pid.toml", DEFAULT_PID_TOML),
        ("smoke.toml", DEFAULT_SMOKE_TOML),
    ];
    if let Some((name, _)) = files.iter().find(|(name, _)| out.join(name).exists()) {
        return Err(DumpError::Exists(out.join(name)));
    }
    // All of them, or (a failure on the way) none.
    let files: Vec<(PathBuf, Vec<u8>)> =
        files.iter().map(|(name, text)| (out.join(name), text.as_bytes().to_vec())).collect();
    crate::io::write_files(&files)?;
    Ok(files.into_iter().map(|(path, _)| path).collect())
}
