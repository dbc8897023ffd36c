//! The environment: reset on a terrain, step with a 12-D action every 20 ms, observe the
//! 11-D state (paper eq. 15), reward (eq. 17) and termination.

use nalgebra::Vector3;

use crate::config::{EstimatorKind, RobotConfig, SimConfig};
use crate::gait::{ACTION_DIM, ActionMap, GaitError, LEGS, TrotGenerator};
use crate::kinematics::{JointAngles, KinematicsError};
use crate::onboard::{Estimator, Sample, Targets};
use crate::sim::sensors::{Imu, ImuReading};
use crate::sim::terrain::{Terrain, TerrainKind};
use crate::sim::{BodyState, Euler, World};
use crate::steer::{Command, Measured, Steering};

pub use crate::obs::{OBS_DIM, OBS_NAMES};
pub use crate::onboard::{SETTLE_S, observation_of};
pub use crate::sim::wrap_angle;

/// Why an episode ended early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Termination {
    /// Roll or pitch deviation from the slope beyond the configured limit.
    Fell {
        /// Roll deviation at the end (rad).
        roll_dev_rad: f64,
        /// Pitch deviation at the end (rad).
        pitch_dev_rad: f64,
    },
    /// The trunk touched the ground.
    BodyContact,
    /// The physics produced NaN or infinity.
    NonFiniteState,
    /// The action had a NaN component.
    NonFiniteAction,
}

impl Termination {
    /// True for the endings that count as falling (not for bad numbers).
    pub fn is_fall(&self) -> bool {
        matches!(self, Self::Fell { .. } | Self::BodyContact)
    }
}

/// What the environment measured in one control step (ground truth and estimates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Simulated time at the end of the step (s).
    pub time_s: f64,
    /// Ground truth of the trunk.
    pub body: BodyState,
    /// True body attitude.
    pub true_euler: Euler,
    /// True slope under the trunk in its heading frame (roll, pitch; rad).
    pub true_slope_rad: (f64, f64),
    /// Attitude from the IMU's accelerometer alone (roll, pitch; rad): the "raw IMU".
    pub raw_imu_rad: (f64, f64),
    /// Estimated attitude (what the observation uses).
    pub est_euler: Euler,
    /// Estimated slope (roll, pitch; rad).
    pub est_slope_rad: (f64, f64),
    /// Body roll minus slope roll (rad).
    pub roll_dev_rad: f64,
    /// Body pitch minus slope pitch (rad).
    pub pitch_dev_rad: f64,
    /// Height above the surface minus the standing height (m).
    pub height_err_m: f64,
    /// Progress along the walking direction in this step (m).
    pub progress_m: f64,
    /// The raw action applied.
    pub action: [f64; ACTION_DIM],
    /// Servo targets (rad) at the end of the step, per leg.
    pub servo_targets: [JointAngles; LEGS],
    /// Servo angles (rad, exact) at the end of the step.
    pub servo_angles: [JointAngles; LEGS],
    /// Foot contacts at the end of the step.
    pub contacts: [bool; LEGS],
    /// Largest loop-closure gap during the step (m).
    pub max_loop_gap_m: f64,
    /// What the steering asked for in this step, when the walk is steered.
    pub commanded: Option<crate::steer::Commanded>,
}

/// The result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The observation after the step.
    pub obs: [f64; OBS_DIM],
    /// The reward of the step.
    pub reward: f64,
    /// True when the episode is over (time limit or termination).
    pub done: bool,
    /// Set when the episode ended early.
    pub termination: Option<Termination>,
    /// Measurements.
    pub info: StepInfo,
}

/// Where to put the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Plane or ramp.
    pub terrain: TerrainKind,
    /// Slope (rad); negative is downhill.
    pub slope_rad: f64,
    /// Walking direction relative to the fall line (rad).
    pub heading_rad: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

/// What the robot's sensors read and its servos were told, tick by tick: the input and
/// output of the on-board controller ([`crate::onboard`]), kept by [`Env::recording`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// The sample before the first tick (the robot at rest), which levels the filter.
    pub first: Option<Sample>,
    /// Per physics tick: the servo targets it ran with and the sample read after it.
    pub ticks: Vec<(Targets, Sample)>,
}

