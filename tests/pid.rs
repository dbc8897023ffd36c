//! The PID baseline's configuration and its sense of direction: it lowers the side and
//! the end of the body that are high, and steers back towards the heading.

use std::path::Path;

use spotdog::config;
use spotdog::eval::Controller;
use spotdog::pid::{Pid, PidConfig};

#[test]
fn default_gains_load_and_match_the_file() {
    let on_disk: PidConfig = config::load(Path::new("configs/pid.toml")).unwrap();
    assert_eq!(on_disk, PidConfig::builtin());
    let bad = std::fs::read_to_string("configs/pid.toml").unwrap().replacen("kp = 4.0", "kp = -4.0", 1);
    let err = config::from_toml_str::<PidConfig>(&bad, Path::new("pid.toml")).unwrap_err().to_string();
    assert!(err.contains("roll.kp") && err.contains("-4"), "{err}");
}

#[test]
fn corrections_have_the_right_signs() {
    let mut obs = [0.0; spotdog::obs::OBS_DIM];
    // Left side high (roll > 0): left legs shorter (z shift up), right legs longer.
    obs[6] = 0.05;
    let a = Pid::new(PidConfig::builtin()).act(&obs);
    assert!(a[8] > 0.0 && a[10] > 0.0 && a[9] < 0.0 && a[11] < 0.0, "{a:?}");
    // Nose low (pitch > 0): front legs longer (z shift down), rear legs shorter.
    let mut obs = [0.0; spotdog::obs::OBS_DIM];
    obs[7] = 0.05;
    let a = Pid::new(PidConfig::builtin()).act(&obs);
    assert!(a[8] < 0.0 && a[9] < 0.0 && a[10] > 0.0 && a[11] > 0.0, "{a:?}");
    // Lying parallel to the estimated slope is no error.
    let mut obs = [0.0; spotdog::obs::OBS_DIM];
    obs[7] = -0.19;
    obs[10] = -0.19;
    let a = Pid::new(PidConfig::builtin()).act(&obs);
    assert!(a[8..].iter().all(|v| v.abs() < 1e-12), "{a:?}");
    // Turned left (yaw > 0): longer steps on the left turn it back.
    let mut obs = [0.0; spotdog::obs::OBS_DIM];
    obs[8] = 0.1;
    let a = Pid::new(PidConfig::builtin()).act(&obs);
    assert!(a[0] > 0.0 && a[2] > 0.0 && a[1] < 0.0 && a[3] < 0.0, "{a:?}");
}
