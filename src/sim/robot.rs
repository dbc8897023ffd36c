//! The Spot Dog robot in rapier: a trunk and four closed five-bar legs with position servos.
//!
//! # Layout (measured fastest among faithful ones; see `design.md`)
//!
//! * The trunk is a plain rigid body.
//! * Each leg is its own multibody: the root is the hip block (the two servos), fixed to
//!   the trunk by an impulse joint; revolute joints A and F (the servos, with armature)
//!   carry the cranks AB and FE; revolute joints B and E carry the long link BD (the foot
//!   at D) and the coupler EC.
//! * Each loop is closed at the knee C by an impulse joint between BD and EC that locks
//!   only the two in-plane translations (the tree already keeps both links in the plane,
//!   so more rows would be redundant).
//! * Only the feet and the trunk collide, and only with the ground.
//!
//! Every link's rigid-body frame has its origin at the link's centre and its local x axis
//! along the link, so joint anchors are (±length/2, 0, 0).

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use crate::config::{RobotConfig, SimConfig};
use crate::gait::LEGS;
use crate::kinematics::{FiveBar, JointAngles, LegPose, Point2};
use crate::sim::servo::{HobbyServo, PerServo};
use crate::sim::terrain::pose_from;

/// Collision group of the ground.
pub const GROUND_GROUP: Group = Group::GROUP_1;
/// Collision group of the robot's colliders.
pub const ROBOT_GROUP: Group = Group::GROUP_2;

/// Width used for the links' rotational inertia about their own axis (m).
const LINK_WIDTH_M: f64 = 0.01;
/// Edge of the cube used for a hip block's inertia (m).
const HIP_BLOCK_M: f64 = 0.035;

/// Handles of one leg.
#[derive(Debug, Clone)]
pub struct LegHandles {
    /// Hip block (multibody root).
    pub hip: RigidBodyHandle,
    /// Crank AB, driven by servo A.
    pub crank_a: RigidBodyHandle,
    /// Crank FE, driven by servo F.
    pub crank_f: RigidBodyHandle,
    /// Long link BD with the foot.
    pub lower: RigidBodyHandle,
    /// Coupler EC.
    pub coupler: RigidBodyHandle,
    /// The foot's collider.
    pub foot: ColliderHandle,
    /// Servo joint A.
    pub joint_a: MultibodyJointHandle,
    /// Servo joint F.
    pub joint_f: MultibodyJointHandle,
    /// Knee C in BD's local frame.
    c_on_lower: Vector,
    /// Knee C in EC's local frame.
    c_on_coupler: Vector,
    /// Foot D in BD's local frame.
    d_on_lower: Vector,
}

/// The robot inside a rapier world.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The trunk.
    pub body: RigidBodyHandle,
    /// The trunk's collider.
    pub body_collider: ColliderHandle,
    /// The legs in the order FL, FR, RL, RR.
    pub legs: [LegHandles; LEGS],
    leg: FiveBar,
    /// Servo angles of the standing pose: the zero of every servo joint's coordinate.
    stand: JointAngles,
    /// Servo set-points after the speed limit, relative to the standing angles (rad),
    /// per leg (θ1, θ2): the servo joints' coordinates.
    setpoint: [[f64; 2]; LEGS],
    max_speed_rad_s: f64,
    kp: f32,
    kd: f32,
    max_torque: f32,
    /// The hobby-servo effects, when any is on ([`crate::sim::servo`]).
    hobby: Option<HobbyServo>,
}

/// Position of hip servo A of leg `i` in the trunk frame (m): the midpoint of the leg's
/// two hip servos sits at (±hip_x_m, ±hip_y_m, hip_z_m), so A is l/2 behind it.
pub fn hip_a_in_body(robot: &RobotConfig, i: usize) -> Vector3<f64> {
    let front = if i < 2 { 1.0 } else { -1.0 };
    let left = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
    Vector3::new(front * robot.body.hip_x_m - 0.5 * robot.leg.l_m, left * robot.body.hip_y_m, robot.body.hip_z_m)
}

/// A point of leg `i`'s plane (leg frame) in the trunk frame (m).
pub fn leg_point_in_body(robot: &RobotConfig, i: usize, p: Point2) -> Vector3<f64> {
    hip_a_in_body(robot, i) + Vector3::new(p.x_m, 0.0, p.z_m)
}

/// Rotation of a link lying at `angle_rad` in the leg plane (from +x towards +z).
fn link_rotation(angle_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&-Vector3::y_axis(), angle_rad)
}

