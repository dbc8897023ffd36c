//! The training settings (`configs/train.toml`): ARS, the per-iteration evaluation, the
//! curriculum and domain randomisation; the run file that names the robot and sim files;
//! and [`Setup`], everything a run needs, resolved.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Checker, ConfigError, RobotConfig, SimConfig, TerrainKind, Validate, builtin, load};
use crate::obs::ObsLayout;

/// Which ARS variant (Mania et al. 2018).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Algorithm {
    /// V1-t: plain parameters, top-b directions.
    #[serde(rename = "v1-t")]
    V1t,
    /// V2-t: V1-t on states normalised by their running mean and std.
    #[serde(rename = "v2-t")]
    V2t,
}

/// How an ARS iteration picks its top b directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rank {
    /// By max(r+, r−), the paper's (and Mania et al.'s): the directions with the best
    /// rollouts. When each direction walks its own slope, heading and randomised robot,
    /// those lean toward the directions that walked the easiest ground.
    #[default]
    Max,
    /// By |r+ − r−|: the directions whose two sides differ most, wherever they walked.
    /// A direction's pair shares its ground and robot, so the difference is the
    /// perturbation's effect there, not the ground's.
    Spread,
}

impl Rank {
    /// True for the paper's ranking (left out of written configs so their hash stays).
    pub fn is_max(&self) -> bool {
        *self == Self::Max
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::V1t => "v1-t",
            Self::V2t => "v2-t",
        })
    }
}

