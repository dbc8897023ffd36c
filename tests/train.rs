//! The trainer: runs are bit-identical whatever the thread count, a resumed or extended
//! run equals an uninterrupted one, stages train only what they name, the run directory
//! holds what it should, and a run that chooses writes the policy it ships.

mod common;

use common::{log_without_time, read, smoke, train_in};
use spotdog::config::{Algorithm, RandomizeConfig, Setup};
use spotdog::policy;
use spotdog::rundir::RunDir;
use spotdog::train;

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
        ..RandomizeConfig::default()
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

/// Trains `setup` (two stages) and returns its summary and the policies its second stage
/// starts from and ends with.
fn the_second_stage(
    setup: &spotdog::config::Setup,
) -> (train::TrainSummary, policy::LinearPolicy, policy::LinearPolicy) {
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(setup, dir.path(), 2, None);
    let load = |i: usize| policy::load(&dir.path().join(format!("history/iteration_{i:04}.toml"))).unwrap().0;
    let first = setup.stage[0].iterations;
    (summary, load(first), load(first + setup.stage[1].iterations))
}

/// The smoke run under V2-t reading `layout`, its first stage training the paper's columns.
fn paper_first(layout: spotdog::obs::ObsLayout) -> Setup {
    let mut setup = smoke();
    setup.ars.algorithm = Algorithm::V2t;
    setup.ars.observation = layout;
    setup.stage[0].train_observations = spotdog::obs::ObsLayout::Paper.names().iter().map(|s| s.to_string()).collect();
    setup
}

#[test]
fn a_stage_that_cancels_the_cross_slope_starts_from_its_start_with_that_column_set() {
    // Stage 2 starts by cancelling the steady cross slope and trains the other three
    // cross-slope columns: its cross_slope_roll_t column is the cancellation of stage 1's
    // last policy, to the bit, the paper block is untouched and the fall line walks alike.
    let mut setup = paper_first(spotdog::obs::ObsLayout::CrossSlope);
    setup.stage[1].headings_deg = vec![90.0, 270.0];
    setup.stage[1].cancel_cross_slope = true;
    setup.stage[1].train_observations =
        ["cross_slope_t", "cross_slope_x_yaw_t", "cross_slope_x_roll_t"].map(String::from).to_vec();
    let (summary, before, after) = the_second_stage(&setup);
    let first = setup.stage[0].iterations;
    let mut cancelled = before.clone();
    assert!(cancelled.cancel_cross_slope());
    let column = spotdog::env::OBS_NAMES.iter().position(|n| *n == "cross_slope_roll_t").unwrap();
    assert!((0..12).any(|a| cancelled.w[a][column] != 0.0) && (0..12).all(|a| before.w[a][column] == 0.0));
    for a in 0..12 {
        assert_eq!(after.w[a][column].to_bits(), cancelled.w[a][column].to_bits(), "action {a}");
        assert_eq!(after.w[a][..11], before.w[a][..11], "the paper block, action {a}");
    }
    assert!(summary.log[first + 1..].iter().all(|r| r.eval_mean == summary.log[first].eval_mean));
}

#[test]
fn a_stage_that_cancels_the_turns_slope_pitch_starts_from_its_start_with_that_column_set() {
    // Stage 2 starts by cancelling the turn's answer to a steady slope pitch and trains the
    // two command columns: its command_turn_x_slope_pitch_t column is the cancellation of
    // stage 1's last policy, to the bit, and every other column but the two trained is
    // untouched, so an unsteered walk walks alike.
    let mut setup = paper_first(spotdog::obs::ObsLayout::Turn);
    setup.stage[1].cancel_turn_slope_pitch = spotdog::config::TurnCancel::Start;
    setup.stage[1].commands = true;
    setup.commands = Some(spotdog::config::CommandsConfig { change_s: [0.5, 1.0], ..Default::default() });
    setup.stage[1].train_observations = ["command_speed_t", "command_yaw_rate_t"].map(String::from).to_vec();
    let (summary, before, after) = the_second_stage(&setup);
    let first = setup.stage[0].iterations;
    let mut cancelled = before.clone();
    assert!(cancelled.cancel_turn_slope_pitch());
    let column = |name: &str| spotdog::env::OBS_NAMES.iter().position(|n| *n == name).unwrap();
    let (product, speed, rate) =
        (column("command_turn_x_slope_pitch_t"), column("command_speed_t"), column("command_yaw_rate_t"));
    assert!((0..12).any(|a| cancelled.w[a][product] != 0.0) && (0..12).all(|a| before.w[a][product] == 0.0));
    for a in 0..12 {
        assert_eq!(after.w[a][product].to_bits(), cancelled.w[a][product].to_bits(), "action {a}");
        for c in (0..spotdog::env::OBS_NAMES.len()).filter(|&c| c != product && c != speed && c != rate) {
            assert_eq!(after.w[a][c].to_bits(), before.w[a][c].to_bits(), "w[{a}][{c}]");
        }
    }
    assert!((0..12).any(|a| after.w[a][speed] != 0.0 || after.w[a][rate] != 0.0), "the command columns trained");
    assert!(summary.log[first + 1..].iter().all(|r| r.eval_mean == summary.log[first].eval_mean));
}

