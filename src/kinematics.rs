//! Five-bar leg kinematics (paper §II, eqs. 1–14): pure geometry, no physics.
//!
//! # The leg
//!
//! Each leg is a planar, symmetric five-bar linkage in the body's sagittal plane. In the
//! leg frame the x axis points forward (the body's walking direction) and z points up
//! (the paper's y); angles are measured from +x towards +z, in radians.
//!
//! ```text
//!        A(0,0) o====l====o F(l,0)        hip servos: θ1 drives AB, θ2 drives FE
//!              /            \
//!          l1 /              \ l1
//!            B o              o E
//!               \            /
//!             l2 \          / l2
//!                 \        /
//!                  `--o---'  C  (knee: BC and EC meet here)
//!                      \
//!                    l3 \        BC extended beyond C by l3
//!                        o D     foot
//! ```
//!
//! Branch ("elbows out", the standing pose's configuration): B lies behind the line A→D
//! and E ahead of the line F→C, so the knee C lies below the line B→E. This is the `+`
//! sign of eq. 8 and the `−` sign of eq. 13; every function here stays on that branch.
//!
//! The seed's typos are corrected (see `design.md`): l_t = l2 + l3 (branch 1 is AB and
//! BD), eq. 13 uses atan2(y_n, x_n) like eq. 8, and θ_l in eq. 9 is θ1.

use std::fmt;

/// Configurations closer than this to a singular one (|sin| of a transmission angle) are
/// refused by [`FiveBar::inverse`], so that FK(IK(p)) = p holds to round-off everywhere
/// IK succeeds. sin = 1e-4 is about 0.006°.
pub const SINGULAR_SIN: f64 = 1e-4;

/// A point in a leg's plane (m), relative to hip joint A: x forward, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point2 {
    /// Forward coordinate (m).
    pub x_m: f64,
    /// Upward coordinate (m).
    pub z_m: f64,
}

impl Point2 {
    /// A point from its coordinates (m).
    pub const fn new(x_m: f64, z_m: f64) -> Self {
        Self { x_m, z_m }
    }
    fn sub(self, o: Self) -> Self {
        Self::new(self.x_m - o.x_m, self.z_m - o.z_m)
    }
    fn add(self, o: Self) -> Self {
        Self::new(self.x_m + o.x_m, self.z_m + o.z_m)
    }
    fn scale(self, k: f64) -> Self {
        Self::new(self.x_m * k, self.z_m * k)
    }
    /// Euclidean norm (m).
    pub fn norm(self) -> f64 {
        self.x_m.hypot(self.z_m)
    }
    /// Distance to another point (m).
    pub fn dist(self, o: Self) -> f64 {
        self.sub(o).norm()
    }
    fn angle(self) -> f64 {
        self.z_m.atan2(self.x_m)
    }
    fn polar(r: f64, angle_rad: f64) -> Self {
        Self::new(r * angle_rad.cos(), r * angle_rad.sin())
    }
    /// z-component of the 2-D cross product: > 0 when `o` lies to the left of `self`.
    fn cross(self, o: Self) -> f64 {
        self.x_m * o.z_m - self.z_m * o.x_m
    }
}

/// The two servo angles of a leg (rad, from the leg's +x axis towards +z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles {
    /// Angle of crank AB at servo A (rad).
    pub theta1_rad: f64,
    /// Angle of crank FE at servo F (rad).
    pub theta2_rad: f64,
}

/// Every joint of an assembled leg, as forward kinematics finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegPose {
    /// The servo angles this pose was assembled from.
    pub joints: JointAngles,
    /// Angle of link EC, from E towards C (rad).
    pub theta3_rad: f64,
    /// Angle of link BC (and BD), from B towards C (rad).
    pub theta4_rad: f64,
    /// Hip joint A (the origin).
    pub a: Point2,
    /// Hip joint F, at (l, 0).
    pub f: Point2,
    /// Elbow B, end of crank AB.
    pub b: Point2,
    /// Elbow E, end of crank FE.
    pub e: Point2,
    /// Knee C, where BC and EC meet.
    pub c: Point2,
    /// Foot D.
    pub d: Point2,
}