/// Augmented Random Search settings (paper §III-E, §IV).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArsConfig {
    /// `v1-t` (the paper's) or `v2-t`.
    pub algorithm: Algorithm,
    /// Step size α.
    pub step_size: f64,
    /// Exploration noise ν (std of the parameter perturbation).
    pub noise: f64,
    /// Directions N sampled per iteration (2N rollouts).
    pub directions: usize,
    /// Top directions b used in the update (b ≤ N).
    pub top_directions: usize,
    /// Control steps per training rollout (500 × 20 ms = 10 s).
    pub episode_steps: usize,
    /// Standard deviation of the random initial W (Algorithm 1, line 1); 0 starts from
    /// W = 0, the open-loop gait.
    pub init_std: f64,
    /// The observation the policy reads: `paper` (the paper's 11 components, the
    /// default, left out of written configs so their hash stays) or `cross-slope` (those
    /// and four that vanish near the fall line; see [`ObsLayout`]).
    #[serde(default, skip_serializing_if = "ObsLayout::is_paper")]
    pub observation: ObsLayout,
    /// Search only policies that treat left and right alike (a mirrored state gets the
    /// mirrored action): half of W's parameters, tied to the other half. The normaliser
    /// sees every state and its mirror image. Off (the default) is left out of written
    /// configs so their hash stays.
    #[serde(default, skip_serializing_if = "is_false")]
    pub mirror: bool,
    /// Weights of W the search never moves, each `ACTION:OBSERVATION`: an action (e.g.
    /// `x_shift_FL`) or a kind of action for all four legs (`step_length`, `x_shift`,
    /// `z_shift`), and an observation component of `observation`. They keep the value
    /// they start with (0 from W = 0). With `mirror`, a weight's mirror image is held
    /// too. Empty (the default) is left out of written configs so their hash stays.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub frozen: Vec<String>,
    /// How each iteration picks its top b directions: `max` (the paper's: by max(r+, r−),
    /// the default, left out of written configs so their hash stays) or `spread` (by
    /// |r+ − r−|, so that a direction on steep ground or with a heavy robot is kept as
    /// readily as one on easy ground; see [`Rank`]).
    #[serde(default, skip_serializing_if = "Rank::is_max")]
    pub rank: Rank,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Evaluation of the current policy after every iteration (no exploration noise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainEvalConfig {
    /// Slopes evaluated (deg).
    pub slopes_deg: Vec<f64>,
    /// Heading of the evaluation walks (deg).
    pub heading_deg: f64,
    /// Control steps per evaluation walk.
    pub episode_steps: usize,
    /// Sensor-noise seed of the evaluation walks (the same every iteration).
    pub seed: u64,
}

/// The slopes of the paper's attitude claims (deg), whose held-out walks straight up a
/// choice judges: 5° within 2° and 11° within 3.5° (`claims::ATTITUDE`).
pub const CLAIM_SLOPES_DEG: [f64; 2] = [5.0, 11.0];

/// One stage of the curriculum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    /// Name for logs.
    pub name: String,
    /// ARS iterations in this stage.
    pub iterations: usize,
    /// Slopes a rollout is drawn from (deg; one per direction, uniformly).
    pub slopes_deg: Vec<f64>,
    /// Headings a rollout is drawn from (deg).
    pub headings_deg: Vec<f64>,
    /// Terrains a rollout is drawn from (`plane`, `ramp`, `hills`; the slope and heading
    /// above lie under hills too). Left out, or `["plane"]`, it is not written to the
    /// resolved config, so older runs keep their hash.
    #[serde(default = "plane_only", skip_serializing_if = "is_plane_only")]
    pub terrains: Vec<TerrainKind>,
    /// The observation components (names of the policy file's `observation`) whose
    /// columns of W this stage trains, and whose normaliser statistics it updates; the
    /// rest of the policy is frozen exactly. Empty (the default): all of them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub train_observations: Vec<String>,
    /// How the run judges this stage's policies on held-out walks ([`ChooseConfig`]):
    /// `none` (the default, left out of written configs), `fall-line` (the claim walks
    /// straight up) or `any-heading` (those and the walks beyond the paper).
    #[serde(default, skip_serializing_if = "Judge::is_none")]
    pub choose: Judge,
    /// Judge this stage's policies every this many iterations (absent: `[choose] every`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choose_every: Option<usize>,
    /// Where this stage starts: `previous` (the default, left out of written configs: the
    /// policy the stage before ended with) or `chosen` (the best policy the last judging
    /// stage before it judged: its held-out walks choose where it stops).
    #[serde(default, skip_serializing_if = "Start::is_previous")]
    pub start: Start,
    /// Start this stage from the policy an earlier stage (named) ended with, its W and its
    /// normaliser, instead of the one the stage just before ended with; with `start =
    /// "chosen"`, from the choice among that stage's candidates (a choosing stage's) instead
    /// of the last choosing stage's. A second attempt at a stage, from the same start and
    /// with other exploration noise (the noise is keyed on the iteration). Judged alike,
    /// the attempts' candidates are chosen among together ([`ChooseConfig`]). Absent (the
    /// default): not written to the resolved config.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
    /// With `start = "chosen"`: rank the candidates by their misses on the held-out walks
    /// up these claim slopes alone (deg, of [`CLAIM_SLOPES_DEG`]), the whole judgement
    /// breaking ties, instead of by the whole judgement. For a stage whose trained
    /// components read zero on those slopes: those walks stay as its start walks them, so
    /// it starts from the candidate best on them, to tune the rest. Every candidate is
    /// then walked to the end. Empty (the default): not written to the resolved config.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub start_ranked_on_deg: Vec<f64>,
    /// The ARS step size α of this stage (absent: `ars.step_size`). A smaller step late
    /// in a run lets the policy settle instead of hopping between iterations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
    /// The ARS step size at this stage's last iteration (absent: no decay): the step goes
    /// linearly from the stage's `step_size` (or `ars.step_size`) at its first iteration
    /// to this at its last, so the stage searches at the full step and settles at the
    /// small one, where its choice judges it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_size_end: Option<f64>,
    /// Control steps per training rollout of this stage (absent: `ars.episode_steps`). A
    /// stage whose walks fail slowly (a traverse that turns downhill over seconds) can roll
    /// out longer than the rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episode_steps: Option<usize>,
    /// The most one control step's `[shaping]` attitude cost takes from this stage's
    /// rollouts (absent: no bound). Past the claim limits' excess the cost grows with the
    /// square of the deviation, so a rollout that rocks far on a steep traverse can cost
    /// tens to hundreds of times what a walk earns, and then a fall, which ends its cost, pays
    /// better than walking on; its few such rollouts then decide the update.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaping_cap: Option<f64>,
    /// Directions N of this stage's iterations (absent: `ars.directions`): more directions
    /// average an update over more of the stage's scenarios.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions: Option<usize>,
    /// Top directions b of this stage's iterations (absent: `ars.top_directions`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_directions: Option<usize>,
    /// How this stage's iterations pick their top b directions (absent: `ars.rank`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rank: Option<Rank>,
    /// Steer a share of this stage's rollouts by speed and yaw-rate commands
    /// (`[commands]`); false (the default) is left out of written configs.
    #[serde(default, skip_serializing_if = "is_false")]
    pub commands: bool,
    /// Before its first iteration, set the policy's `cross_slope_roll_t` column so that,
    /// past the dead band, a steady cross slope moves the action no more than the dead
    /// band's edge does ([`crate::policy::LinearPolicy::cancel_cross_slope`]): the roll
    /// and slope-roll columns, learned on the fall line, then answer the roll relative to
    /// the slope across as they answer it there. False (the default) is left out of
    /// written configs. Needs an observation with the cross-slope components.
    #[serde(default, skip_serializing_if = "is_false")]
    pub cancel_cross_slope: bool,
    /// Set the policy's `command_turn_x_slope_pitch_t` column so that a turn at 0.5 rad/s
    /// (28.6°/s) answers a steady slope pitch as flat ground, and a slower turn in
    /// proportion ([`crate::policy::LinearPolicy::cancel_turn_slope_pitch`]): turning, the
    /// slope pitch along the heading sweeps through readings the fall-line stages never
    /// trained on. `start`: before the stage's first iteration, so that it trains with the
    /// column set; `candidates`: the stage trains without it, and its steered choice
    /// (`choose_steered`) judges and ships each candidate with it. `none` (the default) is
    /// left out of written configs. Needs the `turn` observation.
    #[serde(default, skip_serializing_if = "TurnCancel::is_none")]
    pub cancel_turn_slope_pitch: TurnCancel,
    /// Before its first iteration, set the policy's `turn_attenuation` to this (0 to 1;
    /// [`crate::policy::LinearPolicy::turn_attenuation`]): while it turns, its answer to
    /// everything but the command is scaled down, which no walk that does not turn sees;
    /// the stage and those after it train, judge and ship it so. Absent (the default): the
    /// policy's as it comes. Needs an observation with the command components.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_attenuation: Option<f64>,
    /// Before its first iteration, set the policy's attenuation to fade with the estimated
    /// slope, to none on this slope (degrees, 0 to 90; 0 = no fade;
    /// [`crate::policy::LinearPolicy::turn_attenuation_fade_rad`]). Absent (the default):
    /// the policy's as it comes. Needs an observation with the command components.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_attenuation_fade_deg: Option<f64>,
    /// Ship the best of this stage's policies on held-out steered walks (turns in place
    /// on 5°, turns at ±30°/s on 5° and 11°, a heading held across 11°, the square on
    /// hills; on `[choose] seeds` and `hills_seeds`), judged every `choose_every`
    /// iterations and at its last, instead of its last iteration. For the
    /// last stage, a steered one (`commands = true`) that starts from the chosen policy
    /// (`start = "chosen"`); false (the default) is left out of written configs.
    #[serde(default, skip_serializing_if = "is_false")]
    pub choose_steered: bool,
}

