//! spotdog: train a slope-adaptive trot gait for the Spot Dog five-bar quadruped.
//!
//! The modules, lowest first (each uses only those before it):
//! [`io`] (atomic writes and the stable hash), [`obs`] (the observation's layout),
//! [`rundir`] (the run directory and its log), [`kinematics`] (five-bar FK and IK),
//! [`gait`] (its settings, the trot phase and the semi-elliptical foot trajectories
//! shaped by the 12-D action), [`config`] (the robot, the simulation and training
//! settings as validated TOML), [`sim`] (the rapier world: terrain, robot, servos,
//! sensors), [`estimate`] (attitude filter, leg odometry, slope estimate), [`cluster`]
//! (jobs on threads or MPI ranks), [`policy`] (the linear policy and its file),
//! [`onboard`] (the controller as the robot runs it: sensors in, servo targets out),
//! [`env`](mod@env) (observation, reward, termination), [`eval`] (controllers and
//! metrics), [`pid`] (the PID baseline), [`grid`] (slope × heading × condition grids),
//! [`ars`] (Augmented Random Search), [`train`] (curriculum, checkpoints, resume),
//! [`select`] (choosing the policy to ship), [`plot`] and [`replay`] (figures and the
//! animated walk), [`report`] (the paper's figures and claims), [`sweep`] (grids of whole
//! runs) and [`export`] (the controller as portable C).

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
pub mod sweep;
pub mod train;