impl LegPose {
    /// True when the pose is on the documented branch: B behind the line A→D, E ahead of
    /// the line F→C, the knee below B→E, and no transmission angle within
    /// [`SINGULAR_SIN`] of singular. Exactly these poses are what [`FiveBar::inverse`]
    /// returns.
    pub fn on_branch(&self) -> bool {
        self.d.sub(self.a).cross(self.b.sub(self.a)) < 0.0
            && self.c.sub(self.f).cross(self.e.sub(self.f)) > 0.0
            && self.e.sub(self.b).cross(self.c.sub(self.b)) < 0.0
            && self.conditioning() >= SINGULAR_SIN
    }

    /// The smallest |sin| of the three transmission angles (at B between AB and BD, at E
    /// between FE and EC, at C between BC and EC): 1 is perfectly conditioned, 0 singular.
    pub fn conditioning(&self) -> f64 {
        let at_b = self.b.sub(self.a).cross(self.d.sub(self.b)) / (self.b.dist(self.a) * self.d.dist(self.b));
        let at_e = self.e.sub(self.f).cross(self.c.sub(self.e)) / (self.e.dist(self.f) * self.c.dist(self.e));
        let at_c = self.c.sub(self.b).cross(self.c.sub(self.e)) / (self.c.dist(self.b) * self.c.dist(self.e));
        at_b.abs().min(at_e.abs()).min(at_c.abs())
    }
}

/// Why a kinematic query has no answer.
#[derive(Debug, Clone, PartialEq)]
pub enum KinematicsError {
    /// A link length is not a positive finite number.
    BadLength {
        /// Which length (`l`, `l1`, `l2` or `l3`).
        name: &'static str,
        /// The value given (m).
        value_m: f64,
    },
    /// The two cranks are so far apart that the couplers can never meet.
    CannotClose {
        /// Hip spacing l (m).
        l_m: f64,
        /// The largest hip spacing that can still close, 2(l1 + l2) (m).
        max_m: f64,
    },
    /// The foot target is outside the leg's workspace on the documented branch.
    Unreachable {
        /// The target.
        target: Point2,
        /// What failed.
        reason: &'static str,
    },
    /// The servo angles do not assemble into a closed loop on the documented branch.
    CannotAssemble {
        /// The servo angles.
        joints: JointAngles,
    },
    /// An input was NaN or infinite.
    NotFinite,
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadLength { name, value_m } => {
                write!(f, "five-bar length {name} = {value_m} m: must be a positive finite number")
            }
            Self::CannotClose { l_m, max_m } => {
                write!(f, "five-bar cannot close: hip spacing l = {l_m} m must be below 2(l1 + l2) = {max_m} m")
            }
            Self::Unreachable { target, reason } => {
                write!(f, "foot target (x {:.4} m, z {:.4} m) is unreachable: {reason}", target.x_m, target.z_m)
            }
            Self::CannotAssemble { joints } => write!(
                f,
                "servo angles θ1 = {:.4} rad, θ2 = {:.4} rad do not close the five-bar on its branch",
                joints.theta1_rad, joints.theta2_rad
            ),
            Self::NotFinite => write!(f, "kinematics input is NaN or infinite"),
        }
    }
}

impl std::error::Error for KinematicsError {}

/// The link lengths of a five-bar leg (m); see the module docs for the drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveBar {
    l_m: f64,
    l1_m: f64,
    l2_m: f64,
    l3_m: f64,
}