/// Steered training rollouts (`[commands]`): in the stages with `commands = true`, a share
/// of the directions walk steered ([`crate::steer`]) by a forward speed and a yaw rate
/// drawn per direction (both signs share it) and drawn again once within the rollout, and
/// their return counts how the walk followed the command instead of how far it went
/// straight on: Gaussian kernels of the speed and yaw-rate errors over the last gait
/// cycle, and the yaw kernel on the yaw's lag behind the commanded heading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandsConfig {
    /// Share of a stage's directions that are steered (0–1).
    pub share: f64,
    /// The commanded forward speed's range (m/s).
    pub speed_mps: [f64; 2],
    /// The commanded yaw rate's range (deg/s, left +).
    pub yaw_rate_deg_s: [f64; 2],
    /// When the command is drawn again (s into the rollout, uniform in this range).
    pub change_s: [f64; 2],
    /// Kernel weight of the speed error (1/(m/s)²): exp(−w e²) per control step.
    pub w_speed: f64,
    /// Kernel weight of the yaw-rate error (1/(rad/s)²).
    pub w_yaw_rate: f64,
    /// Share of the `[shaping]` attitude cost a steered rollout pays (0–1; absent: 1, left
    /// out of written configs). Turning on a slope rocks the trunk past the cost's
    /// threshold, so the whole cost can outweigh the tracking kernels.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub shaping_share: f64,
}

fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

impl Default for CommandsConfig {
    /// Every direction steered over the steering's usual range, changed once between
    /// 1.5 and 3.5 s; 0.05 m/s off keeps 0.78 of the speed kernel, 5°/s off 0.80 of the
    /// yaw-rate one.
    fn default() -> Self {
        Self {
            share: 1.0,
            speed_mps: [0.05, 0.3],
            yaw_rate_deg_s: [-30.0, 30.0],
            change_s: [1.5, 3.5],
            w_speed: 100.0,
            w_yaw_rate: 30.0,
            shaping_share: 1.0,
        }
    }
}

impl CommandsConfig {
    fn validate(&self, check: &mut Checker) {
        check.within("commands.share", self.share, 0.0, 1.0);
        for (key, [lo, hi], min, max) in [
            ("commands.speed_mps", self.speed_mps, -1.0, 1.0),
            ("commands.yaw_rate_deg_s", self.yaw_rate_deg_s, -180.0, 180.0),
            ("commands.change_s", self.change_s, 0.0, 1e4),
        ] {
            check.within(key, lo, min, max);
            check.within(key, hi, min, max);
            if lo > hi {
                check.fail(key, format!("[{lo}, {hi}]"), "must be [low, high] with low <= high");
            }
        }
        check.within("commands.w_speed", self.w_speed, 0.0, 1e6);
        check.within("commands.w_yaw_rate", self.w_yaw_rate, 0.0, 1e6);
        check.within("commands.shaping_share", self.shaping_share, 0.0, 1.0);
    }
}

/// How a stage's policies are judged for the run's own choice of the policy to ship.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Judge {
    /// Not judged.
    #[default]
    #[serde(rename = "none")]
    None,
    /// The walks straight up the claim slopes (`[choose] seeds`).
    #[serde(rename = "fall-line")]
    FallLine,
    /// Those and the walks beyond the paper: the slope × heading grids (`[choose]
    /// grid_seed`) and hills (`[choose] hills_seeds`).
    #[serde(rename = "any-heading")]
    AnyHeading,
}

impl Judge {
    fn is_none(&self) -> bool {
        *self == Judge::None
    }
}

/// When a stage cancels the turn's answer to a steady slope pitch (`cancel_turn_slope_pitch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TurnCancel {
    /// Never.
    #[default]
    #[serde(rename = "none")]
    None,
    /// Before the stage's first iteration: the stage trains with it.
    #[serde(rename = "start")]
    Start,
    /// In each candidate of the stage's steered choice, judged and shipped with it; the
    /// stage trains without it.
    #[serde(rename = "candidates")]
    Candidates,
}

impl TurnCancel {
    fn is_none(&self) -> bool {
        *self == TurnCancel::None
    }
}

/// Where a stage starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Start {
    /// The policy the previous stage ended with.
    #[default]
    #[serde(rename = "previous")]
    Previous,
    /// The best of the policies the last judging stage before it judged.
    #[serde(rename = "chosen")]
    Chosen,
}

impl Start {
    fn is_previous(&self) -> bool {
        *self == Start::Previous
    }
}

/// The run's own choice of the policy to ship (`[choose]`): the stages that set `choose`
/// have their policies judged on held-out walks every `every` iterations (and at their
/// last), a stage with `start = "chosen"` continues from the best of the last judging
/// stage's before it, and the best of the last judged stage's is written as
/// `policy_selected.toml` when the run ends (with every judgement in `choose.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChooseConfig {
    /// Sensor seeds of the walks straight up the claim slopes, e.g. `"101-110"` (apart
    /// from the seeds the claims are reported on).
    pub seeds: String,
    /// Sensor seed of the slope × heading grids (`any-heading`).
    pub grid_seed: u64,
    /// Fields of the hills walks (`any-heading`), e.g. `"101-110"`.
    pub hills_seeds: String,
    /// Judge every this many iterations of a stage (and its last).
    pub every: usize,
    /// A walk straight up counts as missed when its largest deviation passes this share
    /// of the claim limit (0–1; absent: 1, the limit itself). Under 1 the choice prefers
    /// candidates with room under the limit, which hold it better on walks they were not
    /// chosen on.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub limit_share: f64,
}

impl ChooseConfig {
    /// The sensor seeds of the claim walks.
    pub fn seed_list(&self) -> Vec<u64> {
        crate::seeds::parse_seeds(&self.seeds).unwrap_or_default()
    }

    /// The hills fields.
    pub fn hills_list(&self) -> Vec<u64> {
        crate::seeds::parse_seeds(&self.hills_seeds).unwrap_or_default()
    }

    fn validate(&self, check: &mut Checker) {
        for (key, text) in [("choose.seeds", &self.seeds), ("choose.hills_seeds", &self.hills_seeds)] {
            if let Err(e) = crate::seeds::parse_seeds(text) {
                check.fail(key, format!("{text:?}"), e);
            }
        }
        if self.every == 0 {
            check.fail("choose.every", self.every, "must be at least 1");
        }
        if !(self.limit_share > 0.0 && self.limit_share <= 1.0) {
            check.fail("choose.limit_share", self.limit_share, "must be in (0, 1]");
        }
    }
}

