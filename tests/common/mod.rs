//! Helpers the test files share: the smoke run, training a run in a folder, reading its
//! files, and running the `spotdog` binary.
#![allow(dead_code)] // each test file uses some of them

use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};

use spotdog::config::Setup;
use spotdog::train::{self, LogRow, TrainSummaryView};

pub fn smoke() -> Setup {
    Setup::load(Path::new("configs/smoke.toml")).unwrap()
}

pub fn train_in(setup: &Setup, dir: &Path, threads: usize, stop_after: Option<usize>) -> train::TrainSummary {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let stop = AtomicBool::new(false);
    let mut on_row = |r: &LogRow, _: &TrainSummaryView| {
        if Some(r.iteration) == stop_after {
            stop.store(true, Ordering::SeqCst);
        }
    };
    if !dir.join("config.toml").exists() {
        train::start(setup, dir).unwrap();
    }
    pool.install(|| train::run(setup, dir, &stop, &mut on_row)).unwrap()
}

pub fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// The log without its wall-clock column.
pub fn log_without_time(dir: &Path) -> Vec<String> {
    read(dir, "log.csv").lines().map(|l| l.rsplit_once(',').map(|(a, _)| a.to_string()).unwrap_or_default()).collect()
}

pub fn spotdog(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_spotdog")).args(args).output().expect("run spotdog");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A smoke run (`spotdog train --config smoke.toml`) in `root/run` for a robot that is not
/// the built-in one: `config dump` into `root/configs`, `robot.toml`'s first `from`
/// replaced by `to`. Returns the run directory.
pub fn smoke_run_for_robot(root: &Path, from: &str, to: &str) -> std::path::PathBuf {
    let configs = root.join("configs");
    let (ok, _, err) = spotdog(&["config", "dump", "--out", configs.to_str().unwrap()]);
    assert!(ok, "{err}");
    let robot = configs.join("robot.toml");
    let text = std::fs::read_to_string(&robot).unwrap();
    assert!(text.contains(from), "robot.toml has no `{from}`");
    std::fs::write(&robot, text.replacen(from, to, 1)).unwrap();
    let run = root.join("run");
    let smoke = configs.join("smoke.toml");
    let (ok, _, err) = spotdog(&["train", "--config", smoke.to_str().unwrap(), "--out", run.to_str().unwrap()]);
    assert!(ok, "{err}");
    run
}
