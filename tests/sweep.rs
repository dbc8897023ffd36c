//! `spotdog sweep` alone (no MPI): recipes × seeds become run directories, each run's
//! shipped policy is judged on the claims beside the PID, the summary holds one row per
//! run and the spread per recipe, a finished sweep is read back rather than retrained,
//! and `spotdog report --sweep` draws it.

use std::path::Path;

use spotdog::cluster::Cluster;
use spotdog::config::Setup;
use spotdog::sweep::{self, JudgeSpec, RunResult};

fn smoke() -> Setup {
    Setup::load(Path::new("configs/smoke.toml")).unwrap()
}

fn spec() -> JudgeSpec {
    JudgeSpec { claim_seeds: vec![1, 2], pid: spotdog::pid::PidConfig::builtin(), beyond: false }
}

fn run(out: &Path) -> Vec<RunResult> {
    let recipes = sweep::recipes(&smoke(), &[sweep::parse_set("ars.step_size=0.02,0.05").unwrap()]).unwrap();
    sweep::sweep(&recipes, &[1, 2], out, &spec(), &Cluster::local(), &|_| {}).unwrap()
}

#[test]
fn a_sweep_trains_every_recipe_and_seed_and_summarises_their_claims() {
    let dir = tempfile::tempdir().unwrap();
    let results = run(dir.path());
    let names: Vec<(String, u64)> = results.iter().map(|r| (r.recipe.clone(), r.seed)).collect();
    assert_eq!(
        names,
        [("ars.step_size=0.02", 1), ("ars.step_size=0.02", 2), ("ars.step_size=0.05", 1), ("ars.step_size=0.05", 2)]
            .map(|(r, s)| (r.to_string(), s))
    );
    for r in &results {
        // The smoke run chooses nothing itself: it ships its best policy, judged on both
        // claim slopes for both seeds, beside the PID on the same walks.
        assert_eq!(r.shipped, "policy_best.toml");
        assert!(Path::new(&r.dir).join("policy_best.toml").exists());
        let j = &r.judgement;
        assert_eq!(j.policy.slopes.len(), 2);
        assert!(j.policy.slopes.iter().all(|s| s.walks == 2));
        assert_eq!(j.pid.as_ref().map(|q| q.slopes.len()), Some(2));
        assert!(j.beyond.is_none(), "paper only");
    }
    // Different training seeds train different policies.
    assert_ne!(results[0].judgement, results[1].judgement);
    let [csv, json, md] = sweep::write_summary(dir.path(), &results, &[1, 2]).unwrap();
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 5);
    let md = std::fs::read_to_string(&md).unwrap();
    assert!(md.contains("## Per recipe") && md.contains("| ars.step_size=0.05 | 2 |"), "{md}");
    let back: Vec<RunResult> = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(back, results);
    // Run again, the finished runs are read, not retrained: the same results.
    let before = std::fs::read(Path::new(&results[0].dir).join("log.csv")).unwrap();
    assert_eq!(run(dir.path()), results);
    assert_eq!(std::fs::read(Path::new(&results[0].dir).join("log.csv")).unwrap(), before);
    // The report of the sweep folder: the tables and the figure.
    let rep = dir.path().join("report");
    let files = spotdog::report::sweep_report(dir.path(), &rep).unwrap();
    assert!(files.iter().any(|f| f.ends_with("fig_sweep.png")));
    let text = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(text.contains("4 runs") && text.contains("## Per run") && text.contains("fig_sweep.png"), "{text}");
    let png = std::fs::read(rep.join("fig_sweep.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
}

#[test]
fn a_folder_without_a_sweep_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let err = spotdog::report::sweep_report(dir.path(), &dir.path().join("r")).unwrap_err().to_string();
    assert!(err.contains("summary.json") && err.contains("spotdog sweep --out"), "{err}");
    std::fs::write(dir.path().join("summary.json"), "[{\"recipe\": 3}]").unwrap();
    let err = spotdog::report::sweep_report(dir.path(), &dir.path().join("r")).unwrap_err().to_string();
    assert!(err.contains("is not a sweep summary"), "{err}");
    assert!(!dir.path().join("r").exists(), "nothing written");
}