#[test]
fn a_stage_that_sets_the_turn_attenuation_trains_and_writes_its_policies_with_it() {
    // Stage 2 starts by setting the turn attenuation and trains the two command columns
    // with steered rollouts: its policies carry it (the one it starts from does not), the
    // unsteered evaluation walks alike, and the same stage without it trains otherwise.
    let mut setup = paper_first(spotdog::obs::ObsLayout::Command);
    setup.stage[1].turn_attenuation = Some(0.5);
    setup.stage[1].commands = true;
    setup.commands = Some(spotdog::config::CommandsConfig { change_s: [0.5, 1.0], ..Default::default() });
    setup.stage[1].train_observations = ["command_speed_t", "command_yaw_rate_t"].map(String::from).to_vec();
    let (summary, before, after) = the_second_stage(&setup);
    let first = setup.stage[0].iterations;
    assert_eq!((before.turn_attenuation, after.turn_attenuation), (0.0, 0.5));
    assert!(summary.log[first + 1..].iter().all(|r| r.eval_mean == summary.log[first].eval_mean));
    let mut plain = setup.clone();
    plain.stage[1].turn_attenuation = None;
    let (_, _, without) = the_second_stage(&plain);
    assert_eq!(without.turn_attenuation, 0.0);
    assert_ne!(without.w, after.w, "the steered rollouts walked with the attenuation");
    // Faded with the slope (to none on 20°; the stage walks 9° and 11°, where about half
    // of it is left), it is set too and trains otherwise again.
    let mut faded = setup.clone();
    faded.stage[1].turn_attenuation_fade_deg = Some(20.0);
    let (_, before, with_fade) = the_second_stage(&faded);
    assert_eq!((before.turn_attenuation_fade_rad, with_fade.turn_attenuation_fade_rad), (0.0, 20f64.to_radians()));
    assert_ne!(with_fade.w, after.w, "the steered rollouts walked with the faded attenuation");
}

#[test]
fn frozen_weights_stay_at_zero_with_their_mirror_images_and_the_rest_is_searched() {
    // The x shifts' answer to the slope pitch held at W = 0's zero in a mirrored search,
    // and one leg's step length to the roll, whose mirror image is held with it.
    let mut setup = smoke();
    setup.ars.mirror = true;
    setup.ars.frozen = vec!["x_shift:slope_pitch_t".into(), "step_length_FL:roll_t".into()];
    let dir = tempfile::tempdir().unwrap();
    train_in(&setup, dir.path(), 2, None);
    let total: usize = setup.stage.iter().map(|s| s.iterations).sum();
    let (p, _) = policy::load(&dir.path().join(format!("history/iteration_{total:04}.toml"))).unwrap();
    let names = spotdog::env::OBS_NAMES;
    let (pitch, roll) =
        (names.iter().position(|n| *n == "slope_pitch_t").unwrap(), names.iter().position(|n| *n == "roll_t").unwrap());
    for a in 4..8 {
        assert_eq!(p.w[a][pitch], 0.0, "x shift {a}");
    }
    assert_eq!((p.w[0][roll], p.w[1][roll]), (0.0, 0.0), "step length FL and its mirror image FR");
    assert!(p.w[2][roll] != 0.0 && p.w[8][pitch] != 0.0, "the rest is searched");
}

