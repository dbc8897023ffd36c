//! The linear policy a = W·s (paper eq. 18), W ∈ R^{12×11}, with an optional running
//! mean/std state normaliser (ARS V2-t), and its human-readable TOML file.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::gait::{ACTION_DIM, action_names};
use crate::obs::{OBS_DIM, OBS_NAMES};

/// The file format tag written into every policy file.
pub const FORMAT: &str = "spotdog-policy-1";

/// Running mean and variance of the observations (Welford), for V2-t.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalizer {
    /// Number of states seen.
    pub count: u64,
    /// Running mean of each observation component.
    pub mean: Vec<f64>,
    /// Running sum of squared deviations (Welford's M2) of each component.
    pub m2: Vec<f64>,
    /// States seen per component, once a stage that trains only some components has
    /// frozen the statistics of the others ([`Normalizer::push_only`]); empty while every
    /// component has seen `count`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub counts: Vec<u64>,
}

impl Normalizer {
    /// A normaliser that has seen nothing (identity transform).
    pub fn new() -> Self {
        Self { count: 0, mean: vec![0.0; OBS_DIM], m2: vec![0.0; OBS_DIM], counts: Vec::new() }
    }

    /// Adds one state.
    pub fn push(&mut self, s: &[f64; OBS_DIM]) {
        if !self.counts.is_empty() {
            return self.push_only(s, &[true; OBS_DIM]);
        }
        self.count += 1;
        let n = self.count as f64;
        for ((x, mean), m2) in s.iter().zip(&mut self.mean).zip(&mut self.m2) {
            let d = x - *mean;
            *mean += d / n;
            *m2 += d * (x - *mean);
        }
    }

    /// Adds one state to the statistics of the components where `which` is true; the
    /// others keep their mean and variance exactly (their own count stops).
    pub fn push_only(&mut self, s: &[f64; OBS_DIM], which: &[bool; OBS_DIM]) {
        if self.counts.is_empty() {
            self.counts = vec![self.count; OBS_DIM];
        }
        self.count += 1;
        for i in (0..OBS_DIM).filter(|&i| which[i]) {
            self.counts[i] += 1;
            let n = self.counts[i] as f64;
            let d = s[i] - self.mean[i];
            self.mean[i] += d / n;
            self.m2[i] += d * (s[i] - self.mean[i]);
        }
    }

    /// States seen by component `i`.
    pub fn count_of(&self, i: usize) -> u64 {
        self.counts.get(i).copied().unwrap_or(self.count)
    }

    /// Standard deviation of component `i`, floored so a constant component is not
    /// blown up (1 until two states have been seen).
    pub fn std(&self, i: usize) -> f64 {
        let count = self.count_of(i);
        if count < 2 {
            return 1.0;
        }
        (self.m2[i] / (count - 1) as f64).sqrt().max(1e-2)
    }

    /// (s − mean) / std.
    pub fn apply(&self, s: &[f64; OBS_DIM]) -> [f64; OBS_DIM] {
        std::array::from_fn(|i| (s[i] - self.mean[i]) / self.std(i))
    }
}

impl Default for Normalizer {
    fn default() -> Self {
        Self::new()
    }
}

/// The policy parameters: W and, for V2-t, the normaliser.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPolicy {
    /// W, row-major: `w[a][s]` maps observation component s to action component a.
    pub w: [[f64; OBS_DIM]; ACTION_DIM],
    /// The state normaliser (V2-t); `None` for V1-t.
    pub normalizer: Option<Normalizer>,
}

impl LinearPolicy {
    /// W = 0: the open-loop gait.
    pub fn zeros(normalized: bool) -> Self {
        Self { w: [[0.0; OBS_DIM]; ACTION_DIM], normalizer: normalized.then(Normalizer::new) }
    }

    /// The parameters as one flat vector (row-major).
    pub fn flat(&self) -> Vec<f64> {
        self.w.iter().flatten().copied().collect()
    }

    /// W from a flat row-major vector of length 12·11.
    pub fn set_flat(&mut self, theta: &[f64]) {
        for (k, v) in theta.iter().enumerate().take(ACTION_DIM * OBS_DIM) {
            self.w[k / OBS_DIM][k % OBS_DIM] = *v;
        }
    }

    /// a = W · normalise(s).
    pub fn act(&self, s: &[f64; OBS_DIM]) -> [f64; ACTION_DIM] {
        let s = match &self.normalizer {
            Some(n) => n.apply(s),
            None => *s,
        };
        std::array::from_fn(|a| self.w[a].iter().zip(&s).map(|(w, x)| w * x).sum())
    }
}

