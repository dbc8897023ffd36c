//! The trot generator: continuous targets, constant stance speed, the nominal gait at
//! zero action, diagonal pairs, and safe mapping of any raw action.

use proptest::prelude::*;
use spotdog::config::RobotConfig;
use spotdog::gait::{ACTION_DIM, ActionMap, GaitError, TrotGenerator};
use spotdog::kinematics::Point2;

const DT_S: f64 = 1.0 / 250.0;
const SUBSTEPS: usize = 5;

fn robot() -> RobotConfig {
    RobotConfig::default_robot()
}

fn max_jump(a: &[Point2; 4], b: &[Point2; 4]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.dist(*q)).fold(0.0, f64::max)
}

#[test]
fn targets_are_continuous_across_phase_boundaries() {
    let r = robot();
    let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
    let nominal_l = r.gait.step_length_m.nominal;
    // Peak swing speed of the nominal gait: π/T_swing·max(L/2, h), T_swing = (1 − β)/f.
    let swing_s = (1.0 - r.gait.duty_factor) / r.gait.frequency_hz;
    let v_peak = std::f64::consts::PI / swing_s * (0.5 * nominal_l).max(r.gait.clearance_m);
    // The generator starts from standing and ramps the step length up (soft start):
    // look at the steady gait, one second after the step-length ramp.
    for _ in 0..((1.0 + r.gait.start_ramp_s) / DT_S) as usize {
        tg.advance(DT_S);
    }
    assert_eq!(tg.current_params().step_length_m, [nominal_l; 4], "the soft start did not finish in 1 s");
    let mut prev = tg.foot_targets();
    let mut worst = 0.0f64;
    for _ in 0..(10.0 / DT_S) as usize {
        let next = tg.advance(DT_S);
        worst = worst.max(max_jump(&prev, &next));
        prev = next;
    }
    assert!(worst <= v_peak * DT_S * 1.0001, "jump {worst} m > {} m", v_peak * DT_S);
    assert!(worst > 0.5 * v_peak * DT_S, "the feet barely move: {worst} m per step");
}

#[test]
fn targets_are_continuous_across_action_changes() {
    let r = robot();
    let map = ActionMap::new(&r.gait);
    let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
    let bound = TrotGenerator::max_target_speed_mps(&r.gait) * DT_S;
    let mut prev = tg.foot_targets();
    let mut worst = 0.0f64;
    // Bang-bang actions: every control period a new extreme (±1 and beyond) per component.
    let mut state = 12345u64;
    for _ in 0..2_000 {
        let raw: [f64; ACTION_DIM] = std::array::from_fn(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            if (state >> 33) & 1 == 0 { -3.0 } else { 3.0 }
        });
        tg.set_params(map.map(&raw).unwrap());
        for _ in 0..SUBSTEPS {
            let next = tg.advance(DT_S);
            worst = worst.max(max_jump(&prev, &next));
            prev = next;
        }
    }
    assert!(worst <= bound + 1e-12, "jump {worst} m exceeds the documented bound {bound} m per step");
    // The bound is one physics step of motion: about 5 mm at 3 Hz and 250 Hz for this robot.
    assert!(bound < 6e-3, "bound {bound} m");
}

#[test]
fn soft_start_begins_at_the_standing_pose() {
    let r = robot();
    let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
    for foot in tg.foot_targets() {
        assert!(foot.dist(r.stance_foot()) < 1e-12, "the first target is not the standing foot");
    }
    let first = tg.advance(DT_S);
    for foot in first {
        assert!(foot.dist(r.stance_foot()) < TrotGenerator::max_target_speed_mps(&r.gait) * DT_S);
    }
}

#[test]
fn start_ramp_grows_the_step_length_linearly() {
    let r = robot();
    let ramp_s = 1.0;
    let (mut gait, mut full) = (r.gait.clone(), r.gait.clone());
    gait.start_ramp_s = ramp_s;
    full.start_ramp_s = 0.0;
    let mut ramped = TrotGenerator::new(&gait, r.stance_foot());
    let mut direct = TrotGenerator::new(&full, r.stance_foot());
    let bound = TrotGenerator::max_target_speed_mps(&gait) * DT_S;
    let mut prev = ramped.foot_targets();
    let steps = (2.0 * ramp_s / DT_S) as usize;
    let half_l = 0.5 * r.gait.step_length_m.nominal;
    for k in 1..=steps {
        let t_s = k as f64 * DT_S;
        let (a, b) = (ramped.advance(DT_S), direct.advance(DT_S));
        let factor = ramped.start_factor();
        assert!((factor - (t_s / ramp_s).min(1.0)).abs() < 1e-9, "factor {factor} at {t_s} s");
        assert!(max_jump(&prev, &a) <= bound + 1e-12, "the ramp jumps at {t_s} s");
        prev = a;
        for (p, q) in a.iter().zip(&b) {
            // Same phase and height; only the fore-aft reach is scaled down.
            assert!((p.z_m - q.z_m).abs() < 1e-12, "the ramp changed the swing height at {t_s} s");
            let reach = (p.x_m - r.stance_foot().x_m).abs();
            assert!(reach <= factor * half_l + 1e-12, "reach {reach} m > {factor} x {half_l} m at {t_s} s");
        }
        if t_s > ramp_s + DT_S {
            assert_eq!(a, b, "the ramp is still on at {t_s} s");
        }
    }
    assert_eq!(TrotGenerator::new(&full, r.stance_foot()).start_factor(), 1.0, "no ramp: full steps at once");
}

