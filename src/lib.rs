//! spotdog: train a slope-adaptive trot gait for the Spot Dog five-bar quadruped.
//!
//! The modules in layers, lowest first; each uses only modules before it
//! (`tests/layering.rs` holds the code to this order):
//!
//! - **foundation**: [`io`] (atomic writes, the stable hash), [`seeds`] (seed lists),
//!   [`cluster`] (jobs on threads or MPI ranks), [`rundir`] (the run directory and its
//!   log), [`plot`] (figures), [`obs`] (the observation's layout);
//! - **the robot and its world**: [`kinematics`] (five-bar FK and IK), [`gait`] (the
//!   trot phase and the semi-elliptical foot trajectories shaped by the 12-D action),
//!   [`steer`] (speed and yaw-rate commands, heading hold: each leg's stride),
//!   [`config`] (the robot, simulation and training settings as validated TOML), [`sim`]
//!   (the rapier world: terrain, robot, servos, sensors), [`estimate`] (attitude filter,
//!   leg odometry, slope estimate);
//! - **the controller**: [`policy`] (the linear policy and its file), [`onboard`] (the
//!   controller as the robot runs it: sensors in, servo targets out), [`env`](mod@env)
//!   (observation, reward, termination);
//! - **judging**: [`eval`] (controllers and metrics), [`pid`] (the PID baseline),
//!   [`grid`] (slope × heading × condition grids), [`claims`] (the paper's targets and
//!   the judgement of a policy against them);
//! - **learning**: [`ars`] (Augmented Random Search), [`train`] (curriculum, checkpoints,
//!   resume, the run's own choice of policy), [`select`] (choosing the policy to ship
//!   from a run), [`sweep`] (grids of whole runs);
//! - **output**: [`replay`] (the animated walk), [`web`] (the 3-D replay page and the
//!   live drive page), [`export`] (the controller as portable C), [`report`] (the
//!   paper's figures and claims, and a sweep's report).

pub mod ars;
pub mod claims;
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
pub mod obs;
pub mod onboard;
pub mod pid;
pub mod plot;
pub mod policy;
pub mod replay;
pub mod report;
pub mod rundir;
pub mod seeds;
pub mod select;
pub mod sim;
pub mod steer;
pub mod sweep;
pub mod train;
pub mod web;