impl crate::cluster::Wire for LinearPolicy {
    fn put(&self, out: &mut Vec<u8>) {
        self.flat().put(out);
        self.normalizer.as_ref().map(|n| (n.count, (n.mean.clone(), (n.m2.clone(), n.counts.clone())))).put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let w = Vec::<f64>::take(input)?;
        type Stats = (u64, (Vec<f64>, (Vec<f64>, Vec<u64>)));
        let normalizer = <Option<Stats> as crate::cluster::Wire>::take(input)?;
        if w.len() != ACTION_DIM * OBS_DIM {
            return None;
        }
        let mut p = Self::zeros(false);
        p.set_flat(&w);
        p.normalizer = match normalizer {
            None => None,
            Some((count, (mean, (m2, counts)))) => {
                if mean.len() != OBS_DIM || m2.len() != OBS_DIM || !(counts.is_empty() || counts.len() == OBS_DIM) {
                    return None;
                }
                Some(Normalizer { count, mean, m2, counts })
            }
        };
        Some(p)
    }
}

/// Where a policy came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The training seed.
    pub seed: u64,
    /// The ARS iteration after which it was saved (0 = untrained).
    pub iteration: usize,
    /// Its evaluation reward (mean over the evaluation slopes), if evaluated.
    pub eval_reward: Option<f64>,
    /// Hash of the resolved configuration that trained it.
    pub config_hash: String,
    /// The spotdog version that wrote it.
    pub spotdog_version: String,
    /// `v1-t` or `v2-t`.
    pub algorithm: String,
}

/// The policy file (TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolicyFile {
    format: String,
    provenance: Provenance,
    /// Observation component names, in order (the columns of W).
    observation: Vec<String>,
    /// Action component names, in order (the rows of W).
    action: Vec<String>,
    /// W, one row per action component.
    w: Vec<Vec<f64>>,
    /// Normaliser; absent for V1-t.
    normalizer: Option<Normalizer>,
}

/// A policy file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// Unreadable.
    #[error("cannot read policy file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not valid TOML or not a policy file.
    #[error("policy file {path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// Serialises a policy with its provenance as TOML text.
pub fn to_toml(policy: &LinearPolicy, provenance: &Provenance) -> String {
    let file = PolicyFile {
        format: FORMAT.to_string(),
        provenance: provenance.clone(),
        observation: OBS_NAMES.iter().map(|s| s.to_string()).collect(),
        action: action_names().to_vec(),
        w: policy.w.iter().map(|r| r.to_vec()).collect(),
        normalizer: policy.normalizer.clone(),
    };
    // Written by hand so W reads as a matrix, one commented row per action component.
    let list = |v: &[String]| v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>().join(", ");
    let mut out = String::from(
        "# spotdog linear policy: a = W * s (paper eq. 18). Rows of w are the action\n\
         # components, columns the observation components, both named below.\n",
    );
    out += &format!("format = {:?}\n", file.format);
    out += &format!("observation = [{}]\n", list(&file.observation));
    out += &format!("action = [{}]\n", list(&file.action));
    out += "w = [\n";
    for (row, name) in file.w.iter().zip(&file.action) {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        out += &format!("    [{}],  # {name}\n", cells.join(", "));
    }
    out += "]\n\n";
    let prov = toml::to_string(&file.provenance).unwrap_or_default();
    out += &format!("[provenance]\n{prov}");
    if let Some(n) = &file.normalizer {
        let norm = toml::to_string(n).unwrap_or_default();
        out += &format!(
            "\n# running state normaliser (V2-t): s' = (s - mean) / std, std from m2 / (count - 1), per component from counts when given\n[normalizer]\n{norm}"
        );
    }
    out
}

