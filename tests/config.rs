//! Loading and validating configuration files: the defaults load, and every kind of bad
//! value is refused with a message that names the file, the key, the value and the rule.

use std::path::Path;

use spotdog::config::{self, ConfigError, DEFAULT_ROBOT_TOML, RobotConfig};

fn robot_with(edit: impl Fn(&str) -> String) -> Result<RobotConfig, ConfigError> {
    config::from_toml_str(&edit(DEFAULT_ROBOT_TOML), Path::new("test-robot.toml"))
}

fn message(edit: impl Fn(&str) -> String) -> String {
    match robot_with(edit) {
        Ok(_) => panic!("the edited config was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn default_robot_file_loads_and_matches_the_embedded_copy() {
    let from_disk: RobotConfig = config::load(Path::new("configs/robot.toml")).unwrap();
    assert_eq!(from_disk, RobotConfig::default_robot());
    let h = from_disk.standing_height_m();
    assert!((0.10..0.16).contains(&h), "standing height {h} m");
}

#[test]
fn missing_file_names_the_path() {
    let err = config::load::<RobotConfig>(Path::new("no/such/robot.toml")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("no/such/robot.toml"), "{msg}");
    assert!(matches!(err, ConfigError::Io { .. }));
}

#[test]
fn unknown_key_is_refused_by_name() {
    let msg = message(|t| t.replace("l3_m = 0.03", "l3_m = 0.03\nl4_m = 0.01"));
    assert!(msg.contains("test-robot.toml") && msg.contains("l4_m"), "{msg}");
}

#[test]
fn wrong_type_is_refused() {
    let msg = message(|t| t.replace("mass_kg = 0.9", "mass_kg = \"heavy\""));
    assert!(msg.contains("mass_kg"), "{msg}");
}

#[test]
fn non_positive_length_names_key_value_and_rule() {
    let msg = message(|t| t.replace("l1_m = 0.05", "l1_m = -0.05"));
    assert!(msg.contains("`leg.l1_m` = -0.05") && msg.contains("positive"), "{msg}");
}

#[test]
fn five_bar_that_cannot_close_is_refused() {
    let msg = message(|t| t.replace("l_m = 0.02", "l_m = 0.4"));
    assert!(msg.contains("leg.l_m") && msg.contains("cannot close"), "{msg}");
}

#[test]
fn unreachable_standing_pose_is_refused() {
    let msg = message(|t| t.replace("foot_z_m = -0.12", "foot_z_m = -0.30"));
    assert!(msg.contains("stance.foot_z_m") && msg.contains("-0.3") && msg.contains("reachable"), "{msg}");
}

#[test]
fn gait_envelope_outside_workspace_is_refused() {
    let msg = message(|t| t.replace("clearance_m = 0.02", "clearance_m = 0.06"));
    assert!(msg.contains("gait.clearance_m") && msg.contains("workspace"), "{msg}");
    let msg = message(|t| t.replace("max = 0.08 }", "max = 0.30 }"));
    assert!(msg.contains("gait.step_length_m.max") && msg.contains("0.3"), "{msg}");
}

#[test]
fn negative_start_ramp_is_refused_and_a_missing_one_means_none() {
    let msg = message(|t| t.replace("start_ramp_s = 1.0", "start_ramp_s = -0.5"));
    assert!(msg.contains("gait.start_ramp_s") && msg.contains("-0.5") && msg.contains("between 0 and 10"), "{msg}");
    // Configs from before the key (older run directories) load with no ramp.
    let old = robot_with(|t| t.lines().filter(|l| !l.starts_with("start_ramp_s")).collect::<Vec<_>>().join("\n"));
    assert_eq!(old.map(|r| r.gait.start_ramp_s).ok(), Some(0.0));
}

#[test]
fn inverted_action_range_is_refused() {
    let msg =
        message(|t| t.replace("min = -0.02, nominal = 0.0, max = 0.02", "min = 0.02, nominal = 0.0, max = -0.02"));
    assert!(msg.contains("gait.x_shift_m") && msg.contains("min ≤ nominal ≤ max"), "{msg}");
}

#[test]
fn several_problems_are_all_reported() {
    let err = robot_with(|t| {
        t.replace("mass_kg = 0.9", "mass_kg = 0.0").replace("max_torque_nm = 1.5", "max_torque_nm = nan")
    })
    .unwrap_err();
    let keys: Vec<_> = err.problems().iter().map(|p| p.key.as_str()).collect();
    assert_eq!(keys, ["body.mass_kg", "servo.max_torque_nm"]);
}
