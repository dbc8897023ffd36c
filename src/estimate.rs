//! State estimation from the robot's own sensors: a Mahony attitude filter (gyro +
//! accelerometer) and the support-plane slope from the feet in contact.

use nalgebra::{UnitQuaternion, Vector3};

use crate::config::EstimatorConfig;
use crate::gait::LEGS;
use crate::sim::sensors::ImuReading;
use crate::sim::{Euler, plane_roll_pitch};

/// Mahony's complementary filter on SO(3): integrates the gyro and pulls the estimated
/// gravity direction towards the accelerometer's, with a PI correction whose integral
/// learns the gyro bias. Accelerometer samples whose magnitude is outside g·(1 ± band)
/// are ignored (the trunk is accelerating hard, they do not show gravity).
///
/// The error term uses the specific force scaled by 1/g rather than normalised: it is
/// then linear in the measurement, so the gait's periodic accelerations (which average to
/// zero over a cycle but are correlated between the vertical and forward axes) average
/// out instead of biasing the tilt, as they would through a normalisation.
#[derive(Debug, Clone)]
pub struct AttitudeFilter {
    q: UnitQuaternion<f64>,
    integral: Vector3<f64>,
    kp: f64,
    ki: f64,
    band: f64,
    gravity_mps2: f64,
}

impl AttitudeFilter {
    /// A filter levelled on the first accelerometer sample `accel_mps2`, yaw 0.
    pub fn new(cfg: &EstimatorConfig, gravity_mps2: f64, accel_mps2: &Vector3<f64>) -> Self {
        let a = accel_mps2;
        let roll = a.y.atan2(a.z);
        let pitch = (-a.x).atan2((a.y * a.y + a.z * a.z).sqrt());
        Self {
            q: UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
            integral: Vector3::zeros(),
            kp: cfg.mahony_kp,
            ki: cfg.mahony_ki,
            band: cfg.accel_trust_band,
            gravity_mps2,
        }
    }

    /// One update with an IMU sample over `dt_s`. `motion_accel_mps2` is the trunk's own
    /// acceleration in the trunk frame as far as it is known (from leg odometry; zero if
    /// not): it is taken off the specific force so that what remains is gravity.
    pub fn update(&mut self, imu: &ImuReading, motion_accel_mps2: &Vector3<f64>, dt_s: f64) {
        let mut omega = imu.gyro_rad_s;
        let a = imu.accel_mps2 - motion_accel_mps2;
        let norm = a.norm();
        if (norm - self.gravity_mps2).abs() <= self.band * self.gravity_mps2 && norm > 0.0 {
            let measured_up = a / self.gravity_mps2;
            let estimated_up = self.q.inverse() * Vector3::z();
            let error = measured_up.cross(&estimated_up);
            self.integral += self.ki * error * dt_s;
            omega += self.kp * error + self.integral;
        } else {
            omega += self.integral;
        }
        self.q *= UnitQuaternion::from_scaled_axis(omega * dt_s);
    }

    /// The estimated orientation.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        self.q
    }

    /// The estimated roll, pitch and yaw.
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.q)
    }
}

/// Leg odometry: the trunk's velocity from the feet in stance, which do not move on the
/// ground, so in the trunk frame v = −(ṗ + ω × p) for each stance foot at p. Its rate of
/// change (plus ω × v) is the trunk's own acceleration, which the attitude filter takes
/// off the accelerometer.
#[derive(Debug, Clone)]
pub struct LegOdometry {
    prev_feet: Option<[Vector3<f64>; LEGS]>,
    prev_contacts: [bool; LEGS],
    velocity: Vector3<f64>,
    time_constant_s: f64,
}

impl LegOdometry {
    /// Odometry whose velocity estimate is low-pass filtered with `time_constant_s`.
    pub fn new(time_constant_s: f64) -> Self {
        Self { prev_feet: None, prev_contacts: [false; LEGS], velocity: Vector3::zeros(), time_constant_s }
    }

    /// One update over `dt_s` with the feet in the trunk frame (from the encoders), the
    /// contact flags and the gyro; returns the trunk's acceleration in its own frame
    /// (m/s²).
    pub fn update(
        &mut self,
        feet_body_m: &[Vector3<f64>; LEGS],
        contacts: &[bool; LEGS],
        gyro_rad_s: &Vector3<f64>,
        dt_s: f64,
    ) -> Vector3<f64> {
        let before = self.velocity;
        if let Some(prev) = self.prev_feet {
            let mut sum = Vector3::zeros();
            let mut n = 0;
            for i in 0..LEGS {
                if contacts[i] && self.prev_contacts[i] {
                    let foot_vel = (feet_body_m[i] - prev[i]) / dt_s;
                    sum -= foot_vel + gyro_rad_s.cross(&feet_body_m[i]);
                    n += 1;
                }
            }
            if n > 0 {
                let measured = sum / n as f64;
                let k = dt_s / (self.time_constant_s + dt_s);
                self.velocity += k * (measured - self.velocity);
            }
        }
        self.prev_feet = Some(*feet_body_m);
        self.prev_contacts = *contacts;
        (self.velocity - before) / dt_s + gyro_rad_s.cross(&self.velocity)
    }