fn plane_only() -> Vec<TerrainKind> {
    vec![TerrainKind::Plane]
}

fn is_plane_only(t: &[TerrainKind]) -> bool {
    t == [TerrainKind::Plane]
}

/// Domain randomisation of the training rollouts: each direction (both of its signs)
/// walks a robot and ground drawn uniformly from these ranges, keyed on (seed,
/// iteration, direction) like its slope. The per-iteration evaluation walks the nominal
/// robot, so the log stays comparable from run to run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomizeConfig {
    /// Foot–ground friction coefficient, [low, high].
    pub friction: [f64; 2],
    /// Factor on the trunk mass, [low, high] (1 = nominal).
    pub body_mass_scale: [f64; 2],
    /// Factor on the servos' maximum torque, [low, high] (1 = nominal).
    pub servo_torque_scale: [f64; 2],
    /// The gait's soft start `gait.start_ramp_s`, [low, high] (s); absent = the robot's.
    /// A short ramp starts the walk with the trunk rocking: a disturbance to learn from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_ramp_s: Option<[f64; 2]>,
    /// The hobby servos' pulse rate `servo.pulse_hz`, [low, high] (Hz); absent = the robot's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_pulse_hz: Option<[f64; 2]>,
    /// Their dead band `servo.deadband_us`, [low, high] (µs); absent = the robot's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_deadband_us: Option<[f64; 2]>,
    /// Their latency `servo.latency_s`, [low, high] (s); absent = the robot's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_latency_s: Option<[f64; 2]>,
    /// Their backlash `servo.backlash_deg`, [low, high] (deg); absent = the robot's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_backlash_deg: Option<[f64; 2]>,
    /// The supply's resistance `servo.supply_ohm`, [low, high] (Ω); absent = the robot's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supply_ohm: Option<[f64; 2]>,
}

impl RandomizeConfig {
    /// Checks every range under `randomize.*`.
    fn validate(&self, check: &mut Checker) {
        let ramp = self.start_ramp_s.map(|r| ("randomize.start_ramp_s".to_string(), r, 0.0, 10.0));
        let servo = super::HOBBY_RANGES.into_iter().zip(self.hobby()).filter_map(|((key, lo, hi), range)| {
            let key =
                if key.starts_with("supply") { format!("randomize.{key}") } else { format!("randomize.servo_{key}") };
            range.map(|r| (key, r, lo, hi))
        });
        for (key, [lo, hi], min, max) in [
            ("randomize.friction".to_string(), self.friction, 0.05, 2.0),
            ("randomize.body_mass_scale".to_string(), self.body_mass_scale, 0.5, 2.0),
            ("randomize.servo_torque_scale".to_string(), self.servo_torque_scale, 0.3, 2.0),
        ]
        .into_iter()
        .chain(ramp)
        .chain(servo)
        {
            check.within(&key, lo, min, max);
            check.within(&key, hi, min, max);
            if lo > hi {
                check.fail(&key, format!("[{lo}, {hi}]"), "must be [low, high] with low <= high");
            }
        }
    }

    /// The hobby-servo ranges in the order of [`super::HOBBY_RANGES`].
    pub fn hobby(&self) -> [Option<[f64; 2]>; 5] {
        [self.servo_pulse_hz, self.servo_deadband_us, self.servo_latency_s, self.servo_backlash_deg, self.supply_ohm]
    }
}

/// A term the training rollouts' return adds to the sim's reward (`[shaping]`), never
/// seen by the evaluation or any reported reward. The paper's claims bound the *largest*
/// roll and pitch deviation of a walk, which the reward's Gaussian kernels barely see
/// (they are flat past 2–3°). So each control step after the first second (when the
/// claims' metrics start) pays `w_excess_per_deg2` × the squared excess (deg) of the roll
/// and of the pitch deviation over `excess_from_share` × the claim limit at the slope
/// walked: the first claim's limit below its slope, the last's above, linear in between
/// ([`crate::claims::limit_at_deg`]).
///
/// With `slow_below_share`, an unsteered rollout also pays for walking slower than that
/// share of the gait's own speed ([`crate::gait::GaitConfig::own_speed_mps`]) after the
/// first second: `w_slow_per_mps2` × the squared shortfall of its mean speed (m/s) per
/// control step walked. Steadiness can be bought by slowing down, which the paper's
/// reward pays for only through progress; the claims ask for a speed on the steepest
/// slope and a better reward than the PID, which walks at the gait's speed. The floor can
/// be kept to the steeper slopes (`slow_from_slope_deg`) and to some stages
/// (`slow_stages`), so that what the other rollouts learn does not pay for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapingConfig {
    /// Deviations up to this share of the slope's claim limit cost nothing.
    pub excess_from_share: f64,
    /// Cost per control step per squared degree of excess.
    pub w_excess_per_deg2: f64,
    /// A mean speed below this share of the gait's own speed costs (absent: no cost).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slow_below_share: Option<f64>,
    /// Cost per control step per squared m/s of shortfall.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub w_slow_per_mps2: f64,
    /// Only rollouts on slopes at least this steep (deg, either way) pay the floor
    /// (absent: 0, every slope).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub slow_from_slope_deg: f64,
    /// Only the rollouts of the stages of these names pay the floor (absent or empty:
    /// every stage).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub slow_stages: Vec<String>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl ShapingConfig {
    /// The cost of one control step with these roll and pitch deviations (rad) on a
    /// slope whose claim limit is `limit_deg` ([`crate::claims::limit_at_deg`]).
    pub fn cost(&self, limit_deg: f64, roll_dev_rad: f64, pitch_dev_rad: f64) -> f64 {
        let from = self.excess_from_share * limit_deg;
        let excess = |e: f64| (e.to_degrees().abs() - from).max(0.0);
        self.w_excess_per_deg2 * (excess(roll_dev_rad).powi(2) + excess(pitch_dev_rad).powi(2))
    }

    /// The cost of an unsteered rollout of stage `stage` on a slope of `slope_deg` that
    /// walked `steps` control steps after the first second at a mean speed of `speed_mps`,
    /// for a gait whose own speed is `own_mps`.
    pub fn slow_cost(&self, (stage, slope_deg): (&str, f64), speed_mps: f64, own_mps: f64, steps: usize) -> f64 {
        let floored = slope_deg.abs() >= self.slow_from_slope_deg
            && (self.slow_stages.is_empty() || self.slow_stages.iter().any(|s| s == stage));
        match self.slow_below_share.filter(|_| floored) {
            Some(share) => self.w_slow_per_mps2 * (share * own_mps - speed_mps).max(0.0).powi(2) * steps as f64,
            None => 0.0,
        }
    }

    fn validate(&self, check: &mut Checker) {
        check.within("shaping.excess_from_share", self.excess_from_share, 0.0, 10.0);
        check.within("shaping.w_excess_per_deg2", self.w_excess_per_deg2, 0.0, 1000.0);
        if let Some(share) = self.slow_below_share {
            check.within("shaping.slow_below_share", share, 0.0, 1.5);
        }
        check.within("shaping.w_slow_per_mps2", self.w_slow_per_mps2, 0.0, 1e5);
        check.within("shaping.slow_from_slope_deg", self.slow_from_slope_deg, 0.0, 90.0);
    }
}

