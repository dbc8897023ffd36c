//! The observation the policy sees: the paper's 11 components (eq. 15), for the
//! `cross-slope` layout four more that are zero on the fall line, for the `command`
//! layout four more that carry a steering command (two of them its yaw rate times the
//! slope across) and are zero without one, and for the `turn` layout two more that carry
//! how fast it turns, alone and times the slope pitch, also zero without one, and for the
//! `steep` layout two more that carry how steep the slope is past 8.5°, alone and times
//! the pitch relative to the slope, zero on gentler slopes (the controller puts them
//! together: [`crate::onboard::observation_of`]).
//!
//! The environment always computes all [`OBS_DIM`] components; a policy reads the first
//! [`ObsLayout::dim`] of them. The paper's components come first, so a `paper` policy sees
//! exactly what it always saw.

/// Number of observation components the environment computes (the largest layout).
pub const OBS_DIM: usize = 23;
/// Number of components of the `turn` layout.
pub const TURN_DIM: usize = 21;
/// Number of components of the `command` layout.
pub const COMMAND_DIM: usize = 19;
/// Number of components of the `cross-slope` layout.
pub const CROSS_SLOPE_DIM: usize = 15;

/// Number of the paper's components (eq. 15): attitude at t−2, t−1, t and the slope.
/// Only these are normalised by the V2-t state normaliser.
pub const PAPER_DIM: usize = 11;

/// Names of the observation components, in order.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "roll_t-2",
    "pitch_t-2",
    "yaw_t-2",
    "roll_t-1",
    "pitch_t-1",
    "yaw_t-1",
    "roll_t",
    "pitch_t",
    "yaw_t",
    "slope_roll_t",
    "slope_pitch_t",
    "cross_slope_roll_t",
    "cross_slope_t",
    "cross_slope_x_yaw_t",
    "cross_slope_x_roll_t",
    "command_speed_t",
    "command_yaw_rate_t",
    "command_yaw_rate_x_cross_slope_t",
    "command_yaw_rate_x_cross_slope_roll_t",
    "command_turn_t",
    "command_turn_x_slope_pitch_t",
    "steep_t",
    "steep_x_pitch_t",
];

/// How each observation component changes when the world is mirrored left for right (y
/// to −y): roll, yaw, the yaw rate and everything signed across the robot change sign,
/// pitch, the speed, the even cross-slope magnitude and the yaw rate times the signed slope
/// roll, how fast it turns (either way) and that times the slope pitch, and the steepness
/// and that times the pitch do not.
pub const OBS_MIRROR_SIGN: [f64; OBS_DIM] = [
    -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0, 1.0,
    1.0, 1.0, 1.0,
];

/// Scale of `command_speed_t`: (commanded speed − the gait's own speed) / this (m/s).
pub const COMMAND_SPEED_SCALE_MPS: f64 = 0.1;
/// Scale of `command_yaw_rate_t`: the commanded yaw rate / this (rad/s; 0.5 rad/s is
/// 28.6°/s).
pub const COMMAND_YAW_RATE_SCALE_RAD_S: f64 = 0.5;

/// Scale of the slope pitch in `command_turn_x_slope_pitch_t` (rad; 5.7°).
pub const TURN_SLOPE_PITCH_SCALE_RAD: f64 = 0.1;

/// Where `steep_t` starts: a slope pitch estimate of at most this (rad, 8.48°) reads as
/// zero. Walking straight up 5° or 7° the estimate stays well under it, so there both
/// steepness components are exactly zero and a policy walks as it did without them.
pub const STEEP_FROM_RAD: f64 = 0.148;
/// Scale of `steep_t`: (|slope pitch| − [`STEEP_FROM_RAD`]) / this (rad), so 11° uphill
/// reads 1.5.
pub const STEEP_SCALE_RAD: f64 = 0.03;
/// Scale of the pitch relative to the slope in `steep_x_pitch_t` (rad).
pub const STEEP_PITCH_SCALE_RAD: f64 = 0.05;