/// Where the servo targets of a control step come from.
enum Drive<'a> {
    /// The environment's own trot generator and IK, from the action.
    Gait,
    /// A controller ticked at the physics rate: given the sample read after each tick, it
    /// returns the targets of the next (`None` ends the episode).
    Ticks(&'a mut dyn FnMut(&Sample) -> Option<Targets>),
}

/// One robot on one terrain.
pub struct Env {
    world: World,
    sim: SimConfig,
    robot_cfg: RobotConfig,
    gait: TrotGenerator,
    map: ActionMap,
    imu: Imu,
    estimator: Estimator,
    last_imu: ImuReading,
    history: [Euler; 3],
    prev_position: Vector3<f64>,
    /// Sideways (world y) position of the trunk when the walk started (m).
    start_y_m: f64,
    control_steps: usize,
    done: bool,
    servo_targets: [JointAngles; LEGS],
    /// The targets a ticked controller asked for the next tick.
    next_targets: Option<Targets>,
    max_loop_gap_m: f64,
    recording: Option<Recording>,
    steering: Option<Steering>,
}

impl Env {
    /// Builds the world for `scenario`, stands the robot and lets it settle for
    /// [`SETTLE_S`]; the trot starts with the first [`Env::step`].
    pub fn new(robot_cfg: &RobotConfig, sim: &SimConfig, scenario: Scenario) -> Result<Self, KinematicsError> {
        Self::build(robot_cfg, sim, scenario, false)
    }

    /// Like [`Env::new`], and keeps every tick's sensor sample and servo targets from the
    /// first (settling included) for [`Env::take_recording`].
    pub fn recording(robot_cfg: &RobotConfig, sim: &SimConfig, scenario: Scenario) -> Result<Self, KinematicsError> {
        Self::build(robot_cfg, sim, scenario, true)
    }

    fn build(
        robot_cfg: &RobotConfig,
        sim: &SimConfig,
        scenario: Scenario,
        record: bool,
    ) -> Result<Self, KinematicsError> {
        let terrain =
            Terrain::new(scenario.terrain, scenario.slope_rad, scenario.heading_rad, scenario.seed, &sim.terrain);
        let world = World::new(robot_cfg, sim, terrain)?;
        let g = sim.physics.gravity_mps2;
        let mut imu = Imu::new(&sim.sensors, g, scenario.seed);
        let first = imu.read(&world.body_state(), world.dt_s());
        let estimator = Estimator::new(robot_cfg, sim, *world.robot.five_bar(), &first.accel_mps2);
        let stand = world.robot.stand_angles();
        let recording = record.then(|| Recording {
            first: Some(Sample {
                imu: first,
                encoders: imu.encoders(&world.robot.joint_angles(&world.physics)),
                contacts: world.foot_contacts(sim.sensors.foot_contact_threshold_n),
            }),
            ticks: Vec::new(),
        });
        let mut env = Self {
            prev_position: world.body_state().position_m,
            start_y_m: 0.0,
            world,
            sim: sim.clone(),
            robot_cfg: robot_cfg.clone(),
            gait: TrotGenerator::new(&robot_cfg.gait, robot_cfg.stance_foot()),
            map: ActionMap::new(&robot_cfg.gait),
            imu,
            estimator,
            last_imu: first,
            history: [Euler::default(); 3],
            control_steps: 0,
            done: false,
            servo_targets: [stand; LEGS],
            next_targets: None,
            max_loop_gap_m: 0.0,
            recording,
            steering: None,
        };
        env.settle(&[stand; LEGS]);
        Ok(env)
    }

