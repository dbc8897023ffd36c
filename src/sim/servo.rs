//! What a hobby servo does between the controller's target and its motor, beyond the
//! ideal position servo: it reads a pulse only at its frame rate and holds the target in
//! between, ignores a change inside its dead band, moves after a latency, has play
//! (backlash) at the horn, and weakens and slows as the battery sags under the current
//! of all eight servos. Every effect is a parameter of the robot file's `[servo]`; with
//! all of them off the robot has no [`HobbyServo`] and the servos are exactly the ideal
//! ones.

use std::collections::VecDeque;

use crate::config::ServoConfig;
use crate::gait::LEGS;

/// One value per servo: per leg, (A, F).
pub type PerServo = [[f64; 2]; LEGS];

/// The state of the eight hobby servos.
#[derive(Debug, Clone)]
pub struct HobbyServo {
    /// Time between two pulse frames read (s; 0: every step).
    frame_s: f64,
    /// Time since the last frame was read (s).
    since_frame_s: f64,
    /// Dead band (rad).
    deadband_rad: f64,
    /// The target each servo holds (joint coordinates, rad).
    held: PerServo,
    /// The held targets of the last steps, oldest first: the latency line.
    line: VecDeque<PerServo>,
    /// Half the backlash (rad).
    half_play_rad: f64,
    /// Supply: internal resistance (Ω), rated voltage (V), A per N·m.
    supply: (f64, f64, f64),
    /// The joint coordinates of the previous step (rad), for the joints' rates.
    last_q: Option<PerServo>,
    /// The supply's factor on torque and speed this step (1 = rated).
    scale: f64,
}

/// How one servo's motor is driven this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Motor target (joint coordinate, rad).
    pub target_rad: f64,
    /// Motor target rate (rad/s).
    pub rate_rad_s: f64,
    /// Whether the motor acts (false: the joint is inside the play, free).
    pub engaged: bool,
}

impl HobbyServo {
    /// The hobby servos of `cfg` for physics steps of `dt_s`, or `None` when every effect
    /// is off (the ideal servo).
    pub fn new(cfg: &ServoConfig, dt_s: f64) -> Option<Self> {
        if cfg.is_ideal() {
            return None;
        }
        let frame_s = if cfg.pulse_hz > 0.0 { 1.0 / cfg.pulse_hz } else { 0.0 };
        let delay = (cfg.latency_s / dt_s).round() as usize;
        Some(Self {
            frame_s,
            since_frame_s: frame_s,
            deadband_rad: cfg.deadband_rad(),
            held: [[0.0; 2]; LEGS],
            line: std::iter::repeat_n([[0.0; 2]; LEGS], delay).collect(),
            half_play_rad: cfg.backlash_deg.to_radians() / 2.0,
            supply: (cfg.supply_ohm, cfg.supply_v(), cfg.amps_per_nm()),
            last_q: None,
            scale: 1.0,
        })
    }

    /// The target each servo moves to in the step of `dt_s` starting now, given the
    /// controller's targets `cmd` (joint coordinates): the last frame read, outside the
    /// dead band, as it was a latency ago.
    pub fn target(&mut self, cmd: &PerServo, dt_s: f64) -> PerServo {
        let read = self.since_frame_s >= self.frame_s - 1e-9;
        if read {
            self.since_frame_s = (self.since_frame_s - self.frame_s).clamp(0.0, self.frame_s);
            for (held, cmd) in self.held.iter_mut().zip(cmd) {
                for (h, c) in held.iter_mut().zip(cmd) {
                    if (*c - *h).abs() > self.deadband_rad {
                        *h = *c;
                    }
                }
            }
        }
        self.since_frame_s += dt_s;
        self.line.push_back(self.held);
        self.line.pop_front().unwrap_or(self.held)
    }

