//! Steering: a forward speed and a yaw rate, or a compass heading to hold, turned into
//! each leg's nominal step length. The legs are planar, so the robot turns by walking its
//! two sides at different speeds (skid steering) and turns in place with opposite strides.
//!
//! Per side the stride is L = u · duty / f for a side speed u (a foot in stance moves its
//! step length in duty / f seconds), with u = v ∓ ω · track / 2 on the left and the right.
//! The speed v is the command divided by the walked speed per stride speed (measured;
//! optionally trimmed by the integral of the leg-odometry speed error, off by default: it
//! made the tracking worse). The commanded yaw rate is integrated into a reference heading,
//! and ω is the command plus a PI on the estimated yaw's lag behind that reference, so
//! slope, slip and the policy's own stride corrections are trimmed out. Heading hold turns
//! the reference towards the held heading at heading_kp per radian still to go, within the
//! yaw-rate limit. The policy's step-length outputs shape the stride around these nominal
//! lengths ([`crate::gait::ActionMap::with_step_lengths`]), and a policy reads its yaw
//! against the reference ([`Steering::reference_yaw`]).

use serde::{Deserialize, Serialize};

use crate::gait::{GaitConfig, LEG_NAMES, LEGS};

/// The steering limits and gains (`[steer]` in the robot file; left out, these
/// defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SteerConfig {
    /// Slowest forward speed a command may ask (m/s; negative walks backwards).
    pub min_speed_mps: f64,
    /// Fastest forward speed a command may ask (m/s).
    pub max_speed_mps: f64,
    /// Largest yaw rate a command may ask, either way (deg/s).
    pub max_yaw_rate_deg_s: f64,
    /// Effective track of skid steering (m): the side speeds' difference per yaw rate.
    /// Wider than the feet's spacing, as the feet slip sideways when the robot turns.
    pub track_m: f64,
    /// Integral gain on the speed error (1/s); 0 = feed-forward only.
    pub speed_ki: f64,
    /// The walked speed per stride speed (L · f / duty) on flat ground, measured: the
    /// feed-forward from a speed to the strides divides by it.
    pub stride_speed_ratio: f64,
    /// Speed the walk loses per radian of slope pitch up its heading (m/s per rad; 0 =
    /// none): on a slope the feet slip downhill in stance, so the trot walks slower up and
    /// faster down by about the same amount at every speed. The feed-forward adds this
    /// times the estimated slope pitch along the heading (the support-plane estimate) to
    /// the side speeds, so a turn on a slope keeps its speed while its heading sweeps
    /// from uphill to downhill.
    pub slope_speed_mps_per_rad: f64,
    /// Yaw rate per radian of the yaw's lag behind the reference heading (1/s).
    pub heading_err_kp: f64,
    /// Integral gain on that lag (1/s²): trims slope and slip out of the turn.
    pub heading_err_ki: f64,
    /// Heading hold: the reference heading turns towards the held one at this yaw rate
    /// per radian still to go (1/s), within the yaw-rate limit.
    pub heading_kp: f64,
    /// Time constant of the low-pass filter on the measured speed (s): the trot swings it
    /// within a step.
    pub filter_s: f64,
    /// A steered walk starts with the robot standing still this long while the gyro's
    /// zero-rate offset is averaged, then taken off every reading (s; 0: none), as the
    /// robot's firmware does at power-up: the heading hold's yaw drifts by what is left
    /// of the gyro's bias ([`crate::env::Env::calibrate_gyro`]).
    pub gyro_calibration_s: f64,
}

impl Default for SteerConfig {
    fn default() -> Self {
        Self {
            min_speed_mps: -0.1,
            max_speed_mps: 0.35,
            max_yaw_rate_deg_s: 45.0,
            track_m: 0.3,
            speed_ki: 0.0,
            stride_speed_ratio: 1.1,
            slope_speed_mps_per_rad: 0.25,
            heading_err_kp: 2.0,
            heading_err_ki: 0.5,
            heading_kp: 1.5,
            filter_s: 0.2,
            gyro_calibration_s: 1.5,
        }
    }
}

