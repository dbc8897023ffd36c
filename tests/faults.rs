//! Nothing lost, nothing half-done. Every writing command, with each of its write points
//! failing in turn ("no space left on device", injected by `SPOTDOG_FAULT=nospace@K`),
//! leaves every file that was there before byte-identical and no temporary file, and says
//! which file and why in words; training killed (SIGKILL) at many write points, a
//! checkpoint half written, resumes to the bytes of an uninterrupted run; damaged run
//! folders are resumed or refused with what to do, unchanged. Each test prints its rows
//! of the fault matrix (`cargo test --test faults -- --nocapture`).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Every file under `dir` (hidden ones too), by path relative to it.
type Snapshot = BTreeMap<String, Vec<u8>>;

fn snapshot(dir: &Path) -> Snapshot {
    fn walk(root: &Path, dir: &Path, out: &mut Snapshot) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                out.insert(format!("{}/", p.strip_prefix(root).unwrap().display()), Vec::new());
                walk(root, &p, out);
            } else {
                out.insert(p.strip_prefix(root).unwrap().display().to_string(), std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = Snapshot::new();
    walk(dir, dir, &mut out);
    out
}

/// A snapshot of a run folder to compare runs by: the wall-clock column of the log
/// dropped (and the figures, whose curves draw nothing but the log's other columns).
fn run_files(dir: &Path) -> Snapshot {
    let mut s = snapshot(dir);
    if let Some(log) = s.get_mut("log.csv") {
        let text = String::from_utf8(log.clone()).unwrap();
        *log = text
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string() + "\n")
            .collect::<String>()
            .into();
    }
    s.remove("reward.png");
    s.remove("reward.svg");
    s
}

fn leftovers(s: &Snapshot) -> Vec<&String> {
    s.keys()
        .filter(|k| {
            let name = k.trim_end_matches('/').rsplit('/').next().unwrap_or(k);
            spotdog::io::is_leftover(name) || name.ends_with(".tmp") || name.contains(".tmp.")
        })
        .collect()
}

struct Out {
    ok: bool,
    stderr: String,
}

fn spotdog(args: &[&str], fault: Option<String>) -> Out {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_spotdog"));
    cmd.args(args).env_remove(spotdog::io::FAULT_VAR);
    if let Some(f) = fault {
        cmd.env(spotdog::io::FAULT_VAR, f);
    }
    let out = cmd.output().expect("run spotdog");
    Out { ok: out.status.success(), stderr: String::from_utf8_lossy(&out.stderr).into_owned() }
}

/// The failure message of a full disk: the file, the cause in words, no Rust debug text.
fn assert_says_no_space(stderr: &str, within: &Path, what: &str) {
    assert!(stderr.contains("No space left on device"), "{what}: {stderr}");
    assert!(
        stderr.contains(&within.display().to_string()),
        "{what}: the message names no file under {}: {stderr}",
        within.display()
    );
    for debug in ["Os {", "Custom {", "kind:", "Error {", "IoError("] {
        assert!(!stderr.contains(debug), "{what}: Rust debug text in {stderr}");
    }
}

