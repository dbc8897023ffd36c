//! Training over MPI (`--features mpi`): `mpirun -n K spotdog train` gives the files of a
//! run alone, bit for bit, for K = 1, 2, 3 and any thread count; resume works under it; a
//! bad config or a rank that dies ends the whole job with an error, never a hang; and a
//! sweep spread over ranks gives the sweep alone. Needs `mpirun` (OpenMPI or MPICH).
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const SPOTDOG: &str = env!("CARGO_BIN_EXE_spotdog");

/// `mpirun -n K spotdog ARGS` (OpenMPI allowed to run as root and to oversubscribe the
/// 2-core machine), or spotdog alone for K = 0.
fn spotdog(k: usize, args: &[&str]) -> Command {
    let mut c = if k == 0 {
        Command::new(SPOTDOG)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["-n", &k.to_string(), SPOTDOG]);
        c
    };
    c.args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1");
    c
}

fn run(k: usize, args: &[&str]) -> Output {
    let out = spotdog(k, args).output().expect("mpirun runs (install OpenMPI or MPICH)");
    assert!(
        out.status.success(),
        "{k} ranks, {args:?}:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A tiny V2-t run (so the normaliser's statistics travel too) over two stages.
fn config(dir: &Path) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    for f in ["robot.toml", "sim.toml"] {
        std::fs::copy(base.join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(base.join("smoke.toml"))
        .unwrap()
        .replace("algorithm = \"v1-t\"", "algorithm = \"v2-t\"")
        .replace("directions = 2\ntop_directions = 2", "directions = 3\ntop_directions = 2");
    assert!(text.contains("v2-t") && text.contains("directions = 3"));
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every file of a run directory; log.csv without its wall-clock column.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            if name.ends_with(".png") || name.ends_with(".svg") {
                continue; // the reward curve is drawn from the log, which has wall-clock times
            }
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "log.csv" {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string() + "\n")
                    .collect::<String>()
                    .into_bytes();
            }
            out.push((name, bytes));
        }
    }
    out.sort();
    out
}

#[test]
fn mpi_runs_equal_the_run_alone_for_any_rank_and_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path());
    let cfg = cfg.to_str().unwrap();
    let alone = tmp.path().join("alone");
    run(0, &["train", "--config", cfg, "--out", alone.to_str().unwrap(), "--threads", "2"]);
    let reference = files(&alone);
    assert!(reference.iter().any(|(n, _)| n == "history/iteration_0003.toml"), "{:?}", reference);
    for (k, threads) in [(1, "2"), (2, "1"), (3, "1"), (3, "2")] {
        let dir = tmp.path().join(format!("k{k}t{threads}"));
        let out = run(k, &["train", "--config", cfg, "--out", dir.to_str().unwrap(), "--threads", threads]);
        let text = String::from_utf8_lossy(&out.stdout);
        if k > 1 {
            assert!(text.contains(&format!("{k} MPI ranks")) && text.contains("bytes"), "{text}");
        }
        assert_eq!(files(&dir), reference, "{k} ranks × {threads} threads differ from the run alone");
    }
}

#[test]
fn resume_under_mpi_equals_the_longer_run_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path());
    let cfg = cfg.to_str().unwrap();
    let alone = tmp.path().join("alone");
    run(0, &["train", "--config", cfg, "--out", alone.to_str().unwrap(), "--iterations", "5"]);
    let split = tmp.path().join("split");
    run(2, &["train", "--config", cfg, "--out", split.to_str().unwrap(), "--iterations", "2", "--threads", "1"]);
    run(3, &["train", "--resume", split.to_str().unwrap(), "--iterations", "5", "--threads", "1"]);
    // The same policies (the extended run's files name the config it was extended from,
    // so compare what they compute).
    for f in ["policy_best.toml", "policy_latest.toml", "history/iteration_0005.toml"] {
        let (a, pa) = spotdog::policy::load(&alone.join(f)).unwrap();
        let (b, pb) = spotdog::policy::load(&split.join(f)).unwrap();
        assert_eq!(spotdog::policy::fingerprint(&a), spotdog::policy::fingerprint(&b), "{f}");
        assert_eq!((pa.iteration, pa.eval_reward.map(f64::to_bits)), (pb.iteration, pb.eval_reward.map(f64::to_bits)));
    }
}

