//! Five-bar kinematics: round trips over the whole workspace, agreement with an
//! independent solution of the loop-closure equations (paper eq. 1), refusal of
//! unreachable targets, and the default robot's poses inside the workspace.

use std::f64::consts::PI;

use proptest::prelude::*;
use spotdog::config::RobotConfig;
use spotdog::gait;
use spotdog::kinematics::{FiveBar, JointAngles, Point2};

fn leg() -> FiveBar {
    RobotConfig::default_robot().five_bar().unwrap()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

#[test]
fn fk_of_ik_is_identity_on_a_dense_grid() {
    let leg = leg();
    let mut reachable = 0;
    let mut worst = 0.0f64;
    // 1 mm grid over a box that contains the whole workspace (reach ≤ l1 + l2 + l3 = 0.18 m).
    for iz in 0..=400 {
        for ix in 0..=400 {
            let p = Point2::new(-0.2 + ix as f64 * 1e-3, -0.2 + iz as f64 * 1e-3);
            let Ok(pose) = leg.inverse_pose(p) else { continue };
            assert!(pose.on_branch(), "IK left the branch at {p:?}");
            let fk = leg.forward(pose.joints).unwrap_or_else(|e| panic!("FK failed at {p:?}: {e}"));
            worst = worst.max(fk.d.dist(p));
            reachable += 1;
        }
    }
    assert!(worst < 1e-9, "worst FK(IK(p)) error {worst} m");
    // The workspace is a sizeable region (thousands of square millimetres), not a sliver.
    assert!(reachable > 5_000, "only {reachable} grid points reachable");
}

#[test]
fn ik_of_fk_is_identity_on_the_branch() {
    let leg = leg();
    let mut on_branch = 0;
    let n = 360;
    for i in 0..n {
        for j in 0..n {
            let q = JointAngles {
                theta1_rad: -PI + 2.0 * PI * i as f64 / n as f64,
                theta2_rad: -PI + 2.0 * PI * j as f64 / n as f64,
            };
            let Ok(pose) = leg.forward(q) else { continue };
            if !pose.on_branch() {
                continue;
            }
            on_branch += 1;
            let back = leg.inverse(pose.d).unwrap_or_else(|e| panic!("IK refused FK's foot {:?}: {e}", pose.d));
            let err = angle_diff(back.theta1_rad, q.theta1_rad).max(angle_diff(back.theta2_rad, q.theta2_rad));
            assert!(err < 1e-8, "IK(FK(θ)) off by {err} rad at {q:?}");
        }
    }
    assert!(on_branch > 2_000, "only {on_branch} joint grid points on the branch");
}

/// Solves eq. (1) for θ3, θ4 by Newton's method, walking from the standing pose to `q`
/// in small steps so the solution stays on the standing pose's branch.
fn newton_theta34(leg: &FiveBar, start: (JointAngles, f64, f64), q: JointAngles) -> (f64, f64) {
    let (l, l1, l2) = (leg.l_m(), leg.l1_m(), leg.l2_m());
    let (q0, mut t3, mut t4) = start;
    let steps = 50;
    for k in 1..=steps {
        let s = k as f64 / steps as f64;
        let t1 = q0.theta1_rad + s * (q.theta1_rad - q0.theta1_rad);
        let t2 = q0.theta2_rad + s * (q.theta2_rad - q0.theta2_rad);
        for _ in 0..50 {
            // f = E + l2·dir(θ3) − B − l2·dir(θ4) = 0
            let f1 = l + l1 * t2.cos() + l2 * t3.cos() - l1 * t1.cos() - l2 * t4.cos();
            let f2 = l1 * t2.sin() + l2 * t3.sin() - l1 * t1.sin() - l2 * t4.sin();
            let (j11, j12) = (-l2 * t3.sin(), l2 * t4.sin());
            let (j21, j22) = (l2 * t3.cos(), -l2 * t4.cos());
            let det = j11 * j22 - j12 * j21;
            t3 -= (j22 * f1 - j12 * f2) / det;
            t4 -= (-j21 * f1 + j11 * f2) / det;
            if f1.abs().max(f2.abs()) < 1e-15 {
                break;
            }
        }
    }
    (t3, t4)
}

#[test]
fn fk_agrees_with_newton_on_the_loop_closure_equations() {
    let robot = RobotConfig::default_robot();
    let leg = leg();
    let stand = leg.inverse_pose(robot.stance_foot()).unwrap();
    let start = (stand.joints, stand.theta3_rad, stand.theta4_rad);
    let mut checked = 0;
    // Joint angles of every foot position of the gait envelope and around it.
    for iz in 0..=12 {
        for ix in 0..=16 {
            let p = Point2::new(-0.07 + 0.01 * ix as f64, -0.16 + 0.007 * iz as f64);
            let Ok(pose) = leg.inverse_pose(p) else { continue };
            if pose.conditioning() < 0.2 {
                continue; // continuation through near-singular poses is not what is tested
            }
            let (t3, t4) = newton_theta34(&leg, start, pose.joints);
            let fk = leg.forward(pose.joints).unwrap();
            assert!(angle_diff(t3, fk.theta3_rad) < 1e-9, "θ3: newton {t3}, fk {} at {p:?}", fk.theta3_rad);
            assert!(angle_diff(t4, fk.theta4_rad) < 1e-9, "θ4: newton {t4}, fk {} at {p:?}", fk.theta4_rad);
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} poses checked");
}

#[test]
fn points_just_outside_the_workspace_are_refused() {
    let leg = leg();
    let centre = RobotConfig::default_robot().stance_foot();
    for k in 0..360 {
        let dir = (k as f64).to_radians();
        let at = |r: f64| Point2::new(centre.x_m + r * dir.cos(), centre.z_m + r * dir.sin());
        // Bisect for the workspace boundary along this ray.
        let (mut inside, mut outside) = (0.0, 0.3);
        assert!(leg.inverse(at(inside)).is_ok());
        assert!(leg.inverse(at(outside)).is_err(), "0.3 m from the stance is reachable");
        while outside - inside > 1e-10 {
            let mid = 0.5 * (inside + outside);
            if leg.inverse(at(mid)).is_ok() { inside = mid } else { outside = mid }
        }
        assert!(leg.inverse(at(inside + 1e-6)).is_err(), "1 µm outside the boundary at {dir} rad was accepted");
        let p = at(inside - 1e-7);
        if let Ok(q) = leg.inverse(p) {
            let d = leg.forward(q).unwrap().d;
            assert!(d.dist(p) < 1e-9, "boundary round trip error {} m", d.dist(p));
        }
    }
    // Beyond full extension, on the hip axis, and inside the folded radius.
    let reach = leg.l1_m() + leg.lt_m();
    assert!(leg.inverse(Point2::new(0.0, -reach - 1e-6)).is_err());
    assert!(leg.inverse(Point2::new(0.0, 0.0)).is_err());
    assert!(leg.inverse(Point2::new(0.0, -(leg.lt_m() - leg.l1_m()) + 1e-4)).is_err());
}

#[test]
fn default_standing_pose_and_gait_envelope_are_inside_with_margin() {
    let robot = RobotConfig::default_robot();
    let leg = leg();
    let min_sin = robot.gait.min_transmission_deg.to_radians().sin();
    let stand = leg.inverse_pose(robot.stance_foot()).unwrap();
    assert!(stand.conditioning() > min_sin, "standing conditioning {}", stand.conditioning());
    gait::check_envelope(&leg, robot.stance_foot(), &robot.gait).unwrap();
    // The margin is real: the envelope grown by 5 mm all round still stays reachable.
    let mut grown = robot.gait.clone();
    grown.x_shift_m.min -= 0.005;
    grown.x_shift_m.max += 0.005;
    grown.z_shift_m.min -= 0.005;
    grown.clearance_m += 0.005;
    grown.min_transmission_deg = 1.0;
    gait::check_envelope(&leg, robot.stance_foot(), &grown).unwrap();
}

proptest! {
    #[test]
    fn ik_never_returns_nan(x in -1.0f64..1.0, z in -1.0f64..1.0) {
        if let Ok(q) = leg().inverse(Point2::new(x, z)) {
            prop_assert!(q.theta1_rad.is_finite() && q.theta2_rad.is_finite());
        }
    }

    #[test]
    fn fk_never_returns_nan(t1 in -10.0f64..10.0, t2 in -10.0f64..10.0) {
        if let Ok(p) = leg().forward(JointAngles { theta1_rad: t1, theta2_rad: t2 }) {
            prop_assert!(p.d.x_m.is_finite() && p.d.z_m.is_finite());
        }
    }
}
