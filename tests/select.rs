//! `spotdog select` as a user meets it: a trained run's history walked on held-out seeds,
//! the steadiest policy within the limits copied out, the same answer on any thread count,
//! and bad runs or flags refused by name without a half-written policy.

use std::path::Path;
use std::process::Command;

fn spotdog(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_spotdog")).args(args).output().expect("run spotdog");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn smoke_run(dir: &Path) {
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/smoke.toml");
    let (ok, _, err) = spotdog(&["train", "--config", config, "--out", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
}

/// (iteration, score, passes) per row of select.csv.
fn rows(dir: &Path) -> Vec<(usize, f64, bool)> {
    let csv = std::fs::read_to_string(dir.join("select.csv")).unwrap();
    csv.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2] == "true")
        })
        .collect()
}

#[test]
fn select_copies_the_steadiest_policy_within_the_limits() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    smoke_run(&run);
    let r = run.to_str().unwrap();
    let walk = ["--slopes", "5,11", "--limits", "20,20", "--seeds", "101,102", "--seconds", "2"];
    let (ok, out, err) = spotdog(&[&["select", "--run", r, "--threads", "2"][..], &walk].concat());
    assert!(ok, "{err}");
    let judged = rows(&run);
    assert_eq!(judged.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2, 3], "one row per iteration");
    let best = judged.iter().filter(|r| r.2).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert!(out.contains(&format!("chosen: iteration {}", best.0)), "{out}");
    let history = run.join("history").join(format!("iteration_{:04}.toml", best.0));
    assert_eq!(std::fs::read(run.join("policy_selected.toml")).unwrap(), std::fs::read(history).unwrap());
    // The chosen policy walks: `spotdog eval` takes it.
    let chosen = run.join("policy_selected.toml");
    let (ok, _, err) = spotdog(&["eval", "--slope", "5", "--seconds", "2", "--policy", chosen.to_str().unwrap()]);
    assert!(ok, "{err}");
    // One thread gives the same judgement.
    let csv = std::fs::read(run.join("select.csv")).unwrap();
    let (ok, _, err) = spotdog(&[&["select", "--run", r, "--threads", "1"][..], &walk].concat());
    assert!(ok, "{err}");
    assert_eq!(csv, std::fs::read(run.join("select.csv")).unwrap());
    // --from/--to narrow the candidates (whether or not one of them passes).
    spotdog(&[&["select", "--run", r, "--from", "2", "--to", "3"][..], &walk].concat());
    assert_eq!(rows(&run).iter().map(|r| r.0).collect::<Vec<_>>(), [2, 3]);
}

#[test]
fn select_refuses_what_it_cannot_judge_and_writes_no_policy() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    smoke_run(&run);
    let r = run.to_str().unwrap();
    let out = tmp.path().join("chosen.toml");
    let o = out.to_str().unwrap();
    let quick = ["--seeds", "101", "--seconds", "2", "--out", o];
    // Limits nothing meets: the judgement is written, no policy.
    let (ok, _, err) = spotdog(&[&["select", "--run", r, "--slopes", "5", "--limits", "0.01"][..], &quick].concat());
    assert!(!ok && err.contains("meets the limits") && err.contains("select.csv"), "{err}");
    assert!(!out.exists() && run.join("select.csv").exists());
    // One limit per slope.
    let (ok, _, err) = spotdog(&[&["select", "--run", r, "--slopes", "5,11", "--limits", "2"][..], &quick].concat());
    assert!(!ok && err.contains("one deviation limit per slope"), "{err}");
    // Walks too short to measure.
    let (ok, _, err) = spotdog(&["select", "--run", r, "--seconds", "0.5", "--out", o]);
    assert!(!ok && err.contains("too short"), "{err}");
    // Not a run directory.
    let (ok, _, err) = spotdog(&["select", "--run", tmp.path().to_str().unwrap(), "--out", o]);
    assert!(!ok && err.contains("not a run directory"), "{err}");
    // A damaged history file is named.
    let bad = run.join("history").join("iteration_0002.toml");
    std::fs::write(&bad, "w = nonsense").unwrap();
    let (ok, _, err) = spotdog(&[&["select", "--run", r][..], &quick].concat());
    assert!(!ok && err.contains("iteration_0002.toml"), "{err}");
    assert!(!out.exists());
}

#[test]
fn select_any_heading_also_requires_the_heading_grid_and_hills() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    smoke_run(&run);
    let r = run.to_str().unwrap();
    // Walks of 2 s are within generous limits but cannot go 1 m forward after the first
    // second: every grid and hills walk fails, so nothing may be chosen.
    let walk = ["--slopes", "5", "--limits", "20", "--seeds", "101,102", "--seconds", "2", "--any-heading"];
    let (ok, out, err) = spotdog(&[&["select", "--run", r, "--from", "2"][..], &walk].concat());
    assert!(!ok, "{out}");
    assert!(err.contains("every heading and hills") && err.contains("select.csv"), "{err}");
    assert!(out.contains("passes 0 of 98 heading and hills walks"), "24 + 72 grid walks and 2 on hills: {out}");
    let csv = std::fs::read_to_string(run.join("select.csv")).unwrap();
    assert!(csv.lines().next().unwrap().starts_with("iteration,score_deg,passes,any_heading_passed,"), "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.contains(",false,0/98,")), "{csv}");
    assert!(!run.join("policy_selected.toml").exists());
}
