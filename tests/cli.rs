//! The command line as a user meets it: `--help`, `eval` with its summary, `--json`,
//! `--trace`, `config dump`, and bad flags refused with a message that says what is
//! allowed.

mod common;

use std::path::Path;
use std::process::Command;

use common::spotdog;

#[test]
fn help_and_version() {
    let (ok, out, _) = spotdog(&["--help"]);
    assert!(ok && out.contains("eval"), "{out}");
    let (ok, out, _) = spotdog(&["--version"]);
    assert!(ok && out.starts_with("spotdog "), "{out}");
}

#[test]
fn eval_json_is_one_object_with_the_metrics() {
    let (ok, out, err) = spotdog(&["eval", "--slope", "0", "--seconds", "3", "--json"]);
    assert!(ok, "{err}");
    assert_eq!(out.trim().lines().count(), 1, "{out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for key in [
        "distance_m",
        "speed_mps",
        "lateral_drift_m",
        "yaw_drift_deg",
        "max_roll_dev_deg",
        "max_pitch_dev_deg",
        "rms_roll_dev_deg",
        "rms_pitch_dev_deg",
        "fell",
        "fall_time_s",
        "max_loop_gap_mm",
        "realtime_factor",
        "physics_steps_per_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {out}");
    }
    assert_eq!(v["fell"], false);
    assert!(v["distance_m"].as_f64().unwrap() > 0.1);
    assert!(v["physics_steps_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    // `spotdog eval --json | head -c 10`: the reader goes away before spotdog writes.
    let mut child = Command::new(env!("CARGO_BIN_EXE_spotdog"))
        .args(["eval", "--slope", "0", "--seconds", "1", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run spotdog");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait for spotdog");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("panicked"), "{:?}: {err}", out.status);
}

#[test]
fn eval_summary_is_readable() {
    let (ok, out, err) = spotdog(&["eval", "--slope", "-5", "--heading", "45", "--seconds", "2"]);
    assert!(ok, "{err}");
    assert!(out.contains("-5.0°") && out.contains("heading 45.0°") && out.contains("outcome"), "{out}");
}

#[test]
fn a_fall_is_the_outcome_and_its_metrics_cover_the_walk_up_to_it() {
    let (ok, out, err) = spotdog(&["eval", "--slope", "40", "--controller", "open-loop"]);
    assert!(ok, "{err}");
    assert!(out.contains("outcome       fell at") && out.contains("from the start"), "{out}");
    assert!(!out.contains("roll max 0.00°"), "metrics up to the fall, not zeros: {out}");
    let (ok, json, _) = spotdog(&["eval", "--slope", "40", "--controller", "open-loop", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["outcome"].as_str().unwrap().starts_with("fell at "), "{json}");
    assert_eq!(v["metrics_from_s"], 0.0);
}

#[test]
fn messages_name_the_thing_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let gif = dir.path().join("missing/walk.gif");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["eval", "--seconds", "1", "--animate", gif.to_str().unwrap()], vec!["does not exist", "missing"]),
        (vec!["drive", "--address", "0.0.0.0"], vec!["0.0.0.0", "--allow-remote"]),
        (vec!["eval", "--policy", d], vec![d, "a directory", "policy_best.toml"]),
        (vec!["train", "--resume", d], vec![d, "not a run directory", "config.toml"]),
        (vec!["eval", "--heading", "400"], vec!["400", "between -360 and 360"]),
    ];
    for (args, needles) in cases {
        let (ok, _, err) = spotdog(&args);
        assert!(!ok, "{args:?} was accepted");
        assert!(!err.contains("Os {") && !err.contains("panicked"), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` missing from: {err}");
        }
    }
    // A run file copied alone: the message says where robot.toml was looked for, and why.
    std::fs::copy("configs/train.toml", dir.path().join("train.toml")).unwrap();
    let run = dir.path().join("train.toml");
    let (ok, _, err) = spotdog(&["train", "--config", run.to_str().unwrap(), "--out", &format!("{d}/r")]);
    assert!(!ok);
    assert!(err.contains("robot.toml") && err.contains("relative to the folder of the run file"), "{err}");
    assert!(!dir.path().join("r").exists(), "nothing written for a bad config");
    // Negative slope lists work without the `=` form.
    let (ok, out, err) = spotdog(&[
        "eval",
        "--grid",
        "--grid-slopes",
        "-11,0,11",
        "--grid-headings",
        "0,180",
        "--controller",
        "open-loop",
        "--seconds",
        "2",
        "--out",
        &format!("{d}/g"),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("-11°"), "{out}");
    // −11° at 0° is 11° at 180° (and −11° at 180° is 11° at 0°): the grid says so.
    assert!(out.contains("2 of the 6 slope × heading cells repeat another, so 4 situations"), "{out}");
}

#[test]
fn config_dump_writes_the_built_in_configs_that_train_from_anywhere() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("my-configs");
    let (ok, text, err) = spotdog(&["config", "dump", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    for f in ["train.toml", "robot.toml", "sim.toml", "pid.toml", "smoke.toml"] {
        let written = std::fs::read_to_string(out.join(f)).unwrap();
        assert_eq!(written, std::fs::read_to_string(Path::new("configs").join(f)).unwrap(), "{f}");
    }
    assert!(text.contains("spotdog train --config"), "{text}");
    // Never over an existing file.
    let (ok, _, err) = spotdog(&["config", "dump", "--out", out.to_str().unwrap()]);
    assert!(!ok && err.contains("already exists") && err.contains("nothing written"), "{err}");
    // The dumped smoke run trains, from another working directory.
    let run = dir.path().join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_spotdog"))
        .current_dir(dir.path())
        .args(["train", "--config", "my-configs/smoke.toml", "--out", "run", "--threads", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(run.join("policy_best.toml").exists());
    let log = std::fs::read_to_string(run.join("log.csv")).unwrap();
    assert!(log.lines().nth(1).unwrap().starts_with("0,gentle,,,,,0,"), "no NaN on iteration 0: {log}");
}

#[test]
fn eval_trace_writes_one_row_per_control_step() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.csv");
    let (ok, _, err) =
        spotdog(&["eval", "--terrain", "ramp", "--slope", "11", "--seconds", "2", "--trace", path.to_str().unwrap()]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 100, "header plus 2 s × 50 Hz rows");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "time_s",
        "roll_deg",
        "slope_pitch_deg",
        "imu_pitch_deg",
        "est_slope_pitch_deg",
        "action_step_length_FL",
        "servo_target_RR_theta2_deg",
        "servo_angle_FL_theta1_deg",
        "contact_RL",
    ] {
        assert!(header.contains(&col), "no column {col}");
    }
    assert!(lines[1..].iter().all(|l| l.split(',').count() == header.len()));
}

#[test]
fn bad_flags_are_refused_with_a_message() {
    for (args, needle) in [
        (vec!["eval", "--slope", "90"], "too steep"),
        (vec!["eval", "--slope", "NaN"], "not a finite number"),
        (vec!["eval", "--slope", "steep"], "not a number"),
        (vec!["eval", "--seconds", "-3"], "more than 0"),
        (vec!["eval", "--seconds", "inf"], "not a finite number"),
        (vec!["eval", "--heading", "north"], "not a number"),
        (vec!["eval", "--terrain", "stairs"], "stairs"),
        (vec!["eval", "--config", "no/such/train.toml"], "no/such/train.toml"),
        (vec!["report", "--out", "never-written", "--seeds", "5-3"], "empty range"),
        (vec!["report", "--out", "never-written", "--seeds", "1,2,2"], "seed 2 is given twice"),
        (vec!["report", "--out", "never-written", "--seeds", "1-x"], "`x` is not a seed"),
        (vec!["select", "--run", "never-read", "--seeds", ""], "is not a seed"),
        (vec!["eval", "--turn-attenuation", "1.5"], "--turn-attenuation 1.5: expected a number from 0 to 1"),
        (vec!["eval", "--controller", "pid", "--turn-attenuation", "0.5"], "cannot go with --controller pid"),
        (vec!["eval", "--turn-attenuation-fade", "120"], "--turn-attenuation-fade 120: expected 0 (no fade)"),
        (
            vec!["eval", "--controller", "open-loop", "--turn-attenuation-fade", "20"],
            "cannot go with --controller open-loop",
        ),
    ] {
        let (ok, out, err) = spotdog(&args);
        assert!(!ok, "{args:?} was accepted: {out}");
        assert!(err.contains(needle), "{args:?}: message lacks `{needle}`: {err}");
        assert!(out.is_empty(), "{args:?} printed to stdout: {out}");
    }
    assert!(!std::path::Path::new("never-written").exists(), "a refused report wrote its folder");
}

#[test]
fn a_bad_config_file_names_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let robot = std::fs::read_to_string("configs/robot.toml").unwrap().replace("l2_m = 0.10", "l2_m = 0.0");
    std::fs::write(dir.path().join("robot.toml"), robot).unwrap();
    std::fs::copy("configs/sim.toml", dir.path().join("sim.toml")).unwrap();
    std::fs::copy("configs/train.toml", dir.path().join("run.toml")).unwrap();
    let run = dir.path().join("run.toml");
    let (ok, _, err) = spotdog(&["eval", "--config", run.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("robot.toml") && err.contains("leg.l2_m") && err.contains("positive"), "{err}");
}

/// The metrics of one `eval --json` walk that do not depend on the machine's speed.
fn walked(args: &[&str]) -> [f64; 4] {
    let (ok, out, err) = spotdog(args);
    assert!(ok, "{args:?}: {err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    ["distance_m", "max_roll_dev_deg", "max_pitch_dev_deg", "total_reward"].map(|k| v[k].as_f64().unwrap())
}

#[test]
fn a_policy_trained_for_another_robot_walks_that_robot() {
    let root = tempfile::tempdir().unwrap();
    let run = common::smoke_run_for_robot(root.path(), "mass_kg = 0.9 ", "mass_kg = 1.17");
    let (policy, resolved) = (run.join("policy_best.toml"), run.join("config.toml"));
    let walk = ["eval", "--slope", "5", "--seconds", "3", "--json", "--policy", policy.to_str().unwrap()];
    let own = walked(&walk);
    // The run's config.toml is a --config too, and gives the same walk.
    assert_eq!(own, walked(&[&walk[..], &["--config", resolved.to_str().unwrap()]].concat()));
    // The built-in robot is lighter: another walk.
    let ours = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/train.toml");
    assert_ne!(own, walked(&[&walk[..], &["--config", ours.to_str().unwrap()]].concat()));
    // The summary says where the robot came from.
    let (ok, out, err) = spotdog(&["eval", "--slope", "5", "--seconds", "3", "--policy", policy.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        out.contains(&format!("config        {} (the config the policy was trained with)", resolved.display())),
        "{out}"
    );
    // So does the report of the run.
    let report = root.path().join("report");
    let (ok, _, err) = spotdog(&[
        "report",
        "--run",
        run.to_str().unwrap(),
        "--paper-only",
        "--seeds",
        "1",
        "--out",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(
        md.contains(&format!("The robot and world: {} (the config the policy was trained with).", resolved.display())),
        "{md}"
    );
}

#[test]
fn a_policy_copied_into_another_run_walks_the_built_in_robot_and_says_so() {
    let root = tempfile::tempdir().unwrap();
    let run = common::smoke_run_for_robot(root.path(), "mass_kg = 0.9 ", "mass_kg = 1.17");
    // The shipped policy, copied into that run: not trained with its config.toml.
    let copied = run.join("theirs.toml");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/spotdog.toml"), &copied).unwrap();
    let walk = ["eval", "--slope", "5", "--seconds", "3", "--json", "--policy", copied.to_str().unwrap()];
    let ours = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/train.toml");
    assert_eq!(walked(&walk), walked(&[&walk[..], &["--config", ours.to_str().unwrap()]].concat()));
    let (ok, _, err) = spotdog(&walk);
    assert!(ok && err.contains("is not the config it was trained with") && err.contains("--config"), "{err}");
    let (ok, out, err) = spotdog(&["eval", "--slope", "5", "--seconds", "3", "--policy", copied.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        out.contains(&format!(
            "config        the built-in configs/ ({} beside the policy",
            run.join("config.toml").display()
        )),
        "{out}"
    );
}
