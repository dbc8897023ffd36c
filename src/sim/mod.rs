//! The rapier world: terrain, the robot with its servos, and the ground truth read from it.

pub mod robot;
pub mod sensors;
pub mod servo;
pub mod terrain;

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use crate::config::{RobotConfig, SimConfig};
use crate::gait::LEGS;
use crate::kinematics::{JointAngles, KinematicsError};
use robot::{GROUND_GROUP, ROBOT_GROUP, Robot};
use terrain::Terrain;

/// Roll, pitch, yaw (rad): intrinsic Z-Y-X Euler angles, right-handed with z up, so a
/// nose-down body has positive pitch and a left-side-up body positive roll.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Euler {
    /// Rotation about the body x axis (rad).
    pub roll_rad: f64,
    /// Rotation about the body y axis (rad).
    pub pitch_rad: f64,
    /// Rotation about the world z axis (rad).
    pub yaw_rad: f64,
}

impl Euler {
    /// The Euler angles of a rotation.
    pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Self {
        let (roll_rad, pitch_rad, yaw_rad) = q.euler_angles();
        Self { roll_rad, pitch_rad, yaw_rad }
    }
}

/// The roll and pitch (rad) of a plane with upward unit normal `n`, as seen from a frame
/// with heading `yaw_rad`: the roll and pitch a body lying flat on it would have.
pub fn plane_roll_pitch(n: &Vector3<f64>, yaw_rad: f64) -> (f64, f64) {
    // Express n in the heading frame (rotate by −yaw about z).
    let (s, c) = yaw_rad.sin_cos();
    let nx = c * n.x + s * n.y;
    let ny = -s * n.x + c * n.y;
    let nz = n.z;
    // A body with roll r, pitch p has its z axis at (sin p cos r, −sin r, cos p cos r).
    let roll = (-ny).atan2((nx * nx + nz * nz).sqrt());
    let pitch = nx.atan2(nz);
    (roll, pitch)
}

/// Ground truth of the trunk at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Position of the trunk centre (m).
    pub position_m: Vector3<f64>,
    /// Orientation.
    pub rotation: UnitQuaternion<f64>,
    /// Linear velocity (m/s, world).
    pub linvel_mps: Vector3<f64>,
    /// Angular velocity (rad/s, world).
    pub angvel_rad_s: Vector3<f64>,
}

impl BodyState {
    /// Roll, pitch and yaw of the trunk.
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.rotation)
    }
    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.position_m.iter().chain(self.linvel_mps.iter()).chain(self.angvel_rad_s.iter()).all(|v| v.is_finite())
            && self.rotation.coords.iter().all(|v| v.is_finite())
    }
}

/// A world: one terrain and one robot, stepped at the physics rate.
pub struct World {
    /// The rapier state.
    pub physics: PhysicsWorld,
    /// The robot's handles and servo state.
    pub robot: Robot,
    /// The terrain.
    pub terrain: Terrain,
    /// The terrain's collider.
    pub ground: ColliderHandle,
    dt_s: f64,
    steps: u64,
}

impl World {
    /// Builds the terrain and stands the robot on it at the origin, its trunk parallel to
    /// the surface and its feet on it in the standing pose.
    pub fn new(robot_cfg: &RobotConfig, sim: &SimConfig, terrain: Terrain) -> Result<Self, KinematicsError> {
        let mut physics = PhysicsWorld::new();
        let p = &sim.physics;
        physics.gravity = Vector::new(0.0, 0.0, -p.gravity_mps2 as f32);
        let ip = &mut physics.integration_parameters;
        ip.dt = (1.0 / p.rate_hz) as f32;
        ip.num_solver_iterations = p.substeps;
        ip.num_internal_pgs_iterations = p.pgs_iterations;
        ip.num_internal_stabilization_iterations = p.stabilization_iterations;
        let ground_groups = InteractionGroups::new(GROUND_GROUP, ROBOT_GROUP, InteractionTestMode::And);
        let ground = terrain.build(&mut physics, sim.terrain.friction, ground_groups);
        // Stand on the surface under the origin: the feet's lowest points touch it.
        let rot = terrain.surface_frame_at(0.0, 0.0);
        let n = rot * Vector3::z();
        let origin = Vector3::new(0.0, 0.0, terrain.height_at(0.0, 0.0));
        let spawn_t = origin + n * robot_cfg.standing_height_m();
        let robot = Robot::build(&mut physics, robot_cfg, sim, (spawn_t, rot))?;
        Ok(Self { physics, robot, terrain, ground, dt_s: 1.0 / p.rate_hz, steps: 0 })
    }

    /// The physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Simulated time since construction (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Commands the servos and advances the physics by one step.
    pub fn step(&mut self, servo_targets: &[JointAngles; LEGS]) {
        self.robot.command(&mut self.physics, servo_targets, self.dt_s);
        self.physics.step();
        self.steps += 1;
    }

    /// Adds `force_n` (N, world frame) at the trunk's centre of mass for the next step.
    pub fn push_trunk(&mut self, force_n: &Vector3<f64>) {
        let impulse = force_n * self.dt_s;
        let rb = &mut self.physics.bodies[self.robot.body];
        rb.apply_impulse(Vector::new(impulse.x as f32, impulse.y as f32, impulse.z as f32), true);
    }

    /// Ground truth of the trunk.
    pub fn body_state(&self) -> BodyState {
        let rb = &self.physics.bodies[self.robot.body];
        let t = rb.translation();
        let r = rb.rotation();
        let v = rb.linvel();
        let w = rb.angvel();
        BodyState {
            position_m: Vector3::new(t.x as f64, t.y as f64, t.z as f64),
            rotation: UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                r.w as f64, r.x as f64, r.y as f64, r.z as f64,
            )),
            linvel_mps: Vector3::new(v.x as f64, v.y as f64, v.z as f64),
            angvel_rad_s: Vector3::new(w.x as f64, w.y as f64, w.z as f64),
        }
    }

    /// The true slope (roll, pitch; rad) under the trunk as seen from heading `yaw_rad`.
    pub fn true_slope(&self, position_m: &Vector3<f64>, yaw_rad: f64) -> (f64, f64) {
        plane_roll_pitch(&self.terrain.normal_at(position_m.x, position_m.y), yaw_rad)
    }

    /// Which feet press on the ground with more than `threshold_n` (N).
    pub fn foot_contacts(&self, threshold_n: f64) -> [bool; LEGS] {
        self.robot.foot_forces_n(&self.physics, self.ground, self.dt_s).map(|f| f > threshold_n)
    }

    /// True when the trunk presses on the ground.
    pub fn body_touches_ground(&self) -> bool {
        self.robot.body_force_n(&self.physics, self.ground, self.dt_s) > 0.0
    }

    /// The largest loop-closure gap of any leg (m).
    pub fn max_loop_gap_m(&self) -> f64 {
        self.robot.max_loop_gap_m(&self.physics)
    }
}

/// An angle wrapped into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI { w + 2.0 * std::f64::consts::PI } else { w }
}