/// The smallest real run: the smoke run's curriculum on 20-step walks.
fn tiny_config(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let text = std::fs::read_to_string(root.join("smoke.toml"))
        .unwrap()
        .replace("\"robot.toml\"", &format!("{:?}", root.join("robot.toml").display().to_string()))
        .replace("\"sim.toml\"", &format!("{:?}", root.join("sim.toml").display().to_string()))
        .replace("episode_steps = 50", "episode_steps = 20");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs a one-shot command with each write point failing in turn (k = 1, 2, …) until it
/// gets through; after every failure the folder `watched` is exactly as before and holds
/// no temporary. Returns (failures, k at which it succeeded).
fn every_write_point(what: &str, args: &[&str], watched: &Path) -> (usize, usize) {
    let before = snapshot(watched);
    let mut failures = 0;
    let mut k = 1;
    loop {
        let out = spotdog(args, Some(format!("nospace@{k}")));
        if out.ok {
            assert!(!out.stderr.contains("No space"), "{what} @{k}: {}", out.stderr);
            println!("{what:<28} no space at write 1..{k:<4} {failures:>3} refused, files unchanged; then completed");
            return (failures, k);
        }
        failures += 1;
        assert_says_no_space(&out.stderr, watched, &format!("{what} @{k}"));
        let after = snapshot(watched);
        assert!(leftovers(&after).is_empty(), "{what} @{k}: leftovers {:?}", leftovers(&after));
        assert!(after == before, "{what} @{k}: files changed: {:?}", changed(&before, &after));
        k += 1;
        assert!(k < 2000, "{what}: more than 2000 write points?");
    }
}

/// Asserts two snapshots equal, naming the files that differ (not their bytes).
#[track_caller]
fn assert_same(a: &Snapshot, b: &Snapshot, what: &str) {
    assert!(a == b, "{what}: these files differ: {:?}", changed(a, b));
}

fn changed(a: &Snapshot, b: &Snapshot) -> Vec<String> {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.into_iter().filter(|k| a.get(*k) != b.get(*k)).cloned().collect()
}

/// A finished tiny run in `dir/name`, trained without faults.
fn trained(dir: &Path, name: &str) -> PathBuf {
    let run = dir.join(name);
    let out = spotdog(&["train", "--config", s(&tiny_config(dir)), "--out", s(&run)], None);
    assert!(out.ok, "{}", out.stderr);
    run
}

#[test]
fn train_with_each_write_point_failing_leaves_a_run_that_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let reference = run_files(&trained(dir.path(), "reference"));
    let config = tiny_config(dir.path());
    let (mut refused, mut figure_only) = (0, 0);
    for k in 1.. {
        let run = dir.path().join(format!("k{k}"));
        let out = spotdog(&["train", "--config", s(&config), "--out", s(&run)], Some(format!("nospace@{k}")));
        let files = snapshot(&run);
        assert!(leftovers(&files).is_empty(), "@{k}: leftovers {:?}", leftovers(&files));
        if out.ok && !out.stderr.contains("No space") {
            println!(
                "train (new run)              no space at write 1..{k:<4} {refused:>3} stopped + resumed exact, {figure_only} figure only; then completed"
            );
            assert_same(&run_files(&run), &reference, "the run");
            assert!(k > 50, "train reached only {k} write points");
            return;
        }
        assert_says_no_space(&out.stderr, &run, &format!("train @{k}"));
        if out.ok {
            // The run is saved; only its reward curve was not drawn.
            figure_only += 1;
            assert!(out.stderr.contains("spotdog plot"), "{}", out.stderr);
        } else {
            refused += 1;
        }
        if !run.join("config.toml").exists() {
            // Failed before the run existed: nothing of it is there.
            assert!(!run.exists(), "@{k}: {files:?}");
            continue;
        }
        let again = spotdog(&["train", "--resume", s(&run)], None);
        assert!(again.ok, "resume after @{k}: {}", again.stderr);
        assert_same(&run_files(&run), &reference, &format!("resumed after no space at write {k}"));
    }
}

#[test]
fn extending_a_run_with_each_write_point_failing_changes_nothing_or_extends_it() {
    let dir = tempfile::tempdir().unwrap();
    let reference = trained(dir.path(), "reference");
    assert!(spotdog(&["train", "--resume", s(&reference), "--iterations", "4"], None).ok);
    let reference = run_files(&reference);
    for k in 1.. {
        let run = trained(dir.path(), &format!("k{k}"));
        let before = snapshot(&run);
        let out = spotdog(&["train", "--resume", s(&run), "--iterations", "4"], Some(format!("nospace@{k}")));
        if out.ok && !out.stderr.contains("No space") {
            println!(
                "train --resume --iterations  no space at write 1..{k:<4} {:>3} refused or stopped; then completed",
                k - 1
            );
            return;
        }
        assert_says_no_space(&out.stderr, &run, &format!("extend @{k}"));
        let after = snapshot(&run);
        assert!(leftovers(&after).is_empty(), "@{k}: leftovers {:?}", leftovers(&after));
        if k == 1 {
            // The first write is the extended config: refused, the run as it was.
            assert!(after == before, "{:?}", changed(&before, &after));
        }
        assert!(spotdog(&["train", "--resume", s(&run), "--iterations", "4"], None).ok);
        assert_same(&run_files(&run), &reference, &format!("extended after no space at write {k}"));
    }
}