#[test]
fn a_command_run_trains_as_the_cross_slope_run_until_a_stage_steers_and_names_the_command() {
    // The smoke run as a cross-slope run, and as a command run whose second stage steers
    // its rollouts and trains the command columns: the first stage, which names the other
    // columns only, is the cross-slope run's to the bit.
    let names = |l: spotdog::obs::ObsLayout| l.names().iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut cross = smoke();
    cross.ars.observation = spotdog::obs::ObsLayout::CrossSlope;
    cross.stage[0].train_observations = names(spotdog::obs::ObsLayout::CrossSlope);
    let mut command = cross.clone();
    command.ars.observation = spotdog::obs::ObsLayout::Command;
    command.stage[1].commands = true;
    command.stage[1].train_observations = ["yaw_t", "command_speed_t", "command_yaw_rate_t"].map(String::from).to_vec();
    command.commands = Some(spotdog::config::CommandsConfig { change_s: [0.5, 1.0], ..Default::default() });
    let (dx, dc) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&cross, dx.path(), 2, None);
    let summary = train_in(&command, dc.path(), 2, None);
    let first = cross.stage[0].iterations;
    let name = format!("history/iteration_{first:04}.toml");
    let (x, _) = policy::load(&dx.path().join(&name)).unwrap();
    let (c, _) = policy::load(&dc.path().join(&name)).unwrap();
    assert_eq!(c.layout, spotdog::obs::ObsLayout::Command);
    assert_eq!(c.flat()[..180], x.flat()[..], "the cross-slope layout's blocks after stage 1");
    assert!(c.flat()[180..].iter().all(|v| *v == 0.0), "the command columns wait for stage 2");
    // The steered stage trains the command columns (and nothing it does not name).
    let (end, _) = policy::load(&dc.path().join("policy_latest.toml")).unwrap();
    assert!(end.w.iter().any(|r| r[15] != 0.0 || r[16] != 0.0), "{:?}", end.w);
    assert!(end.w.iter().zip(&c.w).all(|(a, b)| a[..8] == b[..8] && a[9..15] == b[9..15]));
    assert!(summary.log.len() > first);
}

/// The smoke run as a command run: its first stage trains the cross-slope layout's
/// columns, its second walks steered rollouts and trains the command columns `second`.
fn steered_smoke(second: &[&str]) -> Setup {
    let mut setup = smoke();
    setup.ars.observation = spotdog::obs::ObsLayout::Command;
    setup.stage[0].train_observations =
        spotdog::obs::ObsLayout::CrossSlope.names().iter().map(|s| s.to_string()).collect();
    setup.stage[1].commands = true;
    setup.stage[1].train_observations = second.iter().map(|s| s.to_string()).collect();
    setup.commands = Some(spotdog::config::CommandsConfig { change_s: [0.5, 1.0], ..Default::default() });
    setup
}

#[test]
fn a_turn_run_is_the_command_run_to_the_bit_until_a_stage_names_the_turn() {
    // The same steered run read through the command layout and through the turn layout:
    // while no stage names the turn's two columns, every iteration is the command run's
    // (the turn block is drawn after the others, and those columns stay zero); a steered
    // stage that names them moves them.
    let command = steered_smoke(&["command_speed_t", "command_yaw_rate_t"]);
    let mut turn = command.clone();
    turn.ars.observation = spotdog::obs::ObsLayout::Turn;
    let mut named = turn.clone();
    named.stage[1].train_observations.extend(["command_turn_t", "command_turn_x_slope_pitch_t"].map(String::from));
    let (dc, dt, dn) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (sc, st) = (train_in(&command, dc.path(), 2, None), train_in(&turn, dt.path(), 2, None));
    train_in(&named, dn.path(), 2, None);
    let rewards = |s: &spotdog::train::TrainSummary| s.log.iter().map(|r| r.eval_mean.to_bits()).collect::<Vec<_>>();
    assert_eq!(rewards(&sc), rewards(&st));
    let (c, _) = policy::load(&dc.path().join("policy_latest.toml")).unwrap();
    let (t, _) = policy::load(&dt.path().join("policy_latest.toml")).unwrap();
    let (n, _) = policy::load(&dn.path().join("policy_latest.toml")).unwrap();
    assert_eq!(t.layout, spotdog::obs::ObsLayout::Turn);
    let command_params = c.num_params();
    assert_eq!(t.flat()[..command_params], c.flat()[..], "every block of the command layout");
    assert!(t.flat()[command_params..].iter().all(|v| *v == 0.0), "the turn columns, never named");
    let turn_columns = spotdog::obs::COMMAND_DIM..spotdog::obs::TURN_DIM;
    assert!(n.w.iter().any(|r| r[turn_columns.clone()].iter().any(|v| *v != 0.0)), "named, they move");
    let text = read(dn.path(), "policy_latest.toml");
    assert!(text.contains("\"command_turn_x_slope_pitch_t\"]"), "{text}");
}

