//! Sensors: an IMU at the trunk centre (gyro and accelerometer at the physics rate, white
//! noise and a per-episode bias) and quantised servo encoders.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::config::SensorConfig;
use crate::gait::LEGS;
use crate::kinematics::JointAngles;
use crate::sim::BodyState;

/// One IMU sample, in the trunk frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// Angular rate (rad/s).
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force (m/s²): +g up when at rest.
    pub accel_mps2: Vector3<f64>,
}

/// The IMU model. Its random stream is seeded, so an episode replays bit for bit.
#[derive(Debug, Clone)]
pub struct Imu {
    rng: ChaCha8Rng,
    gyro_noise: Normal<f64>,
    accel_noise: Normal<f64>,
    gyro_bias: Vector3<f64>,
    /// What the robot's calibration at rest took off every gyro reading (rad/s).
    gyro_offset: Vector3<f64>,
    accel_bias: Vector3<f64>,
    gravity_mps2: f64,
    prev_linvel: Option<Vector3<f64>>,
    encoder_resolution_rad: f64,
}

fn normal(std: f64) -> Normal<f64> {
    // Validated configs have finite std ≥ 0, for which `Normal::new` cannot fail.
    Normal::new(0.0, std).unwrap_or_else(|_| Normal::new(0.0, 0.0).unwrap_or_else(|_| unreachable!()))
}

impl Imu {
    /// An IMU with noise from `cfg`, biases drawn from `seed`.
    pub fn new(cfg: &SensorConfig, gravity_mps2: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let gb = normal(cfg.gyro_bias_rad_s);
        let ab = normal(cfg.accel_bias_mps2);
        let gyro_bias = Vector3::from_fn(|_, _| gb.sample(&mut rng));
        let accel_bias = Vector3::from_fn(|_, _| ab.sample(&mut rng));
        Self {
            rng,
            gyro_noise: normal(cfg.gyro_noise_rad_s),
            accel_noise: normal(cfg.accel_noise_mps2),
            gyro_bias,
            gyro_offset: Vector3::zeros(),
            accel_bias,
            gravity_mps2,
            prev_linvel: None,
            encoder_resolution_rad: cfg.encoder_resolution_rad,
        }
    }

    /// Samples the IMU after a physics step of `dt_s` that ended in `state`. The
    /// acceleration is the finite difference of the trunk velocity over the step (zero
    /// on the first sample).
    pub fn read(&mut self, state: &BodyState, dt_s: f64) -> ImuReading {
        let accel_world = match self.prev_linvel {
            Some(v) => (state.linvel_mps - v) / dt_s,
            None => Vector3::zeros(),
        };
        self.prev_linvel = Some(state.linvel_mps);
        let to_body = state.rotation.inverse();
        let specific = to_body * (accel_world + Vector3::new(0.0, 0.0, self.gravity_mps2));
        let gyro = to_body * state.angvel_rad_s;
        let (gn, an) = (self.gyro_noise, self.accel_noise);
        let rng = &mut self.rng;
        let gyro_noise = Vector3::from_fn(|_, _| gn.sample(rng));
        let accel_noise = Vector3::from_fn(|_, _| an.sample(rng));
        ImuReading {
            gyro_rad_s: gyro + self.gyro_bias + gyro_noise - self.gyro_offset,
            accel_mps2: specific + self.accel_bias + accel_noise,
        }
    }

    /// From now on, takes `offset_rad_s` off every gyro reading: what a robot's firmware
    /// does with the zero-rate offset it measured at rest ([`crate::env::Env::calibrate_gyro`]).
    pub fn set_gyro_offset(&mut self, offset_rad_s: Vector3<f64>) {
        self.gyro_offset = offset_rad_s;
    }

    /// What is taken off every gyro reading (rad/s; zero until [`Imu::set_gyro_offset`]).
    pub fn gyro_offset(&self) -> Vector3<f64> {
        self.gyro_offset
    }

    /// The encoders' view of the servo angles: quantised to the configured resolution.
    pub fn encoders(&self, exact: &[JointAngles; LEGS]) -> [JointAngles; LEGS] {
        let r = self.encoder_resolution_rad;
        let q = |a: f64| if r > 0.0 { (a / r).round() * r } else { a };
        exact.map(|j| JointAngles { theta1_rad: q(j.theta1_rad), theta2_rad: q(j.theta2_rad) })
    }
}