    /// Calibrates the gyro as a robot's firmware does at power-up: the robot stands still
    /// for `stand_s` while the gyro's readings are averaged, and from then on that mean
    /// (its zero-rate offset: the bias, to within the noise's average) is taken off every
    /// reading. Then the estimator starts afresh on the next (calibrated) sample, the robot
    /// stands another [`SETTLE_S`] as after [`Env::new`], and the walk starts from there:
    /// its yaw, position and recording (first sample and settling ticks) begin anew.
    /// Nothing happens for `stand_s` ≤ 0 or after the first step; a second calibration
    /// refines the first.
    pub fn calibrate_gyro(&mut self, stand_s: f64) {
        let n = (stand_s / self.world.dt_s()).round();
        if n.is_nan() || n < 1.0 || self.control_steps > 0 {
            return;
        }
        let stand = [self.world.robot.stand_angles(); LEGS];
        let mut sum = Vector3::zeros();
        for _ in 0..n as usize {
            sum += self.physics_step(&stand).imu.gyro_rad_s;
        }
        self.imu.set_gyro_offset(self.imu.gyro_offset() + sum / n);
        let first = self.physics_step(&stand);
        self.estimator =
            Estimator::new(&self.robot_cfg, &self.sim, *self.world.robot.five_bar(), &first.imu.accel_mps2);
        if let Some(r) = &mut self.recording {
            r.first = Some(first);
            r.ticks.clear();
        }
        self.settle(&stand);
    }

    /// Stands the robot for [`SETTLE_S`] and starts the walk's history, position and
    /// sideways reference from there.
    fn settle(&mut self, stand: &[JointAngles; LEGS]) {
        let settle_steps = (SETTLE_S / self.world.dt_s()).round() as usize;
        for _ in 0..settle_steps {
            self.physics_step(stand);
        }
        let phi = self.observed_attitude();
        self.history = [phi; 3];
        self.prev_position = self.world.body_state().position_m;
        self.start_y_m = self.prev_position.y;
    }

    /// Steers the walk from the next step on: each step's nominal stride lengths come
    /// from `steering` and what the robot measured (`None`: the gait's own, as
    /// before).
    pub fn set_steering(&mut self, steering: Option<Steering>) {
        self.steering = steering;
    }

    /// A new command for the steering (nothing without steering).
    pub fn set_command(&mut self, command: Command) {
        if let Some(s) = &mut self.steering {
            s.set_command(command);
        }
    }

    /// The world (ground truth).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Control steps taken.
    pub fn control_steps(&self) -> usize {
        self.control_steps
    }

    /// The current observation.
    pub fn observation(&self) -> [f64; OBS_DIM] {
        observation_of(
            &self.history,
            self.observed_slope(),
            crate::onboard::command_of(self.steering.as_ref(), &self.robot_cfg.gait),
        )
    }

    /// What [`Env::recording`] kept so far; it keeps nothing more after this.
    pub fn take_recording(&mut self) -> Recording {
        self.recording.take().unwrap_or_default()
    }

    /// The servo targets of the next tick of a [`Env::step_ticked`] step (the answer of a
    /// ticked controller to the last sample).
    pub fn set_next_targets(&mut self, targets: Targets) {
        self.next_targets = Some(targets);
    }

    fn observed_attitude(&self) -> Euler {
        match self.sim.estimator.estimator {
            EstimatorKind::Mahony => self.estimator.attitude(),
            EstimatorKind::GroundTruth => self.world.body_state().euler(),
        }
    }

    fn observed_slope(&self) -> (f64, f64) {
        match self.sim.estimator.estimator {
            EstimatorKind::Mahony => self.estimator.slope(),
            EstimatorKind::GroundTruth => {
                let b = self.world.body_state();
                self.world.true_slope(&b.position_m, b.euler().yaw_rad)
            }
        }
    }

    /// One physics step with servo targets, then the sensors and the estimator; returns
    /// what the sensors read.
    fn physics_step(&mut self, targets: &[JointAngles; LEGS]) -> Sample {
        let dt = self.world.dt_s();
        self.world.step(targets);
        let state = self.world.body_state();
        self.last_imu = self.imu.read(&state, dt);
        let sample = Sample {
            imu: self.last_imu,
            encoders: self.imu.encoders(&self.world.robot.joint_angles(&self.world.physics)),
            contacts: self.world.foot_contacts(self.sim.sensors.foot_contact_threshold_n),
        };
        self.estimator.update(&sample, dt);
        self.max_loop_gap_m = self.max_loop_gap_m.max(self.world.max_loop_gap_m());
        if let Some(r) = &mut self.recording {
            r.ticks.push((*targets, sample));
        }
        sample
    }

