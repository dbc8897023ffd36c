//! The controller as the robot runs it: everything between the sensors and the servos.
//!
//! Once per physics tick (4 ms at 250 Hz) the robot reads a [`Sample`] (IMU, servo
//! encoders, foot contacts) and commands eight servo angles. In between runs the
//! [`Estimator`] (forward kinematics of the encoders, leg odometry, the attitude filter,
//! the support-plane slope), and every control period (20 ms) the linear policy picks the
//! gait's parameters, which the trot generator and the five-bar IK turn into targets.
//!
//! [`Env`](crate::env::Env) runs the same [`Estimator`] after each physics step; [`Onboard`]
//! is the whole loop in one object with the [`crate::export`]ed C library's interface,
//! and is what that library is proven against. Both take steering commands (a speed and
//! a yaw rate, or a heading to hold: [`crate::steer`]) and then steer as a steered
//! [`Env`](crate::env::Env) does, step for step. [`ServoController`] is that interface, so
//! an evaluation can drive the simulated robot with either ([`crate::eval::evaluate_onboard`]),
//! or with an exported program over its line protocol ([`ExternalProgram`]).

use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use nalgebra::Vector3;

use crate::config::{EstimatorKind, RobotConfig, SimConfig};
use crate::estimate::{AttitudeFilter, LegOdometry, SlopeEstimator};
use crate::gait::{ActionMap, LEGS, TrotGenerator};
use crate::kinematics::{FiveBar, JointAngles, KinematicsError};
use crate::obs::{OBS_DIM, cross_slope};
use crate::policy::LinearPolicy;
use crate::sim::Euler;
use crate::sim::robot::hip_a_in_body;
use crate::sim::sensors::ImuReading;
use crate::steer::{Command as SteerCommand, Commanded, Measured, Steering};

/// Settling time before the first control step: the robot stands while the filters
/// converge (s).
pub const SETTLE_S: f64 = 0.2;

/// Eight servo targets (rad), per leg (θ1, θ2), legs FL, FR, RL, RR.
pub type Targets = [JointAngles; LEGS];

/// What the robot's sensors give once per physics tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The IMU (trunk frame).
    pub imu: ImuReading,
    /// The servo encoders (rad, leg frame), per leg.
    pub encoders: Targets,
    /// The foot contacts (switches), per leg.
    pub contacts: [bool; LEGS],
}

/// Where the estimator's foot contacts come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactSource {
    /// Foot switches (the [`Sample`]'s contacts), as in training.
    #[default]
    Switches,
    /// The trot generator's stance phase: a leg counts as on the ground while its foot
    /// target is on the stance chord (and every leg while standing). For a robot without
    /// foot switches.
    GaitPhase,
}

/// The state estimate from the robot's own sensors, updated once per physics tick.
#[derive(Debug, Clone)]
pub struct Estimator {
    leg: FiveBar,
    hips_m: [Vector3<f64>; LEGS],
    attitude: AttitudeFilter,
    slope: SlopeEstimator,
    odometry: Option<LegOdometry>,
}

impl Estimator {
    /// An estimator levelled on the first accelerometer sample `first_accel_mps2`.
    pub fn new(robot: &RobotConfig, sim: &SimConfig, leg: FiveBar, first_accel_mps2: &Vector3<f64>) -> Self {
        let e = &sim.estimator;
        Self {
            leg,
            hips_m: std::array::from_fn(|i| hip_a_in_body(robot, i)),
            attitude: AttitudeFilter::new(e, sim.physics.gravity_mps2, first_accel_mps2),
            slope: SlopeEstimator::new(e),
            odometry: e.leg_odometry.then(|| LegOdometry::new(e.odometry_time_constant_s)),
        }
    }

    /// One tick of `dt_s`: the feet from the encoders (a leg whose angles do not assemble
    /// counts as a foot at the trunk centre), the trunk's own acceleration from leg
    /// odometry, then the attitude filter and the slope estimate.
    pub fn update(&mut self, sample: &Sample, dt_s: f64) {
        let mut feet = [Vector3::zeros(); LEGS];
        for (i, q) in sample.encoders.iter().enumerate() {
            if let Ok(pose) = self.leg.forward(*q) {
                feet[i] = self.hips_m[i] + Vector3::new(pose.d.x_m, 0.0, pose.d.z_m);
            }
        }
        let motion = match &mut self.odometry {
            Some(o) => o.update(&feet, &sample.contacts, &sample.imu.gyro_rad_s, dt_s),
            None => Vector3::zeros(),
        };
        self.attitude.update(&sample.imu, &motion, dt_s);
        self.slope.update(&feet, &sample.contacts, self.attitude.euler(), dt_s);
    }