#[test]
fn a_run_whose_last_stage_decays_its_step_is_not_extended_and_stays_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let config = tiny_config(dir.path());
    let text = std::fs::read_to_string(&config).unwrap();
    let decaying = text.replacen(
        "name = \"steep\"\niterations = 2\n",
        "name = \"steep\"\niterations = 2\nstep_size_end = 0.01\n",
        1,
    );
    assert_ne!(decaying, text, "the tiny run's last stage is `steep`, 2 iterations");
    std::fs::write(&config, decaying).unwrap();
    let run = dir.path().join("run");
    let out = spotdog(&["train", "--config", s(&config), "--out", s(&run)], None);
    assert!(out.ok, "{}", out.stderr);
    let before = snapshot(&run);
    let out = spotdog(&["train", "--resume", s(&run), "--iterations", "4"], None);
    assert!(!out.ok, "a decaying last stage was extended");
    for needle in ["step_size_end", "\"steep\"", "--iterations 4", s(&run)] {
        assert!(out.stderr.contains(needle), "the refusal lacks `{needle}`: {}", out.stderr);
    }
    assert_same(&snapshot(&run), &before, "refused extension");
}

#[test]
fn one_shot_commands_with_each_write_point_failing_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let run = trained(dir.path(), "run");
    let mut rows = Vec::new();
    // Every output already there with other contents: a failure must leave them so.
    let junk = |paths: &[PathBuf]| {
        for p in paths {
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, "an earlier version\n").unwrap();
        }
    };
    junk(&[run.join("reward.png"), run.join("reward.svg")]);
    rows.push(("plot", every_write_point("plot", &["plot", s(&run)], &run)));

    let dump = dir.path().join("dump");
    rows.push(("config dump", every_write_point("config dump", &["config", "dump", "--out", s(&dump)], dir.path())));

    let exported = dir.path().join("export");
    assert!(spotdog(&["export", "--out", s(&exported)], None).ok);
    junk(&[exported.join("spotdog.c")]);
    rows.push(("export (replacing one)", every_write_point("export", &["export", "--out", s(&exported)], dir.path())));

    let grid = dir.path().join("grid");
    junk(&[grid.join("grid.csv"), grid.join("grid.txt")]);
    let grid_args =
        ["eval", "--grid", "--grid-slopes", "5", "--grid-headings", "0,90", "--seconds", "2", "--out", s(&grid)];
    rows.push(("eval --grid --out", every_write_point("eval --grid --out", &grid_args, dir.path())));

    let (trace, gif) = (dir.path().join("walk.csv"), dir.path().join("walk.gif"));
    junk(&[trace.clone(), gif.clone()]);
    let eval_args = ["eval", "--slope", "5", "--seconds", "2", "--trace", s(&trace), "--animate", s(&gif)];
    rows.push(("eval --trace --animate", every_write_point("eval --trace --animate", &eval_args, dir.path())));

    junk(&[run.join("select.csv"), run.join("policy_selected.toml")]);
    let select_args =
        ["select", "--run", s(&run), "--seeds", "101", "--seconds", "3", "--slopes", "5", "--limits", "30"];
    rows.push(("select", every_write_point("select", &select_args, &run)));

    for (what, (failures, reached)) in rows {
        assert!(failures >= 5, "{what}: only {failures} write points before success at {reached}");
    }
}