impl FiveBar {
    /// A five-bar with hip spacing `l_m` (AF), cranks `l1_m` (AB = FE), couplers `l2_m`
    /// (BC = CE) and foot extension `l3_m` (CD). All must be positive and finite, and the
    /// loop must be able to close (l < 2(l1 + l2)).
    pub fn new(l_m: f64, l1_m: f64, l2_m: f64, l3_m: f64) -> Result<Self, KinematicsError> {
        for (name, value_m) in [("l", l_m), ("l1", l1_m), ("l2", l2_m), ("l3", l3_m)] {
            if !(value_m.is_finite() && value_m > 0.0) {
                return Err(KinematicsError::BadLength { name, value_m });
            }
        }
        let max_m = 2.0 * (l1_m + l2_m);
        if l_m >= max_m {
            return Err(KinematicsError::CannotClose { l_m, max_m });
        }
        Ok(Self { l_m, l1_m, l2_m, l3_m })
    }

    /// Hip spacing AF (m).
    pub fn l_m(&self) -> f64 {
        self.l_m
    }
    /// Crank length AB = FE (m).
    pub fn l1_m(&self) -> f64 {
        self.l1_m
    }
    /// Coupler length BC = CE (m).
    pub fn l2_m(&self) -> f64 {
        self.l2_m
    }
    /// Foot extension CD (m).
    pub fn l3_m(&self) -> f64 {
        self.l3_m
    }
    /// Length of the straight link BD, l_t = l2 + l3 (m).
    pub fn lt_m(&self) -> f64 {
        self.l2_m + self.l3_m
    }

    /// Forward kinematics: servo angles → the whole assembled leg (knee below B→E).
    ///
    /// Geometrically the same as eqs. 3–6: C is the intersection of the circles of radius
    /// l2 about B and E (eq. 4), taken on the branch's side, and D = B + l_t·(C − B)/l2.
    pub fn forward(&self, joints: JointAngles) -> Result<LegPose, KinematicsError> {
        let JointAngles { theta1_rad, theta2_rad } = joints;
        if !(theta1_rad.is_finite() && theta2_rad.is_finite()) {
            return Err(KinematicsError::NotFinite);
        }
        let a = Point2::new(0.0, 0.0);
        let f = Point2::new(self.l_m, 0.0);
        let b = Point2::polar(self.l1_m, theta1_rad);
        let e = f.add(Point2::polar(self.l1_m, theta2_rad));
        let be = e.sub(b);
        let d_be = be.norm();
        let half = 0.5 * d_be;
        if !(d_be > 1e-12 && half < self.l2_m) {
            return Err(KinematicsError::CannotAssemble { joints });
        }
        let h = (self.l2_m * self.l2_m - half * half).sqrt();
        let u = be.scale(1.0 / d_be);
        // Right-hand perpendicular of B→E: the knee hangs below the elbows.
        let right = Point2::new(u.z_m, -u.x_m);
        let c = b.add(u.scale(half)).add(right.scale(h));
        let theta4_rad = c.sub(b).angle();
        let theta3_rad = c.sub(e).angle();
        let d = b.add(Point2::polar(self.lt_m(), theta4_rad));
        Ok(LegPose { joints, theta3_rad, theta4_rad, a, f, b, e, c, d })
    }

    /// Inverse kinematics (eqs. 7–14, typos corrected): foot target → servo angles on the
    /// documented branch. Targets outside the workspace, or within [`SINGULAR_SIN`] of a
    /// singular configuration, are refused; the result never contains NaN.
    pub fn inverse(&self, target: Point2) -> Result<JointAngles, KinematicsError> {
        Ok(self.inverse_pose(target)?.joints)
    }