#[test]
fn a_steep_run_is_the_turn_run_to_the_bit_and_its_steepness_stage_leaves_5_deg_alone() {
    // Read through the steep layout, a run whose stages never name the steepness columns
    // is the turn run, iteration for iteration (their block is drawn last and stays zero).
    // A second stage that trains only them on 9-11 deg moves them and walks 11 deg
    // otherwise, while the evaluation's 5 deg walk stays the first stage's, to the bit
    // (the steepness reads zero up to 8.5 deg).
    let mut turn = paper_first(spotdog::obs::ObsLayout::Turn);
    turn.stage[1].train_observations = turn.stage[0].train_observations.clone();
    let mut steep = turn.clone();
    steep.ars.observation = spotdog::obs::ObsLayout::Steep;
    let mut named = steep.clone();
    named.stage[1].train_observations = ["steep_t", "steep_x_pitch_t"].map(String::from).to_vec();
    let (dt, ds, dn) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (st, ss) = (train_in(&turn, dt.path(), 2, None), train_in(&steep, ds.path(), 2, None));
    let sn = train_in(&named, dn.path(), 2, None);
    let rewards = |s: &spotdog::train::TrainSummary| s.log.iter().map(|r| r.eval_mean.to_bits()).collect::<Vec<_>>();
    assert_eq!(rewards(&st), rewards(&ss));
    let (t, _) = policy::load(&dt.path().join("policy_latest.toml")).unwrap();
    let (s, _) = policy::load(&ds.path().join("policy_latest.toml")).unwrap();
    let (n, _) = policy::load(&dn.path().join("policy_latest.toml")).unwrap();
    assert_eq!(s.layout, spotdog::obs::ObsLayout::Steep);
    assert_eq!(s.flat()[..t.num_params()], t.flat()[..]);
    assert!(s.flat()[t.num_params()..].iter().all(|v| *v == 0.0), "never named");
    let steep_columns = spotdog::obs::TURN_DIM..spotdog::obs::OBS_DIM;
    assert!(n.w.iter().any(|r| r[steep_columns.clone()].iter().any(|v| *v != 0.0)), "named, they move");
    let first = named.stage[0].iterations;
    let (start, _) = policy::load(&dn.path().join(format!("history/iteration_{first:04}.toml"))).unwrap();
    for (a, (row, was)) in n.w.iter().zip(&start.w).enumerate() {
        assert_eq!(
            row[..spotdog::obs::TURN_DIM],
            was[..spotdog::obs::TURN_DIM],
            "action {a}: only the steepness trains"
        );
    }
    let at = |s: &spotdog::train::TrainSummary, i: usize| s.log[i].eval_per_slope.clone();
    let (five, eleven) = (0, named.eval.slopes_deg.len() - 1);
    assert_eq!(named.eval.slopes_deg[five], 5.0);
    for i in first + 1..=first + named.stage[1].iterations {
        assert_eq!(at(&sn, i)[five].to_bits(), at(&sn, first)[five].to_bits(), "iteration {i}, 5 deg");
    }
    assert_ne!(at(&sn, first + named.stage[1].iterations)[eleven], at(&sn, first)[eleven]);
}

#[test]
fn a_stage_that_trains_only_the_command_columns_logs_the_evaluation_its_policies_walk() {
    // Its updates leave every unsteered walk as it was, so the run keeps the evaluation
    // instead of walking it again: what it logs is what its last policy walks.
    let setup = steered_smoke(&["command_speed_t", "command_yaw_rate_t", "command_yaw_rate_x_cross_slope_t"]);
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(&setup, dir.path(), 2, None);
    let (last, _) = policy::load(&dir.path().join("policy_latest.toml")).unwrap();
    assert!(last.w.iter().any(|r| r[15] != 0.0), "the stage trained the command columns");
    let seconds = setup.eval.episode_steps as f64 / setup.sim.physics.control_hz;
    let walked: Vec<f64> = setup
        .eval
        .slopes_deg
        .iter()
        .map(|s| {
            let scenario = spotdog::env::Scenario {
                terrain: spotdog::sim::terrain::TerrainKind::Plane,
                slope_rad: s.to_radians(),
                heading_rad: setup.eval.heading_deg.to_radians(),
                seed: setup.eval.seed,
            };
            let mut c = spotdog::eval::PolicyController { policy: last.clone() };
            spotdog::eval::evaluate(&setup.robot, &setup.sim, scenario, seconds, &mut c, false)
                .unwrap()
                .metrics
                .total_reward
        })
        .collect();
    let row = summary.log.last().unwrap();
    assert_eq!(row.eval_per_slope, walked);
    let first = setup.stage[0].iterations;
    assert!(summary.log[first + 1..].iter().all(|r| r.eval_per_slope == walked));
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
    setup.choose = Some(spotdog::config::ChooseConfig {
        seeds: "5".into(),
        grid_seed: 5,
        hills_seeds: "5".into(),
        every: 1,
        limit_share: 1.0,
    });
    setup
}