    /// The estimated attitude.
    pub fn attitude(&self) -> Euler {
        self.attitude.euler()
    }

    /// The estimated slope (roll, pitch; rad) in the heading frame.
    pub fn slope(&self) -> (f64, f64) {
        self.slope.slope()
    }

    /// The trunk's forward speed from leg odometry (m/s, along its own x axis), if the
    /// estimator runs it.
    pub fn forward_speed_mps(&self) -> Option<f64> {
        self.odometry.as_ref().map(|o| o.velocity().x)
    }
}

/// Why an on-board controller cannot run.
#[derive(Debug, thiserror::Error)]
pub enum OnboardError {
    /// The sim config observes ground truth, which a robot does not have.
    #[error(
        "estimator.estimator = \"ground-truth\" in the sim config: a robot has no ground truth; the on-board controller needs \"mahony\""
    )]
    GroundTruth,
    /// The robot's leg cannot be built.
    #[error("the robot's leg: {0}")]
    Leg(#[from] KinematicsError),
    /// The external program failed.
    #[error("{program}: {message}")]
    Program {
        /// The program.
        program: String,
        /// What went wrong.
        message: String,
    },
}

/// A controller that runs once per physics tick: sensors in, servo targets out.
pub trait ServoController {
    /// Starts on the first sample (the robot at rest, before any tick) and returns the
    /// targets for the first tick.
    fn start(&mut self, first: &Sample) -> Result<Targets, OnboardError>;
    /// The targets for the next tick, from the sample read after the last one.
    fn tick(&mut self, sample: &Sample) -> Result<Targets, OnboardError>;
    /// Steers from the next control period on by `command` (clipped to the robot's
    /// `[steer]` limits), or stops steering (`None`: the gait's own strides again). The
    /// steering's state carries over from one command to the next, as
    /// [`Steering::set_command`]; [`ServoController::start`] ends steering.
    fn set_command(&mut self, command: Option<SteerCommand>) -> Result<(), OnboardError>;
    /// What the steering asked for at the last control period (`None` when not steered).
    fn commanded(&self) -> Option<Commanded>;
}

/// The whole on-board controller: estimator, policy, trot generator and IK, ticked at
/// the physics rate. It stands for [`SETTLE_S`] (the filters converge), then walks: at the
/// start of every control period the policy maps the observation to the gait's
/// parameters, and each tick advances the trot and solves the IK (holding the last
/// targets if IK ever refuses one).
#[derive(Debug, Clone)]
pub struct Onboard {
    robot: RobotConfig,
    sim: SimConfig,
    leg: FiveBar,
    policy: LinearPolicy,
    contacts: ContactSource,
    estimator: Option<Estimator>,
    gait: TrotGenerator,
    map: ActionMap,
    stand: JointAngles,
    targets: Targets,
    history: [Euler; 3],
    ticks: usize,
    steering: Option<Steering>,
}

impl Onboard {
    /// A controller for `policy` on this robot and estimator; call
    /// [`ServoController::start`] first.
    pub fn new(
        robot: &RobotConfig,
        sim: &SimConfig,
        policy: &LinearPolicy,
        contacts: ContactSource,
    ) -> Result<Self, OnboardError> {
        if sim.estimator.estimator == EstimatorKind::GroundTruth {
            return Err(OnboardError::GroundTruth);
        }
        let leg = robot.five_bar()?;
        let stand = leg.inverse(robot.stance_foot())?;
        Ok(Self {
            robot: robot.clone(),
            sim: sim.clone(),
            leg,
            policy: policy.clone(),
            contacts,
            estimator: None,
            gait: TrotGenerator::new(&robot.gait, robot.stance_foot()),
            map: ActionMap::new(&robot.gait),
            stand,
            targets: [stand; LEGS],
            history: [Euler::default(); 3],
            ticks: 0,
            steering: None,
        })
    }

    /// Physics ticks of standing before the walk starts.
    pub fn settle_ticks(&self) -> usize {
        (SETTLE_S / self.sim.dt_s()).round() as usize
    }