    /// The configured sideways push, if `walk_s` (time since the walk started, s) is
    /// inside its window: horizontal, to the trunk's left for a positive force.
    fn apply_push(&mut self, walk_s: f64) {
        let p = &self.sim.push;
        if p.force_n == 0.0 || walk_s < p.start_s || walk_s >= p.start_s + p.duration_s {
            return;
        }
        let yaw = self.world.body_state().euler().yaw_rad;
        let left = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
        self.world.push_trunk(&(left * p.force_n));
    }

    /// Applies `action` for one control period (trot generator → IK → servos → physics
    /// substeps) and returns the observation, reward and termination.
    pub fn step(&mut self, action: &[f64; ACTION_DIM]) -> Step {
        let mut termination = None;
        // Steered: the strides from the command and what the robot measured so far.
        let measured = self.steering.is_some().then(|| Measured {
            speed_mps: self.estimator.forward_speed_mps(),
            yaw_rad: self.observed_attitude().yaw_rad,
            slope_pitch_rad: self.observed_slope().1,
        });
        let dt_s = self.sim.control_dt_s();
        let map = match (&mut self.steering, measured) {
            (Some(s), Some(m)) => self.map.with_step_lengths(s.update(&m, dt_s)),
            _ => self.map,
        };
        match map.map(action) {
            Ok(params) => self.gait.set_params(params),
            Err(GaitError::NaNAction { .. }) | Err(GaitError::Kinematics { .. }) => {
                termination = Some(Termination::NonFiniteAction)
            }
        }
        self.control_step(action, termination, Drive::Gait)
    }

    /// One control period driven by a controller ticked at the physics rate (an on-board
    /// controller, see [`crate::onboard`]): each tick runs with the targets it gave for it
    /// ([`Env::set_next_targets`] for the first), and `tick` gets the sample read after
    /// it and returns the next targets. Reward, termination and measurements as
    /// [`Env::step`]; a `None` or non-finite target ends the episode as
    /// [`Termination::NonFiniteAction`]. `StepInfo::action` is zero (no action is seen).
    pub fn step_ticked(&mut self, tick: &mut dyn FnMut(&Sample) -> Option<Targets>) -> Step {
        self.control_step(&[0.0; ACTION_DIM], None, Drive::Ticks(tick))
    }

    fn control_step(&mut self, action: &[f64; ACTION_DIM], termination: Option<Termination>, drive: Drive) -> Step {
        self.max_loop_gap_m = 0.0;
        let mut termination = match termination {
            None if !self.done => self.substeps(drive),
            t => t,
        };
        self.control_steps += 1;
        let phi = crate::onboard::policy_attitude(self.observed_attitude(), self.steering.as_ref());
        self.history = [self.history[1], self.history[2], phi];
        let info = self.measure(action);
        let reward = self.reward(&info);
        if termination.is_none() {
            termination = self.termination(&info);
        }
        self.done = self.done || termination.is_some() || self.control_steps >= self.sim.episode.steps;
        Step { obs: self.observation(), reward, done: self.done, termination, info }
    }