/// Dead band of the cross-slope components (rad, 1.43°): a slope roll estimate within it
/// reads as none. Walking straight up 5° or 11° the estimate stays under 0.5°, so there
/// every cross-slope component is exactly zero and a policy walks with its paper columns
/// alone.
pub const CROSS_SLOPE_DEADBAND_RAD: f64 = 0.025;
/// Scale of `cross_slope_t`: (|slope roll| − dead band) / this (rad), so 11° across reads
/// 5.6, about what the normalised paper components read on such a traverse (a smaller
/// component learns that much more slowly under the same ARS step).
pub const CROSS_SLOPE_SCALE_RAD: f64 = 0.03;
/// Scale of the yaw in `cross_slope_x_yaw_t` (rad).
pub const CROSS_YAW_SCALE_RAD: f64 = 0.2;
/// Scale of the roll in `cross_slope_x_roll_t` (rad).
pub const CROSS_ROLL_SCALE_RAD: f64 = 0.05;

/// The observation a policy reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ObsLayout {
    /// The paper's 11 components (eq. 15): roll, pitch and yaw at t−2, t−1 and t, and the
    /// slope's roll and pitch. W is 12×11.
    #[default]
    #[serde(rename = "paper")]
    Paper,
    /// The paper's 11 and four components that vanish near the fall line, so that the
    /// linear policy can schedule its gains on how much of the slope runs across it. With
    /// a = max(|slope roll| − 0.025 rad, 0) / 0.03 rad (the slope roll past a dead band):
    /// `cross_slope_roll_t` = a with the sign of the slope roll, `cross_slope_t` = a,
    /// `cross_slope_x_yaw_t` = a × yaw_t / 0.2 rad and `cross_slope_x_roll_t` = a × roll_t
    /// / 0.05 rad. They are scaled by these constants, not by the state normaliser, so
    /// that they stay exactly zero on the fall line (a running mean would shift them),
    /// where the slope roll estimate stays inside the dead band. W is 12×15.
    #[serde(rename = "cross-slope")]
    CrossSlope,
    /// The cross-slope layout's 15 and the steering command of the last control period:
    /// `command_speed_t` = (commanded speed − the gait's own speed) / 0.1 m/s and
    /// `command_yaw_rate_t` = commanded yaw rate / 0.5 rad/s, both zero when the walk is
    /// not steered (so an unsteered walk reads as one commanded at the gait's own speed,
    /// straight on), and `command_yaw_rate_t` times `cross_slope_t` and times
    /// `cross_slope_roll_t`: with them a turn can depend on how much of the slope runs
    /// across and on which side is uphill (a linear policy cannot multiply; on a traverse
    /// the turn's inner legs are the uphill or the downhill ones). W is 12×19.
    #[serde(rename = "command")]
    Command,
    /// The command layout's 19 and two more, zero when the walk does not turn:
    /// `command_turn_t` = |`command_yaw_rate_t`| and `command_turn_x_slope_pitch_t` = that
    /// times `slope_pitch_t` / 0.1 rad. With them the answer to the slope pitch can change
    /// with how fast the robot turns: walking straight, the slope pitch is the slope's
    /// steady pitch along the heading, which the fall-line stages train it on (uphill,
    /// 5–11°); turning, it sweeps from uphill to downhill once a turn, through readings no
    /// fall-line walk has, and the x shifts' answer to them slows the turn. W is 12×21.
    #[serde(rename = "turn")]
    Turn,
    /// The turn layout's 21 and two more, zero unless the slope is steeper than 8.48°
    /// along the heading: with e = max(|slope pitch| − 0.148 rad, 0) / 0.03 rad,
    /// `steep_t` = e, positive uphill and negative downhill, and `steep_x_pitch_t` =
    /// `steep_t` × (pitch_t − slope pitch) / 0.05 rad. With them the gains can change
    /// past 8.5°: a linear policy that must hold 2° up 5° and 3.5° up 11° with one W
    /// trades one slope against the other, and these let a stage tune the steep slopes
    /// alone while every walk up to 7° stays the same to the bit. W is 12×23.
    #[serde(rename = "steep")]
    Steep,
}