    /// The observation the policy sees now (paper eq. 15).
    pub fn observation(&self) -> [f64; OBS_DIM] {
        observation_of(
            &self.history,
            self.estimator.as_ref().map_or((0.0, 0.0), Estimator::slope),
            command_of(self.steering.as_ref(), &self.robot.gait),
        )
    }

    /// The standing pose's servo angles (rad).
    pub fn stand(&self) -> JointAngles {
        self.stand
    }
}

impl ServoController for Onboard {
    fn start(&mut self, first: &Sample) -> Result<Targets, OnboardError> {
        *self = Self::new(&self.robot, &self.sim, &self.policy, self.contacts)?;
        self.estimator = Some(Estimator::new(&self.robot, &self.sim, self.leg, &first.imu.accel_mps2));
        Ok(self.targets)
    }

    fn tick(&mut self, sample: &Sample) -> Result<Targets, OnboardError> {
        let dt = self.sim.dt_s();
        let settle = self.settle_ticks();
        self.ticks += 1;
        let mut sample = *sample;
        if self.contacts == ContactSource::GaitPhase {
            sample.contacts = if self.ticks <= settle { [true; LEGS] } else { self.gait.in_stance() };
        }
        let estimator = match &mut self.estimator {
            Some(e) => e,
            None => {
                let e = Estimator::new(&self.robot, &self.sim, self.leg, &sample.imu.accel_mps2);
                self.estimator.insert(e)
            }
        };
        estimator.update(&sample, dt);
        if self.ticks < settle {
            return Ok(self.targets);
        }
        let walked = self.ticks - settle;
        if walked.is_multiple_of(self.sim.substeps_per_control()) {
            let attitude = estimator.attitude();
            let measured = Measured {
                speed_mps: estimator.forward_speed_mps(),
                yaw_rad: attitude.yaw_rad,
                slope_pitch_rad: estimator.slope().1,
            };
            let phi = policy_attitude(attitude, self.steering.as_ref());
            self.history = if walked == 0 { [phi; 3] } else { [self.history[1], self.history[2], phi] };
            let action = self.policy.act(&self.observation());
            let map = match &mut self.steering {
                Some(s) => self.map.with_step_lengths(s.update(&measured, self.sim.control_dt_s())),
                None => self.map,
            };
            // A NaN action (only from a broken policy) keeps the last parameters.
            if let Ok(params) = map.map(&action) {
                self.gait.set_params(params);
            }
        }
        self.gait.advance(dt);
        if let Ok(t) = self.gait.servo_targets(&self.leg) {
            self.targets = t;
        }
        Ok(self.targets)
    }

    fn set_command(&mut self, command: Option<SteerCommand>) -> Result<(), OnboardError> {
        if let Some(c) = command {
            let arg = match c {
                SteerCommand::Velocity { yaw_rate_rad_s, .. } => yaw_rate_rad_s,
                SteerCommand::Heading { heading_rad, .. } => heading_rad,
            };
            if !(c.speed_mps().is_finite() && arg.is_finite()) {
                return Err(OnboardError::Program {
                    program: "the on-board controller".into(),
                    message: format!("a steering command needs finite numbers, not {c:?}"),
                });
            }
        }
        match (command, &mut self.steering) {
            (None, _) => self.steering = None,
            (Some(c), Some(s)) => s.set_command(c),
            (Some(c), None) => self.steering = Some(Steering::new(&self.robot.steer, &self.robot.gait, c)),
        }
        Ok(())
    }

    fn commanded(&self) -> Option<Commanded> {
        self.steering.as_ref().map(Steering::commanded)
    }
}

/// The observation from the attitude at t−2, t−1, t, the slope (roll, pitch; rad) and the
/// command components, in the order of [`crate::obs::OBS_NAMES`]: the paper's 11
/// components, the cross-slope ones ([`crate::obs::cross_slope`]), then the command ones
/// ([`crate::obs::command`], [`crate::obs::command_x_slope`], [`crate::obs::command_turn`])
/// and the steepness ones ([`crate::obs::steep`]).
pub fn observation_of(history: &[Euler; 3], slope_rad: (f64, f64), command: [f64; 2]) -> [f64; OBS_DIM] {
    let [a, b, c] = history;
    let (sr, sp) = slope_rad;
    let cross = cross_slope(sr, c.roll_rad, c.yaw_rad);
    let [across_signed, across, across_yaw, across_roll] = cross;
    let [command_speed, command_yaw_rate] = command;
    let [turn_across, turn_uphill] = crate::obs::command_x_slope(command, &cross);
    let [turn, turn_pitch] = crate::obs::command_turn(command, sp);
    let [steep, steep_pitch] = crate::obs::steep(sp, c.pitch_rad);
    [
        a.roll_rad,
        a.pitch_rad,
        a.yaw_rad,
        b.roll_rad,
        b.pitch_rad,
        b.yaw_rad,
        c.roll_rad,
        c.pitch_rad,
        c.yaw_rad,
        sr,
        sp,
        across_signed,
        across,
        across_yaw,
        across_roll,
        command_speed,
        command_yaw_rate,
        turn_across,
        turn_uphill,
        turn,
        turn_pitch,
        steep,
        steep_pitch,
    ]
}

