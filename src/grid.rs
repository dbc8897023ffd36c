//! The evaluation grid: every controller walked on every slope × heading (× sensor seed),
//! on a plane or on hills, in parallel, as a text table, CSV and JSON.

use rayon::prelude::*;
use serde::Serialize;

use crate::config::{RobotConfig, SimConfig};
use crate::env::Scenario;
use crate::eval::{self, Controller, Metrics, OpenLoop, PolicyController};
use crate::kinematics::KinematicsError;
use crate::sim::terrain::TerrainKind;

/// A change to the robot or its world under which the grid is walked: the robustness
/// conditions of the results (sensor noise, friction, payload, weaker servos, a shove).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Condition {
    /// The configs as they are.
    Nominal,
    /// IMU white noise and bias std twice the configured ones.
    ImuX2,
    /// Foot/ground friction set to this coefficient.
    Friction(f64),
    /// Trunk mass raised by this fraction (a payload; 0.2 = +20%).
    Payload(f64),
    /// Servo stall torque scaled by this factor (0.8 = −20%).
    Torque(f64),
    /// A sideways push of this force (N, to the left) for 0.1 s from the middle of the walk.
    Push(f64),
    /// Hobby servos that read a pulse this many times a second (Hz).
    PulseHz(f64),
    /// Hobby servos with this dead band (µs of pulse width).
    DeadbandUs(f64),
    /// Hobby servos that move this long after a pulse (s).
    LatencyS(f64),
    /// Hobby servos with this much play at the horn (deg).
    BacklashDeg(f64),
    /// A battery and wiring of this resistance (Ω), sagging under the servos' current.
    SupplyOhm(f64),
    /// A typical analog hobby servo: [`ANALOG_SERVO`].
    AnalogServo,
    /// A typical digital hobby servo: [`DIGITAL_SERVO`].
    DigitalServo,
}

/// A hobby servo's effects: pulse rate (Hz), dead band (µs), latency (s), backlash (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HobbyEffects {
    /// Pulse frames read per second (Hz).
    pub pulse_hz: f64,
    /// Dead band (µs).
    pub deadband_us: f64,
    /// Command-to-motion latency (s).
    pub latency_s: f64,
    /// Play at the horn (deg).
    pub backlash_deg: f64,
}

/// A typical analog servo (an MG996R class): 50 Hz frames, 4 µs dead band, 10 ms latency,
/// 0.5° of play.
pub const ANALOG_SERVO: HobbyEffects =
    HobbyEffects { pulse_hz: 50.0, deadband_us: 4.0, latency_s: 0.010, backlash_deg: 0.5 };
/// A typical digital servo: 330 Hz frames, 1 µs dead band, 5 ms latency, 0.5° of play.
pub const DIGITAL_SERVO: HobbyEffects =
    HobbyEffects { pulse_hz: 330.0, deadband_us: 1.0, latency_s: 0.005, backlash_deg: 0.5 };
/// The battery of the robustness set (Ω): a pack and wiring that sag 1.2 V on 6 V when
/// the eight servos give 2 N·m together.
pub const SUPPLY_OHM: f64 = 0.3;

impl HobbyEffects {
    fn apply(&self, servo: &mut crate::config::ServoConfig) {
        servo.pulse_hz = self.pulse_hz;
        servo.deadband_us = self.deadband_us;
        servo.latency_s = self.latency_s;
        servo.backlash_deg = self.backlash_deg;
    }
}

/// The lateral push of the robustness set (N for 0.1 s: about 0.3 m/s sideways for
/// this 1.7 kg robot, a firm shove; 15 N knocks it over).
pub const PUSH_FORCE_N: f64 = 5.0;

/// A walk passes when it completes without falling, goes at least this far forward
/// after the first second (m)…
pub const PASS_DISTANCE_M: f64 = 1.0;
/// …and its heading drifts by at most this much (deg).
pub use crate::eval::PASS_YAW_DRIFT_DEG;