/// Whether `fade_rad` can be a policy's `turn_attenuation_fade_rad`
/// ([`crate::policy::LinearPolicy::turn_attenuation_fade_rad`]): 0 (no fade) or a slope
/// up to π/2. The error says what is allowed.
pub fn check_turn_attenuation_fade(fade_rad: f64) -> Result<(), String> {
    if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&fade_rad) {
        return Err("expected 0 (no fade) or the slope it fades to none on, up to pi/2 rad (90 deg)".into());
    }
    Ok(())
}

/// The `turn_attenuation_fade_rad` of a fade given in degrees (the CLI's and a stage's): 0
/// (no fade) to 90. The error says what is allowed.
pub fn turn_attenuation_fade_rad_of_deg(fade_deg: f64) -> Result<f64, String> {
    if !(0.0..=90.0).contains(&fade_deg) {
        return Err("expected 0 (no fade) or the slope in degrees it fades to none on, up to 90".into());
    }
    Ok(fade_deg.to_radians().min(std::f64::consts::FRAC_PI_2))
}

impl ObsLayout {
    /// Every layout.
    pub const ALL: [ObsLayout; 5] =
        [ObsLayout::Paper, ObsLayout::CrossSlope, ObsLayout::Command, ObsLayout::Turn, ObsLayout::Steep];

    /// Whether a policy reading this layout can have `turn_attenuation` `k`
    /// ([`crate::policy::LinearPolicy::turn_attenuation`]): a number from 0 to 1, and not
    /// 0 only when the layout reads the command. The error says what is allowed.
    pub fn check_turn_attenuation(self, k: f64) -> Result<(), String> {
        if !(0.0..=1.0).contains(&k) {
            return Err("expected a number from 0 to 1".into());
        }
        if k != 0.0 && self.dim() < COMMAND_DIM {
            return Err(format!(
                "the layout {} does not read the commanded yaw rate it scales by \
                 (a layout with the command components does: command, turn or steep)",
                self.key()
            ));
        }
        Ok(())
    }

    /// The name in configs (`ars.observation`) and in messages.
    pub fn key(self) -> &'static str {
        match self {
            ObsLayout::Paper => "paper",
            ObsLayout::CrossSlope => "cross-slope",
            ObsLayout::Command => "command",
            ObsLayout::Turn => "turn",
            ObsLayout::Steep => "steep",
        }
    }

    /// True for the paper's layout (the default, left out of written configs).
    pub fn is_paper(&self) -> bool {
        *self == ObsLayout::Paper
    }

    /// Number of components the policy reads (columns of W).
    pub fn dim(self) -> usize {
        match self {
            ObsLayout::Paper => PAPER_DIM,
            ObsLayout::CrossSlope => CROSS_SLOPE_DIM,
            ObsLayout::Command => COMMAND_DIM,
            ObsLayout::Turn => TURN_DIM,
            ObsLayout::Steep => OBS_DIM,
        }
    }

    /// The components' names, in order.
    pub fn names(self) -> &'static [&'static str] {
        &OBS_NAMES[..self.dim()]
    }

    /// The layout whose names are `names`, in order.
    pub fn from_names(names: &[String]) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.names().iter().copied().eq(names.iter().map(String::as_str)))
    }
}

/// The two command components from a commanded speed (m/s) and yaw rate (rad/s), with
/// the gait's own speed `own_speed_mps`; `None` (not steered): zero.
pub fn command(commanded: Option<(f64, f64)>, own_speed_mps: f64) -> [f64; 2] {
    match commanded {
        Some((speed, rate)) => [(speed - own_speed_mps) / COMMAND_SPEED_SCALE_MPS, rate / COMMAND_YAW_RATE_SCALE_RAD_S],
        None => [0.0; 2],
    }
}