/// The joint frame's rotation: its x axis along −y (the leg plane's normal, so positive
/// joint angles turn +x towards +z), y along +x and z along +z.
fn joint_axes() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2)
}

fn v32(v: Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn rod_mass(mass_kg: f64, length_m: f64) -> MassProperties {
    let perp = mass_kg * (length_m * length_m + LINK_WIDTH_M * LINK_WIDTH_M) / 12.0;
    let axial = mass_kg * LINK_WIDTH_M * LINK_WIDTH_M / 6.0;
    MassProperties::new(Vector::ZERO, mass_kg as f32, Vector::new(axial as f32, perp as f32, perp as f32))
}

fn box_mass(mass_kg: f64, x: f64, y: f64, z: f64) -> MassProperties {
    let k = mass_kg / 12.0;
    MassProperties::new(
        Vector::ZERO,
        mass_kg as f32,
        Vector::new((k * (y * y + z * z)) as f32, (k * (x * x + z * z)) as f32, (k * (x * x + y * y)) as f32),
    )
}

/// A link placed in the trunk frame: centre, rotation, and its length.
struct LinkPlacement {
    centre: Vector3<f64>,
    rot: UnitQuaternion<f64>,
    length_m: f64,
}

impl LinkPlacement {
    fn between(a: Vector3<f64>, b: Vector3<f64>, angle_rad: f64) -> Self {
        Self { centre: 0.5 * (a + b), rot: link_rotation(angle_rad), length_m: (b - a).norm() }
    }
    /// A point given in the trunk frame, in this link's local frame.
    fn local(&self, p: Vector3<f64>) -> Vector {
        v32(self.rot.inverse() * (p - self.centre))
    }
    /// The joint frame at trunk-frame point `p`, in this link's local frame.
    fn joint_frame(&self, p: Vector3<f64>) -> Pose {
        let rot = self.rot.inverse() * joint_axes();
        pose_from(self.rot.inverse() * (p - self.centre), rot)
    }
}

impl Robot {
    /// Builds the robot in its standing pose with its trunk at `spawn` (world pose of the
    /// trunk centre). Colliders get friction `friction`.
    pub fn build(
        world: &mut PhysicsWorld,
        robot: &RobotConfig,
        sim: &SimConfig,
        spawn: (Vector3<f64>, UnitQuaternion<f64>),
    ) -> Result<Self, crate::kinematics::KinematicsError> {
        let leg = robot.five_bar()?;
        let stand_pose = leg.inverse_pose(robot.stance_foot())?;
        let (spawn_t, spawn_r) = spawn;
        let to_world = |p: Vector3<f64>, r: UnitQuaternion<f64>| pose_from(spawn_t + spawn_r * p, spawn_r * r);
        let robot_groups = InteractionGroups::new(ROBOT_GROUP, GROUND_GROUP, InteractionTestMode::And);
        let friction = sim.terrain.friction as f32;

        let b = &robot.body;
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_world(Vector3::zeros(), UnitQuaternion::identity()))
                .additional_mass_properties(box_mass(b.mass_kg, b.length_m, b.width_m, b.height_m))
                .can_sleep(false),
        );
        let body_collider = world.insert_collider(
            ColliderBuilder::cuboid((b.length_m / 2.0) as f32, (b.width_m / 2.0) as f32, (b.height_m / 2.0) as f32)
                .density(0.0)
                .friction(friction)
                .collision_groups(robot_groups),
            Some(body),
        );

        let site = LegSite {
            robot,
            sim,
            leg: &leg,
            pose: &stand_pose,
            to_world: &to_world,
            body,
            groups: robot_groups,
            friction,
        };
        let legs = std::array::from_fn(|i| site.build(world, i));
        let s = &robot.servo;
        let stand = stand_pose.joints;
        let out = Self {
            body,
            body_collider,
            legs,
            leg,
            stand,
            setpoint: [[0.0; 2]; LEGS],
            max_speed_rad_s: s.max_speed_rad_s,
            kp: s.kp_nm_per_rad as f32,
            kd: s.kd_nms_per_rad as f32,
            max_torque: s.max_torque_nm as f32,
            hobby: HobbyServo::new(s, sim.dt_s()),
        };
        out.apply_setpoints(world, [[0.0; 2]; LEGS]);
        Ok(out)
    }

    /// The five-bar geometry.
    pub fn five_bar(&self) -> &FiveBar {
        &self.leg
    }

    /// Servo angles of the standing pose (rad).
    pub fn stand_angles(&self) -> JointAngles {
        self.stand
    }

    /// Commands the servos for one physics step of `dt_s`: each set-point moves towards
    /// its target at no more than the servo's speed limit, and the motor holds it with
    /// the servo's gain, damping and torque limit. With hobby-servo effects, the target
    /// is the last pulse frame read, outside the dead band, a latency late; the supply
    /// scales speed and torque; the motor pushes the horn through its play.
    pub fn command(&mut self, world: &mut PhysicsWorld, targets: &[JointAngles; LEGS], dt_s: f64) {
        let zero = [self.stand.theta1_rad, self.stand.theta2_rad];
        // Angles from IK live in (−π, π]; the joint coordinate is relative to the standing
        // pose, so a target that crosses ±π stays continuous.
        let mut cmd: PerServo =
            targets.map(|t| [super::wrap_angle(t.theta1_rad - zero[0]), super::wrap_angle(t.theta2_rad - zero[1])]);
        let scale = self.hobby.as_ref().map_or(1.0, HobbyServo::scale);
        if let Some(h) = &mut self.hobby {
            cmd = h.target(&cmd, dt_s);
        }
        let max_step = self.max_speed_rad_s * scale * dt_s;
        let mut rates = [[0.0; 2]; LEGS];
        for (i, c) in cmd.iter().enumerate() {
            for (k, target) in c.iter().enumerate() {
                let step = (target - self.setpoint[i][k]).clamp(-max_step, max_step);
                self.setpoint[i][k] += step;
                rates[i][k] = step / dt_s;
            }
        }
        if self.hobby.is_some() {
            self.apply_hobby(world, &rates, scale, dt_s);
        } else {
            self.apply_setpoints(world, rates);
        }
    }

    fn apply_setpoints(&self, world: &mut PhysicsWorld, rates: [[f64; 2]; LEGS]) {
        for (i, leg) in self.legs.iter().enumerate() {
            for (k, handle) in [leg.joint_a, leg.joint_f].into_iter().enumerate() {
                if let Some((multibody, link_id)) = world.multibody_joints.get_mut(handle)
                    && let Some(link) = multibody.link_mut(link_id)
                {
                    let data = &mut link.joint.data;
                    let target = self.setpoint[i][k] as f32;
                    data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
                    data.set_motor(JointAxis::AngX, target, rates[i][k] as f32, self.kp, self.kd);
                    data.set_motor_max_force(JointAxis::AngX, self.max_torque);
                }
            }
        }
    }

    /// The motors through the hobby servos' play, with the supply's torque.
    fn apply_hobby(&mut self, world: &mut PhysicsWorld, rates: &PerServo, scale: f64, dt_s: f64) {
        let zero = [self.stand.theta1_rad, self.stand.theta2_rad];
        let q: PerServo =
            self.joint_angles(world).map(|a| [a.theta1_rad - zero[0], a.theta2_rad - zero[1]].map(super::wrap_angle));
        let max_torque = self.max_torque as f64 * scale;
        let gains = (self.kp as f64, self.kd as f64, max_torque);
        let Some(h) = &mut self.hobby else { return };
        let drives = h.drive(&self.setpoint, rates, &q, dt_s, gains);
        for (leg, d) in self.legs.iter().zip(drives) {
            for (handle, d) in [leg.joint_a, leg.joint_f].into_iter().zip(d) {
                if let Some((multibody, link_id)) = world.multibody_joints.get_mut(handle)
                    && let Some(link) = multibody.link_mut(link_id)
                {
                    let data = &mut link.joint.data;
                    let (kp, kd) = if d.engaged { (self.kp, self.kd) } else { (0.0, 0.0) };
                    data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
                    data.set_motor(JointAxis::AngX, d.target_rad as f32, d.rate_rad_s as f32, kp, kd);
                    data.set_motor_max_force(JointAxis::AngX, max_torque as f32);
                }
            }
        }
    }

    /// The servo angles the encoders see (rad, exact), per leg, within π of the standing
    /// angles.
    pub fn joint_angles(&self, world: &PhysicsWorld) -> [JointAngles; LEGS] {
        std::array::from_fn(|i| {
            let leg = &self.legs[i];
            let hip = world.bodies[leg.hip].rotation();
            let angle = |h: RigidBodyHandle, zero: f64| {
                let dir = (hip.inverse() * *world.bodies[h].rotation()) * Vector::X;
                zero + super::wrap_angle((dir.z as f64).atan2(dir.x as f64) - zero)
            };
            JointAngles {
                theta1_rad: angle(leg.crank_a, self.stand.theta1_rad),
                theta2_rad: angle(leg.crank_f, self.stand.theta2_rad),
            }
        })
    }

    /// The largest distance between the two halves of any knee joint (m): how far the
    /// closed loops are from closed.
    pub fn max_loop_gap_m(&self, world: &PhysicsWorld) -> f64 {
        self.legs
            .iter()
            .map(|leg| {
                let c1 = world.bodies[leg.lower].position().transform_point(leg.c_on_lower);
                let c2 = world.bodies[leg.coupler].position().transform_point(leg.c_on_coupler);
                (c1 - c2).length() as f64
            })
            .fold(0.0, f64::max)
    }

    /// World position of every foot centre (m).
    pub fn foot_positions(&self, world: &PhysicsWorld) -> [Vector3<f64>; LEGS] {
        std::array::from_fn(|i| {
            let leg = &self.legs[i];
            let p = world.bodies[leg.lower].position().transform_point(leg.d_on_lower);
            Vector3::new(p.x as f64, p.y as f64, p.z as f64)
        })
    }

    /// The normal force of the ground collider `ground` on every foot during the last
    /// physics step of `dt_s` (N): what a foot switch senses.
    pub fn foot_forces_n(&self, world: &PhysicsWorld, ground: ColliderHandle, dt_s: f64) -> [f64; LEGS] {
        std::array::from_fn(|i| contact_force_n(world, self.legs[i].foot, ground, dt_s))
    }

    /// The contact force between the trunk and the ground in the last step of `dt_s` (N).
    pub fn body_force_n(&self, world: &PhysicsWorld, ground: ColliderHandle, dt_s: f64) -> f64 {
        contact_force_n(world, self.body_collider, ground, dt_s)
    }
}