#[test]
fn a_stage_that_starts_from_the_chosen_policy_takes_the_last_judging_stages_choice() {
    // A fourth stage after the one judged on every heading, training the paper block
    // only: it starts from the third stage's choice (whose cross-slope block it keeps),
    // not from the second's, whose fall-line judgement could tie with it.
    let mut setup = choosing();
    let mut fourth = setup.stage[1].clone();
    fourth.name = "fourth".into();
    fourth.choose = spotdog::config::Judge::None;
    fourth.start = spotdog::config::Start::Chosen;
    fourth.train_observations = spotdog::obs::ObsLayout::Paper.names().iter().map(|s| s.to_string()).collect();
    setup.stage.push(fourth);
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(&setup, dir.path(), 2, None);
    let (chosen, _) = summary.chosen.expect("the run chose");
    assert!([4, 5].contains(&chosen), "{chosen}");
    let flat = |i: usize| policy::load(&RunDir::new(dir.path()).history(i)).unwrap().0.flat();
    assert!(flat(chosen)[132..].iter().any(|v| *v != 0.0));
    assert_eq!(flat(7)[132..], flat(chosen)[132..], "the fourth stage starts from the third's choice");
    assert_ne!(flat(7)[..132], flat(chosen)[..132], "and trains the paper block");
    // It carries the choice on, so the run ships where it ended: the last iteration.
    assert_eq!(summary.carried_to, Some(7));
    let (shipped, prov) = policy::load(&RunDir::new(dir.path()).selected()).unwrap();
    assert_eq!((shipped.flat(), prov.iteration), (flat(7), 7));
}