/// Parses policy TOML text; `path` names the source in errors.
pub fn from_toml(text: &str, path: &str) -> Result<(LinearPolicy, Provenance), PolicyError> {
    let bad = |message: String| PolicyError::Invalid { path: path.to_string(), message };
    let file: PolicyFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    if file.format != FORMAT {
        return Err(bad(format!("`format` = {:?}: expected {FORMAT:?}", file.format)));
    }
    let names: Vec<String> = OBS_NAMES.iter().map(|s| s.to_string()).collect();
    if file.observation != names {
        return Err(bad(format!("`observation` = {:?}: expected the layout {:?}", file.observation, names)));
    }
    if file.action != action_names().to_vec() {
        return Err(bad(format!("`action` = {:?}: expected the layout {:?}", file.action, action_names())));
    }
    if file.w.len() != ACTION_DIM {
        return Err(bad(format!("`w` has {} rows: expected {ACTION_DIM} (one per action component)", file.w.len())));
    }
    let mut w = [[0.0; OBS_DIM]; ACTION_DIM];
    for (r, row) in file.w.iter().enumerate() {
        if row.len() != OBS_DIM {
            return Err(bad(format!("`w` row {r} ({}) has {} entries: expected {OBS_DIM}", file.action[r], row.len())));
        }
        for (c, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(format!("`w[{r}][{c}]` = {v}: every weight must be finite")));
            }
            w[r][c] = *v;
        }
    }
    if let Some(n) = &file.normalizer {
        if n.mean.len() != OBS_DIM || n.m2.len() != OBS_DIM {
            return Err(bad(format!(
                "`normalizer` has {} means and {} m2 values: expected {OBS_DIM} of each",
                n.mean.len(),
                n.m2.len()
            )));
        }
        if let Some(v) = n.mean.iter().chain(&n.m2).find(|v| !v.is_finite()) {
            return Err(bad(format!("`normalizer` holds {v}: every value must be finite")));
        }
        if n.m2.iter().any(|v| *v < 0.0) {
            return Err(bad("`normalizer.m2` has a negative entry: it is a sum of squares".into()));
        }
        if !n.counts.is_empty() && (n.counts.len() != OBS_DIM || n.counts.iter().any(|c| *c > n.count)) {
            return Err(bad(format!(
                "`normalizer.counts` = {:?}: expected none or {OBS_DIM} counts, each at most `count` ({})",
                n.counts, n.count
            )));
        }
    }
    Ok((LinearPolicy { w, normalizer: file.normalizer }, file.provenance))
}

/// Reads a policy file.
pub fn load(path: &Path) -> Result<(LinearPolicy, Provenance), PolicyError> {
    let p = path.display().to_string();
    if path.is_dir() {
        let best = crate::rundir::RunDir::new(path).best();
        let hint = if best.exists() {
            format!("a run directory: give one of its policies, e.g. {}", best.display())
        } else {
            "a directory: give a policy file (policy_best.toml of a run, or one of its history/)".to_string()
        };
        return Err(PolicyError::Invalid { path: p, message: hint });
    }
    let text = std::fs::read_to_string(path).map_err(|source| PolicyError::Io { path: p.clone(), source })?;
    from_toml(&text, &p)
}

/// The shipped policy, `policies/spotdog.toml`, compiled into the binary: the best policy
/// of the default training run (`spotdog train --config configs/train.toml`).
pub const SHIPPED_POLICY_TOML: &str = include_str!("../policies/spotdog.toml");

/// The shipped policy: what `spotdog eval` and `spotdog report` use without `--policy`.
pub fn shipped() -> (LinearPolicy, Provenance) {
    match from_toml(SHIPPED_POLICY_TOML, "policies/spotdog.toml (built in)") {
        Ok(p) => p,
        // The file is compiled in and checked by the test suite.
        Err(e) => panic!("the built-in policy does not parse: {e}"),
    }
}

/// A 64-bit FNV-1a hash (hex) of what the policy computes: W and the normaliser, bit for
/// bit. Two files with the same fingerprint walk the same.
pub fn fingerprint(policy: &LinearPolicy) -> String {
    let mut words: Vec<u64> = policy.w.iter().flatten().map(|v| v.to_bits()).collect();
    if let Some(n) = &policy.normalizer {
        words.push(n.count);
        words.extend(n.mean.iter().chain(&n.m2).map(|v| v.to_bits()));
        words.extend(&n.counts);
    }
    crate::io::fnv1a_hex(words.iter().flat_map(|w| w.to_le_bytes()))
}

/// One line naming a policy for reports: where it came from, its training provenance and
/// its [`fingerprint`].
pub fn describe(path: Option<&Path>, policy: &LinearPolicy, prov: &Provenance) -> String {
    let source = match path {
        Some(p) => format!("`{}`", p.display()),
        None => "the shipped `policies/spotdog.toml` (built in)".to_string(),
    };
    format!(
        "{source}: iteration {} of a {} run with seed {}, config hash {}, weights hash {}",
        prov.iteration,
        prov.algorithm,
        prov.seed,
        prov.config_hash,
        fingerprint(policy)
    )
}

/// The policy in `path`, or the shipped one when `path` is `None`.
pub fn load_or_shipped(path: Option<&Path>) -> Result<(LinearPolicy, Provenance), PolicyError> {
    match path {
        Some(p) => load(p),
        None => Ok(shipped()),
    }
}