    /// The trunk's estimated velocity in its own frame (m/s).
    pub fn velocity(&self) -> Vector3<f64> {
        self.velocity
    }
}

/// The support-plane slope from the feet (the method of the reference implementation):
/// whenever both feet of a diagonal pair are in contact, the vector between them —
/// positions from forward kinematics of the encoders, turned by the estimated roll and
/// pitch into the heading frame — is a line on the ground. The plane's normal is the
/// cross product of the latest FL→RR and FR→RL diagonals; its roll and pitch are
/// low-pass filtered.
#[derive(Debug, Clone)]
pub struct SlopeEstimator {
    diagonals: [Option<Vector3<f64>>; 2],
    roll_rad: f64,
    pitch_rad: f64,
    time_constant_s: f64,
    initialised: bool,
}

impl SlopeEstimator {
    /// An estimator that knows nothing yet (slope 0 until both diagonals are seen).
    pub fn new(cfg: &EstimatorConfig) -> Self {
        Self {
            diagonals: [None, None],
            roll_rad: 0.0,
            pitch_rad: 0.0,
            time_constant_s: cfg.slope_time_constant_s,
            initialised: false,
        }
    }

    /// One update over `dt_s`: `feet_body_m` are the foot centres in the trunk frame (from
    /// the encoders), `contacts` the contact flags, `attitude` the estimated attitude.
    pub fn update(&mut self, feet_body_m: &[Vector3<f64>; LEGS], contacts: &[bool; LEGS], attitude: Euler, dt_s: f64) {
        let tilt = UnitQuaternion::from_euler_angles(attitude.roll_rad, attitude.pitch_rad, 0.0);
        // Legs: 0 FL, 1 FR, 2 RL, 3 RR.
        for (k, (from, to)) in [(0, 3), (1, 2)].into_iter().enumerate() {
            if contacts[from] && contacts[to] {
                self.diagonals[k] = Some(tilt * (feet_body_m[to] - feet_body_m[from]));
            }
        }
        let [Some(d1), Some(d2)] = self.diagonals else { return };
        let mut n = d2.cross(&d1);
        if n.z < 0.0 {
            n = -n;
        }
        let norm = n.norm();
        if norm.is_nan() || norm <= 1e-9 {
            return;
        }
        let (roll, pitch) = plane_roll_pitch(&(n / norm), 0.0);
        if !self.initialised || self.time_constant_s <= 0.0 {
            self.roll_rad = roll;
            self.pitch_rad = pitch;
            self.initialised = true;
        } else {
            let k = dt_s / (self.time_constant_s + dt_s);
            self.roll_rad += k * (roll - self.roll_rad);
            self.pitch_rad += k * (pitch - self.pitch_rad);
        }
    }

    /// The estimated slope (roll, pitch; rad) in the heading frame.
    pub fn slope(&self) -> (f64, f64) {
        (self.roll_rad, self.pitch_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SimConfig;

    #[test]
    fn filter_levels_on_gravity_and_follows_a_tilt() {
        let cfg = SimConfig::default_sim().estimator;
        let g = 9.81;
        // Body pitched nose-up by 10° (pitch −10° in our convention): gravity seen in body.
        let truth = UnitQuaternion::from_euler_angles(0.05, -10f64.to_radians(), 0.0);
        let accel = truth.inverse() * Vector3::new(0.0, 0.0, g);
        let mut f = AttitudeFilter::new(&cfg, g, &Vector3::new(0.0, 0.0, g));
        // 80 s: many time constants of the (slow, 1/kp) correction.
        for _ in 0..20_000 {
            f.update(&ImuReading { gyro_rad_s: Vector3::zeros(), accel_mps2: accel }, &Vector3::zeros(), 0.004);
        }
        let e = f.euler();
        assert!((e.pitch_rad + 10f64.to_radians()).abs() < 1e-3, "pitch {}", e.pitch_rad);
        assert!((e.roll_rad - 0.05).abs() < 1e-3, "roll {}", e.roll_rad);
    }

    #[test]
    fn slope_from_four_feet_on_a_tilted_plane() {
        let cfg = SimConfig::default_sim().estimator;
        let mut s = SlopeEstimator::new(&cfg);
        // Feet on a plane pitched up 8° ahead (body level): z = tan(8°)·x.
        let t = 8f64.to_radians().tan();
        let feet =
            [(0.1, 0.07), (0.1, -0.07), (-0.1, 0.07), (-0.1, -0.07)].map(|(x, y)| Vector3::new(x, y, -0.12 + t * x));
        s.update(&feet, &[true; 4], Euler::default(), 0.004);
        let (roll, pitch) = s.slope();
        assert!(roll.abs() < 1e-12);
        assert!((pitch + 8f64.to_radians()).abs() < 1e-12, "pitch {pitch}");
    }
}