impl SteerConfig {
    /// True for the defaults: left out of resolved configs, so hashes do not change.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// What the robot is told to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Walk at a forward speed (m/s) and a yaw rate (rad/s, left +).
    Velocity {
        /// Forward speed (m/s).
        speed_mps: f64,
        /// Yaw rate (rad/s, counter-clockwise seen from above).
        yaw_rate_rad_s: f64,
    },
    /// Walk at a forward speed (m/s) and turn to, then hold, a heading.
    Heading {
        /// Forward speed (m/s).
        speed_mps: f64,
        /// The yaw to hold (rad, from the start direction, left +).
        heading_rad: f64,
    },
}

impl Command {
    /// The commanded forward speed (m/s).
    pub fn speed_mps(&self) -> f64 {
        match *self {
            Self::Velocity { speed_mps, .. } | Self::Heading { speed_mps, .. } => speed_mps,
        }
    }

    /// The heading to hold, if any (rad).
    pub fn heading_rad(&self) -> Option<f64> {
        match *self {
            Self::Heading { heading_rad, .. } => Some(heading_rad),
            Self::Velocity { .. } => None,
        }
    }
}

/// What one control step measured, as the robot knows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Forward speed from leg odometry (m/s); `None` without it.
    pub speed_mps: Option<f64>,
    /// Estimated yaw (rad).
    pub yaw_rad: f64,
    /// Estimated slope pitch along the heading (rad, nose up negative: walking uphill).
    pub slope_pitch_rad: f64,
}

/// What the steering asked for in a step (for traces and metrics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commanded {
    /// The commanded forward speed (m/s).
    pub speed_mps: f64,
    /// The commanded yaw rate (rad/s; under heading hold, what the hold asked).
    pub yaw_rate_rad_s: f64,
    /// The heading held, if any (rad).
    pub heading_rad: Option<f64>,
}

/// The steering state: the filters and integrals, and the command.
#[derive(Debug, Clone)]
pub struct Steering {
    cfg: SteerConfig,
    stride_per_mps_s: f64,
    max_step_m: f64,
    command: Command,
    speed_filt: f64,
    /// The heading the robot should have now (rad): the commanded yaw rate integrated.
    reference_yaw: Option<f64>,
    speed_int: f64,
    heading_int: f64,
    commanded: Commanded,
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

impl Steering {
    /// Steering for a robot with this gait, starting with `command`.
    pub fn new(cfg: &SteerConfig, gait: &GaitConfig, command: Command) -> Self {
        let mut s = Self {
            cfg: cfg.clone(),
            stride_per_mps_s: gait.duty_factor / gait.frequency_hz,
            max_step_m: gait.step_length_m.max,
            command,
            speed_filt: 0.0,
            reference_yaw: None,
            speed_int: 0.0,
            heading_int: 0.0,
            commanded: Commanded { speed_mps: 0.0, yaw_rate_rad_s: 0.0, heading_rad: None },
        };
        s.set_command(command);
        s
    }

    /// A new command, clipped to the limits (the integrals carry over: the terrain did
    /// not change).
    pub fn set_command(&mut self, command: Command) {
        let c = &self.cfg;
        let v = |x: f64| x.clamp(c.min_speed_mps, c.max_speed_mps);
        let w_max = c.max_yaw_rate_deg_s.to_radians();
        self.command = match command {
            Command::Velocity { speed_mps, yaw_rate_rad_s } => {
                Command::Velocity { speed_mps: v(speed_mps), yaw_rate_rad_s: yaw_rate_rad_s.clamp(-w_max, w_max) }
            }
            Command::Heading { speed_mps, heading_rad } => Command::Heading { speed_mps: v(speed_mps), heading_rad },
        };
    }

    /// The command in force.
    pub fn command(&self) -> Command {
        self.command
    }

    /// What the last [`Steering::update`] asked for.
    pub fn commanded(&self) -> Commanded {
        self.commanded
    }

    /// The heading the robot should have now (rad, as the estimated yaw): the commanded
    /// yaw rate integrated from the yaw at the first update. A policy that holds its yaw
    /// reads its yaw against this, so it turns with the command instead of against it.
    pub fn reference_yaw(&self) -> Option<f64> {
        self.reference_yaw
    }