impl Condition {
    /// Every condition of the robustness grid, nominal first.
    pub const ALL: [Condition; 7] = [
        Condition::Nominal,
        Condition::ImuX2,
        Condition::Friction(0.5),
        Condition::Friction(1.0),
        Condition::Payload(0.2),
        Condition::Torque(0.8),
        Condition::Push(PUSH_FORCE_N),
    ];

    /// The hobby-servo conditions (`--conditions servo`): each effect of the analog servo
    /// alone, a sagging battery, and the analog and the digital servo whole.
    pub const SERVO: [Condition; 7] = [
        Condition::PulseHz(ANALOG_SERVO.pulse_hz),
        Condition::DeadbandUs(ANALOG_SERVO.deadband_us),
        Condition::LatencyS(ANALOG_SERVO.latency_s),
        Condition::BacklashDeg(ANALOG_SERVO.backlash_deg),
        Condition::SupplyOhm(SUPPLY_OHM),
        Condition::AnalogServo,
        Condition::DigitalServo,
    ];

    /// The condition's name on the command line and in tables.
    pub fn name(&self) -> String {
        match self {
            Condition::Nominal => "nominal".into(),
            Condition::ImuX2 => "imu-x2".into(),
            Condition::Friction(f) => format!("friction-{f:.1}"),
            Condition::Payload(p) => format!("payload+{:.0}%", p * 100.0),
            Condition::Torque(t) => format!("torque-{:.0}%", (1.0 - t) * 100.0),
            Condition::Push(f) => format!("push-{f:.0}N"),
            Condition::PulseHz(f) => format!("servo-{f:.0}hz"),
            Condition::DeadbandUs(d) => format!("deadband-{d}us"),
            Condition::LatencyS(l) => format!("latency-{:.0}ms", l * 1e3),
            Condition::BacklashDeg(b) => format!("backlash-{b}deg"),
            Condition::SupplyOhm(r) => format!("battery-{r}ohm"),
            Condition::AnalogServo => "analog-servo".into(),
            Condition::DigitalServo => "digital-servo".into(),
        }
    }

    /// Parses a name of [`Condition::ALL`] or [`Condition::SERVO`].
    pub fn parse(name: &str) -> Result<Self, String> {
        let known = || Self::ALL.into_iter().chain(Self::SERVO);
        known().find(|c| c.name() == name).ok_or_else(|| {
            let names: Vec<String> = known().map(|c| c.name()).collect();
            format!("unknown condition `{name}`: expected one of {}", names.join(", "))
        })
    }

    /// The robot and world configs under this condition, for a walk of `seconds`.
    pub fn apply(&self, robot: &RobotConfig, sim: &SimConfig, seconds: f64) -> (RobotConfig, SimConfig) {
        let (mut r, mut s) = (robot.clone(), sim.clone());
        match *self {
            Condition::Nominal => {}
            Condition::ImuX2 => {
                let n = &mut s.sensors;
                n.gyro_noise_rad_s *= 2.0;
                n.gyro_bias_rad_s *= 2.0;
                n.accel_noise_mps2 *= 2.0;
                n.accel_bias_mps2 *= 2.0;
            }
            Condition::Friction(f) => s.terrain.friction = f,
            Condition::Payload(p) => r.body.mass_kg *= 1.0 + p,
            Condition::Torque(t) => r.servo.max_torque_nm *= t,
            Condition::Push(f) => {
                s.push = crate::config::PushConfig { force_n: f, start_s: seconds / 2.0, duration_s: 0.1 };
            }
            Condition::PulseHz(f) => r.servo.pulse_hz = f,
            Condition::DeadbandUs(d) => r.servo.deadband_us = d,
            Condition::LatencyS(l) => r.servo.latency_s = l,
            Condition::BacklashDeg(b) => r.servo.backlash_deg = b,
            Condition::SupplyOhm(o) => r.servo.supply_ohm = o,
            Condition::AnalogServo => ANALOG_SERVO.apply(&mut r.servo),
            Condition::DigitalServo => DIGITAL_SERVO.apply(&mut r.servo),
        }
        (r, s)
    }
}