fn contact_force_n(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle, dt_s: f64) -> f64 {
    world.narrow_phase.contact_pair(a, b).map_or(0.0, |p| p.total_impulse_magnitude() as f64 / dt_s)
}

/// What every leg is built from: the robot, its standing pose, where the trunk is.
struct LegSite<'a> {
    robot: &'a RobotConfig,
    sim: &'a SimConfig,
    leg: &'a FiveBar,
    pose: &'a LegPose,
    to_world: &'a dyn Fn(Vector3<f64>, UnitQuaternion<f64>) -> Pose,
    body: RigidBodyHandle,
    groups: InteractionGroups,
    friction: f32,
}

/// Where each link of one leg lies in the standing pose (trunk frame).
struct LegPlaces {
    hip: LinkPlacement,
    crank_a: LinkPlacement,
    crank_f: LinkPlacement,
    lower: LinkPlacement,
    coupler: LinkPlacement,
    /// The joints A, F, B, E, C and the foot D (trunk frame).
    points: [Vector3<f64>; 6],
}

impl LegSite<'_> {
    fn places(&self, i: usize) -> LegPlaces {
        let pose = self.pose;
        let p = |q: Point2| leg_point_in_body(self.robot, i, q);
        let (a, f, b, e, c, d) = (p(pose.a), p(pose.f), p(pose.b), p(pose.e), p(pose.c), p(pose.d));
        LegPlaces {
            hip: LinkPlacement { centre: 0.5 * (a + f), rot: UnitQuaternion::identity(), length_m: self.leg.l_m() },
            crank_a: LinkPlacement::between(a, b, pose.joints.theta1_rad),
            crank_f: LinkPlacement::between(f, e, pose.joints.theta2_rad),
            lower: LinkPlacement::between(b, d, pose.theta4_rad),
            coupler: LinkPlacement::between(e, c, pose.theta3_rad),
            points: [a, f, b, e, c, d],
        }
    }

    /// Builds leg `i`: its five links, the foot, the weld to the trunk, the four tree
    /// joints, their settings and the loop closure at the knee, in that order.
    fn build(&self, world: &mut PhysicsWorld, i: usize) -> LegHandles {
        let pl = self.places(i);
        let [.., c, d] = pl.points;
        let l = &self.robot.leg;
        let mut add_body = |place: &LinkPlacement, mass: MassProperties| {
            world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose((self.to_world)(place.centre, place.rot))
                    .additional_mass_properties(mass)
                    .can_sleep(false),
            )
        };
        let hip = add_body(&pl.hip, box_mass(l.hip_mass_kg, HIP_BLOCK_M, HIP_BLOCK_M, HIP_BLOCK_M));
        let crank_a = add_body(&pl.crank_a, rod_mass(l.crank_mass_kg, pl.crank_a.length_m));
        let crank_f = add_body(&pl.crank_f, rod_mass(l.crank_mass_kg, pl.crank_f.length_m));
        let lower = add_body(&pl.lower, rod_mass(l.lower_link_mass_kg, pl.lower.length_m));
        let coupler = add_body(&pl.coupler, rod_mass(l.coupler_mass_kg, pl.coupler.length_m));
        let foot = world.insert_collider(
            ColliderBuilder::ball(l.foot_radius_m as f32)
                .translation(pl.lower.local(d))
                .density(0.0)
                .friction(self.friction)
                .collision_groups(self.groups),
            Some(lower),
        );
        // The hip block is welded to the trunk.
        let weld = GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES)
            .local_frame1(pose_from(pl.hip.centre, UnitQuaternion::identity()))
            .local_frame2(Pose::IDENTITY)
            .contacts_enabled(false);
        world.impulse_joints.insert(self.body, hip, weld, true);
        let [joint_a, joint_b, joint_f, joint_e] =
            self.tree_joints(world, &pl, [hip, crank_a, crank_f, lower, coupler]);
        self.joint_settings(world, [joint_a, joint_b, joint_f, joint_e]);
        // Close the loop at the knee: lock the two in-plane translations (frame y = +x,
        // frame z = +z of the leg plane).
        let closure = GenericJointBuilder::new(JointAxesMask::LIN_Y | JointAxesMask::LIN_Z)
            .local_frame1(pl.lower.joint_frame(c))
            .local_frame2(pl.coupler.joint_frame(c))
            .contacts_enabled(false);
        world.impulse_joints.insert(lower, coupler, closure, true);
        LegHandles {
            hip,
            crank_a,
            crank_f,
            lower,
            coupler,
            foot,
            joint_a,
            joint_f,
            c_on_lower: pl.lower.local(c),
            c_on_coupler: pl.coupler.local(c),
            d_on_lower: pl.lower.local(d),
        }
    }

    /// The leg's multibody tree: hip–A–crank–B–lower link and hip–F–crank–E–coupler.
    fn tree_joints(
        &self,
        world: &mut PhysicsWorld,
        pl: &LegPlaces,
        [hip, crank_a, crank_f, lower, coupler]: [RigidBodyHandle; 5],
    ) -> [MultibodyJointHandle; 4] {
        let [a, f, b, e, _, _] = pl.points;
        let revolute = |parent: &LinkPlacement, child: &LinkPlacement, at: Vector3<f64>| {
            GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(parent.joint_frame(at))
                .local_frame2(child.joint_frame(at))
                .contacts_enabled(false)
        };
        let mb = &mut world.multibody_joints;
        let joint_a = mb.insert(hip, crank_a, revolute(&pl.hip, &pl.crank_a, a), true);
        let joint_b = mb.insert(crank_a, lower, revolute(&pl.crank_a, &pl.lower, b), true);
        let joint_f = mb.insert(hip, crank_f, revolute(&pl.hip, &pl.crank_f, f), true);
        let joint_e = mb.insert(crank_f, coupler, revolute(&pl.crank_f, &pl.coupler, e), true);
        let handles = [joint_a, joint_b, joint_f, joint_e];
        let [Some(joint_a), Some(joint_b), Some(joint_f), Some(joint_e)] = handles else {
            // Inserting a tree of fresh bodies cannot fail; a failure is a bug.
            panic!("rapier refused a leg joint: {handles:?}");
        };
        [joint_a, joint_b, joint_f, joint_e]
    }

    /// Per-DoF settings: no drag on the free root, the servo armature on A and F, a little
    /// viscous friction on the passive joints B and E.
    fn joint_settings(
        &self,
        world: &mut PhysicsWorld,
        [joint_a, joint_b, joint_f, joint_e]: [MultibodyJointHandle; 4],
    ) {
        let mb = &mut world.multibody_joints;
        let servo = &self.robot.servo;
        if let Some((multibody, _)) = mb.get_mut(joint_a) {
            let ndofs = multibody.ndofs();
            for k in 0..6.min(ndofs) {
                multibody.damping_mut()[k] = 0.0;
            }
        }
        let passive = self.sim.physics.passive_joint_damping_nms_per_rad;
        for (handle, armature, damping) in [
            (joint_a, servo.armature_kgm2, 0.0),
            (joint_f, servo.armature_kgm2, 0.0),
            (joint_b, 0.0, passive),
            (joint_e, 0.0, passive),
        ] {
            if let Some((multibody, link_id)) = mb.get_mut(handle) {
                let dof = multibody.link(link_id).map(|l| l.assembly_id()).unwrap_or(0);
                multibody.armature_mut()[dof] = armature as f32;
                multibody.damping_mut()[dof] = damping as f32;
            }
        }
    }
}