/// The training settings of a run (everything but the robot and the sim).
///
/// [`TrainFile`] and [`Setup`] repeat these fields instead of holding a `TrainSettings`:
/// serde cannot combine `#[serde(flatten)]` with `deny_unknown_fields`, and the files keep
/// both their flat layout and the refusal of unknown keys. `TrainSettings::from_fields`
/// (private) is the one conversion from them (`Setup::set_settings` the way back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSettings {
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum, in order.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
    /// The run's own choice of the policy to ship (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choose: Option<ChooseConfig>,
    /// The rollouts' extra cost of attitude excursions (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaping: Option<ShapingConfig>,
    /// Steered rollouts in the stages that ask for them (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commands: Option<CommandsConfig>,
}

impl TrainSettings {
    /// The settings from copies of their parts (a run file and a resolved config both
    /// hold them as loose fields).
    fn from_fields(
        seed: u64,
        ars: &ArsConfig,
        eval: &TrainEvalConfig,
        stage: &[StageConfig],
        randomize: &Option<RandomizeConfig>,
        choose: &Option<ChooseConfig>,
        (shaping, commands): (&Option<ShapingConfig>, &Option<CommandsConfig>),
    ) -> Self {
        Self {
            seed,
            ars: ars.clone(),
            eval: eval.clone(),
            stage: stage.to_vec(),
            randomize: randomize.clone(),
            choose: choose.clone(),
            shaping: shaping.clone(),
            commands: commands.clone(),
        }
    }

    /// Total iterations of the curriculum.
    pub fn total_iterations(&self) -> usize {
        self.stage.iter().map(|s| s.iterations).sum()
    }

    /// The stage (index) that iteration `it` (0-based) belongs to; iterations past the
    /// curriculum stay in the last stage.
    pub fn stage_of(&self, it: usize) -> usize {
        stage_of(&self.stage, it)
    }

    /// Sets the total number of iterations: the curriculum is cut after `total` (stages
    /// that would get no iterations are dropped) or its last stage is lengthened.
    pub fn set_total_iterations(&mut self, total: usize) {
        let mut left = total;
        for s in &mut self.stage {
            s.iterations = s.iterations.min(left);
            left -= s.iterations;
        }
        if let Some(last) = self.stage.last_mut() {
            last.iterations += left;
        }
        let keep_first = self.stage.first().cloned();
        self.stage.retain(|s| s.iterations > 0);
        if self.stage.is_empty()
            && let Some(first) = keep_first
        {
            self.stage.push(first); // total = 0: keep a stage so the curriculum stays valid
        }
    }
}

/// The index of the stage of `stages` that iteration `it` (0-based) belongs to; iterations
/// past the curriculum stay in the last stage.
pub fn stage_of(stages: &[StageConfig], it: usize) -> usize {
    let mut end = 0;
    for (i, s) in stages.iter().enumerate() {
        end += s.iterations;
        if it < end {
            return i;
        }
    }
    stages.len().saturating_sub(1)
}

/// The ARS step size of iteration `it` (0-based) of `stages`, whose default is
/// `ars_step_size`: the stage's `step_size`, going linearly to its `step_size_end` over
/// its iterations when it has one (past the curriculum, the last stage's end).
pub fn step_size_of(stages: &[StageConfig], ars_step_size: f64, it: usize) -> f64 {
    let si = stage_of(stages, it);
    let Some(s) = stages.get(si) else { return ars_step_size };
    let start = s.step_size.unwrap_or(ars_step_size);
    let Some(end) = s.step_size_end else { return start };
    let first: usize = stages[..si].iter().map(|s| s.iterations).sum();
    let span = s.iterations.saturating_sub(1).max(1) as f64;
    let t = (it.saturating_sub(first) as f64 / span).min(1.0);
    start + (end - start) * t
}

fn check_slopes(check: &mut Checker, key: &str, slopes: &[f64]) {
    if slopes.is_empty() {
        check.fail(key, "[]", "needs at least one slope");
    }
    for v in slopes {
        check.within(key, *v, -45.0, 45.0);
    }
}

