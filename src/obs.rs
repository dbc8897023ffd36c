//! The observation the policy sees (paper eq. 15): its size and its components' names
//! (the controller puts it together: [`crate::onboard::observation_of`]).

/// Dimension of the observation (paper eq. 15).
pub const OBS_DIM: usize = 11;

/// Names of the observation components, in order.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "roll_t-2",
    "pitch_t-2",
    "yaw_t-2",
    "roll_t-1",
    "pitch_t-1",
    "yaw_t-1",
    "roll_t",
    "pitch_t",
    "yaw_t",
    "slope_roll_t",
    "slope_pitch_t",
];
