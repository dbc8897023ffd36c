//! spotdog: train a slope-adaptive trot gait for the Spot Dog five-bar quadruped.
//!
//! The pieces, in data-flow order: [`config`] (the robot and every setting as TOML),
//! [`kinematics`] (five-bar FK and IK), [`gait`] (trot phase and semi-elliptical foot
//! trajectories shaped by the 12-D action), [`sim`] (the rapier world: terrain, robot,
//! servos, sensors), [`estimate`] (attitude filter and slope estimate), [`env`](mod@env)
//! (observation, reward, termination), [`policy`] (the linear policy and its file),
//! [`ars`] (Augmented Random Search), [`train`] (curriculum, checkpoints, logs) and
//! [`eval`] (metrics and controllers), [`select`] (choosing the policy to ship from a run's
//! history).

pub mod ars;
pub mod cluster;
pub mod config;
pub mod env;
pub mod estimate;
pub mod eval;
pub mod export;
pub mod gait;
pub mod grid;
pub mod io;
pub mod kinematics;
pub mod onboard;
pub mod pid;
pub mod plot;
pub mod policy;
pub mod replay;
pub mod report;
pub mod rundir;
pub mod select;
pub mod sim;
pub mod sweep;
pub mod train;