impl ArsConfig {
    fn validate(&self, check: &mut Checker) {
        check.positive("ars.step_size", self.step_size);
        check.positive("ars.noise", self.noise);
        if self.directions == 0 {
            check.fail("ars.directions", self.directions, "needs at least 1 direction");
        }
        if self.top_directions == 0 || self.top_directions > self.directions {
            check.fail(
                "ars.top_directions",
                self.top_directions,
                format!("must be between 1 and ars.directions = {}", self.directions),
            );
        }
        if self.episode_steps == 0 {
            check.fail("ars.episode_steps", self.episode_steps, "must be at least 1");
        }
        check.within("ars.init_std", self.init_std, 0.0, 10.0);
        for (i, entry) in self.frozen.iter().enumerate() {
            if let Err(why) = frozen_cells(entry, self.observation) {
                check.fail(&format!("ars.frozen[{i}]"), format!("{entry:?}"), why);
            }
        }
    }

    /// The (action, observation) cells of W that `frozen` holds (each once, in order),
    /// for a policy that reads `observation`.
    pub fn frozen_cells(&self) -> Vec<(usize, usize)> {
        let mut cells: Vec<(usize, usize)> =
            self.frozen.iter().filter_map(|e| frozen_cells(e, self.observation).ok()).flatten().collect();
        cells.sort_unstable();
        cells.dedup();
        cells
    }
}

/// The cells one `ars.frozen` entry names, or what is wrong with it.
fn frozen_cells(entry: &str, observation: ObsLayout) -> Result<Vec<(usize, usize)>, String> {
    let actions = crate::gait::action_names();
    let kinds = ["step_length", "x_shift", "z_shift"];
    let names = observation.names();
    let allowed = format!(
        "ACTION:OBSERVATION, the action one of {} or a kind for all four legs ({}), the observation one of the {} observation's: {}",
        actions.join(", "),
        kinds.join(", "),
        observation.key(),
        names.join(", ")
    );
    let Some((action, component)) = entry.split_once(':') else { return Err(format!("has no `:`: {allowed}")) };
    let (action, component) = (action.trim(), component.trim());
    let rows: Vec<usize> = if kinds.contains(&action) {
        (0..actions.len()).filter(|&r| actions[r].starts_with(&format!("{action}_"))).collect()
    } else {
        actions.iter().position(|a| a == action).into_iter().collect()
    };
    if rows.is_empty() {
        return Err(format!("`{action}` is no action: {allowed}"));
    }
    let Some(column) = names.iter().position(|n| *n == component) else {
        return Err(format!("`{component}` is no observation component: {allowed}"));
    };
    Ok(rows.into_iter().map(|r| (r, column)).collect())
}

impl StageConfig {
    /// The directions N, the top directions b and the control steps per rollout of this
    /// stage's iterations: its own where it sets them, `ars`'s otherwise.
    pub fn search(&self, ars: &ArsConfig) -> (usize, usize, usize) {
        (
            self.directions.unwrap_or(ars.directions),
            self.top_directions.unwrap_or(ars.top_directions),
            self.episode_steps.unwrap_or(ars.episode_steps),
        )
    }

    /// Checks stage `i` of a run whose policy reads `observation`.
    fn validate(&self, i: usize, observation: ObsLayout, check: &mut Checker) {
        if self.iterations == 0 {
            check.fail(&format!("stage[{i}].iterations"), self.iterations, "must be at least 1");
        }
        if self.episode_steps == Some(0) {
            check.fail(&format!("stage[{i}].episode_steps"), 0, "must be at least 1 (or left out: ars.episode_steps)");
        }
        if let Some(cap) = self.shaping_cap {
            check.within(&format!("stage[{i}].shaping_cap"), cap, 0.0, 1e6);
        }
        if self.directions == Some(0) {
            check.fail(
                &format!("stage[{i}].directions"),
                0,
                "needs at least 1 direction (or left out: ars.directions)",
            );
        }
        check_slopes(check, &format!("stage[{i}].slopes_deg"), &self.slopes_deg);
        if self.headings_deg.is_empty() {
            check.fail(&format!("stage[{i}].headings_deg"), "[]", "needs at least one heading (e.g. [0.0])");
        }
        let names = observation.names();
        for name in self.train_observations.iter().filter(|n| !names.contains(&n.as_str())) {
            check.fail(
                &format!("stage[{i}].train_observations"),
                format!("{name:?}"),
                format!(
                    "must name components of the {} observation (ars.observation): {}",
                    observation.key(),
                    names.join(", ")
                ),
            );
        }
        if let Some(a) = self.step_size {
            check.positive(&format!("stage[{i}].step_size"), a);
        }
        if let Some(a) = self.step_size_end {
            check.positive(&format!("stage[{i}].step_size_end"), a);
        }
        if self.cancel_cross_slope && observation.is_paper() {
            check.fail(
                &format!("stage[{i}].cancel_cross_slope"),
                "true",
                "needs the cross-slope components (ars.observation = \"cross-slope\" or a layout after it)",
            );
        }
        if self.cancel_turn_slope_pitch != TurnCancel::None && observation.dim() < crate::obs::TURN_DIM {
            check.fail(
                &format!("stage[{i}].cancel_turn_slope_pitch"),
                format!("{:?}", self.cancel_turn_slope_pitch).to_lowercase(),
                "needs the turn components (ars.observation = \"turn\" or \"steep\")",
            );
        }
        if let Some(k) = self.turn_attenuation
            && let Err(e) = observation.check_turn_attenuation(k)
        {
            check.fail(&format!("stage[{i}].turn_attenuation"), k, e);
        }
        if let Some(fade_deg) = self.turn_attenuation_fade_deg {
            if let Err(allowed) = crate::obs::turn_attenuation_fade_rad_of_deg(fade_deg) {
                check.fail(&format!("stage[{i}].turn_attenuation_fade_deg"), fade_deg, allowed);
            } else if let Err(e) = observation.check_turn_attenuation(if fade_deg > 0.0 { 1.0 } else { 0.0 }) {
                check.fail(&format!("stage[{i}].turn_attenuation_fade_deg"), fade_deg, e);
            }
        }
        if self.cancel_turn_slope_pitch == TurnCancel::Candidates && !self.choose_steered {
            check.fail(
                &format!("stage[{i}].cancel_turn_slope_pitch"),
                "candidates",
                "needs a steered choice (choose_steered = true) to judge the candidates",
            );
        }
        if self.choose_every == Some(0) {
            check.fail(&format!("stage[{i}].choose_every"), 0, "must be at least 1");
        }
        if self.terrains.is_empty() {
            check.fail(&format!("stage[{i}].terrains"), "[]", "needs at least one terrain (e.g. [\"plane\"])");
        }
        for h in &self.headings_deg {
            check.within(&format!("stage[{i}].headings_deg"), *h, -360.0, 360.0);
        }
    }
}