#[test]
fn report_with_each_write_point_failing_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report");
    for f in ["report.md", "fig4_attitude_0deg.png"] {
        std::fs::create_dir_all(&report).unwrap();
        std::fs::write(report.join(f), "an earlier version\n").unwrap();
    }
    let report_args = ["report", "--paper-only", "--seeds", "1", "--out", s(&report)];
    let (failures, _) = every_write_point("report", &report_args, dir.path());
    assert!(failures >= 20, "report: only {failures} write points");
}

/// Starts `args` stalled at write point `k`, waits until it is there, kills it (SIGKILL).
fn kill_at(args: &[&str], k: usize) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spotdog"))
        .args(args)
        .env(spotdog::io::FAULT_VAR, format!("stall@{k}"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run spotdog");
    let stderr = child.stderr.take().unwrap();
    let stalled =
        BufReader::new(stderr).lines().map_while(Result::ok).any(|l| l.contains("fault stall at write point"));
    if stalled {
        child.kill().unwrap();
    }
    child.wait().unwrap();
    stalled
}

#[test]
fn training_killed_at_write_points_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let reference = run_files(&trained(dir.path(), "reference"));
    let config = tiny_config(dir.path());
    // Every third write point: inside the config's write, between the temporary files of
    // a checkpoint, halfway through one, between its renames, in the figures.
    for (kills, k) in (1..).step_by(3).enumerate() {
        let run = dir.path().join(format!("k{k}"));
        if !kill_at(&["train", "--config", s(&config), "--out", s(&run)], k) {
            println!("train killed (SIGKILL)       at write 1..{k} every 3rd: {kills} kills, each resumed exact");
            assert!(kills > 15, "only {kills} kill points");
            return;
        }
        if !run.join("config.toml").exists() {
            continue;
        }
        let out = spotdog(&["train", "--resume", s(&run)], None);
        assert!(out.ok, "resume after a kill at write {k}: {}", out.stderr);
        let files = snapshot(&run);
        assert!(leftovers(&files).is_empty(), "after a kill at {k} and resume: {:?}", leftovers(&files));
        assert_same(&run_files(&run), &reference, &format!("resumed after a kill at write {k}"));
    }
}

#[test]
fn a_sweep_killed_or_out_of_space_is_run_again_to_the_same_summary() {
    let dir = tempfile::tempdir().unwrap();
    let config = tiny_config(dir.path());
    let sweep = |out: &Path| -> Vec<String> {
        let c = s(&config).to_string();
        ["sweep", "--config", &c, "--seeds", "1,2", "--paper-only", "--claim-seeds", "1", "--out", s(out)]
            .map(String::from)
            .to_vec()
    };
    let summary = |out: &Path| {
        // The summary without its wall-time column and the runs' folders.
        let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
        let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let skip: Vec<usize> = ["train_s", "run_dir"].iter().filter_map(|c| head.iter().position(|h| h == c)).collect();
        assert_eq!(skip.len(), 2, "{head:?}");
        text.lines()
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| !skip.contains(i))
                    .map(|(_, f)| f)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>()
    };
    let reference = dir.path().join("reference");
    let argv = sweep(&reference);
    assert!(spotdog(&argv.iter().map(String::as_str).collect::<Vec<_>>(), None).ok);
    let expected = summary(&reference);
    // Its report (`report --sweep`) with each write point failing in turn.
    let report = dir.path().join("sweep-report");
    std::fs::create_dir_all(&report).unwrap();
    std::fs::write(report.join("report.md"), "an earlier version\n").unwrap();
    let (failures, _) =
        every_write_point("report --sweep", &["report", "--sweep", s(&reference), "--out", s(&report)], dir.path());
    assert!(failures >= 8, "report --sweep: {failures}");
    let mut rows = (0, 0);
    for k in [1, 40, 100, 150, 190] {
        for kill in [false, true] {
            let out = dir.path().join(format!("k{k}-{kill}"));
            let owned = sweep(&out);
            let argv: Vec<&str> = owned.iter().map(String::as_str).collect();
            if kill {
                if !kill_at(&argv, k) {
                    continue;
                }
                rows.1 += 1;
            } else {
                let r = spotdog(&argv, Some(format!("nospace@{k}")));
                if r.ok && !r.stderr.contains("No space") {
                    continue;
                }
                assert_says_no_space(&r.stderr, &out, &format!("sweep @{k}"));
                rows.0 += 1;
            }
            let again = spotdog(&argv, None);
            assert!(again.ok, "the sweep run again after write {k}: {}", again.stderr);
            let files = snapshot(&out);
            assert!(leftovers(&files).is_empty(), "{:?}", leftovers(&files));
            assert_eq!(
                summary(&out),
                expected,
                "sweep after {} at write {k}",
                if kill { "a kill" } else { "no space" }
            );
        }
    }
    println!("sweep                        {} no space, {} killed; each run again to the same summary", rows.0, rows.1);
    assert!(rows.0 == 5 && rows.1 == 5, "{rows:?}");
}