    /// Like [`FiveBar::inverse`], but returns the whole pose (every joint position).
    pub fn inverse_pose(&self, target: Point2) -> Result<LegPose, KinematicsError> {
        let Point2 { x_m: x, z_m: y } = target;
        if !(x.is_finite() && y.is_finite()) {
            return Err(KinematicsError::NotFinite);
        }
        let (l, l1, l2, l3, lt) = (self.l_m, self.l1_m, self.l2_m, self.l3_m, self.lt_m());
        let unreachable = |reason| Err(KinematicsError::Unreachable { target, reason });

        // Branch 1, A-B-D (eqs. 7–9).
        let a1 = 2.0 * x * lt;
        let b1 = 2.0 * y * lt;
        let c1 = l1 * l1 - lt * lt - x * x - y * y;
        let r1 = a1.hypot(b1);
        if r1 < 1e-15 {
            return unreachable("the foot is on the hip axis");
        }
        let cos4 = -c1 / r1;
        if !(-1.0..=1.0).contains(&cos4) {
            return unreachable("outside the reach of crank AB and link BD");
        }
        let theta4_rad = y.atan2(x) + cos4.acos();
        let theta1_rad = (y - lt * theta4_rad.sin()).atan2(x - lt * theta4_rad.cos());

        // Branch 2, F-E-C (eqs. 10–14).
        let xc = x - l3 * theta4_rad.cos();
        let yc = y - l3 * theta4_rad.sin();
        let xn = xc - l;
        let yn = yc;
        let m = 2.0 * xn * l2;
        let n = 2.0 * yn * l2;
        let p = l1 * l1 - l2 * l2 - xn * xn - yn * yn;
        let r2 = m.hypot(n);
        if r2 < 1e-15 {
            return unreachable("the knee is on hip axis F");
        }
        let cos3 = -p / r2;
        if !(-1.0..=1.0).contains(&cos3) {
            return unreachable("outside the reach of crank FE and link EC");
        }
        let theta3_rad = yn.atan2(xn) - cos3.acos();
        let theta2_rad = (yn - l2 * theta3_rad.sin()).atan2(xn - l2 * theta3_rad.cos());

        let a = Point2::new(0.0, 0.0);
        let f = Point2::new(l, 0.0);
        let pose = LegPose {
            joints: JointAngles { theta1_rad, theta2_rad },
            theta3_rad,
            theta4_rad,
            a,
            f,
            b: Point2::polar(l1, theta1_rad),
            e: f.add(Point2::polar(l1, theta2_rad)),
            c: Point2::new(xc, yc),
            d: target,
        };
        // The knee must hang below B→E (forward kinematics' branch), and no loop may be
        // (nearly) singular, or FK would not return this target.
        let knee_side = pose.e.sub(pose.b).cross(pose.c.sub(pose.b));
        if knee_side >= 0.0 {
            return unreachable("the knee would fold above the elbows (other branch)");
        }
        if pose.conditioning() < SINGULAR_SIN {
            return unreachable("too close to a singular configuration");
        }
        Ok(pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> FiveBar {
        FiveBar::new(0.02, 0.05, 0.10, 0.03).unwrap()
    }

    #[test]
    fn lengths_are_validated() {
        assert!(matches!(FiveBar::new(0.0, 0.05, 0.1, 0.03), Err(KinematicsError::BadLength { name: "l", .. })));
        assert!(matches!(FiveBar::new(0.02, f64::NAN, 0.1, 0.03), Err(KinematicsError::BadLength { name: "l1", .. })));
        assert!(matches!(FiveBar::new(0.5, 0.05, 0.1, 0.03), Err(KinematicsError::CannotClose { .. })));
    }

    #[test]
    fn standing_foot_below_hips_round_trips() {
        let leg = leg();
        let p = Point2::new(0.01, -0.12);
        let pose = leg.inverse_pose(p).unwrap();
        // Elbows out: B behind A, E ahead of F.
        assert!(pose.b.x_m < 0.0 && pose.e.x_m > leg.l_m());
        assert!(pose.c.z_m < pose.b.z_m.min(pose.e.z_m));
        let fk = leg.forward(pose.joints).unwrap();
        assert!(fk.d.dist(p) < 1e-12);
        assert!(fk.c.dist(pose.c) < 1e-12);
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let leg = leg();
        assert_eq!(leg.inverse(Point2::new(f64::NAN, -0.1)), Err(KinematicsError::NotFinite));
        assert_eq!(
            leg.forward(JointAngles { theta1_rad: f64::INFINITY, theta2_rad: 0.0 }),
            Err(KinematicsError::NotFinite)
        );
    }
}
