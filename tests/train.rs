//! The trainer: ARS finds a known optimum, runs are bit-identical whatever the thread
//! count, a resumed run equals an uninterrupted one, bad configs and policy files are
//! refused by name, and the run directory holds what it should.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use spotdog::ars;
use spotdog::cluster::Cluster;
use spotdog::config::{Algorithm, ConfigError, RandomizeConfig, Setup};
use spotdog::policy;
use spotdog::rundir::RunDir;
use spotdog::train::{self, LogRow, TrainSummaryView};

fn smoke() -> Setup {
    Setup::load(Path::new("configs/smoke.toml")).unwrap()
}

fn train_in(setup: &Setup, dir: &Path, threads: usize, stop_after: Option<usize>) -> train::TrainSummary {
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

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// The log without its wall-clock column.
fn log_without_time(dir: &Path) -> Vec<String> {
    read(dir, "log.csv").lines().map(|l| l.rsplit_once(',').map(|(a, _)| a.to_string()).unwrap_or_default()).collect()
}

#[test]
fn ars_converges_on_a_quadratic_with_a_known_optimum() {
    let optimum: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
    let reward = |theta: &[f64]| -theta.iter().zip(&optimum).map(|(t, o)| (t - o).powi(2)).sum::<f64>();
    let mut theta = vec![0.0; 20];
    let start = -reward(&theta);
    for it in 0..300 {
        let step = ars::Step {
            seed: 5,
            iteration: it,
            directions: 8,
            top: 4,
            step_size: 0.05,
            noise: 0.05,
            mask: None,
            mirror: None,
        };
        ars::iterate(&mut theta, &step, &Cluster::local(), |p, _| Ok((reward(p), ()))).unwrap();
    }
    let end = -reward(&theta);
    assert!(end < 0.01 * start, "squared distance to the optimum went from {start} to {end}");
}

#[test]
fn ars_with_a_mask_trains_only_the_unmasked_parameters() {
    let optimum: Vec<f64> = (0..20).map(|i| (i as f64 * 0.37).sin()).collect();
    let reward = |theta: &[f64]| -theta.iter().zip(&optimum).map(|(t, o)| (t - o).powi(2)).sum::<f64>();
    let mask: Vec<bool> = (0..20).map(|i| i % 3 == 0).collect();
    let start: Vec<f64> = (0..20).map(|i| 0.1 * i as f64).collect();
    let mut theta = start.clone();
    for it in 0..300 {
        let step = ars::Step {
            seed: 5,
            iteration: it,
            directions: 8,
            top: 4,
            step_size: 0.05,
            noise: 0.05,
            mask: Some(&mask),
            mirror: None,
        };
        ars::iterate(&mut theta, &step, &Cluster::local(), |p, _| {
            // Every rollout sees the frozen parameters exactly as they were.
            for i in (0..20).filter(|i| !mask[*i]) {
                assert_eq!(p[i].to_bits(), start[i].to_bits());
            }
            Ok((reward(p), ()))
        })
        .unwrap();
    }
    let trained_gap = |th: &[f64]| (0..20).filter(|i| mask[*i]).map(|i| (th[i] - optimum[i]).powi(2)).sum::<f64>();
    assert!(
        trained_gap(&theta) < 0.02 * trained_gap(&start),
        "the trained parameters went from {} to {} off the optimum",
        trained_gap(&start),
        trained_gap(&theta)
    );
    for i in (0..20).filter(|i| !mask[*i]) {
        assert_eq!(theta[i].to_bits(), start[i].to_bits(), "frozen parameter {i} moved");
    }
}

#[test]
fn the_same_seed_gives_bit_identical_runs_with_one_and_two_threads() {
    let setup = smoke();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&setup, a.path(), 1, None);
    train_in(&setup, b.path(), 2, None);
    for f in ["policy_best.toml", "policy_latest.toml", "config.toml"] {
        assert_eq!(read(a.path(), f), read(b.path(), f), "{f} differs");
    }
    assert_eq!(log_without_time(a.path()), log_without_time(b.path()));
    // A different seed is a different run.
    let mut other = setup.clone();
    other.seed = 2;
    let c = tempfile::tempdir().unwrap();
    train_in(&other, c.path(), 2, None);
    assert_ne!(read(a.path(), "policy_latest.toml"), read(c.path(), "policy_latest.toml"));
}

