//! The linear policy a = W·s (paper eq. 18), W ∈ R^{12×11} (or 12×15 with the
//! `cross-slope` observation layout), with an optional running mean/std state normaliser
//! of the paper's components (ARS V2-t), and its human-readable TOML file.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::gait::{ACTION_DIM, action_names};
use crate::obs::{OBS_DIM, ObsLayout, PAPER_DIM};

/// The file format tag written into every policy file.
pub const FORMAT: &str = "spotdog-policy-1";

/// The columns of W (observation components) a robot standing still on a cross slope
/// reads as the slope's roll: `roll_t-2`, `roll_t-1`, `roll_t` and `slope_roll_t`.
const STEADY_CROSS_SLOPE_COLUMNS: [usize; 4] = [0, 3, 6, 9];
/// The column of `cross_slope_roll_t`.
const CROSS_SLOPE_ROLL_COLUMN: usize = PAPER_DIM;
/// The columns a robot standing still on a slope reads as the slope's pitch along its
/// heading: `pitch_t-2`, `pitch_t-1`, `pitch_t` and `slope_pitch_t`.
const STEADY_SLOPE_PITCH_COLUMNS: [usize; 4] = [1, 4, 7, 10];
/// The column of `command_turn_x_slope_pitch_t` (the `turn` layout's last).
const TURN_X_SLOPE_PITCH_COLUMN: usize = crate::obs::TURN_DIM - 1;