    /// The physics substeps of one control period, driven by the gait or by a ticked
    /// controller (with the push, if any); `Some` when the period ended early.
    fn substeps(&mut self, mut drive: Drive) -> Option<Termination> {
        let dt = self.world.dt_s();
        let walk_start_s = self.control_steps as f64 * self.sim.control_dt_s();
        for sub in 0..self.sim.substeps_per_control() {
            self.apply_push(walk_start_s + sub as f64 * dt);
            match drive {
                Drive::Gait => {
                    self.gait.advance(dt);
                    // A validated config keeps every target reachable; hold the last
                    // targets if IK ever refuses one.
                    if let Ok(t) = self.gait.servo_targets(self.world.robot.five_bar()) {
                        self.servo_targets = t;
                    }
                }
                Drive::Ticks(_) => match self.next_targets.take() {
                    Some(t) if t.iter().all(|j| j.theta1_rad.is_finite() && j.theta2_rad.is_finite()) => {
                        self.servo_targets = t
                    }
                    _ => return Some(Termination::NonFiniteAction),
                },
            }
            let targets = self.servo_targets;
            let sample = self.physics_step(&targets);
            if let Drive::Ticks(tick) = &mut drive {
                self.next_targets = tick(&sample);
            }
            if !self.world.body_state().is_finite() {
                return Some(Termination::NonFiniteState);
            }
        }
        None
    }

    /// What the step measured (ground truth and estimates) after its substeps; moves the
    /// reference of the next step's progress.
    fn measure(&mut self, action: &[f64; ACTION_DIM]) -> StepInfo {
        let body = self.world.body_state();
        let true_euler = body.euler();
        let true_slope = self.world.true_slope(&body.position_m, true_euler.yaw_rad);
        let walk = self.world.terrain.walking_direction_at(self.prev_position.x, self.prev_position.y);
        let progress = (body.position_m - self.prev_position).dot(&walk);
        self.prev_position = body.position_m;
        let a = self.last_imu.accel_mps2;
        StepInfo {
            time_s: self.control_steps as f64 * self.sim.control_dt_s(),
            body,
            true_euler,
            true_slope_rad: true_slope,
            raw_imu_rad: (a.y.atan2(a.z), (-a.x).atan2((a.y * a.y + a.z * a.z).sqrt())),
            est_euler: self.estimator.attitude(),
            est_slope_rad: self.estimator.slope(),
            roll_dev_rad: wrap_angle(true_euler.roll_rad - true_slope.0),
            pitch_dev_rad: wrap_angle(true_euler.pitch_rad - true_slope.1),
            height_err_m: self.world.terrain.height_above(&body.position_m) - self.robot_cfg.standing_height_m(),
            progress_m: progress,
            action: *action,
            servo_targets: self.servo_targets,
            servo_angles: self.world.robot.joint_angles(&self.world.physics),
            contacts: self.world.foot_contacts(self.sim.sensors.foot_contact_threshold_n),
            max_loop_gap_m: self.max_loop_gap_m,
            commanded: self.steering.as_ref().map(Steering::commanded),
        }
    }

    /// The reward of a step (eq. 17, from ground truth; 0 if not finite).
    fn reward(&self, info: &StepInfo) -> f64 {
        let r = &self.sim.reward;
        let g = |w: f64, e: f64| (-w * e * e).exp();
        let mut reward = g(r.w_roll, info.roll_dev_rad)
            + g(r.w_pitch, info.pitch_dev_rad)
            + g(r.w_yaw, wrap_angle(info.true_euler.yaw_rad))
            + g(r.w_height, info.height_err_m)
            + r.w_progress * info.progress_m;
        if r.w_lateral > 0.0 {
            // The walking direction is world +x on every terrain, so sideways is y.
            reward += g(r.w_lateral, info.body.position_m.y - self.start_y_m);
        }
        if reward.is_finite() { reward } else { 0.0 }
    }

    /// Whether the robot fell (or the numbers broke) at the end of a step.
    fn termination(&self, info: &StepInfo) -> Option<Termination> {
        let ep = &self.sim.episode;
        let (roll_dev, pitch_dev) = (info.roll_dev_rad, info.pitch_dev_rad);
        if !info.body.is_finite() {
            Some(Termination::NonFiniteState)
        } else if self.world.body_touches_ground() {
            Some(Termination::BodyContact)
        } else if roll_dev.abs() > ep.max_roll_dev_deg.to_radians()
            || pitch_dev.abs() > ep.max_pitch_dev_deg.to_radians()
        {
            Some(Termination::Fell { roll_dev_rad: roll_dev, pitch_dev_rad: pitch_dev })
        } else {
            None
        }
    }
}