/// The attitude a policy reads: `attitude`, with its yaw against the heading the robot
/// should have now ([`Steering::reference_yaw`]) while `steering` steers.
pub fn policy_attitude(attitude: Euler, steering: Option<&Steering>) -> Euler {
    match steering.and_then(Steering::reference_yaw) {
        Some(reference) => Euler { yaw_rad: crate::sim::wrap_angle(attitude.yaw_rad - reference), ..attitude },
        None => attitude,
    }
}

/// The command components a policy reads while `steering` steers (zero before its first
/// control period, and without steering): what it commanded in its last control period.
pub fn command_of(steering: Option<&Steering>, gait: &crate::gait::GaitConfig) -> [f64; 2] {
    let commanded = steering
        .filter(|s| s.reference_yaw().is_some())
        .map(|s| (s.commanded().speed_mps, s.commanded().yaw_rate_rad_s));
    crate::obs::command(commanded, gait.own_speed_mps())
}

/// Number of fields of a sample line: gyro (3), accelerometer (3), encoders (8), contacts (4).
pub const SAMPLE_FIELDS: usize = 18;
/// Number of fields of a command line: servo angles (8, rad), pulse widths (8, µs).
pub const COMMAND_FIELDS: usize = 16;
/// Number of fields of a command line while the controller steers: the 16, then the
/// commanded forward speed (m/s) and yaw rate (rad/s) of the last control period.
pub const STEERED_COMMAND_FIELDS: usize = 18;

/// A sample as one line of the exported example program's protocol: gyro x y z (rad/s),
/// accelerometer x y z (m/s²), the eight encoder angles FL θ1, FL θ2, FR θ1, … RR θ2 (rad)
/// and the four contacts FL FR RL RR (0 or 1), separated by spaces. Numbers are written
/// so that `strtod` reads back the same bits.
pub fn sample_line(s: &Sample) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(400);
    let (g, a) = (s.imu.gyro_rad_s, s.imu.accel_mps2);
    let angles = s.encoders.iter().flat_map(|j| [j.theta1_rad, j.theta2_rad]);
    for x in [g.x, g.y, g.z, a.x, a.y, a.z].into_iter().chain(angles) {
        let _ = write!(out, "{x:e} ");
    }
    let contacts: Vec<&str> = s.contacts.iter().map(|&c| if c { "1" } else { "0" }).collect();
    out.push_str(&contacts.join(" "));
    out
}

/// A steering command as one line of the protocol (answered by no line): `v SPEED RATE`
/// (m/s, rad/s), `h SPEED HEADING` (m/s, rad from the start direction, left +) or `o`
/// (steering off), numbers written so that `strtod` reads back the same bits.
pub fn steer_line(command: Option<SteerCommand>) -> String {
    match command {
        Some(SteerCommand::Velocity { speed_mps, yaw_rate_rad_s }) => format!("v {speed_mps:e} {yaw_rate_rad_s:e}"),
        Some(SteerCommand::Heading { speed_mps, heading_rad }) => format!("h {speed_mps:e} {heading_rad:e}"),
        None => "o".to_string(),
    }
}

/// One answer of the protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLine {
    /// The servo targets (rad).
    pub targets: Targets,
    /// The pulse widths (µs), in the exported servo order.
    pub pulses_us: [f64; 8],
    /// While steered: the commanded forward speed (m/s) and yaw rate (rad/s).
    pub commanded: Option<(f64, f64)>,
}