#[test]
fn domain_randomisation_changes_the_rollouts_but_not_the_determinism() {
    let mut setup = smoke();
    setup.randomize = Some(RandomizeConfig {
        friction: [0.3, 0.5],
        body_mass_scale: [1.1, 1.3],
        servo_torque_scale: [0.6, 0.8],
        start_ramp_s: Some([0.0, 0.5]),
    });
    let (a, b, plain) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let ra = train_in(&setup, a.path(), 1, None);
    train_in(&setup, b.path(), 2, None);
    assert_eq!(read(a.path(), "policy_latest.toml"), read(b.path(), "policy_latest.toml"));
    assert_eq!(log_without_time(a.path()), log_without_time(b.path()));
    // The randomised rollouts walk another robot on other ground; the evaluation walks
    // the nominal robot, so iteration 0 (before any update) is the same.
    let nominal = Setup { randomize: None, ..smoke() };
    let rp = train_in(&nominal, plain.path(), 2, None);
    assert_eq!(ra.log[0].eval_mean, rp.log[0].eval_mean);
    assert_ne!(ra.log[1].rollout_mean, rp.log[1].rollout_mean);
    // The ranges travel with the run: a resumed run reads them back.
    let resolved = Setup::load_resolved(&a.path().join("config.toml")).unwrap();
    assert_eq!(resolved.randomize, setup.randomize);
}

#[test]
fn a_resumed_run_ends_bit_identical_to_an_uninterrupted_one() {
    let setup = smoke();
    let (whole, parts) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&setup, whole.path(), 2, None);
    let first = train_in(&setup, parts.path(), 2, Some(1));
    assert!(first.interrupted && first.log.last().unwrap().iteration == 1);
    let resumed_setup = Setup::load_resolved(&parts.path().join("config.toml")).unwrap();
    assert_eq!(resumed_setup, setup);
    let second = train_in(&resumed_setup, parts.path(), 1, None);
    assert!(!second.interrupted);
    for f in ["policy_best.toml", "policy_latest.toml"] {
        assert_eq!(read(whole.path(), f), read(parts.path(), f), "{f} differs after resume");
    }
    for it in 0..=setup.settings().total_iterations() {
        let (a, b) = (RunDir::new(whole.path()).history(it), RunDir::new(parts.path()).history(it));
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{} differs after resume", b.display());
    }
    assert_eq!(log_without_time(whole.path()), log_without_time(parts.path()));
}

#[test]
fn the_run_directory_holds_config_log_and_policies() {
    let setup = smoke();
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(&setup, dir.path(), 2, None);
    let total = setup.settings().total_iterations();
    assert_eq!(summary.log.len(), total + 1, "iteration 0 plus one row per iteration");
    let log = read(dir.path(), "log.csv");
    let header = log.lines().next().unwrap();
    for col in [
        "iteration",
        "stage",
        "rollout_mean",
        "sigma_r",
        "update_norm",
        "eval_mean",
        "eval_5deg",
        "eval_11deg",
        "eval_distance_m",
        "env_steps",
        "elapsed_s",
    ] {
        assert!(header.split(',').any(|c| c == col), "no column {col}");
    }
    let stages: Vec<&str> = log.lines().skip(1).map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(stages, ["gentle", "gentle", "steep", "steep"]);
    let (best, prov) = policy::load(&dir.path().join("policy_best.toml")).unwrap();
    assert_eq!(prov.iteration, summary.best_iteration);
    assert_eq!(prov.config_hash, setup.hash());
    let best_row = &summary.log[summary.best_iteration];
    assert_eq!(prov.eval_reward, Some(best_row.eval_mean));
    assert!(summary.log.iter().all(|r| r.eval_mean <= best_row.eval_mean));
    assert!(best.w.iter().flatten().all(|v| v.is_finite()));
    // history/ keeps every iteration's policy: the best one is there, the last one is
    // the latest, and each carries its own iteration and evaluation.
    let history: Vec<_> = std::fs::read_dir(RunDir::new(dir.path()).history_dir()).unwrap().collect();
    assert_eq!(history.len(), total + 1, "one policy per iteration, from 0");
    for row in &summary.log {
        let (_, p) = policy::load(&RunDir::new(dir.path()).history(row.iteration)).unwrap();
        assert_eq!((p.iteration, p.eval_reward), (row.iteration, Some(row.eval_mean)));
    }
    let (from_history, _) = policy::load(&RunDir::new(dir.path()).history(summary.best_iteration)).unwrap();
    assert_eq!(from_history.w, best.w);
    assert_eq!(
        read(&RunDir::new(dir.path()).history_dir(), &format!("iteration_{total:04}.toml")),
        read(dir.path(), "policy_latest.toml")
    );
    // A second start in the same directory is refused, and the run is untouched.
    let before = read(dir.path(), "policy_latest.toml");
    let err = train::start(&setup, dir.path()).unwrap_err().to_string();
    assert!(err.contains("already holds a run") && err.contains("--resume"), "{err}");
    assert_eq!(before, read(dir.path(), "policy_latest.toml"));
}