/// What a damaged run folder must get from `train --resume RUN --iterations 4`.
enum Expect {
    /// Refused, unchanged, with a message holding these words; and after doing what it
    /// says (if anything), resumed exactly.
    Refused(&'static [&'static str], Option<fn(&Path)>),
    /// Resumed to the bytes of an undamaged run.
    Resumed,
}

fn edit(path: &Path, f: impl FnOnce(String) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, f(text)).unwrap();
}

fn restore_latest(run: &Path) {
    std::fs::copy(run.join("history/iteration_0003.toml"), run.join("policy_latest.toml")).unwrap();
}

#[test]
fn damaged_run_folders_are_resumed_or_refused_unchanged() {
    type Damage = fn(&Path);
    let cases: Vec<(&str, Damage, Expect)> = vec![
        (
            "log.csv cut mid-row",
            |r| {
                let b = std::fs::read(r.join("log.csv")).unwrap();
                std::fs::write(r.join("log.csv"), &b[..b.len() - 40]).unwrap();
            },
            Expect::Refused(&["log.csv", "restore it"], None),
        ),
        (
            "log.csv cut by a row",
            |r| edit(&r.join("log.csv"), |t| t.lines().take(3).map(|l| format!("{l}\n")).collect()),
            Expect::Refused(&["log.csv", "cut short"], None),
        ),
        (
            "log.csv with a foreign header",
            |r| edit(&r.join("log.csv"), |t| t.replacen("iteration,stage", "step,phase", 1)),
            Expect::Refused(&["log.csv", "header"], None),
        ),
        ("log.csv missing", |r| std::fs::remove_file(r.join("log.csv")).unwrap(), Expect::Refused(&["log.csv"], None)),
        (
            "policy_latest.toml missing",
            |r| std::fs::remove_file(r.join("policy_latest.toml")).unwrap(),
            Expect::Refused(&["policy_latest.toml", "copy history/iteration_0003.toml"], Some(restore_latest)),
        ),
        (
            "policy_latest.toml corrupted",
            |r| std::fs::write(r.join("policy_latest.toml"), "W = [[1.0, \n").unwrap(),
            Expect::Refused(&["policy_latest.toml", "restore policy_latest.toml"], Some(restore_latest)),
        ),
        (
            "policy_best.toml missing",
            |r| std::fs::remove_file(r.join("policy_best.toml")).unwrap(),
            Expect::Refused(&["policy_best.toml"], None),
        ),
        (
            "config.toml edited",
            |r| edit(&r.join("config.toml"), |t| t.replacen("step_size = 0.02", "step_size = 0.03", 1)),
            Expect::Refused(&["config.toml was edited"], None),
        ),
        (
            "config.toml not TOML",
            |r| std::fs::write(r.join("config.toml"), "[[[\n").unwrap(),
            Expect::Refused(&["config.toml"], None),
        ),
        (
            "history/ missing",
            |r| std::fs::remove_dir_all(r.join("history")).unwrap(),
            Expect::Refused(&["history"], None),
        ),
        (
            "history/ with a gap",
            |r| std::fs::remove_file(r.join("history/iteration_0001.toml")).unwrap(),
            Expect::Refused(&["iteration_0001.toml is missing"], None),
        ),
        (
            "stray files of the user",
            |r| {
                std::fs::write(r.join("notes.txt"), "mine\n").unwrap();
                std::fs::write(r.join("history/notes.txt"), "mine\n").unwrap();
            },
            Expect::Resumed,
        ),
        (
            "a killed write's temporaries",
            |r| {
                std::fs::write(r.join(".policy_latest.toml.tmp-4242"), "half a pol").unwrap();
                std::fs::write(r.join("history/.iteration_0003.toml.old-4242"), "an old one").unwrap();
            },
            Expect::Resumed,
        ),
        (
            "a checkpoint killed before its commit point",
            // log.csv, policy_best.toml and history/ already at iteration 3, policy_latest.toml at 2.
            |r| {
                std::fs::copy(r.join("history/iteration_0002.toml"), r.join("policy_latest.toml")).unwrap();
            },
            Expect::Resumed,
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    let extend = |run: &Path| spotdog(&["train", "--resume", s(run), "--iterations", "4"], None);
    let reference = trained(dir.path(), "reference");
    assert!(extend(&reference).ok);
    let reference = run_files(&reference);
    let (mut refused, mut resumed) = (0, 0);
    for (i, (what, damage, expect)) in cases.iter().enumerate() {
        let run = trained(dir.path(), &format!("case{i}"));
        damage(&run);
        let before = snapshot(&run);
        let out = match expect {
            // Resumed first, then extended like the reference.
            Expect::Resumed => match spotdog(&["train", "--resume", s(&run)], None) {
                r if r.ok => extend(&run),
                r => r,
            },
            Expect::Refused(..) => extend(&run),
        };
        match expect {
            Expect::Refused(words, fix) => {
                assert!(!out.ok, "{what}: resumed");
                for w in *words {
                    assert!(out.stderr.contains(w), "{what}: the message lacks {w:?}: {}", out.stderr);
                }
                for debug in ["Os {", "Custom {", "kind:"] {
                    assert!(!out.stderr.contains(debug), "{what}: Rust debug text in {}", out.stderr);
                }
                assert!(snapshot(&run) == before, "{what}: changed {:?}", changed(&before, &snapshot(&run)));
                // Plain --resume refuses it too, and changes nothing.
                assert!(!spotdog(&["train", "--resume", s(&run)], None).ok, "{what}");
                assert!(snapshot(&run) == before, "{what}: --resume changed {:?}", changed(&before, &snapshot(&run)));
                let message = out.stderr.trim().replace('\n', " ");
                match fix {
                    Some(fix) => {
                        fix(&run);
                        let again = extend(&run);
                        assert!(again.ok, "{what}, fixed as told: {}", again.stderr);
                        assert_same(&run_files(&run), &reference, &format!("{what}, fixed as told"));
                        println!("{what:<44} refused, unchanged; done as told, resumed exact: {message}");
                    }
                    None => println!("{what:<44} refused, unchanged: {message}"),
                }
                refused += 1;
            }
            Expect::Resumed => {
                assert!(out.ok, "{what}: {}", out.stderr);
                let mut files = run_files(&run);
                assert!(leftovers(&snapshot(&run)).is_empty(), "{what}: {:?}", leftovers(&snapshot(&run)));
                // The user's own files stay, untouched.
                for stray in ["notes.txt", "history/notes.txt"] {
                    if let Some(b) = before.get(stray) {
                        assert_eq!(files.remove(stray).as_ref(), Some(b), "{what}");
                    }
                }
                assert_same(&files, &reference, what);
                println!("{what:<44} resumed exact");
                resumed += 1;
            }
        }
    }
    println!("damaged run folders: {refused} refused unchanged, {resumed} resumed exact");
}