#[test]
fn stance_moves_back_at_constant_speed() {
    let r = robot();
    let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
    for _ in 0..((1.0 + r.gait.start_ramp_s) / DT_S) as usize {
        tg.advance(DT_S);
    }
    let l = r.gait.step_length_m.nominal;
    let expected = r.gait.frequency_hz * l / r.gait.duty_factor * DT_S;
    let mut checked = 0;
    let mut prev = tg.foot_targets();
    let mut prev_phase = tg.phase();
    for _ in 0..1_000 {
        let next = tg.advance(DT_S);
        let phase = tg.phase();
        // FL (offset 0) is in stance for phase in [1 − β, 1): compare steps wholly inside.
        if prev_phase >= 1.0 - r.gait.duty_factor && phase > prev_phase {
            let dx = prev[0].x_m - next[0].x_m;
            assert!((dx - expected).abs() < 1e-12, "stance step {dx} m, expected {expected} m");
            assert!((next[0].z_m - r.stance_foot().z_m).abs() < 1e-12, "stance leaves the chord");
            checked += 1;
        }
        prev = next;
        prev_phase = phase;
    }
    assert!(checked > 400, "only {checked} stance steps seen");
}

#[test]
fn zero_action_gives_the_nominal_gait() {
    let r = robot();
    let map = ActionMap::new(&r.gait);
    let p = map.map(&[0.0; ACTION_DIM]).unwrap();
    assert_eq!(p, map.nominal());
    assert_eq!(p.step_length_m, [r.gait.step_length_m.nominal; 4]);
    assert_eq!(p.x_shift_m, [r.gait.x_shift_m.nominal; 4]);
    assert_eq!(p.z_shift_m, [r.gait.z_shift_m.nominal; 4]);
    // Commanding it changes nothing: the generator starts on the nominal gait.
    let mut a = TrotGenerator::new(&r.gait, r.stance_foot());
    let mut b = a.clone();
    b.set_params(p);
    for _ in 0..500 {
        assert_eq!(a.advance(DT_S), b.advance(DT_S));
    }
}

#[test]
fn diagonal_pairs_move_together_half_a_cycle_apart() {
    let r = robot();
    let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
    // A step that divides half a cycle exactly.
    let dt_s = 0.5 / r.gait.frequency_hz / 125.0;
    let half_cycle = 125;
    let ramp_steps = (r.gait.start_ramp_s / dt_s).ceil() as usize;
    let mut history = Vec::new();
    for _ in 0..(ramp_steps + 800) {
        let t = tg.advance(dt_s);
        assert_eq!(t[0], t[3], "FL and RR differ");
        assert_eq!(t[1], t[2], "FR and RL differ");
        history.push(t);
    }
    // After the soft start (rate limit and step-length ramp), FR repeats FL half a cycle later.
    for k in (ramp_steps + half_cycle + 250)..history.len() {
        assert!(history[k][1].dist(history[k - half_cycle][0]) < 1e-9, "FR is not FL half a cycle later");
    }
    // The swing really lifts the foot by the clearance.
    let top = history.iter().map(|t| t[0].z_m).fold(f64::MIN, f64::max);
    assert!((top - r.stance_foot().z_m - r.gait.clearance_m).abs() < 1e-4);
}

#[test]
fn nan_action_is_a_named_error() {
    let r = robot();
    let mut raw = [0.0; ACTION_DIM];
    raw[9] = f64::NAN;
    let err = ActionMap::new(&r.gait).map(&raw).unwrap_err();
    assert_eq!(err, GaitError::NaNAction { index: 9, name: "z_shift_FR".into() });
    assert!(err.to_string().contains("z_shift_FR"));
}

fn raw_component() -> impl Strategy<Value = f64> {
    prop_oneof![
        -2.0f64..2.0,
        Just(1e6),
        Just(-1e6),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::NAN),
        Just(f64::MAX),
    ]
}

proptest! {
    #[test]
    fn any_action_gives_reachable_targets_or_a_clear_error(
        raws in proptest::collection::vec(proptest::array::uniform12(raw_component()), 1..6)
    ) {
        let r = robot();
        let leg = r.five_bar().unwrap();
        let map = ActionMap::new(&r.gait);
        let mut tg = TrotGenerator::new(&r.gait, r.stance_foot());
        for raw in &raws {
            match map.map(raw) {
                Ok(p) => {
                    for i in 0..4 {
                        prop_assert!((r.gait.step_length_m.min..=r.gait.step_length_m.max).contains(&p.step_length_m[i]));
                        prop_assert!((r.gait.x_shift_m.min..=r.gait.x_shift_m.max).contains(&p.x_shift_m[i]));
                        prop_assert!((r.gait.z_shift_m.min..=r.gait.z_shift_m.max).contains(&p.z_shift_m[i]));
                    }
                    tg.set_params(p);
                }
                Err(e) => {
                    prop_assert!(raw.iter().any(|a| a.is_nan()));
                    let is_nan_error = matches!(e, GaitError::NaNAction { .. });
                    prop_assert!(is_nan_error, "unexpected error {}", e);
                }
            }
            for _ in 0..37 {
                tg.advance(DT_S);
                let q = tg.servo_targets(&leg);
                prop_assert!(q.is_ok(), "servo targets failed: {:?}", q.clone().err());
                for j in q.unwrap() {
                    prop_assert!(j.theta1_rad.is_finite() && j.theta2_rad.is_finite());
                }
            }
        }
    }
}