#[test]
fn v2t_saves_and_restores_its_normaliser() {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    let dir = tempfile::tempdir().unwrap();
    train_in(&setup, dir.path(), 2, None);
    let (p, prov) = policy::load(&dir.path().join("policy_latest.toml")).unwrap();
    assert_eq!(prov.algorithm, "v2-t");
    let n = p.normalizer.clone().expect("a V2-t policy carries its normaliser");
    assert!(n.count > 100);
    assert!(n.mean[10] < -0.05, "slope pitch mean {} on 5–11° uphill", n.mean[10]);
    // The normaliser changes what the policy does: it is part of the policy.
    let obs = [0.01; spotdog::obs::OBS_DIM];
    let mut plain = p.clone();
    plain.normalizer = None;
    assert_ne!(p.act(&obs), plain.act(&obs));
}

fn setup_with(edit: impl Fn(&str) -> String) -> Result<Setup, ConfigError> {
    let dir = tempfile::tempdir().unwrap();
    for f in ["robot.toml", "sim.toml"] {
        std::fs::copy(Path::new("configs").join(f), dir.path().join(f)).unwrap();
    }
    // The paper run's config: the default's curriculum without the layout and the third stage.
    let text = edit(&std::fs::read_to_string("configs/train_fall_line.toml").unwrap());
    std::fs::write(dir.path().join("train.toml"), text).unwrap();
    Setup::load(&dir.path().join("train.toml"))
}