/// Parses a command line of the protocol: eight servo angles (rad), eight pulse widths
/// (µs) and, while steered, the commanded speed (m/s) and yaw rate (rad/s).
pub fn parse_command_line(line: &str) -> Result<CommandLine, String> {
    let fields: Vec<&str> = line.split_whitespace().collect();
    if fields.len() != COMMAND_FIELDS && fields.len() != STEERED_COMMAND_FIELDS {
        return Err(format!(
            "a command line has {COMMAND_FIELDS} numbers (8 servo angles, 8 pulse widths; {STEERED_COMMAND_FIELDS} while steered: then the commanded speed and yaw rate), this one {}: {line:?}",
            fields.len()
        ));
    }
    let mut v = [0.0; STEERED_COMMAND_FIELDS];
    for (x, f) in v.iter_mut().zip(&fields) {
        *x = f.parse::<f64>().map_err(|_| format!("{f:?} is not a number in the command line {line:?}"))?;
    }
    let targets = std::array::from_fn(|i| JointAngles { theta1_rad: v[2 * i], theta2_rad: v[2 * i + 1] });
    let pulses_us = std::array::from_fn(|i| v[8 + i]);
    let commanded = (fields.len() == STEERED_COMMAND_FIELDS).then_some((v[16], v[17]));
    Ok(CommandLine { targets, pulses_us, commanded })
}

/// An exported controller's example program run as a child process: one sample line in,
/// one command line out, per tick.
pub struct ExternalProgram {
    program: PathBuf,
    child: Child,
    stdin: BufWriter<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    line: String,
    lines: usize,
    /// The last steering command sent, and what the last answer said was commanded.
    sent: Option<SteerCommand>,
    commanded: Option<(f64, f64)>,
}

impl ExternalProgram {
    /// Starts `program` (for example `export/spotdog_example`).
    pub fn spawn(program: &Path) -> Result<Self, OnboardError> {
        let fail = |message: String| OnboardError::Program { program: program.display().to_string(), message };
        let mut child = Command::new(program)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                fail(format!(
                    "cannot start it ({e}): give the example program built from `spotdog export` (run `make` in the export folder)"
                ))
            })?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(fail("cannot open its standard input and output".into()));
        };
        Ok(Self {
            program: program.to_path_buf(),
            child,
            stdin: BufWriter::new(stdin),
            stdout: BufReader::new(stdout),
            line: String::new(),
            lines: 0,
            sent: None,
            commanded: None,
        })
    }

    fn exchange(&mut self, sample: &Sample) -> Result<Targets, OnboardError> {
        let program = self.program.display().to_string();
        let fail = |message: String| OnboardError::Program { program: program.clone(), message };
        self.lines += 1;
        writeln!(self.stdin, "{}", sample_line(sample))
            .and_then(|()| self.stdin.flush())
            .map_err(|e| fail(format!("cannot write sample line {}: {e} (did it exit?)", self.lines)))?;
        self.line.clear();
        let n = self
            .stdout
            .read_line(&mut self.line)
            .map_err(|e| fail(format!("cannot read its answer to sample line {}: {e}", self.lines)))?;
        if n == 0 {
            return Err(fail(format!("it exited without answering sample line {}", self.lines)));
        }
        let answer = parse_command_line(self.line.trim())
            .map_err(|m| fail(format!("answer to sample line {}: {m}", self.lines)))?;
        self.commanded = answer.commanded;
        Ok(answer.targets)
    }
}

impl ServoController for ExternalProgram {
    fn start(&mut self, first: &Sample) -> Result<Targets, OnboardError> {
        // spotdog_init ends steering.
        self.sent = None;
        self.exchange(first)
    }
    fn tick(&mut self, sample: &Sample) -> Result<Targets, OnboardError> {
        self.exchange(sample)
    }

    fn set_command(&mut self, command: Option<SteerCommand>) -> Result<(), OnboardError> {
        let program = self.program.display().to_string();
        writeln!(self.stdin, "{}", steer_line(command)).and_then(|()| self.stdin.flush()).map_err(|e| {
            OnboardError::Program { program, message: format!("cannot write a steering command: {e} (did it exit?)") }
        })?;
        self.sent = command;
        Ok(())
    }

    fn commanded(&self) -> Option<Commanded> {
        self.commanded.map(|(speed_mps, yaw_rate_rad_s)| Commanded {
            speed_mps,
            yaw_rate_rad_s,
            heading_rad: self.sent.and_then(|c| c.heading_rad()),
        })
    }
}

impl Drop for ExternalProgram {
    fn drop(&mut self) {
        // Closing its input ends the example program; do not leave it running.
        let _ = self.stdin.flush();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