/// The command layout's last two components from the command components and the
/// cross-slope ones: `command_yaw_rate_t` × `cross_slope_t` and × `cross_slope_roll_t`
/// (zero unsteered and on the fall line).
pub fn command_x_slope(command: [f64; 2], cross: &[f64; CROSS_SLOPE_DIM - PAPER_DIM]) -> [f64; 2] {
    [command[1] * cross[1], command[1] * cross[0]]
}

/// The turn layout's last two components from the command components and the slope
/// pitch (rad): |`command_yaw_rate_t`| and that times the slope pitch / 0.1 rad (zero
/// when the walk does not turn).
pub fn command_turn(command: [f64; 2], slope_pitch_rad: f64) -> [f64; 2] {
    let turn = command[1].abs();
    [turn, turn * (slope_pitch_rad / TURN_SLOPE_PITCH_SCALE_RAD)]
}

/// The steep layout's last two components from the slope pitch and the pitch at t (rad):
/// `steep_t` (positive uphill, where the slope pitch is negative) and `steep_x_pitch_t`;
/// both zero while |slope pitch| ≤ [`STEEP_FROM_RAD`].
pub fn steep(slope_pitch_rad: f64, pitch_rad: f64) -> [f64; 2] {
    let past = (slope_pitch_rad.abs() - STEEP_FROM_RAD).max(0.0) / STEEP_SCALE_RAD;
    let steep = if slope_pitch_rad < 0.0 { past } else { -past };
    [steep, steep * ((pitch_rad - slope_pitch_rad) / STEEP_PITCH_SCALE_RAD)]
}