#[test]
fn a_steer_stage_that_chooses_ships_its_best_iteration_on_held_out_steered_walks() {
    // The choosing run as a turn run, with a last stage that trains the command columns
    // on steered rollouts from the third stage's choice and ships the best of its
    // iterations (6 and 7) on the held-out steered walks, each judged and shipped with
    // the turn's answer to a steady slope pitch cancelled.
    let mut setup = choosing();
    setup.ars.observation = spotdog::obs::ObsLayout::Turn;
    let mut steer = setup.stage[1].clone();
    steer.name = "steer".into();
    steer.choose = spotdog::config::Judge::None;
    steer.start = spotdog::config::Start::Chosen;
    steer.commands = true;
    steer.choose_steered = true;
    steer.cancel_turn_slope_pitch = spotdog::config::TurnCancel::Candidates;
    steer.choose_every = Some(1);
    steer.train_observations = ["command_speed_t", "command_yaw_rate_t"].map(String::from).to_vec();
    setup.stage.push(steer);
    setup.commands = Some(spotdog::config::CommandsConfig { change_s: [0.5, 1.0], ..Default::default() });
    let dir = tempfile::tempdir().unwrap();
    let summary = train_in(&setup, dir.path(), 2, None);
    let (chosen, _) = summary.chosen.clone().expect("the run chose");
    assert!([4, 5].contains(&chosen), "{chosen}");
    assert!(summary.steered_choice);
    // The summary says how long each choice took: the second and third stages' among
    // their iterations, each at the next stage's start, then the steered one.
    let times: Vec<((usize, usize), bool)> = summary.choice_times.iter().map(|c| (c.iterations, c.steered)).collect();
    assert_eq!(times, [((2, 3), false), ((4, 5), false), ((6, 7), true)]);
    assert!(summary.choice_times.iter().all(|c| c.seconds > 0.0 && c.seconds < summary.wall_s));
    // Every candidate's judgement, and the one with the lowest score (falls and short
    // turns first, a tie to the earlier) is what ships. The latest is walked first and to
    // the end; an earlier one stops once it ranks below it (blank: not walked).
    let csv = read(dir.path(), "choose_steered.csv");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| if v.is_empty() { f64::NAN } else { v.parse::<f64>().unwrap() }).collect())
        .collect();
    assert_eq!(rows.iter().map(|r| r[0] as usize).collect::<Vec<_>>(), [6, 7], "{csv}");
    let whole = |r: &Vec<f64>| r[11].is_nan();
    assert!(whole(&rows[1]), "{csv}");
    for r in &rows {
        // One turn in place, 16 turns, 4 straight walks, two heading holds (one seed each)
        // and the square (one field), or as many as it walked before it stopped.
        assert!(if whole(r) { r[1] == 24.0 } else { r[1] == r[11] && r[1] < 24.0 }, "{csv}");
        // The misses are the falls and the short turns in place.
        assert_eq!(r[2], r[3] + r[4], "{csv}");
    }
    let key = |r: &Vec<f64>| (r[2], r[10]);
    let best = if whole(&rows[0]) && key(&rows[0]) <= key(&rows[1]) { 6 } else { 7 };
    if !whole(&rows[0]) {
        assert!(key(&rows[0]) > key(&rows[1]), "a candidate stops only once it ranks below the best: {csv}");
    }
    assert_eq!(summary.carried_to, Some(best), "{csv}");
    // The stage trained without the cancellation (its history's turn-times-slope-pitch
    // column is the one of the choice it started from); what ships is the best iteration
    // with it.
    let history = |i: usize| policy::load(&RunDir::new(dir.path()).history(i)).unwrap().0;
    let product = spotdog::obs::TURN_DIM - 1;
    let start = history(chosen);
    assert!([6, 7].iter().all(|&i| (0..12).all(|a| history(i).w[a][product] == start.w[a][product])));
    let mut cancelled = history(best);
    assert!(cancelled.cancel_turn_slope_pitch());
    assert!((0..12).any(|a| cancelled.w[a][product] != history(best).w[a][product]));
    let (shipped, prov) = policy::load(&RunDir::new(dir.path()).selected()).unwrap();
    assert_eq!((shipped.flat(), prov.iteration), (cancelled.flat(), best));
    // Unsteered, the shipped policy is the third stage's choice: only the command
    // columns moved.
    let (chosen_policy, _) = policy::load(&RunDir::new(dir.path()).history(chosen)).unwrap();
    assert_eq!(shipped.unsteered(), chosen_policy.unsteered());
    // The same run on one thread chooses the same, to the bit.
    let one = tempfile::tempdir().unwrap();
    train_in(&setup, one.path(), 1, None);
    for f in ["policy_selected.toml", "choose_steered.csv"] {
        assert_eq!(read(one.path(), f), read(dir.path(), f), "{f}");
    }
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
    assert_eq!(summary.carried_to, None, "no stage after the last judging one: the choice ships");
    assert!(judgement.beyond.is_some(), "stage 3 walks beyond the fall line");
    let csv = read(dir.path(), "choose.csv");
    // Every stage's judgements stay: stage 2's on the fall line, stage 3's on every heading.
    let judged: Vec<(&str, &str)> =
        csv.lines().skip(1).map(|l| (l.split(',').next().unwrap(), l.split(',').nth(1).unwrap())).collect();
    assert_eq!(judged, [("2", "fall-line"), ("3", "fall-line"), ("4", "any-heading"), ("5", "any-heading")], "{csv}");
    let (shipped, prov) = policy::load(&RunDir::new(dir.path()).selected()).unwrap();
    let (from_history, _) = policy::load(&dir.path().join(format!("history/iteration_{iteration:04}.toml"))).unwrap();
    assert_eq!((shipped, prov.iteration), (from_history, iteration));
    let eval = summary.log.iter().find(|r| r.iteration == iteration).map(|r| r.eval_mean);
    assert_eq!(prov.eval_reward, eval, "the file names its iteration's evaluation reward");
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

/// The choosing run's first two stages with a second attempt at the second: a stage that
/// starts from where the first stage ended and is judged alike.
fn two_attempts(first_attempt_slopes_deg: Vec<f64>) -> Setup {
    let mut setup = choosing();
    setup.stage.truncate(2);
    setup.stage[1].slopes_deg = first_attempt_slopes_deg;
    let mut again = smoke().stage[1].clone();
    again.name = "steep-again".into();
    again.choose = spotdog::config::Judge::FallLine;
    again.start_from = Some(setup.stage[0].name.clone());
    setup.stage.push(again);
    setup
}