/// Running mean and variance of the paper's observation components (Welford), for V2-t.
/// The `cross-slope` components are scaled by constants instead ([`crate::obs`]).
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
        Self { count: 0, mean: vec![0.0; PAPER_DIM], m2: vec![0.0; PAPER_DIM], counts: Vec::new() }
    }

    /// Adds one state (its paper components).
    pub fn push(&mut self, s: &[f64; PAPER_DIM]) {
        if !self.counts.is_empty() {
            return self.push_only(s, &[true; PAPER_DIM]);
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
    pub fn push_only(&mut self, s: &[f64; PAPER_DIM], which: &[bool; PAPER_DIM]) {
        if self.counts.is_empty() {
            self.counts = vec![self.count; PAPER_DIM];
        }
        self.count += 1;
        for i in (0..PAPER_DIM).filter(|&i| which[i]) {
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

    /// (s − mean) / std of the paper's components; the others as they are.
    pub fn apply(&self, s: &[f64; OBS_DIM]) -> [f64; OBS_DIM] {
        std::array::from_fn(|i| if i < PAPER_DIM { (s[i] - self.mean[i]) / self.std(i) } else { s[i] })
    }
}

impl Default for Normalizer {
    fn default() -> Self {
        Self::new()
    }
}

/// The policy parameters: the observation it reads, W and, for V2-t, the normaliser.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPolicy {
    /// The observation components W reads (its columns).
    pub layout: ObsLayout,
    /// W, row-major: `w[a][s]` maps observation component s to action component a. The
    /// columns past `layout.dim()` are zero.
    pub w: [[f64; OBS_DIM]; ACTION_DIM],
    /// The state normaliser (V2-t); `None` for V1-t.
    pub normalizer: Option<Normalizer>,
    /// How much of its answer to the walk the policy gives up while it turns (0 = none,
    /// at most 1): every component but the four command ones (attitude, slope, cross
    /// slope, turn, steepness) is scaled by max(0, 1 − `turn_attenuation` ×
    /// |`command_yaw_rate_t`|) before W, `command_yaw_rate_t` being the commanded yaw rate
    /// over 0.5 rad/s (28.6°/s). A walk that does not turn reads that component as zero
    /// and walks as with 0, to the bit. Only layouts that read the command have it.
    pub turn_attenuation: f64,
    /// The estimated slope (rad: √(`slope_roll_t`² + `slope_pitch_t`²)) at which
    /// [`Self::turn_attenuation`] has faded to nothing: on an estimated slope σ the
    /// attenuation is `turn_attenuation` × max(0, 1 − σ / this). 0 = it does not fade (0 to
    /// π/2).
    pub turn_attenuation_fade_rad: f64,
}

/// Index of `command_yaw_rate_t` among the observation components.
const COMMAND_YAW_RATE: usize = crate::obs::CROSS_SLOPE_DIM + 1;

/// Index of `slope_roll_t` among the observation components (`slope_pitch_t` follows).
const SLOPE_ROLL: usize = 9;

impl LinearPolicy {
    /// W = 0 (the open-loop gait) over the paper's observation.
    pub fn zeros(normalized: bool) -> Self {
        Self::zeros_with(ObsLayout::Paper, normalized)
    }

    /// W = 0 over `layout`.
    pub fn zeros_with(layout: ObsLayout, normalized: bool) -> Self {
        Self {
            layout,
            w: [[0.0; OBS_DIM]; ACTION_DIM],
            normalizer: normalized.then(Normalizer::new),
            turn_attenuation: 0.0,
            turn_attenuation_fade_rad: 0.0,
        }
    }

    /// Number of parameters: 12 × the layout's dimension.
    pub fn num_params(&self) -> usize {
        ACTION_DIM * self.layout.dim()
    }

    /// The cell `(row, column)` of W that parameter `k` of [`Self::flat`] is: the 12×11
    /// block of the paper's components row-major, then (`cross-slope`, `command`, `turn`)
    /// the 12×4 block of the cross-slope ones row-major, then (`command`, `turn`) the 12×4
    /// block of the command ones, then (`turn`) the 12×2 block of the turn ones. So each
    /// block is perturbed by the same draws whatever the layout adds after it.
    pub fn param_cell(&self, k: usize) -> (usize, usize) {
        let mut start = 0;
        for (from, to) in self.blocks() {
            let n = ACTION_DIM * (to - from);
            if k < start + n {
                let j = k - start;
                return (j / (to - from), from + j % (to - from));
            }
            start += n;
        }
        (ACTION_DIM, 0) // past the end: no cell
    }

    /// The parameter of [`Self::flat`] that is cell `(row, column)` of W (the inverse of
    /// [`Self::param_cell`]).
    pub fn param_index(&self, row: usize, column: usize) -> usize {
        let mut start = 0;
        for (from, to) in self.blocks() {
            if column < to {
                return start + row * (to - from) + (column - from);
            }
            start += ACTION_DIM * (to - from);
        }
        start
    }

    /// The layout's column blocks (first column, one past the last), in parameter order.
    fn blocks(&self) -> impl Iterator<Item = (usize, usize)> + use<> {
        let dim = self.layout.dim();
        use crate::obs::{COMMAND_DIM, CROSS_SLOPE_DIM, TURN_DIM};
        [
            (0, PAPER_DIM),
            (PAPER_DIM, CROSS_SLOPE_DIM),
            (CROSS_SLOPE_DIM, COMMAND_DIM),
            (COMMAND_DIM, TURN_DIM),
            (TURN_DIM, OBS_DIM),
        ]
        .into_iter()
        .filter(move |&(from, _)| from < dim)
    }

    /// For every parameter of [`Self::flat`], the parameter it must equal (times the sign)
    /// in a policy that treats the robot's left and right alike: the same observation
    /// column on the mirrored leg's row, signed by how the column mirrors. A policy with
    /// `θ[k] = sign · θ[partner]` for all k acts on a mirrored state as the mirrored action.
    pub fn mirror_pairs(&self) -> Vec<(usize, f64)> {
        (0..self.num_params())
            .map(|k| {
                let (r, c) = self.param_cell(k);
                (self.param_index(crate::gait::mirror_action(r), c), crate::obs::OBS_MIRROR_SIGN[c])
            })
            .collect()
    }

    /// The parameters as one flat vector, in the order of [`Self::param_cell`].
    pub fn flat(&self) -> Vec<f64> {
        (0..self.num_params()).map(|k| self.param_cell(k)).map(|(r, c)| self.w[r][c]).collect()
    }

    /// The policy as a walk that is not steered sees it: the command columns, which read
    /// zero there, cleared (the steepness columns, which read the slope, stay), and so is
    /// the normaliser's total count once every component keeps its own
    /// ([`Normalizer::push_only`]: then the total does not enter the transform); `None`
    /// when a command weight is not finite (∞ · 0 is no zero). Two policies with the same
    /// `unsteered()` walk every unsteered walk alike, to the bit.
    pub fn unsteered(&self) -> Option<Self> {
        self.reading_before(crate::obs::CROSS_SLOPE_DIM)
    }

    /// The policy as an unsteered walk that reads no cross slope sees it (straight up a
    /// slope, [`crate::eval::Metrics::cross_slope_steps`] zero): [`Self::unsteered`] with
    /// the cross-slope columns cleared too. Two policies with the same `fall_line()` walk
    /// such a walk alike, to the bit. It keeps the paper's columns and the steepness ones.
    pub fn fall_line(&self) -> Option<Self> {
        self.reading_before(PAPER_DIM)
    }

    /// The policy with the columns from `first` up to the steepness ones cleared (they read
    /// zero), `None` when one of their weights is not finite; see [`Self::unsteered`].
    fn reading_before(&self, first: usize) -> Option<Self> {
        let zero = first..crate::obs::TURN_DIM;
        if self.w.iter().any(|row| row[zero.clone()].iter().any(|v| !v.is_finite())) {
            return None;
        }
        let mut p = self.clone();
        for row in &mut p.w {
            row[zero.clone()].fill(0.0);
        }
        // Unsteered, the yaw-rate component reads zero and nothing is attenuated.
        p.turn_attenuation = 0.0;
        p.turn_attenuation_fade_rad = 0.0;
        if let Some(n) = p.normalizer.as_mut().filter(|n| n.counts.len() == n.mean.len()) {
            n.count = 0;
        }
        Some(p)
    }

    /// W from a flat vector in the order of [`Self::flat`].
    pub fn set_flat(&mut self, theta: &[f64]) {
        for (k, v) in theta.iter().enumerate().take(self.num_params()) {
            let (r, c) = self.param_cell(k);
            self.w[r][c] = *v;
        }
    }

    /// Sets the `cross_slope_roll_t` column so that, past the cross-slope dead band, the
    /// columns that read a steady cross slope (the roll at t−2, t−1 and t, which a robot
    /// standing on the slope reads as the slope's roll, and the slope roll) together with
    /// it answer one as they answer the dead band's edge: per action row, the column is
    /// −[`crate::obs::CROSS_SLOPE_SCALE_RAD`] × Σ W / σ over those columns (σ the
    /// normaliser's standard deviation; 1 without one). A policy learned on the fall line
    /// then answers the roll relative to the slope across, as it answers the roll there,
    /// instead of a cross slope of 11° as a roll of 11° off the slope. The column reads
    /// zero inside the dead band, so every walk near the fall line is unchanged; the other
    /// columns are left as they are, and a mirror-symmetric W stays exactly symmetric.
    /// Returns false (and changes nothing) for a layout without the cross-slope components.
    pub fn cancel_cross_slope(&mut self) -> bool {
        self.cancel_steady(&STEADY_CROSS_SLOPE_COLUMNS, CROSS_SLOPE_ROLL_COLUMN, crate::obs::CROSS_SLOPE_SCALE_RAD)
    }

    /// Sets the `command_turn_x_slope_pitch_t` column so that, turning at 0.5 rad/s (28.6°/s,
    /// `command_turn_t` = 1) either way, the columns that read a steady slope pitch (the
    /// pitch at t−2, t−1 and t, which a robot standing on the slope reads as the slope's
    /// pitch along its heading, and the slope pitch) together with it answer one as they
    /// answer flat ground, and at slower turns in proportion: per action row, the column
    /// is −[`crate::obs::TURN_SLOPE_PITCH_SCALE_RAD`] × Σ W / σ over those columns (σ the
    /// normaliser's standard deviation; 1 without one). Walking straight, the slope pitch
    /// is the slope's steady pitch along the heading, which the fall-line stages train the
    /// policy on (uphill); turning, it sweeps from uphill to downhill and back once a turn,
    /// through readings none of those walks had, and averages to flat ground's. The column
    /// reads zero unless the walk turns, so every other walk is unchanged; the other
    /// columns are left as they are, and a mirror-symmetric W stays exactly symmetric
    /// (the pitch and the product both keep their sign in the mirror). Returns false (and
    /// changes nothing) for a layout without the turn components.
    pub fn cancel_turn_slope_pitch(&mut self) -> bool {
        self.cancel_steady(
            &STEADY_SLOPE_PITCH_COLUMNS,
            TURN_X_SLOPE_PITCH_COLUMN,
            crate::obs::TURN_SLOPE_PITCH_SCALE_RAD,
        )
    }

    /// Per action row, sets `column` to −`scale_rad` × Σ W / σ over the `steady` columns
    /// (σ the normaliser's standard deviation; 1 without one): a component that reads a
    /// steady slope as `scale_rad` per unit then cancels their answer to it. False (and
    /// nothing changed) when the layout has no `column`.
    fn cancel_steady(&mut self, steady: &[usize], column: usize, scale_rad: f64) -> bool {
        if self.layout.dim() <= column {
            return false;
        }
        let std = |i: usize| self.normalizer.as_ref().map_or(1.0, |n| n.std(i));
        for a in 0..ACTION_DIM {
            let per_rad: f64 = steady.iter().map(|&i| self.w[a][i] / std(i)).sum();
            self.w[a][column] = -scale_rad * per_rad;
        }
        true
    }

    /// Sets [`Self::turn_attenuation`]: a number from 0 to 1, and not 0 only for a layout
    /// that reads the command. The error says which, after the value.
    pub fn set_turn_attenuation(&mut self, k: f64) -> Result<(), String> {
        self.layout.check_turn_attenuation(k).map_err(|allowed| format!("{k}: {allowed}"))?;
        self.turn_attenuation = k;
        Ok(())
    }

    /// Sets [`Self::turn_attenuation_fade_rad`] (0 to π/2). The error says what is
    /// allowed, after the value.
    pub fn set_turn_attenuation_fade(&mut self, fade_rad: f64) -> Result<(), String> {
        crate::obs::check_turn_attenuation_fade(fade_rad).map_err(|allowed| format!("{fade_rad}: {allowed}"))?;
        self.turn_attenuation_fade_rad = fade_rad;
        Ok(())
    }

    /// The factor [`Self::turn_attenuation`] scales the non-command components by, for
    /// the raw observation `s` (1 when the walk does not turn or the policy has none).
    pub fn turn_scale(&self, s: &[f64; OBS_DIM]) -> f64 {
        if self.turn_attenuation == 0.0 {
            return 1.0;
        }
        let k = if self.turn_attenuation_fade_rad > 0.0 {
            // sqrt of the sum, not hypot: the C controller computes the same to the bit.
            let (roll_rad, pitch_rad) = (s[SLOPE_ROLL], s[SLOPE_ROLL + 1]);
            let slope_rad = (roll_rad * roll_rad + pitch_rad * pitch_rad).sqrt();
            self.turn_attenuation * (1.0 - slope_rad / self.turn_attenuation_fade_rad).max(0.0)
        } else {
            self.turn_attenuation
        };
        (1.0 - k * s[COMMAND_YAW_RATE].abs()).max(0.0)
    }

    /// a = W · normalise(s), over the layout's components, the non-command ones scaled by
    /// [`Self::turn_scale`] while the walk turns.
    pub fn act(&self, s: &[f64; OBS_DIM]) -> [f64; ACTION_DIM] {
        let scale = self.turn_scale(s);
        let mut s = match &self.normalizer {
            Some(n) => n.apply(s),
            None => *s,
        };
        if scale != 1.0 {
            let command = crate::obs::CROSS_SLOPE_DIM..crate::obs::COMMAND_DIM;
            for (i, x) in s.iter_mut().enumerate() {
                if !command.contains(&i) {
                    *x *= scale;
                }
            }
        }
        let dim = self.layout.dim();
        std::array::from_fn(|a| self.w[a][..dim].iter().zip(&s).map(|(w, x)| w * x).sum())
    }
}

impl crate::cluster::Wire for LinearPolicy {
    fn put(&self, out: &mut Vec<u8>) {
        self.flat().put(out);
        self.normalizer.as_ref().map(|n| (n.count, (n.mean.clone(), (n.m2.clone(), n.counts.clone())))).put(out);
        self.turn_attenuation.put(out);
        self.turn_attenuation_fade_rad.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let w = Vec::<f64>::take(input)?;
        type Stats = (u64, (Vec<f64>, (Vec<f64>, Vec<u64>)));
        let normalizer = <Option<Stats> as crate::cluster::Wire>::take(input)?;
        // The layout is the one whose W has this many parameters.
        let layout = ObsLayout::ALL.into_iter().find(|l| ACTION_DIM * l.dim() == w.len())?;
        let mut p = Self::zeros_with(layout, false);
        p.set_flat(&w);
        p.normalizer = match normalizer {
            None => None,
            Some((count, (mean, (m2, counts)))) => {
                if mean.len() != PAPER_DIM || m2.len() != PAPER_DIM || !(counts.is_empty() || counts.len() == PAPER_DIM)
                {
                    return None;
                }
                Some(Normalizer { count, mean, m2, counts })
            }
        };
        p.turn_attenuation = f64::take(input)?;
        p.turn_attenuation_fade_rad = f64::take(input)?;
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
    /// [`LinearPolicy::turn_attenuation`]; absent for 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    turn_attenuation: f64,
    /// [`LinearPolicy::turn_attenuation_fade_rad`]; absent for 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    turn_attenuation_fade_rad: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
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
        observation: policy.layout.names().iter().map(|s| s.to_string()).collect(),
        action: action_names().to_vec(),
        w: policy.w.iter().map(|r| r[..policy.layout.dim()].to_vec()).collect(),
        normalizer: policy.normalizer.clone(),
        turn_attenuation: policy.turn_attenuation,
        turn_attenuation_fade_rad: policy.turn_attenuation_fade_rad,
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
    out += "]\n";
    if file.turn_attenuation != 0.0 {
        out += &format!(
            "# while turning, the answer to every component but the command ones is scaled by\n\
             # max(0, 1 - turn_attenuation * |command_yaw_rate_t|)\n\
             turn_attenuation = {:?}\n",
            file.turn_attenuation
        );
    }
    if file.turn_attenuation_fade_rad != 0.0 {
        out += &format!(
            "# the attenuation fades with the estimated slope, to none on {:.1} deg:\n\
             # turn_attenuation * max(0, 1 - slope / turn_attenuation_fade_rad)\n\
             turn_attenuation_fade_rad = {:?}\n",
            file.turn_attenuation_fade_rad.to_degrees(),
            file.turn_attenuation_fade_rad
        );
    }
    out += "\n";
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
    let Some(layout) = ObsLayout::from_names(&file.observation) else {
        let layouts: Vec<String> = ObsLayout::ALL.iter().map(|l| format!("{} {:?}", l.key(), l.names())).collect();
        return Err(bad(format!(
            "`observation` = {:?}: expected one of the layouts {}",
            file.observation,
            layouts.join(" or ")
        )));
    };
    let dim = layout.dim();
    if file.action != action_names().to_vec() {
        return Err(bad(format!("`action` = {:?}: expected the layout {:?}", file.action, action_names())));
    }
    if file.w.len() != ACTION_DIM {
        return Err(bad(format!("`w` has {} rows: expected {ACTION_DIM} (one per action component)", file.w.len())));
    }
    let mut w = [[0.0; OBS_DIM]; ACTION_DIM];
    for (r, row) in file.w.iter().enumerate() {
        if row.len() != dim {
            return Err(bad(format!(
                "`w` row {r} ({}) has {} entries: expected {dim} (one per observation component)",
                file.action[r],
                row.len()
            )));
        }
        for (c, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(format!("`w[{r}][{c}]` = {v}: every weight must be finite")));
            }
            w[r][c] = *v;
        }
    }
    if let Some(n) = &file.normalizer {
        if n.mean.len() != PAPER_DIM || n.m2.len() != PAPER_DIM {
            return Err(bad(format!(
                "`normalizer` has {} means and {} m2 values: expected {PAPER_DIM} of each (the paper's components)",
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
        if !n.counts.is_empty() && (n.counts.len() != PAPER_DIM || n.counts.iter().any(|c| *c > n.count)) {
            return Err(bad(format!(
                "`normalizer.counts` = {:?}: expected none or {PAPER_DIM} counts, each at most `count` ({})",
                n.counts, n.count
            )));
        }
    }
    let mut policy =
        LinearPolicy { layout, w, normalizer: file.normalizer, turn_attenuation: 0.0, turn_attenuation_fade_rad: 0.0 };
    policy.set_turn_attenuation(file.turn_attenuation).map_err(|e| bad(format!("`turn_attenuation` = {e}")))?;
    policy
        .set_turn_attenuation_fade(file.turn_attenuation_fade_rad)
        .map_err(|e| bad(format!("`turn_attenuation_fade_rad` = {e}")))?;
    Ok((policy, file.provenance))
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
    let mut words: Vec<u64> = policy.flat().iter().map(|v| v.to_bits()).collect();
    if let Some(n) = &policy.normalizer {
        words.push(n.count);
        words.extend(n.mean.iter().chain(&n.m2).map(|v| v.to_bits()));
        words.extend(&n.counts);
    }
    if policy.turn_attenuation != 0.0 {
        words.push(policy.turn_attenuation.to_bits());
    }
    if policy.turn_attenuation_fade_rad != 0.0 {
        words.push(policy.turn_attenuation_fade_rad.to_bits());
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

#[cfg(test)]
mod tests {
    use super::*;

    fn prov() -> Provenance {
        Provenance {
            seed: 1,
            iteration: 3,
            eval_reward: None,
            config_hash: "0".into(),
            spotdog_version: "test".into(),
            algorithm: "v2-t".into(),
        }
    }

    #[test]
    fn a_cross_slope_policy_round_trips_and_reads_its_extra_columns_unnormalised() {
        let mut p = LinearPolicy::zeros_with(ObsLayout::CrossSlope, true);
        let theta: Vec<f64> = (0..p.num_params()).map(|k| (k as f64 * 0.37).sin() * 0.1).collect();
        p.set_flat(&theta);
        assert_eq!(p.flat(), theta);
        let n = p.normalizer.as_mut().unwrap();
        for k in 0..5 {
            n.push(&std::array::from_fn(|i| (i * k) as f64 * 0.01));
        }
        let (back, _) = from_toml(&to_toml(&p, &prov()), "mem").unwrap();
        assert_eq!(back, p);
        assert_eq!(fingerprint(&back), fingerprint(&p));
        // W's last four columns multiply the cross-slope components as they are.
        let mut s = [0.0; OBS_DIM];
        s[..PAPER_DIM].copy_from_slice(&p.normalizer.as_ref().unwrap().mean);
        s[14] = 2.0;
        let a = p.act(&s);
        for (r, out) in a.iter().enumerate() {
            assert_eq!(*out, p.w[r][14] * 2.0, "action {r}");
        }
        // The paper block is the first 132 parameters, in the paper layout's order.
        let mut paper = LinearPolicy::zeros(true);
        paper.set_flat(&theta[..132]);
        assert!((0..ACTION_DIM).all(|r| paper.w[r][..PAPER_DIM] == p.w[r][..PAPER_DIM]));
    }

    #[test]
    fn a_turn_attenuated_policy_gives_up_its_answer_to_the_walk_while_turning_and_only_then() {
        use crate::obs::{COMMAND_DIM, CROSS_SLOPE_DIM, OBS_NAMES};
        assert_eq!(OBS_NAMES[COMMAND_YAW_RATE], "command_yaw_rate_t");
        let mut p = LinearPolicy::zeros_with(ObsLayout::Steep, true);
        let theta: Vec<f64> = (0..p.num_params()).map(|k| (k as f64 * 0.41).cos() * 0.1).collect();
        p.set_flat(&theta);
        let n = p.normalizer.as_mut().unwrap();
        for k in 0..7 {
            n.push(&std::array::from_fn(|i| ((i + 3 * k) as f64 * 0.7).sin() * 0.05));
        }
        let mut half = p.clone();
        half.turn_attenuation = 0.5;
        let state = |yaw_rate: f64| -> [f64; OBS_DIM] {
            let mut s: [f64; OBS_DIM] = std::array::from_fn(|i| ((i * 5) as f64 * 0.3).sin() * 0.04);
            s[COMMAND_YAW_RATE] = yaw_rate;
            s
        };
        // Not turning: the same actions to the bit.
        let straight = state(0.0);
        assert_eq!(half.turn_scale(&straight), 1.0);
        assert_eq!(half.act(&straight).map(f64::to_bits), p.act(&straight).map(f64::to_bits));
        // Turning at 0.5 rad/s the answer to every non-command component is halved, at
        // 1 rad/s (0.5 per 0.5 rad/s taken off twice) it is gone, and no further.
        let command = CROSS_SLOPE_DIM..COMMAND_DIM;
        let with_columns = |k: f64| {
            let mut q = p.clone();
            for row in &mut q.w {
                row.iter_mut().enumerate().filter(|(i, _)| !command.contains(i)).for_each(|(_, v)| *v *= k);
            }
            q
        };
        for (yaw_rate, k) in [(1.0, 0.5), (-1.0, 0.5), (2.0, 0.0), (3.5, 0.0), (0.4, 0.8)] {
            let s = state(yaw_rate);
            assert!((half.turn_scale(&s) - k).abs() < 1e-15, "{yaw_rate}");
            let (a, b) = (half.act(&s), with_columns(k).act(&s));
            assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12), "{yaw_rate}: {a:?} against {b:?}");
            assert_ne!(a, p.act(&s), "{yaw_rate}");
        }
        // Written only when set, read back as it was; unsteered and fall-line views drop it.
        let text = to_toml(&half, &prov());
        assert!(text.contains("\nturn_attenuation = 0.5\n"), "{text}");
        assert!(!to_toml(&p, &prov()).contains("turn_attenuation"));
        let (back, _) = from_toml(&text, "mem").unwrap();
        assert_eq!(back, half);
        assert_ne!(fingerprint(&back), fingerprint(&p));
        assert_eq!(half.unsteered(), p.unsteered());
        assert_eq!(half.fall_line(), p.fall_line());
        // And carried over MPI.
        let mut wire = Vec::new();
        crate::cluster::Wire::put(&half, &mut wire);
        let got = <LinearPolicy as crate::cluster::Wire>::take(&mut wire.as_slice());
        assert_eq!(got.as_ref(), Some(&half));
    }

    #[test]
    fn a_faded_turn_attenuation_shrinks_with_the_estimated_slope_to_none() {
        use crate::obs::OBS_NAMES;
        assert_eq!((OBS_NAMES[SLOPE_ROLL], OBS_NAMES[SLOPE_ROLL + 1]), ("slope_roll_t", "slope_pitch_t"));
        let mut p = LinearPolicy::zeros_with(ObsLayout::Turn, true);
        let theta: Vec<f64> = (0..p.num_params()).map(|k| (k as f64 * 0.29).sin() * 0.1).collect();
        p.set_flat(&theta);
        p.set_turn_attenuation(1.0).unwrap();
        let mut faded = p.clone();
        faded.set_turn_attenuation_fade(0.2).unwrap();
        let state = |slope_roll_rad: f64, slope_pitch_rad: f64, yaw_rate: f64| -> [f64; OBS_DIM] {
            let mut s: [f64; OBS_DIM] = std::array::from_fn(|i| ((i * 3) as f64 * 0.5).cos() * 0.03);
            (s[SLOPE_ROLL], s[SLOPE_ROLL + 1], s[COMMAND_YAW_RATE]) = (slope_roll_rad, slope_pitch_rad, yaw_rate);
            s
        };
        // Flat: the whole attenuation; on a slope of 0.1 rad (0.06 across, 0.08 along) half
        // of it; on 0.2 rad and steeper none, so the policy walks as without it.
        for (s, scale) in [(state(0.0, 0.0, 0.6), 0.4), (state(0.06, -0.08, 0.6), 0.7), (state(0.0, 0.2, 0.6), 1.0)] {
            assert!((faded.turn_scale(&s) - scale).abs() < 1e-12, "{s:?}: {}", faded.turn_scale(&s));
        }
        let (steep, mut off) = (state(-0.12, 0.19, 0.9), p.clone());
        off.turn_attenuation = 0.0;
        assert_eq!(faded.act(&steep).map(f64::to_bits), off.act(&steep).map(f64::to_bits));
        // Not turning, it changes nothing.
        let straight = state(0.03, 0.04, 0.0);
        assert_eq!(faded.act(&straight).map(f64::to_bits), p.act(&straight).map(f64::to_bits));
        // Written, read back, fingerprinted and carried over MPI; the unsteered view drops it.
        let text = to_toml(&faded, &prov());
        assert!(text.contains("\nturn_attenuation_fade_rad = 0.2\n") && text.contains("11.5 deg"), "{text}");
        assert!(!to_toml(&p, &prov()).contains("turn_attenuation_fade_rad"));
        let (back, _) = from_toml(&text, "mem").unwrap();
        assert_eq!(back, faded);
        assert_ne!(fingerprint(&faded), fingerprint(&p));
        assert_eq!(faded.unsteered(), p.unsteered());
        let mut wire = Vec::new();
        crate::cluster::Wire::put(&faded, &mut wire);
        assert_eq!(<LinearPolicy as crate::cluster::Wire>::take(&mut wire.as_slice()).as_ref(), Some(&faded));
        // Out of range: refused by name, with what is allowed.
        for bad in ["-0.1", "1.6", "nan"] {
            let e = from_toml(
                &text.replace("turn_attenuation_fade_rad = 0.2", &format!("turn_attenuation_fade_rad = {bad}")),
                "p.toml",
            )
            .unwrap_err()
            .to_string();
            assert!(
                e.contains("p.toml") && e.contains("`turn_attenuation_fade_rad` =") && e.contains("up to pi/2"),
                "{e}"
            );
        }
    }

    #[test]
    fn a_turn_attenuation_out_of_range_or_without_the_command_is_refused_by_name() {
        let mut p = LinearPolicy::zeros_with(ObsLayout::Turn, true);
        p.turn_attenuation = 0.5;
        let text = to_toml(&p, &prov());
        for bad in ["1.5", "-0.1", "nan"] {
            let e = from_toml(&text.replace("turn_attenuation = 0.5", &format!("turn_attenuation = {bad}")), "p.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("p.toml") && e.contains("`turn_attenuation`") && e.contains("from 0 to 1"), "{e}");
        }
        let mut paper = LinearPolicy::zeros_with(ObsLayout::CrossSlope, true);
        paper.turn_attenuation = 0.5;
        let e = from_toml(&to_toml(&paper, &prov()), "p.toml").unwrap_err().to_string();
        assert!(e.contains("`turn_attenuation` = 0.5") && e.contains("cross-slope") && e.contains("command"), "{e}");
    }

    /// A mirror-symmetric W over `layout` (weights sin(k · `step`) · 0.2, mirror images
    /// made equal), the columns `zero` cleared, and a normaliser that has seen 50 states,
    /// component i of the k-th `state(i, k)`.
    fn symmetric_with_stats(
        layout: ObsLayout,
        step: f64,
        zero: std::ops::Range<usize>,
        state: impl Fn(usize, usize) -> f64,
    ) -> LinearPolicy {
        let mut p = LinearPolicy::zeros_with(layout, true);
        let mut theta: Vec<f64> = (0..p.num_params()).map(|k| (k as f64 * step).sin() * 0.2).collect();
        for (k, (partner, sign)) in p.mirror_pairs().into_iter().enumerate() {
            if partner < k {
                theta[k] = sign * theta[partner];
            } else if partner == k && sign < 0.0 {
                theta[k] = 0.0;
            }
        }
        p.set_flat(&theta);
        for row in &mut p.w {
            row[zero.clone()].fill(0.0);
        }
        let n = p.normalizer.as_mut().unwrap();
        for k in 0..50 {
            n.push(&std::array::from_fn(|i| state(i, k)));
        }
        p
    }

    #[test]
    fn cancelling_the_cross_slope_makes_a_steady_traverse_act_as_the_dead_bands_edge() {
        use crate::obs::{CROSS_SLOPE_DEADBAND_RAD, OBS_NAMES};
        use crate::sim::Euler;
        assert_eq!(
            STEADY_CROSS_SLOPE_COLUMNS.map(|i| OBS_NAMES[i]),
            ["roll_t-2", "roll_t-1", "roll_t", "slope_roll_t"]
        );
        assert_eq!(OBS_NAMES[CROSS_SLOPE_ROLL_COLUMN], "cross_slope_roll_t");
        // A mirror-symmetric W over the command layout, the cross-slope columns zero (as
        // a fall-line stage leaves them), and a normaliser that has seen some states.
        let mut p = symmetric_with_stats(ObsLayout::Command, 0.61, PAPER_DIM..crate::obs::CROSS_SLOPE_DIM, |i, k| {
            ((i * 7 + k * 3) as f64 * 0.9).sin() * 0.05 * (1 + i % 3) as f64
        });
        let standing = |sr: f64| {
            let e = Euler { roll_rad: sr, pitch_rad: 0.0, yaw_rad: 0.0 };
            crate::onboard::observation_of(&[e, e, e], (sr, 0.0), [0.0, 0.0])
        };
        let before = p.clone();
        assert!(p.cancel_cross_slope());
        let (edge, mirrored) =
            (p.act(&standing(CROSS_SLOPE_DEADBAND_RAD)), p.act(&standing(-CROSS_SLOPE_DEADBAND_RAD)));
        for sr in [0.03, 0.1, 0.19, -0.05, -0.19] {
            let a = p.act(&standing(sr));
            let at_edge = if sr > 0.0 { edge } else { mirrored };
            for r in 0..ACTION_DIM {
                assert!(
                    (a[r] - at_edge[r]).abs() < 1e-12,
                    "slope roll {sr}: action {r} {} against {}",
                    a[r],
                    at_edge[r]
                );
            }
            // Without the cancellation the same traverse moves the action.
            let moved = before.act(&standing(sr));
            assert!((0..ACTION_DIM).any(|r| (moved[r] - at_edge[r]).abs() > 1e-3), "slope roll {sr}");
        }
        // Inside the dead band (the fall line) the policy acts as before, to the bit; only
        // the one column changed, and W is as symmetric as it was.
        for sr in [0.0, 0.01, -0.024] {
            assert_eq!(p.act(&standing(sr)), before.act(&standing(sr)));
        }
        for (r, (row, was)) in p.w.iter().zip(&before.w).enumerate() {
            for c in (0..OBS_DIM).filter(|&c| c != CROSS_SLOPE_ROLL_COLUMN) {
                assert_eq!(row[c].to_bits(), was[c].to_bits(), "w[{r}][{c}]");
            }
        }
        let flat = p.flat();
        for (k, (partner, sign)) in p.mirror_pairs().into_iter().enumerate() {
            assert_eq!(flat[k], sign * flat[partner], "parameter {k}");
        }
        // The paper's layout has no such column.
        assert!(!LinearPolicy::zeros(true).cancel_cross_slope());
    }

    #[test]
    fn cancelling_the_turns_slope_pitch_makes_a_full_turn_answer_a_slope_as_flat_ground() {
        use crate::obs::{OBS_NAMES, command, command_turn};
        use crate::sim::Euler;
        assert_eq!(
            STEADY_SLOPE_PITCH_COLUMNS.map(|i| OBS_NAMES[i]),
            ["pitch_t-2", "pitch_t-1", "pitch_t", "slope_pitch_t"]
        );
        assert_eq!(OBS_NAMES[TURN_X_SLOPE_PITCH_COLUMN], "command_turn_x_slope_pitch_t");
        // A mirror-symmetric W over the turn layout, the turn columns zero (as the stages
        // before a steered one leave them), and a normaliser that has seen some states.
        use crate::obs::TURN_DIM;
        let mut p = symmetric_with_stats(ObsLayout::Turn, 0.37, TURN_DIM - 2..TURN_DIM, |i, k| {
            ((i * 5 + k * 3) as f64 * 0.7).sin() * 0.05 * (1 + i % 3) as f64 - 0.1
        });
        // Standing on a slope of pitch `sp` along the heading, commanded to turn at `rate`.
        let standing = |sp: f64, rate: f64| {
            let e = Euler { roll_rad: 0.0, pitch_rad: sp, yaw_rad: 0.0 };
            let s = crate::onboard::observation_of(&[e, e, e], (0.0, sp), command(Some((0.15, rate)), 0.34));
            assert_eq!(s[TURN_DIM - 2..TURN_DIM], command_turn(command(Some((0.15, rate)), 0.34), sp));
            s
        };
        let before = p.clone();
        assert!(p.cancel_turn_slope_pitch());
        for rate in [0.5, -0.5] {
            let flat = p.act(&standing(0.0, rate));
            for sp in [-0.19, -0.1, 0.05, 0.19] {
                let a = p.act(&standing(sp, rate));
                for r in 0..ACTION_DIM {
                    assert!((a[r] - flat[r]).abs() < 1e-12, "slope pitch {sp}, rate {rate}: action {r}");
                }
                // Without the cancellation the slope moves the action.
                let moved = before.act(&standing(sp, rate));
                assert!((0..ACTION_DIM).any(|r| (moved[r] - flat[r]).abs() > 1e-3), "slope pitch {sp}");
                // At half the rate, half of the slope's answer is left.
                let (half, half_flat, whole) = (
                    p.act(&standing(sp, rate / 2.0)),
                    p.act(&standing(0.0, rate / 2.0)),
                    before.act(&standing(sp, 0.0)),
                );
                let whole_flat = before.act(&standing(0.0, 0.0));
                for r in 0..ACTION_DIM {
                    let left = (half[r] - half_flat[r]) - 0.5 * (whole[r] - whole_flat[r]);
                    assert!(left.abs() < 1e-12, "slope pitch {sp}, half rate: action {r} by {left}");
                }
            }
        }
        // Not turning, the policy acts as before, to the bit, steered or not; only the one
        // column changed, and W is as symmetric as it was.
        for sp in [0.0, -0.1, 0.15] {
            assert_eq!(p.act(&standing(sp, 0.0)), before.act(&standing(sp, 0.0)));
        }
        for (r, (row, was)) in p.w.iter().zip(&before.w).enumerate() {
            for c in (0..OBS_DIM).filter(|&c| c != TURN_X_SLOPE_PITCH_COLUMN) {
                assert_eq!(row[c].to_bits(), was[c].to_bits(), "w[{r}][{c}]");
            }
        }
        let flat = p.flat();
        for (k, (partner, sign)) in p.mirror_pairs().into_iter().enumerate() {
            assert_eq!(flat[k], sign * flat[partner], "parameter {k}");
        }
        // The layouts before it have no such column.
        assert!(!LinearPolicy::zeros_with(ObsLayout::Command, true).cancel_turn_slope_pitch());
    }

    #[test]
    fn the_fall_line_view_keeps_the_steepness_columns_and_walks_a_steep_slope_alike() {
        use crate::obs::{TURN_DIM, steep};
        use crate::sim::Euler;
        let p = symmetric_with_stats(ObsLayout::Steep, 0.41, 0..0, |i, k| ((i * 7 + k) as f64 * 0.3).cos() * 0.04);
        let (fall, unsteered) = (p.fall_line().unwrap(), p.unsteered().unwrap());
        for r in 0..ACTION_DIM {
            assert!(fall.w[r][PAPER_DIM..TURN_DIM].iter().all(|v| *v == 0.0), "action {r}");
            assert_eq!(fall.w[r][TURN_DIM..], p.w[r][TURN_DIM..], "action {r}");
            assert_eq!(unsteered.w[r][TURN_DIM..], p.w[r][TURN_DIM..], "action {r}");
        }
        // Straight up 11°, unsteered, with no cross slope: the steepness columns read, and
        // the fall-line view acts as the whole policy, to the bit.
        let (sp, pitch) = (-0.192, -0.18);
        let e = Euler { roll_rad: 0.0, pitch_rad: pitch, yaw_rad: 0.0 };
        let s = crate::onboard::observation_of(&[e, e, e], (0.0, sp), [0.0, 0.0]);
        assert_eq!(s[TURN_DIM..], steep(sp, pitch));
        assert!(s[TURN_DIM] > 1.0);
        assert_eq!(fall.act(&s), p.act(&s));
        let mut cleared = fall.clone();
        cleared.w.iter_mut().for_each(|row| row[TURN_DIM..].fill(0.0));
        assert_ne!(cleared.act(&s), p.act(&s));
    }

    #[test]
    fn a_policy_file_with_another_layout_is_refused_by_name() {
        let text = to_toml(&LinearPolicy::zeros(true), &prov());
        let bad = text.replace("\"slope_pitch_t\"]", "\"slope_pitch_t\", \"slope_yaw_t\"]");
        let err = from_toml(&bad, "p.toml").unwrap_err().to_string();
        assert!(err.contains("p.toml") && err.contains("slope_yaw_t") && err.contains("cross-slope"), "{err}");
        // The cross-slope names with 11 weights per row.
        let cross = LinearPolicy::zeros_with(ObsLayout::CrossSlope, true);
        let names = to_toml(&cross, &prov());
        let line = names.lines().find(|l| l.starts_with("observation")).unwrap();
        let short = text.replace(text.lines().find(|l| l.starts_with("observation")).unwrap(), line);
        let err = from_toml(&short, "q.toml").unwrap_err().to_string();
        assert!(err.contains("has 11 entries: expected 15"), "{err}");
    }
}
