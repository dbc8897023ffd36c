//! Loading and validating configuration files (robot, sim and run files): the defaults
//! load, and every kind of bad value is refused with a message that names the file, the
//! key, the value and the rule.

use std::path::Path;

use spotdog::config::{self, ConfigError, DEFAULT_ROBOT_TOML, RobotConfig, Setup};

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

/// Writes the default configs into a temporary folder with the sim and run files edited.
fn setup_with(
    sim_edit: impl Fn(&str) -> String,
    train_edit: impl Fn(&str) -> String,
) -> Result<config::Setup, ConfigError> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("robot.toml"), DEFAULT_ROBOT_TOML).unwrap();
    std::fs::write(dir.path().join("sim.toml"), sim_edit(config::DEFAULT_SIM_TOML)).unwrap();
    std::fs::write(dir.path().join("train.toml"), train_edit(config::DEFAULT_TRAIN_TOML)).unwrap();
    config::Setup::load(&dir.path().join("train.toml"))
}

#[test]
fn hills_and_stage_terrains_at_their_defaults_keep_the_config_hash() {
    let default = config::Setup::builtin().hash();
    let same = |s: &str| s.to_string();
    assert_eq!(setup_with(same, same).unwrap().hash(), default);
    // configs/sim.toml spells the hills defaults out; a sim file without them is the same.
    assert!(config::DEFAULT_SIM_TOML.contains("[terrain.hills]"));
    let spelled_out = setup_with(
        |s| {
            let (head, tail) = s.split_once("[terrain.hills]").unwrap();
            format!("{head}{}", &tail[tail.find("[sensors]").unwrap()..])
        },
        |s| s.replace("headings_deg = [0.0]\n", "headings_deg = [0.0]\nterrains = [\"plane\"]\n"),
    )
    .unwrap();
    assert_eq!(spelled_out.hash(), default, "defaults written out are the same config");
    // A real change is part of the config, and survives the resolved round trip.
    let hills = setup_with(
        |s| s.replace("max_slope_deg = 12.0", "max_slope_deg = 8.0"),
        |s| s.replacen("headings_deg = [0.0]\n", "headings_deg = [0.0]\nterrains = [\"plane\", \"hills\"]\n", 1),
    )
    .unwrap();
    assert_ne!(hills.hash(), default);
    let text = hills.to_toml();
    assert!(text.contains("terrains = [\"plane\", \"hills\"]") && text.contains("max_slope_deg = 8.0"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("config.toml"), &text).unwrap();
    assert_eq!(config::Setup::load_resolved(&dir.path().join("config.toml")).unwrap().hash(), hills.hash());
}

#[test]
fn bad_hills_and_terrains_are_refused_by_name() {
    let same = |s: &str| s.to_string();
    let err = setup_with(|s| s.replace("waves = 8 ", "waves = 40 "), same).unwrap_err().to_string();
    assert!(err.contains("terrain.hills.waves") && err.contains("40") && err.contains("between 1 and 16"), "{err}");
    let err = setup_with(|s| s.replace("wavelength_m = [2.0, 6.0]", "wavelength_m = [3.0, 1.0]"), same)
        .unwrap_err()
        .to_string();
    assert!(err.contains("terrain.hills.wavelength_m") && err.contains("[3, 1]"), "{err}");
    let err =
        setup_with(same, |s| s.replacen("headings_deg = [0.0]\n", "headings_deg = [0.0]\nterrains = [\"mud\"]\n", 1))
            .unwrap_err()
            .to_string();
    assert!(err.contains("mud") && err.contains("hills"), "{err}");
    let err = setup_with(same, |s| s.replacen("headings_deg = [0.0]\n", "headings_deg = [0.0]\nterrains = []\n", 1))
        .unwrap_err()
        .to_string();
    assert!(err.contains("stage[0].terrains"), "{err}");
}

fn run_file_with(edit: impl Fn(&str) -> String) -> Result<Setup, ConfigError> {
    let dir = tempfile::tempdir().unwrap();
    for f in ["robot.toml", "sim.toml"] {
        std::fs::copy(Path::new("configs").join(f), dir.path().join(f)).unwrap();
    }
    // The paper run's config: the default's curriculum without the layout and the third stage.
    let text = edit(&std::fs::read_to_string("configs/train_fall_line.toml").unwrap());
    std::fs::write(dir.path().join("train.toml"), text).unwrap();
    Setup::load(&dir.path().join("train.toml"))
}

fn refused_run_file(edit: impl Fn(&str) -> String, needles: &[&str]) {
    let err = run_file_with(edit).expect_err("the edited config was accepted").to_string();
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`: {err}");
    }
}

#[test]
fn bad_training_configs_are_refused_by_name() {
    refused_run_file(|t| t.replace("noise = 0.03", "noise = 0.03\nlearning = 1"), &["train.toml", "learning"]);
    refused_run_file(
        |t| t.replace("top_directions = 8", "top_directions = 17"),
        &["ars.top_directions", "17", "ars.directions = 16"],
    );
    refused_run_file(|t| t.replace("step_size = 0.02", "step_size = 0.0"), &["ars.step_size", "positive"]);
    refused_run_file(|t| t.replace("step_size = 0.02", "step_size = -0.1"), &["ars.step_size", "-0.1"]);
    refused_run_file(
        |t| t.replacen("slopes_deg = [5.0, 6.0, 7.0]", "slopes_deg = []", 1),
        &["stage[0].slopes_deg", "at least one slope"],
    );
    // A key added to the first stage.
    let in_stage_0 = |line: &'static str| {
        move |t: &str| t.replacen("slopes_deg = [5.0, 6.0, 7.0]", &format!("slopes_deg = [5.0, 6.0, 7.0]\n{line}"), 1)
    };
    refused_run_file(in_stage_0("episode_steps = 0"), &["stage[0].episode_steps", "0", "at least 1"]);
    refused_run_file(in_stage_0("shaping_cap = -1.0"), &["stage[0].shaping_cap", "-1"]);
    refused_run_file(in_stage_0("directions = 4"), &["stage[0].top_directions", "8", "the stage's directions = 4"]);
    refused_run_file(in_stage_0("directions = 0"), &["stage[0].directions", "0", "at least 1"]);
    refused_run_file(|t| t.replace("robot = \"robot.toml\"", "robot = \"nowhere.toml\""), &["nowhere.toml"]);
    refused_run_file(|t| t.replace("algorithm = \"v2-t\"", "algorithm = \"v3\""), &["algorithm", "v3"]);
    refused_run_file(
        |t| t.replace("noise = 0.03", "noise = 0.03\nrank = \"best\""),
        &["rank", "best", "max", "spread"],
    );
    // The default run file ends with its [randomize] table: replace it.
    fn without_randomize(t: &str) -> &str {
        t.split("\n[randomize]").next().unwrap_or(t)
    }
    fn randomize(friction: &'static str) -> impl Fn(&str) -> String {
        move |t: &str| {
            let rest = "body_mass_scale = [1.0, 1.2]\nservo_torque_scale = [0.8, 1.0]\n";
            format!("{}\n[randomize]\nfriction = {friction}\n{rest}", without_randomize(t))
        }
    }
    refused_run_file(randomize("[1.0, 0.5]"), &["randomize.friction", "[1, 0.5]", "low <= high"]);
    refused_run_file(randomize("[0.0, 0.5]"), &["randomize.friction", "0.05"]);
    refused_run_file(
        |t| format!("{}\n[randomize]\nfriction = [0.5, 1.0]\n", without_randomize(t)),
        &["train.toml", "body_mass_scale"],
    );
    assert!(run_file_with(randomize("[0.5, 1.0]")).unwrap().randomize.is_some());
    let with_ramp =
        |ramp: &'static str| move |t: &str| format!("{}start_ramp_s = {ramp}\n", randomize("[0.5, 1.0]")(t));
    refused_run_file(with_ramp("[1.0, -1.0]"), &["randomize.start_ramp_s", "-1", "between 0 and 10"]);
    assert_eq!(
        run_file_with(with_ramp("[0.0, 1.0]")).unwrap().randomize.and_then(|r| r.start_ramp_s),
        Some([0.0, 1.0])
    );
    assert!(run_file_with(|t| without_randomize(t).to_string()).unwrap().randomize.is_none());
    let err = Setup::load(Path::new("configs/missing.toml")).unwrap_err().to_string();
    assert!(err.contains("configs/missing.toml"), "{err}");
    // The defaults themselves are fine, and the built-in copy matches the files.
    assert!(run_file_with(|t| t.to_string()).is_ok());
    let on_disk = Setup::load(Path::new("configs/train.toml")).unwrap();
    assert_eq!(on_disk, Setup::builtin());
    assert_eq!(on_disk.settings().total_iterations(), 95);
    // The steep recipe is the default with the steepness read, one stage more and a
    // longer search across.
    let steep = Setup::load(Path::new("configs/train_steep.toml")).unwrap();
    assert_eq!(steep.ars.observation, spotdog::obs::ObsLayout::Steep);
    let names: Vec<&str> = steep.stage.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["gentle", "steep", "steep-tune", "across", "steer"]);
    assert_eq!(steep.stage[2].train_observations, ["steep_t", "steep_x_pitch_t"]);
    let mut back = steep.clone();
    back.ars.observation = spotdog::obs::ObsLayout::Turn;
    back.stage.remove(2);
    // Its across stage walks twice the directions, each for 10 s.
    let across = &mut back.stage[2];
    assert_eq!((across.directions, across.top_directions, across.episode_steps), (Some(32), Some(16), Some(500)));
    (across.directions, across.top_directions, across.episode_steps) = (None, None, None);
    assert_eq!(back, on_disk);
}

#[test]
fn steered_stages_need_a_valid_commands_section() {
    // The paper run's first stage: `iterations = 40`.
    let steer = |t: &str| t.replacen("iterations = 40\n", "iterations = 40\ncommands = true\n", 1);
    refused_run_file(steer, &["stage[0].commands", "[commands]"]);
    let section = |share: &'static str, speed: &'static str| {
        move |t: &str| {
            format!(
                "{}\n[commands]\nshare = {share}\nspeed_mps = {speed}\nyaw_rate_deg_s = [-30.0, 30.0]\nchange_s = [1.5, 3.5]\nw_speed = 100.0\nw_yaw_rate = 30.0\n",
                steer(t)
            )
        }
    };
    refused_run_file(section("1.5", "[0.05, 0.3]"), &["commands.share", "1.5"]);
    refused_run_file(section("0.5", "[0.3, 0.05]"), &["commands.speed_mps", "low <= high"]);
    let ok = run_file_with(section("0.5", "[0.05, 0.3]")).unwrap();
    assert!(ok.stage[0].commands && ok.commands.is_some());
    // Without the key a stage is not steered, and the key is left out of written configs.
    let plain = run_file_with(|t| t.to_string()).unwrap();
    assert!(!plain.stage[0].commands);
    assert!(!toml::to_string(&plain).unwrap().contains("commands"));
}

#[test]
fn cutting_the_curriculum_keeps_a_valid_resolved_config() {
    let mut setup = Setup::builtin();
    let mut t = setup.settings();
    t.set_total_iterations(5);
    assert_eq!(t.stage.len(), 1, "the later stages get no iterations and are dropped");
    assert_eq!(t.total_iterations(), 5);
    setup.set_settings(t);
    let dir = tempfile::tempdir().unwrap();
    spotdog::train::start(&setup, dir.path()).unwrap();
    assert_eq!(Setup::load_resolved(&dir.path().join("config.toml")).unwrap(), setup);
    let mut longer = Setup::builtin().settings();
    longer.set_total_iterations(250);
    assert_eq!(longer.stage.iter().map(|s| s.iterations).collect::<Vec<_>>(), [20, 30, 30, 170]);
}

#[test]
fn a_run_directorys_config_is_a_config_file_too_and_a_bad_one_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let mut setup = Setup::builtin();
    setup.robot.body.mass_kg = 1.17;
    let file = dir.path().join("config.toml");
    std::fs::write(&file, setup.to_toml()).unwrap();
    // `--config` takes it as it takes a run file naming robot.toml and sim.toml.
    assert_eq!(Setup::load(&file).unwrap(), setup);
    std::fs::write(&file, setup.to_toml().replacen("mass_kg = 1.17", "mass_kg = -1.0", 1)).unwrap();
    let err = Setup::load(&file).unwrap_err().to_string();
    for needle in [file.to_str().unwrap(), "mass_kg", "-1"] {
        assert!(err.contains(needle), "message lacks `{needle}`: {err}");
    }
}

#[test]
fn a_paper_run_naming_a_cross_slope_component_is_refused() {
    refused_run_file(
        |t| {
            t.replace(
                "headings_deg = [0.0]\n\n[[stage]]\nname = \"steep\"",
                "headings_deg = [0.0]\ntrain_observations = [\"cross_slope_t\"]\n\n[[stage]]\nname = \"steep\"",
            )
        },
        &["stage[0].train_observations", "cross_slope_t", "paper observation (ars.observation)"],
    );
}

#[test]
fn an_unknown_observation_layout_is_refused() {
    refused_run_file(
        |t| t.replace("init_std = 0.0", "init_std = 0.0\nobservation = \"wide\""),
        &["observation", "wide", "paper", "cross-slope"],
    );
}

#[test]
fn a_stage_naming_an_unknown_observation_is_refused() {
    refused_run_file(
        |t| {
            t.replace(
                "headings_deg = [0.0]\n\n[[stage]]\nname = \"steep\"",
                "headings_deg = [0.0]\ntrain_observations = [\"slope_yaw\"]\n\n[[stage]]\nname = \"steep\"",
            )
        },
        &["stage[0].train_observations", "slope_yaw", "slope_roll_t"],
    );
}

#[test]
fn cancelling_the_cross_slope_needs_the_cross_slope_components() {
    let cancel = |t: &str| {
        t.replace("slopes_deg = [9.0, 10.0, 11.0]", "slopes_deg = [9.0, 10.0, 11.0]\ncancel_cross_slope = true")
    };
    refused_run_file(cancel, &["stage[1].cancel_cross_slope", "cross-slope"]);
    let ok = run_file_with(|t| cancel(t).replace("init_std = 0.0", "init_std = 0.0\nobservation = \"cross-slope\""))
        .unwrap();
    assert!(ok.stage[1].cancel_cross_slope && !ok.stage[0].cancel_cross_slope);
    // Left out, it is not written into the resolved config (every run keeps its hash).
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("cancel_cross_slope"));
    assert!(ok.to_toml().contains("cancel_cross_slope = true"));
}

#[test]
fn a_stage_s_turn_attenuation_is_a_number_from_0_to_1_for_a_layout_that_reads_the_command() {
    let attenuate = |k: &'static str| {
        move |t: &str| {
            t.replace(
                "slopes_deg = [9.0, 10.0, 11.0]",
                &format!("slopes_deg = [9.0, 10.0, 11.0]\nturn_attenuation = {k}"),
            )
        }
    };
    let command = |t: String| t.replace("init_std = 0.0", "init_std = 0.0\nobservation = \"command\"");
    refused_run_file(attenuate("0.5"), &["stage[1].turn_attenuation", "0.5", "layout paper", "command"]);
    refused_run_file(|t| command(attenuate("1.5")(t)), &["stage[1].turn_attenuation", "1.5", "from 0 to 1"]);
    let ok = run_file_with(|t| command(attenuate("0.5")(t))).unwrap();
    assert_eq!((ok.stage[0].turn_attenuation, ok.stage[1].turn_attenuation), (None, Some(0.5)));
    assert!(ok.to_toml().contains("turn_attenuation = 0.5"));
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("turn_attenuation"));
}

#[test]
fn a_stage_s_turn_attenuation_fade_is_a_slope_from_0_to_90_degrees_for_a_layout_that_reads_the_command() {
    let fade = |deg: &'static str| {
        move |t: &str| {
            t.replace(
                "slopes_deg = [9.0, 10.0, 11.0]",
                &format!("slopes_deg = [9.0, 10.0, 11.0]\nturn_attenuation = 0.5\nturn_attenuation_fade_deg = {deg}"),
            )
        }
    };
    let command = |t: String| t.replace("init_std = 0.0", "init_std = 0.0\nobservation = \"command\"");
    refused_run_file(fade("20.0"), &["stage[1].turn_attenuation_fade_deg", "20", "layout paper", "command"]);
    for bad in ["-1.5", "95.5"] {
        refused_run_file(|t| command(fade(bad)(t)), &["stage[1].turn_attenuation_fade_deg", bad, "up to 90"]);
    }
    let ok = run_file_with(|t| command(fade("20.0")(t))).unwrap();
    assert_eq!(ok.stage[1].turn_attenuation_fade_deg, Some(20.0));
    assert!(ok.to_toml().contains("turn_attenuation_fade_deg = 20.0"));
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("turn_attenuation_fade"));
}

#[test]
fn cancelling_the_turns_slope_pitch_needs_the_turn_components_and_for_candidates_a_steered_choice() {
    let cancel = |when: &'static str| {
        move |t: &str| {
            t.replace(
                "slopes_deg = [9.0, 10.0, 11.0]",
                &format!("slopes_deg = [9.0, 10.0, 11.0]\ncancel_turn_slope_pitch = \"{when}\""),
            )
        }
    };
    let turn = |t: String| t.replace("init_std = 0.0", "init_std = 0.0\nobservation = \"turn\"");
    refused_run_file(cancel("start"), &["stage[1].cancel_turn_slope_pitch", "start", "turn"]);
    let command = |t: &str| cancel("start")(t).replace("init_std = 0.0", "init_std = 0.0\nobservation = \"command\"");
    refused_run_file(command, &["stage[1].cancel_turn_slope_pitch", "ars.observation = \"turn\""]);
    refused_run_file(
        |t| turn(cancel("candidates")(t)),
        &["stage[1].cancel_turn_slope_pitch", "candidates", "choose_steered"],
    );
    refused_run_file(|t| turn(cancel("always")(t)), &["cancel_turn_slope_pitch", "always", "candidates"]);
    let ok = run_file_with(|t| turn(cancel("start")(t))).unwrap();
    assert_eq!(ok.stage[1].cancel_turn_slope_pitch, spotdog::config::TurnCancel::Start);
    assert_eq!(ok.stage[0].cancel_turn_slope_pitch, spotdog::config::TurnCancel::None);
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("cancel_turn_slope_pitch"));
    assert!(ok.to_toml().contains("cancel_turn_slope_pitch = \"start\""));
}

#[test]
fn a_speed_floor_out_of_range_is_refused_by_name_and_left_out_it_is_not_written() {
    fn shaping(floor: &'static str) -> impl Fn(&str) -> String {
        move |t: &str| format!("{t}\n[shaping]\nexcess_from_share = 0.75\nw_excess_per_deg2 = 10.0\n{floor}")
    }
    refused_run_file(
        shaping("slow_below_share = 2.5\nw_slow_per_mps2 = 200.0\n"),
        &["shaping.slow_below_share", "2.5"],
    );
    refused_run_file(shaping("slow_below_share = 0.9\nw_slow_per_mps2 = -1.0\n"), &["shaping.w_slow_per_mps2", "-1"]);
    let ok = run_file_with(shaping("slow_below_share = 0.9\nw_slow_per_mps2 = 200.0\n")).unwrap();
    let s = ok.shaping.as_ref().unwrap();
    assert_eq!((s.slow_below_share, s.w_slow_per_mps2), (Some(0.9), 200.0));
    assert!(ok.to_toml().contains("slow_below_share = 0.9"));
    let off = run_file_with(shaping("")).unwrap().to_toml();
    assert!(!off.contains("slow_below_share") && !off.contains("w_slow_per_mps2"), "{off}");
    assert!(!off.contains("slow_from_slope_deg") && !off.contains("slow_stages"), "{off}");
    // Kept to some slopes and stages: the stages must exist, the slope be a slope.
    refused_run_file(
        shaping("slow_below_share = 0.9\nslow_stages = [\"stepe\"]\n"),
        &["shaping.slow_stages", "stepe", "gentle", "steep"],
    );
    refused_run_file(
        shaping("slow_below_share = 0.9\nslow_from_slope_deg = -9.0\n"),
        &["shaping.slow_from_slope_deg", "-9"],
    );
    let kept = run_file_with(shaping("slow_below_share = 0.9\nslow_from_slope_deg = 9.0\nslow_stages = [\"steep\"]\n"))
        .unwrap();
    let s = kept.shaping.as_ref().unwrap();
    assert_eq!((s.slow_from_slope_deg, s.slow_stages.as_slice()), (9.0, &["steep".to_string()][..]));
}

#[test]
fn frozen_weights_that_name_nothing_are_refused_by_name() {
    let frozen = |entry: &'static str| {
        move |t: &str| t.replace("init_std = 0.0", &format!("init_std = 0.0\nfrozen = [{entry:?}]"))
    };
    refused_run_file(frozen("x_shift_FX:slope_pitch_t"), &["ars.frozen[0]", "x_shift_FX", "x_shift_FL", "z_shift"]);
    refused_run_file(frozen("x_shift:cross_slope_t"), &["ars.frozen[0]", "cross_slope_t", "paper observation"]);
    refused_run_file(frozen("x_shift"), &["ars.frozen[0]", "has no `:`"]);
    let ok = run_file_with(frozen("x_shift:slope_pitch_t")).unwrap();
    assert_eq!(ok.ars.frozen_cells(), (4..8).map(|a| (a, 10)).collect::<Vec<_>>());
    assert!(ok.to_toml().contains("frozen = [\"x_shift:slope_pitch_t\"]"));
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("frozen"));
}

#[test]
fn choosing_without_its_settings_is_refused_by_name() {
    let section = "\n[choose]\nseeds = \"101-110\"\ngrid_seed = 101\nhills_seeds = \"101-110\"\nevery = 5\n";
    let judged =
        |t: &str| t.replace("slopes_deg = [9.0, 10.0, 11.0]", "slopes_deg = [9.0, 10.0, 11.0]\nchoose = \"fall-line\"");
    refused_run_file(judged, &["stage[1].choose", "[choose]"]);
    refused_run_file(
        |t| t.replace("slopes_deg = [9.0, 10.0, 11.0]", "slopes_deg = [9.0, 10.0, 11.0]\nstart = \"chosen\""),
        &["stage[1].start", "chosen", "an earlier stage that judges"],
    );
    refused_run_file(
        |t| format!("{}{}", judged(t), section.replace("\"101-110\"\ngrid", "\"101-x\"\ngrid")),
        &["choose.seeds", "101-x"],
    );
    refused_run_file(
        |t| format!("{}{}", judged(t), section.replace("every = 5", "every = 0")),
        &["choose.every", "at least 1"],
    );
    refused_run_file(
        |t| format!("{}{}", judged(t), section.replace("every = 5", "every = 5\nlimit_share = 1.2")),
        &["choose.limit_share", "1.2", "(0, 1]"],
    );
    refused_run_file(
        |t| {
            format!(
                "{}{}",
                judged(t).replace("choose = \"fall-line\"", "choose = \"fall-line\"\nchoose_every = 0"),
                section
            )
        },
        &["stage[1].choose_every", "at least 1"],
    );
    // The steered choice is for a last stage that steers and starts from the choice.
    refused_run_file(
        |t| {
            format!(
                "{}{}",
                judged(t).replace("choose = \"fall-line\"", "choose = \"fall-line\"\nchoose_steered = true"),
                section
            )
        },
        &["stage[1].choose_steered", "true", "a steered one (commands = true)"],
    );
    refused_run_file(|t| t.replace("init_std = 0.0", "init_std = 0.0\nmirror = 1"), &["mirror"]);
    let ok = run_file_with(|t| format!("{}{}", judged(t), section)).unwrap();
    assert_eq!(ok.choose.unwrap().seed_list(), (101..=110).collect::<Vec<u64>>());
}

#[test]
fn hobby_servo_effects_are_off_unless_set_refused_out_of_range_and_part_of_the_config_when_on() {
    let ideal = robot_with(|t| t.to_string()).unwrap();
    assert!(ideal.servo.is_ideal());
    let analog = robot_with(|t| {
        t.replace("armature_kgm2 = 5.0e-3\n", "armature_kgm2 = 5.0e-3\npulse_hz = 50.0\nbacklash_deg = 0.5\n")
    })
    .unwrap();
    assert!(!analog.servo.is_ideal() && analog.servo.pulse_hz == 50.0 && analog.servo.backlash_deg == 0.5);
    let msg = message(|t| t.replace("armature_kgm2 = 5.0e-3\n", "armature_kgm2 = 5.0e-3\nbacklash_deg = 20.0\n"));
    assert!(msg.contains("servo.backlash_deg") && msg.contains("20") && msg.contains("between 0 and 10"), "{msg}");
    let msg = message(|t| t.replace("armature_kgm2 = 5.0e-3\n", "armature_kgm2 = 5.0e-3\nlatency_s = -0.01\n"));
    assert!(msg.contains("servo.latency_s") && msg.contains("-0.01"), "{msg}");
    // Off, the effects are not written into a resolved config (every run keeps its
    // hash); on, they are, and change it.
    let mut setup = Setup::builtin();
    let off = setup.hash();
    assert!(!setup.to_toml().contains("pulse_hz"));
    setup.robot.servo.pulse_hz = 50.0;
    assert!(setup.to_toml().contains("pulse_hz = 50.0"));
    assert_ne!(setup.hash(), off);
}

#[test]
fn hobby_servo_randomize_ranges_are_checked_against_the_robot_files_limits() {
    let add = |line: &'static str| move |t: &str| t.replacen("\nfriction = [", &format!("\n{line}\nfriction = ["), 1);
    let ok = run_file_with(add("servo_latency_s = [0.0, 0.012]")).unwrap();
    assert_eq!(ok.randomize.unwrap().servo_latency_s, Some([0.0, 0.012]));
    refused_run_file(
        add("servo_backlash_deg = [0.0, 12.0]"),
        &["randomize.servo_backlash_deg", "12", "between 0 and 10"],
    );
    refused_run_file(add("supply_ohm = [0.5, 0.1]"), &["randomize.supply_ohm", "low <= high"]);
}

#[test]
fn a_stage_with_step_size_end_decays_its_step_linearly_and_leaves_the_others_alone() {
    let decaying = |t: &str| {
        t.replacen(
            "name = \"gentle\"\niterations = 40\n",
            "name = \"gentle\"\niterations = 40\nstep_size = 0.03\nstep_size_end = 0.01\n",
            1,
        )
    };
    let s = run_file_with(decaying).unwrap();
    let at = |it: usize| config::step_size_of(&s.stage, s.ars.step_size, it);
    // Iterations 0..40 are the first stage: 0.03 at its first, 0.01 at its last.
    assert!((at(0) - 0.03).abs() < 1e-15, "{}", at(0));
    assert!((at(39) - 0.01).abs() < 1e-15, "{}", at(39));
    assert!((at(13) - (0.03 - 0.02 * 13.0 / 39.0)).abs() < 1e-15, "{}", at(13));
    assert!((1..40).all(|i| at(i) < at(i - 1)), "the step never grows within the stage");
    // The second stage has no step of its own: the run's, throughout and past the end.
    assert!([40, 100, 199, 250].iter().all(|&i| at(i) == 0.02));
    // Left out, nothing decays, and the resolved config does not name it (older runs keep
    // their hash).
    let plain = run_file_with(|t| t.to_string()).unwrap();
    assert!((0..200).all(|i| config::step_size_of(&plain.stage, 0.02, i) == 0.02));
    assert!(!plain.to_toml().contains("step_size_end") && s.to_toml().contains("step_size_end = 0.01"));
    refused_run_file(
        |t| decaying(t).replace("step_size_end = 0.01", "step_size_end = -0.01"),
        &["stage[0].step_size_end", "-0.01", "positive"],
    );
}

#[test]
fn a_stage_that_starts_from_an_earlier_one_must_name_one_it_can_start_from() {
    let again = |t: &str, from: &str| {
        format!(
            "{t}\n[[stage]]\nname = \"steep-again\"\niterations = 10\nslopes_deg = [9.0, 11.0]\nheadings_deg = [0.0]\nstart_from = \"{from}\"\n"
        )
    };
    let s = run_file_with(|t| again(t, "gentle")).unwrap();
    assert_eq!(s.stage[2].start_from.as_deref(), Some("gentle"));
    assert!(s.to_toml().contains("start_from = \"gentle\""));
    // Left out, the resolved config does not name it (older runs keep their hash).
    assert!(!run_file_with(|t| t.to_string()).unwrap().to_toml().contains("start_from"));
    refused_run_file(|t| again(t, "stairs"), &["stage[2].start_from", "\"stairs\"", "earlier stage", "gentle, steep"]);
    refused_run_file(
        |t| again(t, "steep-again"),
        &["stage[2].start_from", "\"steep-again\"", "earlier stage", "gentle, steep"],
    );
    // With start = "chosen": the choice among a choosing stage's candidates.
    let chosen = |t: &str, from: &str| {
        let judged = t.replace("name = \"steep\"\n", "name = \"steep\"\nchoose = \"fall-line\"\n");
        again(&judged, from).replace("start_from", "start = \"chosen\"\nstart_from")
            + "\n[choose]\nseeds = \"101-120\"\ngrid_seed = 101\nhills_seeds = \"101-110\"\nevery = 5\n"
    };
    let s = run_file_with(|t| chosen(t, "steep")).unwrap();
    assert_eq!((s.stage[2].start, s.stage[2].start_from.as_deref()), (config::Start::Chosen, Some("steep")));
    refused_run_file(
        |t| chosen(t, "gentle"),
        &["stage[2].start_from", "\"gentle\"", "stage that judges its policies", ": steep"],
    );
    // Its start ranked on some claim slopes alone: written when set, refused off the
    // claim slopes or without start = "chosen".
    let ranked = |t: &str, on: &str| {
        chosen(t, "steep").replace("start_from", &format!("start_ranked_on_deg = {on}\nstart_from"))
    };
    let s = run_file_with(|t| ranked(t, "[5.0]")).unwrap();
    assert_eq!(s.stage[2].start_ranked_on_deg, vec![5.0]);
    assert!(s.to_toml().contains("start_ranked_on_deg = [5.0]"));
    assert!(!run_file_with(|t| chosen(t, "steep")).unwrap().to_toml().contains("start_ranked_on_deg"));
    refused_run_file(
        |t| ranked(t, "[5.0, 7.0]"),
        &["stage[2].start_ranked_on_deg", "7", "claim slopes", "[5.0, 11.0]"],
    );
    refused_run_file(
        |t| ranked(t, "[5.0]").replace("start = \"chosen\"\n", ""),
        &["stage[2].start_ranked_on_deg", "[5.0]", "start = \"chosen\""],
    );
}