#[test]
fn a_second_attempt_at_a_stage_starts_where_the_named_stage_ended_and_is_chosen_among_with_the_first() {
    // Iterations 2-3 are the first attempt, 4-5 the second, from iteration 1's policy.
    let (a, b) = (two_attempts(vec![9.0, 11.0]), two_attempts(vec![5.0]));
    let (da, db) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (sa, _) = (train_in(&a, da.path(), 2, None), train_in(&b, db.path(), 1, None));
    let at = |d: &std::path::Path, i: usize| policy::load(&RunDir::new(d).history(i)).unwrap().0;
    // The first attempts differ (other slopes); the second attempts are alike to the
    // bit (W and normaliser): they depend on where the first stage ended, not on the
    // attempt before them.
    assert_ne!(at(da.path(), 3), at(db.path(), 3));
    for i in [4, 5] {
        assert_eq!(at(da.path(), i), at(db.path(), i), "iteration {i}");
    }
    let count = |i: usize| at(da.path(), i).normalizer.unwrap().count;
    assert!(count(1) < count(4) && count(4) < count(3), "{} {} {}", count(1), count(4), count(3));
    // The run's choice is the best of both attempts' candidates by their judgements.
    let (iterations, best) = best_in_choose_csv(da.path(), 0);
    assert_eq!(iterations, [2, 3, 4, 5]);
    let (chosen, _) = sa.chosen.expect("the run chose");
    assert_eq!(chosen, best);
}

/// The iterations `choose.csv` judged, and the best of them after the first `skip` by the
/// judgements it lists (misses straight up, beyond and of steadiness, then the score; a
/// tie to the earlier; a candidate stopped after some walks is not a choice).
fn best_in_choose_csv(dir: &std::path::Path, skip: usize) -> (Vec<usize>, usize) {
    let csv = read(dir, "choose.csv");
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let key = |r: &[&str]| {
        let n = |k: usize| r[k].parse::<usize>().unwrap();
        (n(2), n(3), n(4), r[5].parse::<f64>().unwrap())
    };
    let best = rows[skip..]
        .iter()
        .filter(|r| r.last().is_some_and(|s| s.is_empty()))
        .reduce(|x, y| if key(y) < key(x) { y } else { x })
        .unwrap();
    (rows.iter().map(|r| r[0].parse().unwrap()).collect(), best[0].parse().unwrap())
}

/// The choosing run with a second attempt at its third stage from the same start: the
/// second stage's choice.
fn two_traverses(first_attempt_headings_deg: Vec<f64>) -> Setup {
    let mut setup = choosing();
    setup.stage[2].headings_deg = first_attempt_headings_deg;
    let mut again = setup.stage[2].clone();
    again.name = "across-again".into();
    again.headings_deg = vec![90.0, 270.0];
    again.start_from = Some(setup.stage[1].name.clone());
    setup.stage.push(again);
    setup
}

#[test]
fn a_second_attempt_from_a_stages_choice_starts_from_it_again_and_is_chosen_among_with_the_first() {
    // Iterations 2-3 are judged on the fall line, 4-5 (the first traverse) and 6-7 (the
    // second, from the same choice) on every heading.
    let (a, b) = (two_traverses(vec![90.0, 270.0]), two_traverses(vec![45.0]));
    let (da, db) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (sa, _) = (train_in(&a, da.path(), 2, None), train_in(&b, db.path(), 1, None));
    let at = |d: &std::path::Path, i: usize| policy::load(&RunDir::new(d).history(i)).unwrap().0;
    assert_ne!(at(da.path(), 5), at(db.path(), 5));
    for i in [6, 7] {
        assert_eq!(at(da.path(), i), at(db.path(), i), "iteration {i}");
        // The fall line of the second stage's choice, as in the first traverse.
        assert_eq!(at(da.path(), i).flat()[..132], at(da.path(), 4).flat()[..132], "iteration {i}");
    }
    let (iterations, best) = best_in_choose_csv(da.path(), 2);
    assert_eq!(iterations, [2, 3, 4, 5, 6, 7]);
    let (chosen, _) = sa.chosen.expect("the run chose");
    assert_eq!(chosen, best);
}