    /// One control step of `dt_s`: the nominal step length of each leg (m, negative
    /// backwards) for what was measured.
    pub fn update(&mut self, m: &Measured, dt_s: f64) -> [f64; LEGS] {
        let c = &self.cfg;
        let w_max = c.max_yaw_rate_deg_s.to_radians();
        let reference = self.reference_yaw.unwrap_or(m.yaw_rad);
        let (speed, yaw_rate_cmd, heading) = match self.command {
            Command::Velocity { speed_mps, yaw_rate_rad_s } => (speed_mps, yaw_rate_rad_s, None),
            Command::Heading { speed_mps, heading_rad } => {
                let w = (c.heading_kp * wrap(heading_rad - reference)).clamp(-w_max, w_max);
                (speed_mps, w, Some(heading_rad))
            }
        };
        let reference = wrap(reference + yaw_rate_cmd * dt_s);
        self.reference_yaw = Some(reference);
        self.commanded = Commanded { speed_mps: speed, yaw_rate_rad_s: yaw_rate_cmd, heading_rad: heading };
        if let Some(v) = m.speed_mps {
            let k = (dt_s / c.filter_s.max(dt_s)).min(1.0);
            self.speed_filt += k * (v - self.speed_filt);
            // Anti-windup: the integral trims at most half the speed range.
            let span = 0.5 * (c.max_speed_mps - c.min_speed_mps);
            self.speed_int = (self.speed_int + c.speed_ki * (speed - self.speed_filt) * dt_s).clamp(-span, span);
        }
        let lag = wrap(reference - m.yaw_rad);
        self.heading_int = (self.heading_int + c.heading_err_ki * lag * dt_s).clamp(-w_max, w_max);
        let u_v = (speed + self.speed_int - c.slope_speed_mps_per_rad * m.slope_pitch_rad) / c.stride_speed_ratio;
        let u_w = yaw_rate_cmd + c.heading_err_kp * lag + self.heading_int;
        std::array::from_fn(|leg| {
            let side = if LEG_NAMES[leg].ends_with('R') { 1.0 } else { -1.0 };
            ((u_v + side * 0.5 * c.track_m * u_w) * self.stride_per_mps_s).clamp(-self.max_step_m, self.max_step_m)
        })
    }
}

/// A command schedule: from each time on (s), a command.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule(pub Vec<(f64, Command)>);

impl Schedule {
    /// The command at time `t_s` (the first one before its time).
    pub fn at(&self, t_s: f64) -> Option<Command> {
        let mut out = self.0.first().map(|(_, c)| *c);
        for (t, c) in &self.0 {
            if *t <= t_s {
                out = Some(*c);
            }
        }
        out
    }

    /// The times at which the command changes (s).
    pub fn changes(&self) -> Vec<f64> {
        self.0.iter().map(|(t, _)| *t).collect()
    }