fn refused(edit: impl Fn(&str) -> String, needles: &[&str]) {
    let err = setup_with(edit).expect_err("the edited config was accepted").to_string();
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`: {err}");
    }
}

#[test]
fn bad_training_configs_are_refused_by_name() {
    refused(|t| t.replace("noise = 0.03", "noise = 0.03\nlearning = 1"), &["train.toml", "learning"]);
    refused(
        |t| t.replace("top_directions = 8", "top_directions = 17"),
        &["ars.top_directions", "17", "ars.directions = 16"],
    );
    refused(|t| t.replace("step_size = 0.02", "step_size = 0.0"), &["ars.step_size", "positive"]);
    refused(|t| t.replace("step_size = 0.02", "step_size = -0.1"), &["ars.step_size", "-0.1"]);
    refused(
        |t| t.replacen("slopes_deg = [5.0, 6.0, 7.0]", "slopes_deg = []", 1),
        &["stage[0].slopes_deg", "at least one slope"],
    );
    refused(|t| t.replace("robot = \"robot.toml\"", "robot = \"nowhere.toml\""), &["nowhere.toml"]);
    refused(|t| t.replace("algorithm = \"v2-t\"", "algorithm = \"v3\""), &["algorithm", "v3"]);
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
    refused(randomize("[1.0, 0.5]"), &["randomize.friction", "[1, 0.5]", "low <= high"]);
    refused(randomize("[0.0, 0.5]"), &["randomize.friction", "0.05"]);
    refused(
        |t| format!("{}\n[randomize]\nfriction = [0.5, 1.0]\n", without_randomize(t)),
        &["train.toml", "body_mass_scale"],
    );
    assert!(setup_with(randomize("[0.5, 1.0]")).unwrap().randomize.is_some());
    let with_ramp =
        |ramp: &'static str| move |t: &str| format!("{}start_ramp_s = {ramp}\n", randomize("[0.5, 1.0]")(t));
    refused(with_ramp("[1.0, -1.0]"), &["randomize.start_ramp_s", "-1", "between 0 and 10"]);
    assert_eq!(setup_with(with_ramp("[0.0, 1.0]")).unwrap().randomize.and_then(|r| r.start_ramp_s), Some([0.0, 1.0]));
    assert!(setup_with(|t| without_randomize(t).to_string()).unwrap().randomize.is_none());
    let err = Setup::load(Path::new("configs/missing.toml")).unwrap_err().to_string();
    assert!(err.contains("configs/missing.toml"), "{err}");
    // The defaults themselves are fine, and the built-in copy matches the files.
    assert!(setup_with(|t| t.to_string()).is_ok());
    let on_disk = Setup::load(Path::new("configs/train.toml")).unwrap();
    assert_eq!(on_disk, Setup::builtin());
    assert_eq!(on_disk.settings().total_iterations(), 130);
}

#[test]
fn bad_policy_files_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let setup = smoke();
    train_in(&setup, dir.path(), 2, None);
    let good = read(dir.path(), "policy_best.toml");
    let check = |text: String, needles: &[&str]| {
        let err = policy::from_toml(&text, "bad.toml").expect_err("accepted").to_string();
        for n in needles {
            assert!(err.contains(n), "message lacks `{n}`: {err}");
        }
    };
    // One row short.
    let mut lines: Vec<&str> = good.lines().collect();
    let row = lines.iter().position(|l| l.contains("# z_shift_RR")).unwrap();
    lines.remove(row);
    check(lines.join("\n"), &["bad.toml", "`w` has 11 rows", "expected 12"]);
    // A weight that is not finite.
    let nan = good.replacen("    [", "    [nan, ", 1);
    check(nan, &["bad.toml", "row 0", "12 entries"]);
    let inf = {
        let line = good.lines().find(|l| l.contains("# step_length_FL")).unwrap();
        let first = line.trim_start().trim_start_matches('[').split(',').next().unwrap();
        good.replacen(first, "inf", 1)
    };
    check(inf, &["w[0][0]", "finite"]);
    // Another layout of the observation.
    check(good.replace("\"roll_t-2\", \"pitch_t-2\"", "\"pitch_t-2\", \"roll_t-2\""), &["observation", "layout"]);
    check(good.replace("spotdog-policy-1", "spotdog-policy-9"), &["format", "spotdog-policy-9"]);
    check("w = 3".to_string(), &["bad.toml"]);
    let err = policy::load(Path::new("no/such/policy.toml")).unwrap_err().to_string();
    assert!(err.contains("no/such/policy.toml"), "{err}");
    // And the good file round-trips exactly.
    let (p, prov) = policy::from_toml(&good, "good.toml").unwrap();
    assert_eq!(policy::to_toml(&p, &prov), good);
}

#[test]
fn cutting_the_curriculum_keeps_a_valid_resolved_config() {
    let mut setup = Setup::builtin();
    let mut t = setup.settings();
    t.set_total_iterations(5);
    assert_eq!(t.stage.len(), 1, "the steep stage gets no iterations and is dropped");
    assert_eq!(t.total_iterations(), 5);
    setup.set_settings(t);
    let dir = tempfile::tempdir().unwrap();
    train::start(&setup, dir.path()).unwrap();
    assert_eq!(Setup::load_resolved(&dir.path().join("config.toml")).unwrap(), setup);
    let mut longer = Setup::builtin().settings();
    longer.set_total_iterations(250);
    assert_eq!(longer.stage.iter().map(|s| s.iterations).collect::<Vec<_>>(), [40, 49, 161]);
}

#[test]
fn a_stage_that_trains_some_observations_leaves_the_rest_of_the_policy_exactly() {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    // The second stage walks every heading on hills too, and trains only the slope roll.
    setup.stage[1].headings_deg = vec![0.0, 90.0, 225.0];
    setup.stage[1].terrains =
        vec![spotdog::sim::terrain::TerrainKind::Plane, spotdog::sim::terrain::TerrainKind::Hills];
    setup.stage[1].train_observations = vec!["slope_roll_t".into()];
    let dir = tempfile::tempdir().unwrap();
    train_in(&setup, dir.path(), 2, None);
    let (after_first, _) = policy::load(&dir.path().join("history/iteration_0001.toml")).unwrap();
    let (last, _) = policy::load(&dir.path().join("policy_latest.toml")).unwrap();
    let (n1, n3) = (after_first.normalizer.unwrap(), last.normalizer.unwrap());
    let roll = spotdog::env::OBS_NAMES.iter().position(|n| *n == "slope_roll_t").unwrap();
    for i in 0..spotdog::obs::PAPER_DIM {
        let same = (0..12).all(|a| after_first.w[a][i].to_bits() == last.w[a][i].to_bits())
            && n1.mean[i].to_bits() == n3.mean[i].to_bits()
            && n1.std(i).to_bits() == n3.std(i).to_bits();
        assert_eq!(same, i != roll, "observation component {i}: frozen {}", i != roll);
    }
    assert_eq!(n3.count_of(roll), n3.count);
    assert!(n3.count_of(0) < n3.count, "frozen components stop counting");
    // Saved and reloaded, the per-component counts come back.
    let text = read(dir.path(), "policy_latest.toml");
    assert!(text.contains("counts = ["), "{text}");
}

#[test]
fn a_cross_slope_run_trains_the_paper_block_as_a_paper_run_until_a_stage_adds_the_rest() {
    // Stage 1 trains the paper's components only: its iterations are the paper run's, to
    // the bit (the paper block of W is perturbed by the same draws, the extra columns stay
    // zero). Stage 2 trains the cross-slope components only, on headings across the slope.
    let paper_names: Vec<String> = spotdog::obs::ObsLayout::Paper.names().iter().map(|s| s.to_string()).collect();
    let mut paper = smoke();
    paper.ars.algorithm = Algorithm::V2t;
    let mut cross = paper.clone();
    cross.ars.observation = spotdog::obs::ObsLayout::CrossSlope;
    cross.stage[0].train_observations = paper_names;
    cross.stage[1].headings_deg = vec![90.0, 270.0];
    cross.stage[1].train_observations =
        ["cross_slope_roll_t", "cross_slope_t", "cross_slope_x_yaw_t", "cross_slope_x_roll_t"]
            .map(String::from)
            .to_vec();
    let (dp, dc) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&paper, dp.path(), 2, None);
    let summary = train_in(&cross, dc.path(), 2, None);
    let first = cross.stage[0].iterations;
    // The evaluation walks the fall line, where the cross-slope components stay zero:
    // stage 2 leaves it as it was, to the bit, and on a tie the later iteration is the best.
    assert!(summary.log[first + 1..].iter().all(|r| r.eval_mean == summary.log[first].eval_mean));
    let top = summary.log.iter().map(|r| r.eval_mean).fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(Some(summary.best_iteration), summary.log.iter().rposition(|r| r.eval_mean == top));
    let name = format!("history/iteration_{first:04}.toml");
    let (p, _) = policy::load(&dp.path().join(&name)).unwrap();
    let (c, _) = policy::load(&dc.path().join(&name)).unwrap();
    assert_eq!(c.layout, spotdog::obs::ObsLayout::CrossSlope);
    assert_eq!(c.flat()[..132], p.flat()[..], "the paper block after stage 1");
    assert!(c.flat()[132..].iter().all(|v| *v == 0.0), "the cross-slope columns wait for stage 2");
    assert_eq!(
        c.normalizer,
        p.normalizer.map(|mut n| {
            n.counts = vec![n.count; 11];
            n
        })
    );
    // After stage 2 the paper block is as it was and the cross-slope columns have moved.
    let (end, _) = policy::load(&dc.path().join("policy_latest.toml")).unwrap();
    assert_eq!(end.flat()[..132], c.flat()[..132]);
    assert!(end.flat()[132..].iter().any(|v| *v != 0.0));
    let text = read(dc.path(), "policy_latest.toml");
    assert!(text.contains("\"cross_slope_x_roll_t\"]"), "{text}");
}

#[test]
fn a_paper_run_naming_a_cross_slope_component_is_refused() {
    refused(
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
    refused(
        |t| t.replace("init_std = 0.0", "init_std = 0.0\nobservation = \"wide\""),
        &["observation", "wide", "paper", "cross-slope"],
    );
}

#[test]
fn a_stage_naming_an_unknown_observation_is_refused() {
    refused(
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
fn a_finished_run_extended_by_more_iterations_equals_a_longer_run() {
    let setup = smoke();
    let (short, long) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&setup, short.path(), 2, None);
    let extended = train::extend(&setup, short.path(), 5).unwrap();
    assert_eq!(extended.extended_from, [setup.hash()]);
    assert_eq!(Setup::load_resolved(&short.path().join("config.toml")).unwrap(), extended);
    train_in(&extended, short.path(), 2, None);
    let mut longer = setup.clone();
    let mut t = longer.settings();
    t.set_total_iterations(5);
    longer.set_settings(t);
    train_in(&longer, long.path(), 1, None);
    assert_eq!(log_without_time(short.path()), log_without_time(long.path()));
    for f in ["policy_latest.toml", "policy_best.toml", "history/iteration_0005.toml"] {
        let (a, _) = policy::load(&short.path().join(f)).unwrap();
        let (b, _) = policy::load(&long.path().join(f)).unwrap();
        assert_eq!(policy::fingerprint(&a), policy::fingerprint(&b), "{f}");
    }
    // Shorter is refused, and the run directory is left as it was.
    let before = read(short.path(), "config.toml");
    let err = train::extend(&extended, short.path(), 4).unwrap_err().to_string();
    assert!(err.contains("5 iterations") && err.contains("would not extend"), "{err}");
    assert_eq!(before, read(short.path(), "config.toml"));
}

#[test]
fn a_mirrored_run_treats_left_and_right_alike() {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    setup.ars.mirror = true;
    let dir = tempfile::tempdir().unwrap();
    train_in(&setup, dir.path(), 2, None);
    let (p, _) = policy::load(&dir.path().join("policy_latest.toml")).unwrap();
    let theta = p.flat();
    assert!(theta.iter().any(|v| *v != 0.0), "the run trained");
    // Every parameter is its mirror partner's, signed, to the bit.
    for (k, (partner, sign)) in p.mirror_pairs().into_iter().enumerate() {
        assert_eq!(theta[k].to_bits(), (sign * theta[partner]).to_bits(), "parameter {k}");
    }
    // The normaliser saw every state and its mirror image: the components that change
    // sign have no mean.
    let n = p.normalizer.as_ref().unwrap();
    for i in 0..spotdog::obs::PAPER_DIM {
        if spotdog::obs::OBS_MIRROR_SIGN[i] < 0.0 {
            assert!(n.mean[i].abs() < 1e-9 * n.std(i), "component {i}: mean {}", n.mean[i]);
        }
    }
    // So the policy answers a mirrored state with the mirrored action.
    let s: [f64; spotdog::obs::OBS_DIM] = std::array::from_fn(|i| 0.01 * (i as f64 + 1.0) * (-1f64).powi(i as i32));
    let mirrored: [f64; spotdog::obs::OBS_DIM] = std::array::from_fn(|i| s[i] * spotdog::obs::OBS_MIRROR_SIGN[i]);
    let (a, b) = (p.act(&s), p.act(&mirrored));
    for (i, ai) in a.iter().enumerate() {
        let bj = b[spotdog::gait::mirror_action(i)];
        assert!((ai - bj).abs() < 1e-9 * (1.0 + ai.abs()), "action {i}: {ai} against {bj}");
    }
    // Without mirror, the same run is not symmetric.
    setup.ars.mirror = false;
    let plain = tempfile::tempdir().unwrap();
    train_in(&setup, plain.path(), 2, None);
    let (q, _) = policy::load(&plain.path().join("policy_latest.toml")).unwrap();
    let t = q.flat();
    assert!(q.mirror_pairs().into_iter().enumerate().any(|(k, (j, s))| t[k] != s * t[j]));
}

/// The smoke run with a third stage that starts from the policy the second stage's
/// held-out walks chose, and whose own policies are judged for shipping.
fn choosing() -> Setup {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    setup.ars.mirror = true;
    setup.ars.observation = spotdog::obs::ObsLayout::CrossSlope;
    setup.stage[1].choose = spotdog::config::Judge::FallLine;
    let mut across = setup.stage[1].clone();
    across.name = "across".into();
    across.headings_deg = vec![90.0, 270.0];
    across.train_observations = ["cross_slope_roll_t", "cross_slope_t", "cross_slope_x_yaw_t", "cross_slope_x_roll_t"]
        .map(String::from)
        .to_vec();
    across.start = spotdog::config::Start::Chosen;
    across.choose = spotdog::config::Judge::AnyHeading;
    setup.stage.push(across);
    setup.choose =
        Some(spotdog::config::ChooseConfig { seeds: "5".into(), grid_seed: 5, hills_seeds: "5".into(), every: 1 });
    setup
}

#[test]
fn a_run_that_chooses_writes_the_policy_it_ships_and_every_judgement() {
    let setup = choosing();
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(&setup, dir.path(), 2, None);
    // Stage 2 (iterations 2 and 3) and stage 3 (4 and 5) were judged; the shipped policy
    // is one of stage 3's, byte for byte its history file but for the provenance.
    let (iteration, judgement) = summary.chosen.clone().expect("the run chose");
    assert!([4, 5].contains(&iteration), "{iteration}");
    assert!(judgement.beyond.is_some(), "stage 3 walks beyond the fall line");
    let csv = read(dir.path(), "choose.csv");
    let judged: Vec<&str> = csv.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(judged, ["4", "5"], "{csv}");
    let (shipped, prov) = policy::load(&RunDir::new(dir.path()).selected()).unwrap();
    let (from_history, _) = policy::load(&dir.path().join(format!("history/iteration_{iteration:04}.toml"))).unwrap();
    assert_eq!((shipped, prov.iteration), (from_history, iteration));
    // Stage 3 starts from stage 2's choice, and the fall line stays it: the paper block of
    // the shipped policy is that of iteration 2 or 3.
    let paper = |i: usize| {
        let (p, _) = policy::load(&dir.path().join(format!("history/iteration_{i:04}.toml"))).unwrap();
        p.flat()[..132].to_vec()
    };
    let end = paper(iteration);
    assert!(end == paper(2) || end == paper(3));
    // A resumed run that stopped at the stage boundary chooses the same, to the bit.
    let again = tempfile::tempdir().unwrap();
    let stopped = train_in(&setup, again.path(), 1, Some(3));
    assert!(stopped.interrupted && stopped.chosen.is_none());
    train_in(&setup, again.path(), 2, None);
    for f in ["policy_selected.toml", "policy_latest.toml", "choose.csv"] {
        assert_eq!(read(again.path(), f), read(dir.path(), f), "{f}");
    }
    assert_eq!(log_without_time(again.path()), log_without_time(dir.path()));
}

#[test]
fn choosing_without_its_settings_is_refused_by_name() {
    let section = "\n[choose]\nseeds = \"101-110\"\ngrid_seed = 101\nhills_seeds = \"101-110\"\nevery = 5\n";
    let judged =
        |t: &str| t.replace("slopes_deg = [9.0, 10.0, 11.0]", "slopes_deg = [9.0, 10.0, 11.0]\nchoose = \"fall-line\"");
    refused(judged, &["stage[1].choose", "[choose]"]);
    refused(
        |t| t.replace("slopes_deg = [9.0, 10.0, 11.0]", "slopes_deg = [9.0, 10.0, 11.0]\nstart = \"chosen\""),
        &["stage[1].start", "chosen", "an earlier stage that judges"],
    );
    refused(
        |t| format!("{}{}", judged(t), section.replace("\"101-110\"\ngrid", "\"101-x\"\ngrid")),
        &["choose.seeds", "101-x"],
    );
    refused(|t| format!("{}{}", judged(t), section.replace("every = 5", "every = 0")), &["choose.every", "at least 1"]);
    refused(|t| t.replace("init_std = 0.0", "init_std = 0.0\nmirror = 1"), &["mirror"]);
    let ok = setup_with(|t| format!("{}{}", judged(t), section)).unwrap();
    assert_eq!(ok.choose.unwrap().seed_list(), (101..=110).collect::<Vec<u64>>());
}