impl TrainSettings {
    /// The stages that judge their policies need `[choose]`, and one that starts from the
    /// chosen policy needs an earlier one that judges.
    fn validate_choices(&self, check: &mut Checker) {
        for (i, s) in self.stage.iter().enumerate() {
            if s.choose != Judge::None && self.choose.is_none() {
                check.fail(
                    &format!("stage[{i}].choose"),
                    format!("{:?}", s.choose),
                    "needs a [choose] section (its seeds and how often to judge)",
                );
            }
            let last = i + 1 == self.stage.len();
            if s.choose_steered && !(last && s.commands && s.start == Start::Chosen && s.choose == Judge::None) {
                check.fail(
                    &format!("stage[{i}].choose_steered"),
                    "true",
                    "is for the last stage, a steered one (commands = true) that starts from the chosen policy (start = \"chosen\") and sets no choose of its own",
                );
            }
            if s.choose_steered && self.choose.is_none() {
                check.fail(&format!("stage[{i}].choose_steered"), "true", "needs a [choose] section (its seeds)");
            }
            if let Some(from) = &s.start_from {
                // With start = "chosen", the choice among a choosing stage's candidates.
                let chosen = s.start == Start::Chosen;
                let earlier: Vec<&str> = self.stage[..i]
                    .iter()
                    .filter(|e| !chosen || e.choose != Judge::None)
                    .map(|e| e.name.as_str())
                    .collect();
                if !earlier.contains(&from.as_str()) {
                    check.fail(
                        &format!("stage[{i}].start_from"),
                        format!("{from:?}"),
                        format!(
                            "must name an earlier {}: {}",
                            if chosen { "stage that judges its policies (start = \"chosen\")" } else { "stage" },
                            if earlier.is_empty() { "none".into() } else { earlier.join(", ") }
                        ),
                    );
                }
            }
            for &slope in &s.start_ranked_on_deg {
                if !CLAIM_SLOPES_DEG.contains(&slope) {
                    check.fail(
                        &format!("stage[{i}].start_ranked_on_deg"),
                        slope,
                        format!("must list claim slopes: {CLAIM_SLOPES_DEG:?}"),
                    );
                }
            }
            if !s.start_ranked_on_deg.is_empty() && s.start != Start::Chosen {
                check.fail(
                    &format!("stage[{i}].start_ranked_on_deg"),
                    format!("{:?}", s.start_ranked_on_deg),
                    "ranks the candidates a stage starts from: needs start = \"chosen\"",
                );
            }
            if s.start == Start::Chosen && !self.stage[..i].iter().any(|e| e.choose != Judge::None) {
                check.fail(
                    &format!("stage[{i}].start"),
                    "\"chosen\"",
                    "needs an earlier stage that judges its policies (choose = \"fall-line\" or \"any-heading\")",
                );
            }
        }
    }
}

impl Validate for TrainSettings {
    fn validate(&self, check: &mut Checker) {
        self.ars.validate(check);
        check_slopes(check, "eval.slopes_deg", &self.eval.slopes_deg);
        check.within("eval.heading_deg", self.eval.heading_deg, -360.0, 360.0);
        if self.eval.episode_steps == 0 {
            check.fail("eval.episode_steps", self.eval.episode_steps, "must be at least 1");
        }
        if self.stage.is_empty() {
            check.fail("stage", "[]", "the curriculum needs at least one [[stage]]");
        }
        for (i, s) in self.stage.iter().enumerate() {
            s.validate(i, self.ars.observation, check);
            let (n, top, _) = s.search(&self.ars);
            if n > 0 && (top == 0 || top > n) {
                check.fail(
                    &format!("stage[{i}].top_directions"),
                    top,
                    format!("must be between 1 and the stage's directions = {n}"),
                );
            }
        }
        if let Some(r) = &self.randomize {
            r.validate(check);
        }
        if let Some(c) = &self.choose {
            c.validate(check);
        }
        if let Some(s) = &self.shaping {
            s.validate(check);
            for name in s.slow_stages.iter().filter(|n| !self.stage.iter().any(|e| &e.name == *n)) {
                let names: Vec<&str> = self.stage.iter().map(|e| e.name.as_str()).collect();
                check.fail(
                    "shaping.slow_stages",
                    format!("{name:?}"),
                    format!("names no stage (the stages: {names:?})"),
                );
            }
        }
        if let Some(c) = &self.commands {
            c.validate(check);
        }
        for (i, s) in self.stage.iter().enumerate() {
            if s.commands && self.commands.is_none() {
                check.fail(
                    &format!("stage[{i}].commands"),
                    "true",
                    "needs a [commands] section (the commands' ranges and the tracking kernels)",
                );
            }
        }
        self.validate_choices(check);
    }
}

/// The top-level file a run is described by (`configs/train.toml`): which robot and
/// which simulation settings (paths relative to this file), and the training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainFile {
    /// The robot description, relative to this file.
    pub robot: PathBuf,
    /// The simulation settings, relative to this file.
    pub sim: PathBuf,
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (`[randomize]`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
    /// The run's own choice of the policy to ship (`[choose]`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choose: Option<ChooseConfig>,
    /// The rollouts' extra cost of attitude excursions (`[shaping]`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaping: Option<ShapingConfig>,
    /// Steered rollouts (`[commands]`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commands: Option<CommandsConfig>,
}