/// A controller that can be cloned for every walk of the grid.
pub type ControllerFactory = Box<dyn Fn() -> Box<dyn Controller> + Sync>;

/// The grid's controllers, named, in the order of its tables: the policy, the PID
/// baseline and the open loop, each if given.
pub fn controllers(
    policy: Option<crate::policy::LinearPolicy>,
    pid: Option<crate::pid::PidConfig>,
    open_loop: bool,
) -> Vec<(String, ControllerFactory)> {
    let mut out: Vec<(String, ControllerFactory)> = Vec::new();
    if let Some(policy) = policy {
        out.push(("policy".into(), Box::new(move || Box::new(PolicyController { policy: policy.clone() }))));
    }
    if let Some(pid) = pid {
        out.push(("pid".into(), Box::new(move || Box::new(crate::pid::Pid::new(pid.clone())))));
    }
    if open_loop {
        out.push(("open-loop".into(), Box::new(|| Box::new(OpenLoop))));
    }
    out
}

/// One cell of the grid. In JSON: its controller, condition, slope, heading and seed,
/// `completed` and `passed`, and the walk's metrics.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The controller's name.
    pub controller: String,
    /// The condition's name ([`Condition::name`]).
    pub condition: String,
    /// Slope (deg).
    pub slope_deg: f64,
    /// Heading (deg).
    pub heading_deg: f64,
    /// Sensor seed (on hills also the seed of the field).
    pub seed: u64,
    /// All metrics of the walk.
    pub metrics: Metrics,
}

impl Cell {
    /// Walked the whole time without falling.
    pub fn completed(&self) -> bool {
        self.metrics.completed()
    }

    /// Completed, at least [`PASS_DISTANCE_M`] forward and the heading held within
    /// [`PASS_YAW_DRIFT_DEG`] ([`passes`]): what the robustness summary counts.
    pub fn passed(&self) -> bool {
        passes(&self.metrics)
    }
}

impl Serialize for Cell {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut c = s.serialize_struct("Cell", 8)?;
        c.serialize_field("controller", &self.controller)?;
        c.serialize_field("condition", &self.condition)?;
        c.serialize_field("slope_deg", &self.slope_deg)?;
        c.serialize_field("heading_deg", &self.heading_deg)?;
        c.serialize_field("seed", &self.seed)?;
        c.serialize_field("completed", &self.completed())?;
        c.serialize_field("passed", &self.passed())?;
        c.serialize_field("metrics", &self.metrics)?;
        c.end()
    }
}

/// The default slopes: −15° to +15° by 2°.
pub fn default_slopes_deg() -> Vec<f64> {
    (0..16).map(|i| -15.0 + 2.0 * i as f64).collect()
}

/// The default headings: up the fall line, diagonally, across, down.
pub fn default_headings_deg() -> Vec<f64> {
    vec![0.0, 45.0, 90.0, 180.0]
}

/// How many cells of slopes × headings repeat an earlier one on a plane, where slope −s°
/// at heading h is the same incline as s° at h + 180° (the same walk): the grid walks
/// `slopes × headings − mirrored_cells` different situations.
pub fn mirrored_cells(slopes_deg: &[f64], headings_deg: &[f64]) -> usize {
    let key = |s: f64, h: f64| {
        let (s, h) = if s < 0.0 { (-s, h + 180.0) } else { (s, h) };
        // Headings that differ by whole turns are one heading; the key is exact to 1e-9°.
        ((s * 1e9).round() as i64, (h.rem_euclid(360.0) * 1e9).round() as i64 % 360_000_000_000)
    };
    let mut seen = std::collections::HashSet::new();
    let mut repeats = 0;
    for &s in slopes_deg {
        for &h in headings_deg {
            if !seen.insert(key(s, h)) {
                repeats += 1;
            }
        }
    }
    repeats
}

