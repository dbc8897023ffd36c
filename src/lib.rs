//! spotdog: train a slope-adaptive trot gait for the Spot Dog five-bar quadruped.
//!
//! The pieces, in data-flow order: [`config`] (the robot and every setting as TOML),
//! [`kinematics`] (five-bar FK and IK), [`gait`] (trot phase and semi-elliptical foot
//! trajectories shaped by the 12-D action).

pub mod config;
pub mod gait;
pub mod kinematics;