impl Validate for TrainFile {
    fn validate(&self, check: &mut Checker) {
        self.settings().validate(check);
    }
}

impl TrainFile {
    fn settings(&self) -> TrainSettings {
        TrainSettings::from_fields(
            self.seed,
            &self.ars,
            &self.eval,
            &self.stage,
            &self.randomize,
            &self.choose,
            (&self.shaping, &self.commands),
        )
    }
}

/// Everything a run needs, resolved: what a run directory's `config.toml` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setup {
    /// Seed of everything random in training.
    pub seed: u64,
    /// ARS.
    pub ars: ArsConfig,
    /// Per-iteration evaluation.
    pub eval: TrainEvalConfig,
    /// The curriculum.
    pub stage: Vec<StageConfig>,
    /// Domain randomisation of the training rollouts (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<RandomizeConfig>,
    /// The run's own choice of the policy to ship (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choose: Option<ChooseConfig>,
    /// The rollouts' extra cost of attitude excursions (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaping: Option<ShapingConfig>,
    /// Steered rollouts (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commands: Option<CommandsConfig>,
    /// The robot.
    pub robot: RobotConfig,
    /// The simulation settings.
    pub sim: SimConfig,
    /// Hashes of the configs this run was extended from (`train --resume DIR
    /// --iterations N` past its end): checkpoints written under them are this run's, since
    /// a longer last stage leaves every earlier iteration as it was.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extended_from: Vec<String>,
}

impl Validate for Setup {
    fn validate(&self, check: &mut Checker) {
        self.settings().validate(check);
        self.robot.validate(check);
        self.sim.validate(check);
    }
}

/// The built-in default run file, `configs/train.toml`.
pub const DEFAULT_TRAIN_TOML: &str = include_str!("../../configs/train.toml");
/// The smoke run file, `configs/smoke.toml` (a few tiny iterations), compiled in.
pub const DEFAULT_SMOKE_TOML: &str = include_str!("../../configs/smoke.toml");

impl Setup {
    /// The built-in defaults (`configs/train.toml` with `configs/robot.toml` and
    /// `configs/sim.toml`).
    pub fn builtin() -> Self {
        let file: TrainFile = builtin(DEFAULT_TRAIN_TOML, "configs/train.toml");
        Self::from_parts(file.settings(), RobotConfig::default_robot(), SimConfig::default_sim())
    }

    fn from_parts(t: TrainSettings, robot: RobotConfig, sim: SimConfig) -> Self {
        Self {
            seed: t.seed,
            ars: t.ars,
            eval: t.eval,
            stage: t.stage,
            randomize: t.randomize,
            choose: t.choose,
            shaping: t.shaping,
            commands: t.commands,
            robot,
            sim,
            extended_from: Vec::new(),
        }
    }

    /// The training settings alone.
    pub fn settings(&self) -> TrainSettings {
        TrainSettings::from_fields(
            self.seed,
            &self.ars,
            &self.eval,
            &self.stage,
            &self.randomize,
            &self.choose,
            (&self.shaping, &self.commands),
        )
    }

    /// Replaces the training settings.
    pub fn set_settings(&mut self, t: TrainSettings) {
        self.seed = t.seed;
        self.ars = t.ars;
        self.eval = t.eval;
        self.stage = t.stage;
        self.randomize = t.randomize;
        self.choose = t.choose;
        self.shaping = t.shaping;
        self.commands = t.commands;
    }

    /// Loads a run file and the robot and sim files it names (relative to it), or a run
    /// directory's `config.toml`, which holds them inline ([`Self::load_resolved`]).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        if is_resolved(path) {
            return Self::load_resolved(path);
        }
        let run: TrainFile = load(path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        // A missing robot or sim file: say where it was looked for and why there.
        let named = |key: &str, name: &Path, e: ConfigError| match e {
            ConfigError::Io { path: p, source } => ConfigError::Named {
                key: key.to_string(),
                name: name.display().to_string(),
                run_file: path.to_path_buf(),
                path: p,
                source,
            },
            other => other,
        };
        let robot = load(&base.join(&run.robot)).map_err(|e| named("robot", &run.robot, e))?;
        let sim = load(&base.join(&run.sim)).map_err(|e| named("sim", &run.sim, e))?;
        Ok(Self::from_parts(run.settings(), robot, sim))
    }

    /// The run file at `path` (with the robot and sim files it names), or the built-in
    /// defaults without one.
    pub fn load_or_builtin(path: Option<&Path>) -> Result<Self, ConfigError> {
        path.map_or_else(|| Ok(Self::builtin()), Self::load)
    }

    /// The same config with another training seed and/or total number of iterations
    /// (the curriculum cut or its last stage lengthened; [`TrainSettings::set_total_iterations`]).
    pub fn overridden(mut self, seed: Option<u64>, iterations: Option<usize>) -> Self {
        let mut t = self.settings();
        if let Some(seed) = seed {
            t.seed = seed;
        }
        if let Some(n) = iterations {
            t.set_total_iterations(n);
        }
        self.set_settings(t);
        self
    }

    /// Loads a resolved config (a run directory's `config.toml`).
    pub fn load_resolved(path: &Path) -> Result<Self, ConfigError> {
        load(path)
    }

    /// The resolved config as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not serialise the config: {e}\n"))
    }

    /// A stable 64-bit FNV-1a hash of the resolved config, as hex.
    pub fn hash(&self) -> String {
        crate::io::fnv1a_hex(self.to_toml().bytes())
    }
}

/// Whether the TOML file at `path` is a resolved config (a run directory's `config.toml`:
/// the robot and sim inline as tables) rather than a run file naming them. A file that
/// cannot be read or parsed is not: loading it as a run file then says why.
fn is_resolved(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .is_some_and(|t| t.get("robot").is_some_and(toml::Value::is_table))
}