/// What to walk: every controller under every condition on every slope × heading.
pub struct Grid<'a> {
    /// The controllers, by name.
    pub controllers: &'a [(String, ControllerFactory)],
    /// The conditions.
    pub conditions: &'a [Condition],
    /// Slopes (deg).
    pub slopes_deg: &'a [f64],
    /// Headings (deg).
    pub headings_deg: &'a [f64],
    /// Length of each walk (s).
    pub seconds: f64,
    /// Seeds of the sensor noise (and of the hills); every cell is walked with each.
    pub seeds: &'a [u64],
    /// The terrain (plane or hills; the ramp has its own walks).
    pub terrain: TerrainKind,
}

impl<'a> Grid<'a> {
    /// `controllers` under the nominal condition on every slope × heading × seed of
    /// `terrain`, walks of `seconds`.
    pub fn nominal(
        controllers: &'a [(String, ControllerFactory)],
        slopes_deg: &'a [f64],
        headings_deg: &'a [f64],
        seconds: f64,
        seeds: &'a [u64],
        terrain: TerrainKind,
    ) -> Self {
        Self { controllers, conditions: &[Condition::Nominal], slopes_deg, headings_deg, seconds, seeds, terrain }
    }
}

/// Whether a walk passes: completed, at least [`PASS_DISTANCE_M`] forward after the first
/// second and the heading held within [`PASS_YAW_DRIFT_DEG`].
pub fn passes(m: &Metrics) -> bool {
    m.completed() && m.distance_m >= PASS_DISTANCE_M && m.yaw_drift_deg.abs() <= PASS_YAW_DRIFT_DEG
}

/// Walks the grid in parallel; cells come in controller, condition, slope, heading, seed
/// order whatever the thread count.
pub fn run(robot: &RobotConfig, sim: &SimConfig, grid: &Grid) -> Result<Vec<Cell>, KinematicsError> {
    let seconds = grid.seconds;
    let configs: Vec<(RobotConfig, SimConfig)> = grid.conditions.iter().map(|c| c.apply(robot, sim, seconds)).collect();
    let mut jobs: Vec<(usize, usize, f64, f64, u64)> = Vec::new();
    for c in 0..grid.controllers.len() {
        for k in 0..grid.conditions.len() {
            for &s in grid.slopes_deg {
                for &h in grid.headings_deg {
                    for &seed in grid.seeds {
                        jobs.push((c, k, s, h, seed));
                    }
                }
            }
        }
    }
    let controllers = grid.controllers;
    jobs.par_iter()
        .map(|&(c, k, slope, heading, seed)| {
            let (robot, sim) = (&configs[k].0, &configs[k].1);
            let scenario = Scenario {
                terrain: grid.terrain,
                slope_rad: slope.to_radians(),
                heading_rad: heading.to_radians(),
                seed,
            };
            let mut controller = (controllers[c].1)();
            let metrics = eval::evaluate(robot, sim, scenario, seconds, controller.as_mut(), false)?.metrics;
            Ok(Cell {
                controller: controllers[c].0.clone(),
                condition: grid.conditions[k].name(),
                slope_deg: slope,
                heading_deg: heading,
                seed,
                metrics,
            })
        })
        .collect()
}