    /// Parses `T:SPEED,RATE;T:SPEED,RATE;…` (s, m/s, deg/s), e.g. `0:0.25,0;3:0.15,30;6:0,0`;
    /// a rate written `hDEG` holds that heading instead (deg from the start direction).
    pub fn parse(text: &str) -> Result<Self, String> {
        let help = "a schedule is TIME:SPEED,RATE entries separated by `;` (s, m/s, deg/s; RATE as hDEG holds a heading), e.g. 0:0.25,0;3:0.15,30;6:0,h90";
        let mut out: Vec<(f64, Command)> = Vec::new();
        for entry in text.split(';').map(str::trim).filter(|e| !e.is_empty()) {
            let bad = |what: &str| format!("`{entry}`: {what}; {help}");
            let (t, rest) = entry.split_once(':').ok_or_else(|| bad("no `:` after the time"))?;
            let (v, w) = rest.split_once(',').ok_or_else(|| bad("no `,` between speed and rate"))?;
            let num = |s: &str, what: &str| -> Result<f64, String> {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(&format!("`{}` is not a {what}", s.trim())))
            };
            let t = num(t, "time in seconds")?;
            if t < 0.0 || out.last().is_some_and(|(p, _)| t <= *p) {
                return Err(bad("times must start at 0 or later and grow from entry to entry"));
            }
            let speed_mps = num(v, "speed in m/s")?;
            let w = w.trim();
            let command = match w.strip_prefix('h') {
                Some(h) => Command::Heading { speed_mps, heading_rad: num(h, "heading in degrees")?.to_radians() },
                None => Command::Velocity { speed_mps, yaw_rate_rad_s: num(w, "yaw rate in deg/s")?.to_radians() },
            };
            out.push((t, command));
        }
        if out.is_empty() {
            return Err(format!("the schedule is empty; {help}"));
        }
        Ok(Self(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gait() -> GaitConfig {
        crate::config::Setup::builtin().robot.gait
    }

    #[test]
    fn a_straight_command_gives_equal_strides_and_a_turn_opposite_ones() {
        let cfg = SteerConfig { heading_err_kp: 0.0, heading_err_ki: 0.0, ..SteerConfig::default() };
        let g = gait();
        let per = g.duty_factor / g.frequency_hz / cfg.stride_speed_ratio;
        let mut s = Steering::new(&cfg, &g, Command::Velocity { speed_mps: 0.2, yaw_rate_rad_s: 0.0 });
        let m = Measured { speed_mps: Some(0.2), yaw_rad: 0.0, slope_pitch_rad: 0.0 };
        let l = s.update(&m, 0.02);
        assert!(l.iter().all(|x| (x - 0.2 * per).abs() < 1e-12), "{l:?}");
        // Turning in place: left strides backwards, right forwards.
        s.set_command(Command::Velocity { speed_mps: 0.0, yaw_rate_rad_s: 0.5 });
        let l = s.update(&m, 0.02);
        let want = 0.5 * cfg.track_m * 0.5 * g.duty_factor / g.frequency_hz;
        assert!((l[1] - want).abs() < 1e-12 && (l[0] + want).abs() < 1e-12, "{l:?}");
        assert_eq!((l[0], l[1]), (l[2], l[3]));
    }

    #[test]
    fn uphill_the_strides_lengthen_and_downhill_shorten_by_the_slope_feed_forward() {
        let cfg = SteerConfig { heading_err_kp: 0.0, heading_err_ki: 0.0, ..SteerConfig::default() };
        let g = gait();
        let per = g.duty_factor / g.frequency_hz / cfg.stride_speed_ratio;
        let at = |slope_pitch_rad: f64| {
            let mut s = Steering::new(&cfg, &g, Command::Velocity { speed_mps: 0.2, yaw_rate_rad_s: 0.0 });
            s.update(&Measured { speed_mps: None, yaw_rad: 0.0, slope_pitch_rad }, 0.02)
        };
        let (flat, up, down) = (at(0.0), at(-0.19), at(0.19));
        let extra = cfg.slope_speed_mps_per_rad * 0.19 * per;
        assert!(extra > 0.0);
        for leg in 0..LEGS {
            assert!((up[leg] - flat[leg] - extra).abs() < 1e-12, "{up:?} against {flat:?}");
            assert!((flat[leg] - down[leg] - extra).abs() < 1e-12, "{down:?} against {flat:?}");
        }
        // Off, a slope changes nothing.
        let off = SteerConfig { slope_speed_mps_per_rad: 0.0, ..cfg.clone() };
        let mut s = Steering::new(&off, &g, Command::Velocity { speed_mps: 0.2, yaw_rate_rad_s: 0.0 });
        assert_eq!(s.update(&Measured { speed_mps: None, yaw_rad: 0.0, slope_pitch_rad: -0.19 }, 0.02), flat);
    }

    #[test]
    fn commands_are_clipped_to_the_limits() {
        let cfg = SteerConfig::default();
        let mut s = Steering::new(&cfg, &gait(), Command::Velocity { speed_mps: 9.0, yaw_rate_rad_s: -9.0 });
        assert_eq!(
            s.command(),
            Command::Velocity { speed_mps: cfg.max_speed_mps, yaw_rate_rad_s: -cfg.max_yaw_rate_deg_s.to_radians() }
        );
        let l = s.update(&Measured { speed_mps: None, yaw_rad: 0.0, slope_pitch_rad: 0.0 }, 0.02);
        assert!(l.iter().all(|x| x.abs() <= gait().step_length_m.max));
    }

    #[test]
    fn heading_hold_turns_towards_the_heading_the_short_way() {
        let cfg = SteerConfig::default();
        let mut s = Steering::new(&cfg, &gait(), Command::Heading { speed_mps: 0.2, heading_rad: 170f64.to_radians() });
        s.update(&Measured { speed_mps: Some(0.2), yaw_rad: -170f64.to_radians(), slope_pitch_rad: 0.0 }, 0.02);
        // 20° to go from the reference (the yaw at the start), clockwise (through ±180°).
        assert!(s.commanded().yaw_rate_rad_s < 0.0, "{:?}", s.commanded());
    }

    #[test]
    fn schedules_parse_and_refuse_with_the_reason() {
        let s = Schedule::parse("0:0.25,0;3:0.15,30;6:0,h90").unwrap();
        assert_eq!(s.0.len(), 3);
        assert_eq!(s.at(4.0), Some(Command::Velocity { speed_mps: 0.15, yaw_rate_rad_s: 30f64.to_radians() }));
        assert_eq!(s.at(7.0).and_then(|c| c.heading_rad()), Some(90f64.to_radians()));
        for (bad, why) in
            [("0:0.2", "no `,`"), ("0:x,0", "`x` is not a speed"), ("3:0.2,0;1:0.1,0", "grow"), ("", "empty")]
        {
            let e = Schedule::parse(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}

/// A path of waypoints (m, in the world frame of the walk: x the start direction, y to
/// its left, from the start position) and the line-of-sight guidance that follows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    /// The points, the start first.
    pub points: Vec<(f64, f64)>,
}

/// Guidance looks this far ahead along the path (m): the heading points at the path this
/// far on, so the robot turns back onto it smoothly.
pub const LOOKAHEAD_M: f64 = 0.3;
/// A waypoint is reached within this distance (m).
pub const REACHED_M: f64 = 0.15;

impl Waypoints {
    /// A named path: `square` (1.5 m sides, turning left), `eight` (a figure eight of two
    /// 0.75 m circles), or `X,Y;X,Y;…` (m; the start, 0,0, is put first).
    pub fn parse(text: &str) -> Result<Self, String> {
        let help = "waypoints are `square`, `eight`, or X,Y points in metres separated by `;` (from the start, x ahead, y to the left), e.g. 1,0;1,1;0,1";
        let points = match text.trim() {
            "square" => Self::square().points,
            "eight" => {
                // Two circles through the start, left then right, 16 points each.
                let r = 0.75;
                let mut p = Vec::new();
                for (side, n) in [(1.0, 16), (-1.0, 16)] {
                    for k in 0..=n {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        p.push((r * a.sin(), side * r * (1.0 - a.cos())));
                    }
                }
                p.dedup();
                p
            }
            other => {
                let mut p = vec![(0.0, 0.0)];
                for entry in other.split(';').map(str::trim).filter(|e| !e.is_empty()) {
                    let (x, y) = entry.split_once(',').ok_or_else(|| format!("`{entry}`: no `,`; {help}"))?;
                    let num = |s: &str| {
                        s.trim().parse::<f64>().ok().filter(|v| v.is_finite() && v.abs() <= 1000.0).ok_or_else(|| {
                            format!("`{entry}`: `{}` is not a distance in metres (within ±1000); {help}", s.trim())
                        })
                    };
                    p.push((num(x)?, num(y)?));
                }
                if p.len() < 2 {
                    return Err(format!("no waypoints in `{other}`; {help}"));
                }
                p
            }
        };
        Ok(Self { points })
    }

    /// The square: 1.5 m sides from the start, turning left.
    pub fn square() -> Self {
        Self { points: vec![(0.0, 0.0), (1.5, 0.0), (1.5, 1.5), (0.0, 1.5), (0.0, 0.0)] }
    }

    /// The path's length (m).
    pub fn length_m(&self) -> f64 {
        self.points.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum()
    }

    /// How long a walk along the path at `speed_mps` may take (s): twice the path's time
    /// at that speed (at least 0.05 m/s) plus 10 s.
    pub fn walk_seconds(&self, speed_mps: f64) -> f64 {
        2.0 * self.length_m() / speed_mps.abs().max(0.05) + 10.0
    }

    /// The distance from (x, y) to the path (m): the nearest of its segments.
    pub fn cross_track_m(&self, x: f64, y: f64) -> f64 {
        self.points.windows(2).map(|w| segment_distance(w[0], w[1], (x, y)).0).fold(f64::INFINITY, f64::min)
    }

    /// The point `s_m` along the path from the start of segment `leg` (m), past its end
    /// onto the next segments; the last point beyond the path's end.
    fn along_from(&self, leg: usize, s_m: f64) -> (f64, f64) {
        let mut s = s_m;
        for w in self.points.windows(2).skip(leg) {
            let (a, b) = (w[0], w[1]);
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            if s <= len && len > 0.0 {
                return (a.0 + (b.0 - a.0) * s / len, a.1 + (b.1 - a.1) * s / len);
            }
            s -= len;
        }
        self.points.last().copied().unwrap_or_default()
    }

    /// Guidance from (x, y) on segment `leg` (from point `leg` to `leg + 1`): the heading
    /// to walk (rad) and the segment to follow next (moves on when the segment's end is
    /// within [`REACHED_M`] or passed); `None` when the last point is reached.
    pub fn guide(&self, leg: usize, x: f64, y: f64) -> Option<(f64, usize)> {
        let mut leg = leg;
        loop {
            let (a, b) = (*self.points.get(leg)?, *self.points.get(leg + 1)?);
            let (dist_end, along, len) = {
                let (_, t, len) = segment_distance(a, b, (x, y));
                ((b.0 - x).hypot(b.1 - y), t, len)
            };
            if dist_end < REACHED_M || along >= len {
                leg += 1;
                if leg + 1 >= self.points.len() {
                    return None;
                }
                continue;
            }
            // Line of sight: aim at the point LOOKAHEAD_M further along the path (into
            // the next segments when this one ends sooner; at most its last point).
            let target = self.along_from(leg, along.max(0.0) + LOOKAHEAD_M);
            return Some(((target.1 - y).atan2(target.0 - x), leg));
        }
    }
}

/// Past its last point a waypoint walk holds its place there ([`PlaceHold`]): it walks
/// back to the point once this far from it (m)...
pub const HOLD_LEAVE_M: f64 = REACHED_M;
/// ...until this near (m).
pub const HOLD_BACK_M: f64 = 0.05;
/// The speed per metre from the point (1/s), up to the path's.
pub const HOLD_GAIN_PER_S: f64 = 1.0;

/// Holds a robot at the last point of its path: stepping in place alone, a robot on a
/// slope slides downhill. Near the point it keeps the heading of the path's last segment
/// and steps forwards or backwards along it towards the point ([`HOLD_GAIN_PER_S`]);
/// once farther than [`HOLD_LEAVE_M`] it walks back to it, facing it or facing away
/// (then backwards), whichever is the smaller turn, until within [`HOLD_BACK_M`]. The
/// legs are planar, so a sideways offset takes a turn to correct.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlaceHold {
    returning: bool,
}

impl PlaceHold {
    /// The command from (x, y) with estimated yaw `yaw_rad`, at up to `speed_mps`; `None`
    /// for a path of fewer than 2 points.
    pub fn command(&mut self, path: &Waypoints, (x, y): (f64, f64), speed_mps: f64, yaw_rad: f64) -> Option<Command> {
        let n = path.points.len();
        let (a, b) = (*path.points.get(n.checked_sub(2)?)?, *path.points.get(n - 1)?);
        let (dx, dy) = (b.0 - x, b.1 - y);
        let (dist, speed) = (dx.hypot(dy), speed_mps.abs());
        self.returning = if self.returning { dist > HOLD_BACK_M } else { dist > HOLD_LEAVE_M };
        if self.returning {
            let bearing = dy.atan2(dx);
            let err = wrap(bearing - yaw_rad);
            let (heading_rad, sign) = if err.abs() <= std::f64::consts::FRAC_PI_2 {
                (bearing, 1.0)
            } else {
                (wrap(bearing + std::f64::consts::PI), -1.0)
            };
            let v = sign * (HOLD_GAIN_PER_S * dist).min(speed) * err.cos().abs();
            return Some(Command::Heading { speed_mps: v, heading_rad });
        }
        let heading_rad = (b.1 - a.1).atan2(b.0 - a.0);
        let along_m = dx * heading_rad.cos() + dy * heading_rad.sin();
        Some(Command::Heading { speed_mps: (HOLD_GAIN_PER_S * along_m).clamp(-speed, speed), heading_rad })
    }
}

/// The speed (m/s) to walk towards a heading `err_rad` off the robot's yaw: `speed_mps`
/// times the cosine of the error, and none from 90° off on, so that at a corner the robot
/// turns nearly on the spot instead of overshooting it.
pub fn approach_speed_mps(speed_mps: f64, err_rad: f64) -> f64 {
    speed_mps * wrap(err_rad).cos().max(0.0)
}

/// Distance from `p` to the segment a–b, the position along it of p's foot (m from a,
/// unclamped) and the segment's length.
fn segment_distance(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> (f64, f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy).max(1e-9);
    let t = ((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len;
    let tc = t.clamp(0.0, len);
    let (fx, fy) = (a.0 + dx / len * tc, a.1 + dy / len * tc);
    ((p.0 - fx).hypot(p.1 - fy), t, len)
}

#[cfg(test)]
mod waypoint_tests {
    use super::*;

    #[test]
    fn the_square_is_six_metres_and_guidance_goes_round_it() {
        let w = Waypoints::parse("square").unwrap();
        assert!((w.length_m() - 6.0).abs() < 1e-12);
        assert_eq!(w.cross_track_m(0.7, 0.1), 0.1f64.max(0.0));
        // At the start, straight ahead; near the first corner, turning left to the second.
        let (h, leg) = w.guide(0, 0.0, 0.0).unwrap();
        assert!(h.abs() < 1e-12 && leg == 0);
        let (h, leg) = w.guide(0, 1.45, 0.0).unwrap();
        assert_eq!(leg, 1);
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 0.2, "{h}");
        assert_eq!(w.guide(3, 0.0, 0.05), None);
        // Past the end it holds the last point: facing along the last side (down -y),
        // stepping on when short of it and back when past it...
        let mut hold = PlaceHold::default();
        let mut at = |x: f64, y: f64, yaw: f64| match hold.command(&w, (x, y), 0.2, yaw) {
            Some(Command::Heading { speed_mps, heading_rad }) => (speed_mps, heading_rad),
            other => panic!("{other:?}"),
        };
        let down = -std::f64::consts::FRAC_PI_2;
        let (v, h) = at(0.0, 0.1, down);
        assert!((h - down).abs() < 1e-12 && (v - 0.1).abs() < 1e-12, "{v} {h}");
        assert!(at(0.0, -0.1, down).0 < 0.0);
        // ...and from farther than it leaves for, back to it the shorter way round: facing
        // it (the point ahead, along +x) or backwards (the point behind), until near it.
        let (v, h) = at(-0.5, 0.0, 0.2);
        assert!(h.abs() < 1e-12 && v > 0.0, "{v} {h}");
        let (v, h) = at(0.5, 0.0, 0.2);
        assert!(h.abs() < 1e-12 && v < 0.0, "{v} {h}");
        assert!(at(0.1, 0.0, 0.0).1.abs() < 1e-12, "still returning at 0.1 m");
        assert_eq!(at(0.02, 0.0, 0.0).1, down, "back at the point");
        // Towards a corner it slows: full speed on the heading, none at 90° and past it.
        let v = |deg: f64| approach_speed_mps(0.2, deg.to_radians());
        assert_eq!(v(0.0), 0.2);
        assert!((v(60.0) - 0.1).abs() < 1e-12 && (v(-60.0 + 360.0) - 0.1).abs() < 1e-12);
        assert_eq!((v(90.5), v(-135.0), v(180.0)), (0.0, 0.0, 0.0));
        let e = Waypoints::parse("eight").unwrap();
        assert!((e.length_m() - 2.0 * std::f64::consts::TAU * 0.75).abs() < 0.1);
        assert!(Waypoints::parse("1,x").unwrap_err().contains("`x` is not a distance"));
    }
}