#[test]
fn a_start_ranked_on_some_claim_slopes_is_the_candidate_with_the_fewest_misses_there() {
    // The third stage trains only the cross-slope columns, so its first iteration keeps
    // the start's paper block: the second stage's candidate (iteration 2 or 3) best on
    // the listed slope's held-out walks, the whole judgement breaking ties. On held-out
    // seed 7 with a 60% margin the two candidates tie on the whole count of misses
    // (iteration 2 the steadier), and iteration 3 misses fewer walks up 11°.
    let mut setup = choosing();
    let c = setup.choose.as_mut().unwrap();
    (c.seeds, c.limit_share) = ("7".into(), 0.6);
    let plan = spotdog::claims::Plan {
        seeds: vec![7],
        limit_share: 0.6,
        pid: Some(spotdog::pid::PidConfig::builtin()),
        beyond: None,
    };
    let mut starts = Vec::new();
    for on in [vec![], vec![5.0], vec![11.0]] {
        let mut setup = setup.clone();
        setup.stage[2].start_ranked_on_deg = on.clone();
        let dir = tempfile::tempdir().unwrap();
        train_in(&setup, dir.path(), 2, None);
        let at = |i: usize| policy::load(&RunDir::new(dir.path()).history(i)).unwrap().0;
        let key = |i: usize| {
            let j = spotdog::claims::judge(&setup, &at(i), &plan).unwrap();
            (j.fall_line_misses_on(&on), j.rank_key())
        };
        let best = if key(3).partial_cmp(&key(2)) == Some(std::cmp::Ordering::Less) { 3 } else { 2 };
        assert_eq!(at(4).flat()[..132], at(best).flat()[..132], "ranked on {on:?} deg");
        starts.push(best);
    }
    // The whole judgement and the 5° walks start from iteration 2, the 11° walks from 3.
    assert_eq!(starts, [2, 2, 3]);
}

#[test]
fn a_stage_with_its_own_rollout_length_trains_as_before_until_it_and_rolls_out_longer() {
    let paper = smoke();
    let mut longer = paper.clone();
    longer.stage[1].episode_steps = Some(80);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (sa, sb) = (train_in(&paper, a.path(), 1, None), train_in(&longer, b.path(), 2, None));
    let w = |dir: &std::path::Path, i: usize| policy::load(&RunDir::new(dir).history(i)).unwrap().0.flat();
    let first = paper.stage[0].iterations;
    assert_eq!(w(a.path(), first), w(b.path(), first), "the first stage rolls out as before");
    assert_ne!(w(a.path(), first + 1), w(b.path(), first + 1), "the second rolls out longer");
    // Every rollout of the second stage walked 30 control steps more (none fell so soon),
    // and the evaluations as many as before.
    let more = |s: &train::TrainSummary| s.log.last().unwrap().env_steps - s.log[first].env_steps;
    let rollouts = (2 * paper.ars.directions * paper.stage[1].iterations) as u64;
    assert_eq!(more(&sb) - more(&sa), rollouts * 30);
    assert_eq!(Setup::load_resolved(&b.path().join("config.toml")).unwrap().stage[1].episode_steps, Some(80));
    assert!(!read(a.path(), "config.toml").contains("episode_steps = 80"));
}

#[test]
fn a_stage_that_ranks_by_spread_trains_as_the_paper_until_it_and_its_run_file_says_so() {
    let mut paper = smoke();
    (paper.ars.directions, paper.ars.top_directions) = (4, 2);
    let mut spread = paper.clone();
    spread.stage[1].rank = Some(spotdog::config::Rank::Spread);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    train_in(&paper, a.path(), 1, None);
    train_in(&spread, b.path(), 2, None);
    let w = |dir: &std::path::Path, i: usize| {
        policy::load(&dir.join(format!("history/iteration_{i:04}.toml"))).unwrap().0.flat()
    };
    let first = paper.stage[0].iterations;
    assert_eq!(w(a.path(), first), w(b.path(), first), "the first stage ranks as the paper in both");
    let last = first + paper.stage[1].iterations;
    assert_ne!(w(a.path(), last), w(b.path(), last), "the spread kept other directions");
    // The run file says how the stage ranked, and a resumed run reads it back; the
    // paper's ranking is not written, so the default run's hash stays.
    assert_eq!(Setup::load_resolved(&b.path().join("config.toml")).unwrap().stage[1].rank, spread.stage[1].rank);
    let names_rank = |dir: &std::path::Path| read(dir, "config.toml").lines().any(|l| l.starts_with("rank ="));
    assert!(names_rank(b.path()) && !names_rank(a.path()));
}