/// Why a grid's files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// The robot could not be built.
    #[error("cannot build the robot: {0}")]
    Robot(#[from] KinematicsError),
    /// The folder could not be made.
    #[error("cannot create {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The cells could not be formatted.
    #[error("cannot format the grid: {0}")]
    Format(String),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// Walks `grid` and writes `grid.csv`, `grid.json` and `grid.txt` (the text table) into
/// `out`; returns the cells and the table.
pub fn run_into(
    robot: &RobotConfig,
    sim: &SimConfig,
    grid: &Grid,
    out: &std::path::Path,
) -> Result<(Vec<Cell>, String), GridError> {
    let cells = run(robot, sim, grid)?;
    let csv = csv(&cells).map_err(|e| GridError::Format(e.to_string()))?;
    let json = serde_json::to_string_pretty(&cells).map_err(|e| GridError::Format(e.to_string()))?;
    let table = text_table(&cells, grid.slopes_deg, grid.headings_deg);
    // The three together, or (a failure on the way) none.
    crate::io::write_files(&[
        (out.join("grid.csv"), csv),
        (out.join("grid.json"), json.into_bytes()),
        (out.join("grid.txt"), table.clone().into_bytes()),
    ])?;
    Ok((cells, table))
}

/// The conditions named on the command line (names of [`Condition::ALL`] and
/// [`Condition::SERVO`], `all` for the first set, `servo` for the second, nominal first;
/// the nominal one when none are given).
pub fn parse_conditions(names: &[String]) -> Result<Vec<Condition>, String> {
    if names.is_empty() {
        return Ok(vec![Condition::Nominal]);
    }
    let mut out: Vec<Condition> = Vec::new();
    for n in names.iter().map(|n| n.trim()) {
        let some: Vec<Condition> = match n {
            "all" => Condition::ALL.to_vec(),
            "servo" => std::iter::once(Condition::Nominal).chain(Condition::SERVO).collect(),
            _ => vec![Condition::parse(n).map_err(|e| format!("--conditions: {e}, or `all` or `servo`"))?],
        };
        for c in some {
            if !out.contains(&c) {
                out.push(c);
            }
        }
    }
    Ok(out)
}

/// A text table per controller and condition: rows are slopes, columns headings; a cell
/// is the distance walked after the first second, or where it fell (with several seeds:
/// the walks passed of the cell's seeds, and the shortest distance). With more than one
/// condition, a summary of the walks passed per condition and controller follows.
pub fn text_table(cells: &[Cell], slopes_deg: &[f64], headings_deg: &[f64]) -> String {
    let mut out = String::new();
    let mut groups: Vec<(&str, &str)> = Vec::new();
    let mut controllers: Vec<&str> = Vec::new();
    let mut conditions: Vec<&str> = Vec::new();
    for c in cells {
        if !groups.contains(&(c.controller.as_str(), c.condition.as_str())) {
            groups.push((&c.controller, &c.condition));
        }
        if !controllers.contains(&c.controller.as_str()) {
            controllers.push(&c.controller);
        }
        if !conditions.contains(&c.condition.as_str()) {
            conditions.push(&c.condition);
        }
    }
    for (name, condition) in groups {
        let mine: Vec<&Cell> = cells.iter().filter(|c| c.controller == name && c.condition == condition).collect();
        let walked = mine.iter().filter(|c| c.completed()).count();
        let passed = mine.iter().filter(|c| c.passed()).count();
        let label = if conditions.len() > 1 { format!("{name} [{condition}]") } else { name.to_string() };
        let seeds =
            mine.iter().filter(|c| c.slope_deg == mine[0].slope_deg && c.heading_deg == mine[0].heading_deg).count();
        let what = if seeds > 1 {
            format!("cell: walks passed of {seeds} seeds; shortest distance after 1 s, m")
        } else {
            "cell: metres forward after 1 s, or FELL at s".to_string()
        };
        out +=
            &format!("{label}: passed {passed} of {} walks, walked the whole time in {walked} ({what})\n", mine.len());
        out += "  slope  ";
        for h in headings_deg {
            out += &format!("| heading {:>5.0}° ", h);
        }
        out += "\n";
        for s in slopes_deg {
            out += &format!("  {:>+5.0}° ", s);
            for h in headings_deg {
                let here: Vec<&&Cell> = mine.iter().filter(|c| c.slope_deg == *s && c.heading_deg == *h).collect();
                let text = match here.as_slice() {
                    [] => "-".to_string(),
                    [c] if c.completed() => format!("{:>7.2} m", c.metrics.distance_m),
                    [c] => format!("FELL {:>4.1} s", c.metrics.fall_time_s.unwrap_or(c.metrics.walked_s)),
                    many => {
                        let ok = many.iter().filter(|c| c.passed()).count();
                        let shortest = many.iter().map(|c| c.metrics.distance_m).fold(f64::INFINITY, f64::min);
                        format!("{ok}/{} {shortest:>5.2}", many.len())
                    }
                };
                out += &format!("| {text:>14} ");
            }
            out += "\n";
        }
        out += "\n";
    }
    if conditions.len() > 1 {
        out += &format!(
            "walks passed per condition (completed, >= {PASS_DISTANCE_M} m forward, heading within {PASS_YAW_DRIFT_DEG}°)\n"
        );
        let width = conditions.iter().map(|c| c.chars().count()).max().unwrap_or(0).max(14);
        out += &format!("  {:<width$} ", "condition");
        for name in &controllers {
            out += &format!("| {name:>10} ");
        }
        out += "\n";
        for condition in &conditions {
            out += &format!("  {condition:<width$} ");
            for name in &controllers {
                let mine: Vec<&Cell> =
                    cells.iter().filter(|c| c.controller == *name && c.condition == *condition).collect();
                let passed = mine.iter().filter(|c| c.passed()).count();
                out += &format!("| {:>10} ", format!("{passed}/{}", mine.len()));
            }
            out += "\n";
        }
    }
    out
}

/// The grid as CSV: one row per walk.
pub fn csv(cells: &[Cell]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "controller",
        "condition",
        "terrain",
        "slope_deg",
        "heading_deg",
        "seed",
        "completed",
        "passed",
        "distance_m",
        "speed_mps",
        "lateral_drift_m",
        "yaw_drift_deg",
        "max_roll_dev_deg",
        "max_pitch_dev_deg",
        "rms_roll_dev_deg",
        "rms_pitch_dev_deg",
        "fall_time_s",
        "total_reward",
        "outcome",
    ])?;
    for c in cells {
        let m = &c.metrics;
        w.write_record([
            c.controller.clone(),
            c.condition.clone(),
            m.terrain.clone(),
            format!("{}", c.slope_deg),
            format!("{}", c.heading_deg),
            c.seed.to_string(),
            c.completed().to_string(),
            c.passed().to_string(),
            format!("{:.4}", m.distance_m),
            format!("{:.4}", m.speed_mps),
            format!("{:.4}", m.lateral_drift_m),
            format!("{:.3}", m.yaw_drift_deg),
            format!("{:.3}", m.max_roll_dev_deg),
            format!("{:.3}", m.max_pitch_dev_deg),
            format!("{:.3}", m.rms_roll_dev_deg),
            format!("{:.3}", m.rms_pitch_dev_deg),
            m.fall_time_s.map(|t| format!("{t:.2}")).unwrap_or_default(),
            format!("{:.2}", m.total_reward),
            m.outcome.to_string(),
        ])?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

#[cfg(test)]
mod tests {
    use super::mirrored_cells;

    #[test]
    fn mirrored_cells_counts_each_incline_once() {
        // −11° at 0° is 11° at 180°, −11° at 180° is 11° at 0° (and 360° is 0°).
        assert_eq!(mirrored_cells(&[-11.0, 11.0], &[0.0, 90.0, 180.0]), 2);
        assert_eq!(mirrored_cells(&[11.0], &[0.0, 360.0]), 1);
        // The report's old fine grid walked every situation twice; its mirror-free one once.
        let signed: Vec<f64> = (0..12).map(|i| -11.0 + 2.0 * f64::from(i)).collect();
        let positive: Vec<f64> = (0..6).map(|i| 1.0 + 2.0 * f64::from(i)).collect();
        let every30: Vec<f64> = (0..12).map(|i| 30.0 * f64::from(i)).collect();
        assert_eq!(mirrored_cells(&signed, &every30), 72);
        assert_eq!(mirrored_cells(&positive, &every30), 0);
        // The report's grids (and select --any-heading's) walk every situation once.
        let report = crate::claims::BeyondWalks::default();
        for (slopes, headings) in [&report.coarse, &report.fine] {
            assert_eq!(mirrored_cells(slopes, headings), 0, "{slopes:?} × {headings:?}");
        }
        assert_eq!(report.fine, (positive, every30));
        // Headings 0–180° only: −s at 45° has no mirror among them.
        assert_eq!(mirrored_cells(&[-3.0, 3.0], &[0.0, 45.0, 90.0, 135.0, 180.0]), 2);
    }
}