/// Waits for `child` at most `limit`; kills it and fails if it hangs.
fn finish_within(mut child: std::process::Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("the MPI job hung for {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn a_bad_config_ends_the_job_with_its_message() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path());
    let text = std::fs::read_to_string(&cfg).unwrap().replace("step_size = 0.02", "step_size = -1.0");
    std::fs::write(&cfg, text).unwrap();
    let out_dir = tmp.path().join("run");
    let child = spotdog(2, &["train", "--config", cfg.to_str().unwrap(), "--out", out_dir.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = finish_within(child, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("ars.step_size") && err.contains("tiny.toml"), "{err}");
    assert!(!out_dir.exists());
}

/// The pid of the process whose environment says it is MPI rank `rank` of a job started
/// after `after` (OpenMPI and MPICH both set one of these variables).
fn rank_pid(rank: usize) -> Option<u32> {
    let want = [format!("OMPI_COMM_WORLD_RANK={rank}"), format!("PMI_RANK={rank}")];
    for e in std::fs::read_dir("/proc").ok()? {
        let e = e.ok()?;
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let (Ok(cmd), Ok(env)) = (std::fs::read(e.path().join("cmdline")), std::fs::read(e.path().join("environ")))
        else {
            continue;
        };
        if !String::from_utf8_lossy(&cmd).starts_with(SPOTDOG) {
            continue;
        }
        if env.split(|&b| b == 0).any(|v| want.iter().any(|w| v == w.as_bytes())) {
            return Some(pid);
        }
    }
    None
}

#[test]
fn a_rank_that_dies_ends_the_job_and_the_run_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path());
    let cfg = cfg.to_str().unwrap();
    let dir = tmp.path().join("run");
    let child = spotdog(
        2,
        &["train", "--config", cfg, "--out", dir.to_str().unwrap(), "--iterations", "200", "--threads", "1"],
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    // Kill rank 1 once the run has checkpointed a few iterations.
    let start = Instant::now();
    while !dir.join("history/iteration_0003.toml").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the job did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = rank_pid(1).expect("rank 1 is running");
    assert!(Command::new("kill").args(["-9", &pid.to_string()]).status().unwrap().success());
    let out = finish_within(child, Duration::from_secs(60));
    assert!(!out.status.success(), "the job went on without rank 1");
    // The run directory is consistent: it resumes (alone) and finishes.
    run(0, &["train", "--resume", dir.to_str().unwrap(), "--iterations", "200"]);
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 202, "header + iterations 0..=200");
}

#[test]
fn a_sweep_over_ranks_equals_the_sweep_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path());
    let cfg = cfg.to_str().unwrap();
    let table = |k: usize, name: &str| {
        let out = tmp.path().join(name);
        let args = [
            "sweep",
            "--config",
            cfg,
            "--seeds",
            "1-2",
            "--set",
            "ars.step_size=0.02,0.05",
            "--claim-seeds",
            "1-2",
            "--paper-only",
        ];
        let mut args: Vec<&str> = args.to_vec();
        let out_s = out.display().to_string();
        args.extend(["--out", &out_s, "--threads", "1"]);
        run(k, &args);
        let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{csv}");
        // The run directories differ by name and the wall time by chance; the rest is equal.
        let header: Vec<&str> = csv.lines().next().unwrap_or_default().split(',').collect();
        let time = header.iter().position(|c| *c == "train_s").expect("a train_s column");
        csv.lines()
            .map(|l| {
                let mut cells: Vec<String> = l.replace(&out_s, "OUT").split(',').map(str::to_string).collect();
                cells[time] = "-".into();
                cells.join(",")
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(table(0, "alone"), table(3, "three"));
}