/// The four cross-slope components from the slope roll and the attitude at t (rad).
pub fn cross_slope(slope_roll_rad: f64, roll_rad: f64, yaw_rad: f64) -> [f64; CROSS_SLOPE_DIM - PAPER_DIM] {
    let across = (slope_roll_rad.abs() - CROSS_SLOPE_DEADBAND_RAD).max(0.0) / CROSS_SLOPE_SCALE_RAD;
    let signed = if slope_roll_rad < 0.0 { -across } else { across };
    [signed, across, across * (yaw_rad / CROSS_YAW_SCALE_RAD), across * (roll_rad / CROSS_ROLL_SCALE_RAD)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_prefixes_known_by_their_names() {
        for l in ObsLayout::ALL {
            let names: Vec<String> = l.names().iter().map(|s| s.to_string()).collect();
            assert_eq!(ObsLayout::from_names(&names), Some(l));
            assert_eq!(l.names().len(), l.dim());
        }
        assert_eq!(ObsLayout::Paper.dim(), 11);
        assert_eq!(ObsLayout::from_names(&["roll_t".to_string()]), None);
    }

    #[test]
    fn the_mirror_signs_are_how_each_component_changes_when_left_and_right_swap() {
        use crate::sim::Euler;
        let e = |r: f64, p: f64, y: f64| Euler { roll_rad: r, pitch_rad: p, yaw_rad: y };
        let history = [e(0.01, -0.02, 0.03), e(0.04, 0.05, -0.06), e(0.07, -0.08, 0.09)];
        let mirrored = history.map(|h| e(-h.roll_rad, h.pitch_rad, -h.yaw_rad));
        let command = command(Some((0.2, 0.4)), 0.34);
        let obs = crate::onboard::observation_of(&history, (0.15, -0.19), command);
        let back = crate::onboard::observation_of(&mirrored, (-0.15, -0.19), [command[0], -command[1]]);
        for i in 0..OBS_DIM {
            assert_ne!(obs[i], 0.0, "{} reads zero here: the test would not see its sign", OBS_NAMES[i]);
            assert_eq!(back[i], OBS_MIRROR_SIGN[i] * obs[i], "{}", OBS_NAMES[i]);
        }
    }

    #[test]
    fn the_turn_times_the_slope_reads_zero_unsteered_and_on_the_fall_line() {
        let turning = command(Some((0.15, 0.5)), 0.34);
        assert_eq!(command_x_slope(command(None, 0.34), &cross_slope(0.15, 0.0, 0.0)), [0.0, 0.0]);
        assert_eq!(command_x_slope(turning, &cross_slope(0.01, 0.0, 0.0)), [0.0, 0.0]);
        // Turning left (+) with the uphill side on the left (slope roll +): both +; with it
        // on the right, the signed one turns negative.
        let [a, b] = command_x_slope(turning, &cross_slope(0.085, 0.0, 0.0));
        assert!(a > 1.9 && (a - b).abs() < 1e-12, "{a} {b}");
        let [c, d] = command_x_slope(turning, &cross_slope(-0.085, 0.0, 0.0));
        assert!((c - a).abs() < 1e-12 && (d + b).abs() < 1e-12, "{c} {d}");
    }

    #[test]
    fn the_turn_reads_zero_unless_the_walk_turns_and_alike_either_way() {
        let own = 0.34;
        assert_eq!(command_turn(command(None, own), -0.19), [0.0, 0.0]);
        // Steered straight on, at any speed: nothing either.
        assert_eq!(command_turn(command(Some((0.1, 0.0)), own), -0.19), [0.0, 0.0]);
        let left = command_turn(command(Some((0.15, 0.5)), own), -0.0873);
        let right = command_turn(command(Some((0.15, -0.5)), own), -0.0873);
        assert_eq!(left, right);
        assert!((left[0] - 1.0).abs() < 1e-12, "{left:?}");
        assert!((left[1] + 0.873).abs() < 1e-12, "{left:?}");
        // Downhill the slope pitch, and with it the product, changes sign.
        assert_eq!(command_turn(command(Some((0.15, 0.5)), own), 0.0873)[1], -left[1]);
    }

    #[test]
    fn the_steepness_reads_zero_up_to_8_5_deg_and_changes_sign_downhill() {
        // Up and down 5°, 7° and 8.4° (the slope pitch is negative uphill), whatever the pitch.
        for deg in [0.0, 5.0, 7.0, 8.4] {
            let sp = f64::to_radians(deg);
            assert_eq!(steep(-sp, 0.1), [0.0, 0.0], "{deg}");
            assert_eq!(steep(sp, -0.1), [0.0, 0.0], "{deg}");
        }
        // 11° uphill reads (0.192 - 0.148) / 0.03 = 1.47; pitched 1° nose-up off the slope.
        let sp = -f64::to_radians(11.0);
        let [up, up_pitch] = steep(sp, sp + f64::to_radians(1.0));
        assert!((up - 1.466).abs() < 1e-3, "{up}");
        assert!((up_pitch - up * 0.349).abs() < 1e-3, "{up_pitch}");
        let [down, down_pitch] = steep(-sp, -sp + f64::to_radians(1.0));
        assert_eq!((down, down_pitch), (-up, -up_pitch));
    }

    #[test]
    fn cross_slope_vanishes_near_the_fall_line_and_is_even_in_the_slope_roll_but_one() {
        assert_eq!(cross_slope(0.0, 0.03, -0.2), [0.0; 4]);
        // Inside the dead band (the estimate's noise on the fall line): nothing.
        assert_eq!(cross_slope(0.02, 0.03, -0.2), [0.0; 4]);
        assert_eq!(cross_slope(-0.02, 0.03, -0.2), [0.0; 4]);
        let left = cross_slope(0.082, 0.02, 0.1);
        let right = cross_slope(-0.082, 0.02, 0.1);
        assert_eq!(left[1..], right[1..]);
        assert_eq!(left[0], -right[0]);
        assert!((left[0] - 1.9).abs() < 1e-12);
        assert!((left[1] - 1.9).abs() < 1e-12);
        assert!((left[2] - 1.9 * 0.5).abs() < 1e-12);
        assert!((left[3] - 1.9 * 0.4).abs() < 1e-12);
    }
}