    /// The supply's factor on the servos' torque and speed this step (1 = rated).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// How each motor is driven, given the servos' set-points (the gear outputs) and
    /// their rates, and the joints' coordinates `q` now (rad): through the play at the
    /// horn, the motor pushes only from its edges. Also takes the step's torques, gain
    /// `kp`, damping `kd` and limit `max_torque_nm` into the supply for the next step.
    pub fn drive(
        &mut self,
        setpoint: &PerServo,
        rate: &PerServo,
        q: &PerServo,
        dt_s: f64,
        (kp, kd, max_torque_nm): (f64, f64, f64),
    ) -> [[Drive; 2]; LEGS] {
        let last = self.last_q.unwrap_or(*q);
        self.last_q = Some(*q);
        let mut torque_sum_nm = 0.0;
        let drives = std::array::from_fn(|i| {
            std::array::from_fn(|k| {
                let (m, qn, qd) = (setpoint[i][k], q[i][k], (q[i][k] - last[i][k]) / dt_s);
                let p = self.half_play_rad;
                let d = if qn < m - p {
                    Drive { target_rad: m - p, rate_rad_s: rate[i][k], engaged: true }
                } else if qn > m + p {
                    Drive { target_rad: m + p, rate_rad_s: rate[i][k], engaged: true }
                } else if p > 0.0 {
                    Drive { target_rad: qn, rate_rad_s: qd, engaged: false }
                } else {
                    Drive { target_rad: m, rate_rad_s: rate[i][k], engaged: true }
                };
                if d.engaged {
                    let tau = kp * (d.target_rad - qn) + kd * (d.rate_rad_s - qd);
                    torque_sum_nm += tau.abs().min(max_torque_nm);
                }
                d
            })
        });
        let (ohm, volts, amps_per_nm) = self.supply;
        self.scale = ((volts - ohm * amps_per_nm * torque_sum_nm) / volts).clamp(0.2, 1.0);
        drives
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo(f: impl FnOnce(&mut ServoConfig)) -> ServoConfig {
        let mut c = ServoConfig {
            kp_nm_per_rad: 10.0,
            kd_nms_per_rad: 0.25,
            max_torque_nm: 1.5,
            max_speed_rad_s: 6.5,
            armature_kgm2: 0.005,
            pulse_hz: 0.0,
            deadband_us: 0.0,
            pulse_us_per_rad: None,
            latency_s: 0.0,
            backlash_deg: 0.0,
            supply_ohm: 0.0,
            supply_v: None,
            amps_per_nm: None,
        };
        f(&mut c);
        c
    }

    fn step(cmd: f64) -> PerServo {
        [[cmd; 2]; LEGS]
    }

    #[test]
    fn an_ideal_servo_has_no_hobby_state() {
        assert!(HobbyServo::new(&servo(|_| {}), 0.004).is_none());
    }

    #[test]
    fn a_50_hz_servo_holds_each_pulse_for_20_ms_and_moves_a_latency_later() {
        let mut h = HobbyServo::new(&servo(|c| (c.pulse_hz, c.latency_s) = (50.0, 0.008)), 0.004).unwrap();
        // The command ramps by 0.01 rad per 4 ms step.
        let seen: Vec<f64> = (0..12).map(|n| h.target(&step(0.01 * n as f64), 0.004)[0][0]).collect();
        // Read at steps 0, 5, 10 (every 20 ms), seen two steps (8 ms) later.
        let want = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05, 0.05, 0.05, 0.05, 0.05];
        for (s, w) in seen.iter().zip(want) {
            assert!((s - w).abs() < 1e-12, "{seen:?}");
        }
    }

    #[test]
    fn the_dead_band_ignores_small_changes() {
        // 4 µs at 2000/π µs/rad is 6.3 mrad.
        let mut h = HobbyServo::new(&servo(|c| c.deadband_us = 4.0), 0.004).unwrap();
        assert_eq!(h.target(&step(0.005), 0.004)[1][1], 0.0);
        assert_eq!(h.target(&step(0.007), 0.004)[1][1], 0.007);
        assert_eq!(h.target(&step(0.002), 0.004)[1][1], 0.007);
    }

    #[test]
    fn inside_the_play_the_joint_is_free_and_outside_it_is_pushed_from_the_edge() {
        let mut h = HobbyServo::new(&servo(|c| c.backlash_deg = 1.0), 0.004).unwrap();
        let p = 0.5_f64.to_radians();
        let gains = (10.0, 0.25, 1.5);
        let d = h.drive(&step(0.1), &step(0.0), &step(0.1 + 0.5 * p), 0.004, gains);
        assert!(!d[0][0].engaged);
        let d = h.drive(&step(0.1), &step(0.0), &step(0.1 - 2.0 * p), 0.004, gains);
        assert!(d[2][1].engaged && (d[2][1].target_rad - (0.1 - p)).abs() < 1e-12);
    }

    #[test]
    fn a_sagging_supply_weakens_the_servos_under_load() {
        let mut h = HobbyServo::new(&servo(|c| c.supply_ohm = 0.3), 0.004).unwrap();
        assert_eq!(h.scale(), 1.0);
        // Every servo at its 1.5 N·m limit: 12 N·m × 2 A/(N·m) × 0.3 Ω = 7.2 V of sag on 6 V.
        h.drive(&step(1.0), &step(0.0), &step(0.0), 0.004, (10.0, 0.25, 1.5));
        assert!((h.scale() - 0.2).abs() < 1e-12, "{}", h.scale());
        // Unloaded, it recovers.
        h.drive(&step(0.0), &step(0.0), &step(0.0), 0.004, (10.0, 0.25, 1.5));
        assert_eq!(h.scale(), 1.0);
    }
}
