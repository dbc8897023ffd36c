//! `spotdog export`: the exported C controller, built with the system C compiler, against
//! the Rust controller — every servo target of recorded episodes to the bit in double,
//! within a stated bound in float — and walking the simulated robot in closed loop; and
//! (an ignored test the CI runs) cross-compiled for a Cortex-M7 and a Cortex-M4F and run
//! under QEMU on the same recorded walks.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::spotdog as cli;
use spotdog::config::Setup;
use spotdog::env::{Env, Recording, Scenario};
use spotdog::eval::PolicyController;
use spotdog::eval::{self, Metrics};
use spotdog::export;
use spotdog::onboard::{self, CommandLine, ContactSource, ExternalProgram, Onboard, Sample, ServoController, Targets};
use spotdog::policy::{self, LinearPolicy, Provenance};
use spotdog::sim::terrain::TerrainKind;
use spotdog::steer::{Command as SteerCommand, Schedule, Steering};

/// Exports `policy` into `dir` and builds its example program with `defines`.
fn build(setup: &Setup, policy: &LinearPolicy, prov: &Provenance, dir: &Path, defines: &[&str], name: &str) -> PathBuf {
    if !dir.join("spotdog_params.h").exists() {
        export::export(setup, policy, prov, "a test", dir).unwrap();
    }
    let exe = dir.join(name);
    let out = Command::new("cc")
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off"])
        .args(defines)
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("example_main.c"))
        .arg(dir.join("spotdog.c"))
        .arg("-lm")
        .output()
        .expect("the system C compiler `cc` runs");
    assert!(out.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&out.stderr));
    exe
}

fn scenario(terrain: TerrainKind, slope_deg: f64, heading_deg: f64, seed: u64) -> Scenario {
    Scenario { terrain, slope_rad: slope_deg.to_radians(), heading_rad: heading_deg.to_radians(), seed }
}

/// The episodes the comparisons replay: up and down the fall line, across it, a ramp and
/// hills, each 10 s of the policy walking.
fn scenarios() -> Vec<Scenario> {
    vec![
        scenario(TerrainKind::Plane, 11.0, 0.0, 1),
        scenario(TerrainKind::Plane, 5.0, 0.0, 2),
        scenario(TerrainKind::Plane, -11.0, 0.0, 3),
        scenario(TerrainKind::Plane, 7.0, 90.0, 4),
        scenario(TerrainKind::Ramp, 11.0, 0.0, 5),
        scenario(TerrainKind::Hills, 0.0, 30.0, 6),
    ]
}

/// A 10 s episode of `policy` in the simulator, every tick's sensor sample and targets kept.
fn record(setup: &Setup, policy: &LinearPolicy, sc: Scenario) -> Recording {
    record_steered(setup, policy, sc, None)
}

/// The same, steered by `schedule` as `spotdog eval --commands` steers a walk.
fn record_steered(setup: &Setup, policy: &LinearPolicy, sc: Scenario, schedule: Option<&Schedule>) -> Recording {
    let mut env = Env::recording(&setup.robot, &setup.sim, sc).unwrap();
    if let Some(s) = schedule {
        env.calibrate_gyro(setup.robot.steer.gyro_calibration_s);
        env.set_steering(Some(Steering::new(&setup.robot.steer, &setup.robot.gait, s.at(0.0).unwrap())));
    }
    let mut obs = env.observation();
    for k in 0..500 {
        if let Some(c) = schedule.and_then(|s| s.at(k as f64 * setup.sim.control_dt_s())) {
            env.set_command(c);
        }
        let step = env.step(&policy.act(&obs));
        obs = step.obs;
        if step.done {
            break;
        }
    }
    env.take_recording()
}

/// One line of the example program's input.
enum Input<'a> {
    Sample(&'a Sample),
    Steer(Option<SteerCommand>),
}

/// A recording's samples as a controller's input: the first, then one per tick; steered
/// by `schedule`, each control period's command goes in before the tick that starts it
/// (the last settling tick for the first period, then every SUBSTEPS-th tick).
fn inputs<'a>(setup: &Setup, rec: &'a Recording, schedule: Option<&Schedule>) -> Vec<Input<'a>> {
    let settle = (onboard::SETTLE_S / setup.sim.dt_s()).round() as usize;
    let sub = setup.sim.substeps_per_control();
    let mut out = vec![Input::Sample(rec.first.as_ref().unwrap())];
    let mut sent = schedule.and_then(|s| s.at(0.0));
    if sent.is_some() {
        out.push(Input::Steer(sent));
    }
    for (i, (_, sample)) in rec.ticks.iter().enumerate() {
        if let Some(s) = schedule
            && i + 1 >= settle
            && (i + 1 - settle).is_multiple_of(sub)
        {
            let k = (i + 1 - settle) / sub;
            let c = s.at(k as f64 * setup.sim.control_dt_s());
            if c != sent {
                sent = c;
                out.push(Input::Steer(c));
            }
        }
        out.push(Input::Sample(sample));
    }
    out
}

/// The Rust controller's answers (targets, pulse widths, what it commanded) to `inputs`:
/// one per sample.
fn rust_answers(setup: &Setup, policy: &LinearPolicy, inputs: &[Input], contacts: ContactSource) -> Vec<CommandLine> {
    let mut c = Onboard::new(&setup.robot, &setup.sim, policy, contacts).unwrap();
    let stand = c.stand();
    let mut out = Vec::new();
    for (k, input) in inputs.iter().enumerate() {
        let targets = match input {
            Input::Sample(s) if k == 0 => c.start(s).unwrap(),
            Input::Sample(s) => c.tick(s).unwrap(),
            Input::Steer(command) => {
                c.set_command(*command).unwrap();
                continue;
            }
        };
        out.push(CommandLine {
            targets,
            pulses_us: export::pulse_widths(setup, stand, &targets),
            commanded: c.commanded().map(|m| (m.speed_mps, m.yaw_rate_rad_s)),
        });
    }
    out
}

/// The inputs as the example program's input lines.
fn input_text(inputs: &[Input]) -> String {
    let mut text = String::new();
    for input in inputs {
        text += &match input {
            Input::Sample(s) => onboard::sample_line(s),
            Input::Steer(c) => onboard::steer_line(*c),
        };
        text.push('\n');
    }
    text
}

/// The exported program's answers to the same inputs, through its line protocol.
fn c_answers(exe: &Path, inputs: &[Input]) -> Vec<CommandLine> {
    let text = input_text(inputs);
    let mut child = Command::new(exe).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || std::io::Write::write_all(&mut stdin, text.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap().lines().map(|l| onboard::parse_command_line(l).unwrap()).collect()
}

fn pair(c: &CommandLine) -> (Targets, [f64; 8]) {
    (c.targets, c.pulses_us)
}

/// The Rust controller's commands (targets and pulse widths) for a recording's samples:
/// the answer to the first sample, then one per tick.
fn rust_commands(
    setup: &Setup,
    policy: &LinearPolicy,
    rec: &Recording,
    contacts: ContactSource,
) -> Vec<(Targets, [f64; 8])> {
    rust_answers(setup, policy, &inputs(setup, rec, None), contacts).iter().map(pair).collect()
}

/// The exported program's commands for the same samples, through its line protocol.
fn c_commands(setup: &Setup, exe: &Path, rec: &Recording) -> Vec<(Targets, [f64; 8])> {
    c_answers(exe, &inputs(setup, rec, None)).iter().map(pair).collect()
}

fn angles(t: &Targets) -> [f64; 8] {
    export::servo_angles(t)
}

fn same_bits(a: &(Targets, [f64; 8]), b: &(Targets, [f64; 8])) -> bool {
    let (x, y) = (angles(&a.0), angles(&b.0));
    x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits())
        && a.1.iter().zip(&b.1).all(|(p, q)| p.to_bits() == q.to_bits())
}

fn shipped() -> (Setup, LinearPolicy, Provenance) {
    let (policy, prov) = policy::shipped();
    (Setup::builtin(), policy, prov)
}

#[test]
fn the_rust_controller_is_the_one_the_simulator_ran() {
    let (setup, policy, _) = shipped();
    for sc in scenarios() {
        let rec = record(&setup, &policy, sc);
        let commands = rust_commands(&setup, &policy, &rec, ContactSource::Switches);
        // Tick k ran with the answer to the sample read after tick k − 1.
        for (k, (targets, _)) in rec.ticks.iter().enumerate() {
            assert_eq!(angles(targets), angles(&commands[k].0), "{sc:?}, tick {k}");
        }
    }
}

#[test]
fn exported_double_gives_the_same_servo_targets_to_the_bit() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let exe_gait = build(&setup, &policy, &prov, dir.path(), &["-DSPOTDOG_CONTACTS_FROM_GAIT=1"], "gait");
    // The shipped policy reads the turn observation: the C computes it too.
    let params = std::fs::read_to_string(dir.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_OBS_DIM 21"), "{params}");
    let (mut ticks, mut exact) = (0, 0);
    for sc in scenarios() {
        let rec = record(&setup, &policy, sc);
        for (exe, contacts) in [(&exe, ContactSource::Switches), (&exe_gait, ContactSource::GaitPhase)] {
            let rust = rust_commands(&setup, &policy, &rec, contacts);
            let c = c_commands(&setup, exe, &rec);
            assert_eq!(rust.len(), c.len());
            for (k, (r, c)) in rust.iter().zip(&c).enumerate() {
                ticks += 1;
                if same_bits(r, c) {
                    exact += 1;
                } else {
                    panic!(
                        "{sc:?}, {contacts:?}, tick {k}: Rust {:?} {:?}, C {:?} {:?}",
                        angles(&r.0),
                        r.1,
                        angles(&c.0),
                        c.1
                    );
                }
            }
        }
    }
    eprintln!("double: {exact} of {ticks} commands bit-identical");
    assert_eq!(exact, ticks);
    assert!(ticks > 12 * 2500, "{ticks} ticks compared");
}

#[test]
fn exported_double_matches_without_normaliser_and_without_leg_odometry() {
    // A V1-t policy (no normaliser) with made-up weights, and the estimator without leg
    // odometry: the other branches of the generated code.
    let (mut setup, _, prov) = shipped();
    setup.sim.estimator.leg_odometry = false;
    let mut policy = LinearPolicy::zeros(false);
    let theta: Vec<f64> = (0..132).map(|k| 0.05 * ((k * 37 % 17) as f64 - 8.0) / 8.0).collect();
    policy.set_flat(&theta);
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let scenarios = [scenario(TerrainKind::Plane, 9.0, 0.0, 7), scenario(TerrainKind::Plane, -7.0, 45.0, 8)];
    assert_same_commands(&setup, &policy, &exe, &scenarios);
}

/// The C program's commands equal the Rust controller's to the bit on walks of `scenarios`
/// (with foot switches); returns the ticks compared.
fn assert_same_commands(setup: &Setup, policy: &LinearPolicy, exe: &Path, scenarios: &[Scenario]) -> usize {
    let mut compared = 0;
    for &sc in scenarios {
        let rec = record(setup, policy, sc);
        let rust = rust_commands(setup, policy, &rec, ContactSource::Switches);
        let c = c_commands(setup, exe, &rec);
        assert_eq!(rust.len(), c.len());
        for (k, (r, c)) in rust.iter().zip(&c).enumerate() {
            assert!(same_bits(r, c), "{sc:?}, tick {k}");
        }
        compared += rust.len();
    }
    compared
}

#[test]
fn exported_double_matches_a_paper_layout_policy() {
    // The shipped policy reads the cross-slope observation (15 components); a policy of
    // the paper's 11 (the paper run's, policies/spotdog_fall_line.toml) exports as well.
    let dir = Path::new("policies");
    let (policy, prov) = policy::load(&dir.join("spotdog_fall_line.toml")).unwrap();
    let setup = Setup::load_resolved(&dir.join("spotdog_fall_line.config.toml")).unwrap();
    assert_eq!(policy.layout, spotdog::obs::ObsLayout::Paper);
    let out = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, out.path(), &[], "double");
    let params = std::fs::read_to_string(out.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_OBS_DIM 11"), "{params}");
    let walks = [scenario(TerrainKind::Plane, 11.0, 0.0, 3), scenario(TerrainKind::Plane, -9.0, 135.0, 4)];
    let compared = assert_same_commands(&setup, &policy, &exe, &walks);
    assert!(compared > 2 * 400, "{compared} ticks compared");
}

/// The float build's largest difference from the Rust (double) controller over the
/// recorded episodes: bounded by 1 mrad (0.06°) in servo angle.
#[test]
fn exported_float_stays_within_a_milliradian() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &["-DSPOTDOG_FLOAT"], "float");
    let (mut worst, mut worst_us): (f64, f64) = (0.0, 0.0);
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let walks = scenarios()
        .into_iter()
        .map(|sc| (sc, None))
        .chain(steered_scenarios().into_iter().map(|sc| (sc, Some(&schedule))));
    for (sc, steer) in walks {
        let rec = record_steered(&setup, &policy, sc, steer);
        let input = inputs(&setup, &rec, steer);
        let rust: Vec<_> = rust_answers(&setup, &policy, &input, ContactSource::Switches).iter().map(pair).collect();
        let c: Vec<_> = c_answers(&exe, &input).iter().map(pair).collect();
        for (r, c) in rust.iter().zip(&c) {
            // As angles: π − ε and −π + ε are the same crank direction (θ1 stands at
            // −3.05 rad and crosses ±π within a stride).
            for (a, b) in angles(&r.0).iter().zip(&angles(&c.0)) {
                worst = worst.max(spotdog::sim::wrap_angle(a - b).abs());
            }
            for (a, b) in r.1.iter().zip(&c.1) {
                worst_us = worst_us.max((a - b).abs());
            }
        }
    }
    eprintln!("float: largest servo-angle difference {worst:.3e} rad, pulse {worst_us:.3e} us");
    assert!(worst < 1e-3, "float differs by {worst} rad");
    // 1 mrad at the default 636.62 us/rad.
    assert!(worst_us < 0.64, "float pulses differ by {worst_us} us");
}

/// The pulse widths a robot gets follow its servos' angles: no jump of a full turn where a
/// crank's angle crosses ±π, and never the calibration's end stops on these walks.
#[test]
fn pulse_widths_are_continuous_within_the_servo_range() {
    let (setup, policy, _) = shipped();
    let (lo, hi) = (setup.robot.calibration.min_us, setup.robot.calibration.max_us);
    let mut crossings = 0;
    for sc in scenarios() {
        let rec = record(&setup, &policy, sc);
        let commands = rust_commands(&setup, &policy, &rec, ContactSource::Switches);
        for pair in commands.windows(2) {
            let (a, b) = (angles(&pair[0].0), angles(&pair[1].0));
            crossings += a.iter().zip(&b).filter(|(x, y)| (*x - *y).abs() > std::f64::consts::PI).count();
            for (i, (p, q)) in pair[0].1.iter().zip(&pair[1].1).enumerate() {
                // 100 us in 4 ms is 0.16 rad: more than the trot asks of a servo in a tick.
                assert!((p - q).abs() < 100.0, "{sc:?}: servo {i} pulse jumps {p} -> {q} us");
                assert!(*q > lo && *q < hi, "{sc:?}: servo {i} at its end stop, {q} us");
            }
        }
    }
    // The walks do cross ±π (else this test would not test the wrap).
    assert!(crossings > 100, "{crossings} crossings of ±π");
}

fn same_walk(a: &Metrics, b: &Metrics) {
    let strip = |m: &Metrics| {
        let mut m = m.clone();
        m.controller.clear();
        m.realtime_factor = 0.0;
        m.physics_steps_per_s = 0.0;
        m
    };
    assert_eq!(strip(a), strip(b));
}

#[test]
fn closed_loop_with_the_exported_program_walks_as_the_policy() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let exe_float = build(&setup, &policy, &prov, dir.path(), &["-DSPOTDOG_FLOAT"], "float");
    let sc = scenario(TerrainKind::Plane, 11.0, 0.0, 1);
    let rust =
        eval::evaluate(&setup.robot, &setup.sim, sc, 10.0, &mut PolicyController { policy: policy.clone() }, false)
            .unwrap()
            .metrics;
    let mut onboard = Onboard::new(&setup.robot, &setup.sim, &policy, ContactSource::Switches).unwrap();
    let rust_onboard =
        eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 10.0, ("onboard", &mut onboard), None, false).unwrap();
    same_walk(&rust, &rust_onboard.metrics);
    let mut program = ExternalProgram::spawn(&exe).unwrap();
    let c =
        eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 10.0, ("c", &mut program), None, false).unwrap().metrics;
    same_walk(&rust, &c);
    assert!(c.completed() && c.distance_m > 2.0, "{c:?}");
    // In float the walk is another sample of the same gait: within the noise of seeds.
    let mut program = ExternalProgram::spawn(&exe_float).unwrap();
    let f =
        eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 10.0, ("c", &mut program), None, false).unwrap().metrics;
    assert!(f.completed(), "{f:?}");
    assert!((f.distance_m - rust.distance_m).abs() < 0.1 * rust.distance_m, "{} vs {}", f.distance_m, rust.distance_m);
    assert!((f.largest_dev_deg() - rust.largest_dev_deg()).abs() < 1.0, "{f:?} against {rust:?}");
}

/// Speed and yaw-rate commands, a turn in place, heading hold and walking backwards, in 10 s.
const SCHEDULE: &str = "0:0.2,0;2:0.1,30;4:0,-30;6:0.3,h45;8:-0.05,0";

fn steered_scenarios() -> Vec<Scenario> {
    vec![
        scenario(TerrainKind::Plane, 0.0, 0.0, 11),
        scenario(TerrainKind::Plane, 11.0, 90.0, 12),
        scenario(TerrainKind::Plane, -5.0, 30.0, 13),
        scenario(TerrainKind::Hills, 0.0, 0.0, 14),
    ]
}

#[test]
fn the_rust_controller_steers_as_the_simulator_steered() {
    let (setup, policy, _) = shipped();
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    for sc in steered_scenarios() {
        let rec = record_steered(&setup, &policy, sc, Some(&schedule));
        let answers = rust_answers(&setup, &policy, &inputs(&setup, &rec, Some(&schedule)), ContactSource::Switches);
        assert_eq!(answers.len(), rec.ticks.len() + 1);
        for (k, (targets, _)) in rec.ticks.iter().enumerate() {
            assert_eq!(angles(targets), angles(&answers[k].targets), "{sc:?}, tick {k}");
        }
        // Steered from the first control period on, and it says what it commanded.
        let settle = (onboard::SETTLE_S / setup.sim.dt_s()).round() as usize;
        assert!(answers[settle..].iter().all(|a| a.commanded.is_some()));
        let turning = answers.iter().filter_map(|a| a.commanded).filter(|c| c.1 > 0.5).count();
        assert!(turning > 400, "{turning} ticks turning left");
    }
}

#[test]
fn exported_double_steers_to_the_bit() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let params = std::fs::read_to_string(dir.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_STEER_MAX_YAW_RATE_RAD_S"), "{params}");
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let (mut ticks, mut exact, mut steered) = (0, 0, 0);
    for sc in steered_scenarios() {
        let rec = record_steered(&setup, &policy, sc, Some(&schedule));
        let input = inputs(&setup, &rec, Some(&schedule));
        let rust = rust_answers(&setup, &policy, &input, ContactSource::Switches);
        let c = c_answers(&exe, &input);
        assert_eq!(rust.len(), c.len());
        for (k, (r, c)) in rust.iter().zip(&c).enumerate() {
            ticks += 1;
            steered += usize::from(c.commanded.is_some());
            let commanded_same = match (r.commanded, c.commanded) {
                (Some(a), Some(b)) => a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits(),
                (a, b) => a == b,
            };
            if same_bits(&pair(r), &pair(c)) && commanded_same {
                exact += 1;
            } else {
                panic!("{sc:?}, tick {k}: Rust {r:?}, C {c:?}");
            }
        }
    }
    eprintln!("double, steered: {exact} of {ticks} commands bit-identical ({steered} of them steered)");
    assert_eq!(exact, ticks);
    assert!(steered > 4 * 2400, "{steered} steered ticks");
}

/// Walks `policy` steered by `schedule` on `sc`, checks that the Rust controller is the
/// simulator's and the program `exe` the Rust controller, to the bit, and hands the walk's
/// inputs and the Rust controller's answers to `then`; the number of answers compared.
fn steer_alike(
    setup: &Setup,
    policy: &LinearPolicy,
    exe: &Path,
    sc: Scenario,
    schedule: &Schedule,
    then: impl FnOnce(&[Input], &[CommandLine]),
) -> usize {
    let rec = record_steered(setup, policy, sc, Some(schedule));
    let input = inputs(setup, &rec, Some(schedule));
    let rust = rust_answers(setup, policy, &input, ContactSource::Switches);
    for (k, (targets, _)) in rec.ticks.iter().enumerate() {
        assert_eq!(angles(targets), angles(&rust[k].targets), "{sc:?}, tick {k}");
    }
    let c = c_answers(exe, &input);
    assert_eq!(rust.len(), c.len());
    for (k, (r, c)) in rust.iter().zip(&c).enumerate() {
        assert!(same_bits(&pair(r), &pair(c)), "{sc:?}, tick {k}: Rust {r:?}, C {c:?}");
    }
    then(&input, &rust);
    rust.len()
}

#[test]
fn exported_double_steers_a_policy_that_reads_every_component_to_the_bit() {
    // The shipped policy read through the largest layout (the command components, the
    // turn's and the steepness'), with made-up weights on all of them.
    let (setup, shipped, prov) = shipped();
    let mut policy = shipped.clone();
    policy.layout = spotdog::obs::ObsLayout::Steep;
    for (a, row) in policy.w.iter_mut().enumerate() {
        row[15] = 0.04 * ((a * 5 % 7) as f64 - 3.0) / 3.0;
        row[16] = -0.03 * ((a * 3 % 5) as f64 - 2.0) / 2.0;
        row[17] = 0.02 * ((a * 7 % 3) as f64 - 1.0);
        row[18] = -0.02 * ((a * 2 % 5) as f64 - 2.0) / 2.0;
        row[19] = 0.03 * ((a * 3 % 7) as f64 - 3.0) / 3.0;
        row[20] = -0.05 * ((a * 5 % 3) as f64 - 1.0);
        row[21] = 0.01 * ((a * 7 % 5) as f64 - 2.0) / 2.0;
        row[22] = -0.01 * ((a * 3 % 4) as f64 - 1.5) / 1.5;
    }
    let mut flat_only = policy.clone();
    flat_only.w.iter_mut().for_each(|row| row[spotdog::obs::TURN_DIM..].fill(0.0));
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let params = std::fs::read_to_string(dir.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_OBS_DIM 23"), "{params}");
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let mut compared = 0;
    // Flat, across 11° and straight up 11° (where the steepness components read).
    let walks = steered_scenarios().into_iter().take(2).chain([scenario(TerrainKind::Plane, 11.0, 0.0, 15)]);
    for (n, sc) in walks.enumerate() {
        compared += steer_alike(&setup, &policy, &exe, sc, &schedule, |input, rust| {
            // The command columns do act: the same walk without them goes otherwise.
            let plain = rust_answers(&setup, &shipped, input, ContactSource::Switches);
            assert!(plain.iter().zip(rust).any(|(a, b)| angles(&a.targets) != angles(&b.targets)));
            // Straight up 11° the steepness columns act too; on flat ground they read nothing.
            let flat = rust_answers(&setup, &flat_only, input, ContactSource::Switches);
            let differs = flat.iter().zip(rust).any(|(a, b)| angles(&a.targets) != angles(&b.targets));
            match n {
                0 => assert!(!differs, "{sc:?}"),
                2 => assert!(differs, "{sc:?}"),
                _ => {}
            }
        });
    }
    assert!(compared > 3 * 2500, "{compared}");
}

#[test]
fn exported_double_steers_a_turn_attenuated_policy_to_the_bit() {
    // The shipped policy giving up half its answer to the walk per 0.5 rad/s of turn.
    let (setup, shipped, prov) = shipped();
    let mut policy = shipped.clone();
    policy.turn_attenuation = 0.5;
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let params = std::fs::read_to_string(dir.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_TURN_ATTENUATION_ON 1"), "{params}");
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let first_turn = (2.0 / setup.sim.dt_s()).round() as usize;
    let mut compared = 0;
    for sc in steered_scenarios().into_iter().take(2) {
        compared += steer_alike(&setup, &policy, &exe, sc, &schedule, |input, rust| {
            // Walking straight (the schedule's first 2 s) it is the shipped policy to the
            // bit; once it turns it walks otherwise.
            let plain = rust_answers(&setup, &shipped, input, ContactSource::Switches);
            let same = |k: usize| angles(&plain[k].targets) == angles(&rust[k].targets);
            assert!((0..first_turn).all(same), "{sc:?}");
            assert!(!(first_turn..rust.len()).all(same), "{sc:?}");
        });
    }
    eprintln!("double, turn-attenuated: {compared} commands bit-identical");
    assert!(compared > 2 * 2500, "{compared}");
}

#[test]
fn exported_double_steers_a_policy_whose_turn_attenuation_fades_with_the_slope_to_the_bit() {
    // The whole answer given up per 0.5 rad/s of turn on flat ground, fading to none on an
    // estimated slope of 0.2 rad (11.5°), on flat ground and across 11°.
    let (setup, shipped, prov) = shipped();
    let mut unfaded = shipped.clone();
    unfaded.set_turn_attenuation(1.0).unwrap();
    let mut policy = unfaded.clone();
    policy.set_turn_attenuation_fade(0.2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let params = std::fs::read_to_string(dir.path().join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_TURN_ATTENUATION_FADE_RAD"), "{params}");
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let mut compared = 0;
    for sc in steered_scenarios().into_iter().take(2) {
        compared += steer_alike(&setup, &policy, &exe, sc, &schedule, |input, rust| {
            // It walks neither as the unfaded policy nor as the shipped one.
            for other in [&unfaded, &shipped] {
                let theirs = rust_answers(&setup, other, input, ContactSource::Switches);
                assert!(theirs.iter().zip(rust).any(|(a, b)| angles(&a.targets) != angles(&b.targets)), "{sc:?}");
            }
        });
    }
    eprintln!("double, turn attenuation fading with the slope: {compared} commands bit-identical");
    assert!(compared > 2 * 2500, "{compared}");
}

#[test]
fn eval_onboard_steers_the_exported_program_as_the_steered_policy() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let schedule = Schedule::parse(SCHEDULE).unwrap();
    let sc = scenario(TerrainKind::Plane, 5.0, 45.0, 21);
    let mut controller = PolicyController { policy: policy.clone() };
    let rust = eval::evaluate_steered(&setup.robot, &setup.sim, sc, 10.0, &mut controller, &schedule, false).unwrap();
    let tracking = rust.metrics.tracking.clone().unwrap();
    let mut onboard = Onboard::new(&setup.robot, &setup.sim, &policy, ContactSource::Switches).unwrap();
    let o =
        eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 10.0, ("onboard", &mut onboard), Some(&schedule), false)
            .unwrap();
    same_walk(&rust.metrics, &o.metrics);
    let mut program = ExternalProgram::spawn(&exe).unwrap();
    let c = eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 10.0, ("c", &mut program), Some(&schedule), false)
        .unwrap();
    same_walk(&rust.metrics, &c.metrics);
    assert_eq!(c.metrics.tracking, Some(tracking.clone()));
    // It did turn: left at 30°/s for 2 s, then right in place, then to 45° and held.
    assert!(tracking.turned_deg.abs() < 90.0 && tracking.samples > 100, "{tracking:?}");
    assert!(tracking.yaw_rate_rms_err_deg_s < 10.0, "{tracking:?}");
    // And the CLI: `eval --onboard` with a schedule prints the tracking.
    let exe_arg = exe.display().to_string();
    let (ok, stdout, stderr) = cli(&[
        "eval",
        "--slope",
        "5",
        "--heading",
        "45",
        "--seed",
        "21",
        "--commands",
        SCHEDULE,
        "--onboard",
        &exe_arg,
        "--json",
    ]);
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let rms = json["tracking"]["yaw_rate_rms_err_deg_s"].as_f64().unwrap();
    assert_eq!(rms.to_bits(), tracking.yaw_rate_rms_err_deg_s.to_bits(), "{json}");
}

#[test]
fn the_example_program_refuses_a_bad_steering_line() {
    let (setup, policy, prov) = shipped();
    let dir = tempfile::tempdir().unwrap();
    let exe = build(&setup, &policy, &prov, dir.path(), &[], "double");
    let rec = record(&setup, &policy, scenario(TerrainKind::Plane, 0.0, 0.0, 1));
    let first = onboard::sample_line(rec.first.as_ref().unwrap());
    for (bad, why) in [("v 0.2", "a steering line is"), ("h nan 0", "finite numbers"), ("v x 1", "a steering line is")]
    {
        let mut child =
            Command::new(&exe).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let text = format!("{first}\n{bad}\n{}\n", onboard::sample_line(&rec.ticks[0].1));
        std::io::Write::write_all(child.stdin.as_mut().unwrap(), text.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("line 2") && err.contains(why), "{bad}: {err}");
    }
}

#[test]
fn a_program_that_fails_ends_the_walk_with_its_name() {
    let (setup, ..) = shipped();
    let sc = scenario(TerrainKind::Plane, 11.0, 0.0, 1);
    let err = ExternalProgram::spawn(Path::new("/nonexistent/spotdog_example")).err().unwrap().to_string();
    assert!(err.contains("/nonexistent/spotdog_example") && err.contains("spotdog export"), "{err}");
    // `true` exits at once without answering.
    let mut program = ExternalProgram::spawn(Path::new("true")).unwrap();
    let err = eval::evaluate_onboard(&setup.robot, &setup.sim, sc, 1.0, ("true", &mut program), None, false)
        .unwrap_err()
        .to_string();
    assert!(err.contains("true") && err.contains("sample line 1"), "{err}");
}

#[test]
fn export_refuses_a_foreign_folder_and_replaces_an_earlier_export_whole() {
    let (setup, policy, prov) = shipped();
    let root = tempfile::tempdir().unwrap();
    let foreign = root.path().join("mine");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "keep me").unwrap();
    let err = export::export(&setup, &policy, &prov, "x", &foreign).unwrap_err().to_string();
    assert!(err.contains("not an earlier export") && err.contains("notes.txt"), "{err}");
    assert_eq!(std::fs::read_to_string(foreign.join("notes.txt")).unwrap(), "keep me");

    let missing = root.path().join("no/such/folder");
    let err = export::export(&setup, &policy, &prov, "x", &missing).unwrap_err().to_string();
    assert!(err.contains("does not exist"), "{err}");
    assert!(!root.path().join("no").exists());

    let dir = root.path().join("export");
    export::export(&setup, &policy, &prov, "x", &dir).unwrap();
    std::fs::write(dir.join("spotdog_example"), "a build").unwrap();
    let again = export::export(&setup, &policy, &prov, "x", &dir).unwrap();
    assert_eq!(again.trained_config_hash, None, "the shipped policy was trained with the built-in config");
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    let mut expected: Vec<String> = export::FILES.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(names, expected);
    // Nothing is left beside it.
    let beside: Vec<String> = std::fs::read_dir(root.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(beside.len(), 2, "{beside:?}");
}

#[test]
fn hex_constants_read_back_exactly() {
    for x in [0.0, -0.0, 1.0, 0.1, -9.81, 1e-300, 5e-324, f64::MAX, std::f64::consts::PI, 2.0 / 3.0] {
        let h = export::hex_float(x).unwrap();
        // Rust does not parse hex floats; check the digits instead.
        let (sign, rest) = h.strip_prefix('-').map_or((1.0, h.as_str()), |r| (-1.0, r));
        let rest = rest.strip_prefix("0x").unwrap();
        let (mant, exp) = rest.split_once('p').unwrap();
        let (int, frac) = mant.split_once('.').unwrap_or((mant, "0"));
        let frac_bits = u64::from_str_radix(&format!("{frac:0<13}"), 16).unwrap();
        let value = sign
            * (int.parse::<f64>().unwrap() + frac_bits as f64 / (1u64 << 52) as f64)
            * 2f64.powi(exp.parse::<i32>().unwrap());
        assert_eq!(value.to_bits(), x.to_bits(), "{x:e} -> {h}");
    }
    assert_eq!(export::hex_float(f64::NAN), None);
}

#[test]
fn the_stand_is_the_first_command() {
    let (setup, policy, _) = shipped();
    let rec = record(&setup, &policy, scenario(TerrainKind::Plane, 0.0, 0.0, 1));
    let c = rust_commands(&setup, &policy, &rec, ContactSource::Switches);
    let stand = setup.robot.five_bar().unwrap().inverse(setup.robot.stance_foot()).unwrap();
    assert_eq!(c[0].0, [stand; 4]);
    // At the standing angles every pulse is the neutral one.
    assert!(c[0].1.iter().all(|&p| p == 1500.0), "{:?}", c[0].1);
}

#[test]
fn export_writes_a_c_library_that_walks_and_refuses_bad_input_cleanly() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("robot");
    let out_s = out.to_str().unwrap();
    let (ok, text, err) = cli(&["export", "--out", out_s]);
    assert!(ok, "{err}");
    assert!(text.contains("the shipped policies/spotdog.toml") && text.contains("policy hash"), "{text}");
    for f in ["spotdog.h", "spotdog.c", "spotdog_params.h", "example_main.c", "robot_main.c", "Makefile", "README.md"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let params = std::fs::read_to_string(out.join("spotdog_params.h")).unwrap();
    assert!(params.contains("#define SPOTDOG_POLICY_HASH") && params.contains("#define SPOTDOG_W {"), "{params}");
    // Built the way its README says, it drives the simulated robot up 11°.
    let made = Command::new("make").arg("-C").arg(&out).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let exe = out.join("spotdog_example");
    let (ok, text, err) = cli(&["eval", "--slope", "11", "--seconds", "3", "--onboard", exe.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(text.contains("outcome       completed"), "{text}");

    // A bad policy file: a clear error, and nothing written.
    let bad = root.path().join("bad.toml");
    std::fs::write(&bad, "format = \"nonsense\"\n").unwrap();
    let other = root.path().join("other");
    let (ok, _, err) = cli(&["export", "--policy", bad.to_str().unwrap(), "--out", other.to_str().unwrap()]);
    assert!(!ok && err.contains("bad.toml"), "{err}");
    assert!(!other.exists());
    // An --out whose folder does not exist.
    let (ok, _, err) = cli(&["export", "--out", root.path().join("a/b").to_str().unwrap()]);
    assert!(!ok && err.contains("does not exist"), "{err}");
    // A calibration that makes no sense names the key.
    let configs = root.path().join("configs");
    let (ok, _, err) = cli(&["config", "dump", "--out", configs.to_str().unwrap()]);
    assert!(ok, "{err}");
    let robot = configs.join("robot.toml");
    let mut text = std::fs::read_to_string(&robot).unwrap();
    text += "\n[calibration]\ndirection = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, 2.0]\n";
    std::fs::write(&robot, text).unwrap();
    let train = configs.join("train.toml");
    let (ok, _, err) = cli(&["export", "--config", train.to_str().unwrap(), "--out", other.to_str().unwrap()]);
    assert!(!ok && err.contains("calibration.direction[7]") && err.contains("1 or -1"), "{err}");
    assert!(!other.exists());
}

#[test]
fn export_of_a_run_policy_takes_the_config_it_was_trained_with() {
    let root = tempfile::tempdir().unwrap();
    let run = common::smoke_run_for_robot(root.path(), "frequency_hz = 3.0", "frequency_hz = 2.5");
    for (policy, out) in [("policy_best.toml", "e1"), ("history/iteration_0002.toml", "e2")] {
        let out = root.path().join(out);
        let (ok, text, err) =
            cli(&["export", "--policy", run.join(policy).to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(ok, "{err}");
        assert!(text.contains("the config of") && !text.contains("note:"), "{text}");
        let params = std::fs::read_to_string(out.join("spotdog_params.h")).unwrap();
        assert!(params.contains("#define SPOTDOG_FREQUENCY_HZ 0x1.4000000000000p+1"), "{params}");
    }
}

/// One chip under QEMU: its board, the compiler's CPU flags, and extra defines.
struct Chip {
    name: &'static str,
    board: &'static str,
    flags: &'static [&'static str],
}

/// Cross-compiles the export in `dir` with the QEMU harness (`tests/chip/`) for `chip`;
/// returns the ELF and the controller's own code size (bytes of text of spotdog.c alone).
fn build_for_chip(dir: &Path, chip: &Chip) -> (PathBuf, u64) {
    let harness = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/chip");
    for f in ["startup.c", "mps2.ld", "qemu_main.c"] {
        std::fs::copy(harness.join(f), dir.join(f)).unwrap();
    }
    let gcc = |args: &[&str]| {
        let out = Command::new("arm-none-eabi-gcc")
            .current_dir(dir)
            .args(["-std=c99", "-O2", "-Wall", "-ffp-contract=off", "-mthumb", "-mfloat-abi=hard"])
            .args(chip.flags)
            .args(args)
            .output()
            .expect("arm-none-eabi-gcc runs (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi)");
        assert!(out.status.success(), "arm-none-eabi-gcc failed:\n{}", String::from_utf8_lossy(&out.stderr));
    };
    let object = format!("{}.o", chip.name);
    gcc(&["-c", "spotdog.c", "-o", &object]);
    // The firmware example for a real robot (PCA9685 and MPU-6050 over I2C) compiles for
    // the chip too, warnings as errors.
    gcc(&["-Wextra", "-Werror", "-pedantic", "-c", "robot_main.c", "-o", &format!("{}-robot.o", chip.name)]);
    let elf = format!("{}.elf", chip.name);
    gcc(&[
        "--specs=rdimon.specs",
        "-nostartfiles",
        "-T",
        "mps2.ld",
        "startup.c",
        "qemu_main.c",
        "spotdog.c",
        "-lm",
        "-o",
        &elf,
    ]);
    let size = Command::new("arm-none-eabi-size").current_dir(dir).arg(&object).output().unwrap();
    let text = String::from_utf8_lossy(&size.stdout);
    let code: u64 = text.lines().nth(1).and_then(|l| l.split_whitespace().next()).and_then(|t| t.parse().ok()).unwrap();
    (dir.join(elf), code)
}

/// Runs `elf` on `board` under QEMU on the recording's samples; returns its commands and
/// (ticks, SysTick counts in all, the largest, the calibration loop's counts, the bytes of
/// the controller's state).
fn run_on_chip(dir: &Path, elf: &Path, board: &str, inputs: &[Input]) -> (Vec<CommandLine>, [u64; 5]) {
    std::fs::write(dir.join("samples.txt"), input_text(inputs)).unwrap();
    let out = Command::new("qemu-system-arm")
        .current_dir(dir)
        .args(["-M", board, "-nographic", "-semihosting", "-icount", "shift=0", "-kernel"])
        .arg(elf)
        .output()
        .expect("qemu-system-arm runs (Debian: qemu-system-arm)");
    let report = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "QEMU failed: {report}");
    let numbers: Vec<u64> =
        report.split_whitespace().skip_while(|w| *w != "ticks").filter_map(|w| w.parse().ok()).collect();
    assert_eq!(numbers.len(), 5, "{report}");
    let text = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    let commands = text.lines().map(|l| onboard::parse_command_line(l).unwrap()).collect();
    (commands, [numbers[0], numbers[1], numbers[2], numbers[3], numbers[4]])
}

/// Instructions per SysTick count under `-icount shift=0` (one instruction per virtual
/// ns, SysTick at the MPS2 boards' 25 MHz): the calibration loop is 6 instructions a pass
/// for 100000 passes, and the test checks the scale against it.
const INSTRUCTIONS_PER_COUNT: f64 = 40.0;

#[test]
#[ignore = "needs arm-none-eabi-gcc, newlib and qemu-system-arm (the CI installs them): cargo test --release --test export -- --ignored"]
fn the_export_runs_on_cortex_m7_and_m4f_under_qemu() {
    let (setup, policy, prov) = shipped();
    let chips = [
        Chip { name: "cortex-m7-double", board: "mps2-an500", flags: &["-mcpu=cortex-m7", "-mfpu=fpv5-d16"] },
        Chip {
            name: "cortex-m4f-float",
            board: "mps2-an386",
            flags: &["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-DSPOTDOG_FLOAT"],
        },
    ];
    for chip in &chips {
        let dir = tempfile::tempdir().unwrap();
        export::export(&setup, &policy, &prov, "a test", dir.path()).unwrap();
        let (elf, code_bytes) = build_for_chip(dir.path(), chip);
        let (mut ticks, mut exact, mut worst_rad, mut worst_us) = (0usize, 0usize, 0.0f64, 0.0f64);
        let (mut steps, mut counts, mut worst_counts, mut state_bytes) = (0u64, 0u64, 0u64, 0u64);
        // The recorded walks, and two steered by the schedule.
        let schedule = Schedule::parse(SCHEDULE).unwrap();
        let walks = scenarios()
            .into_iter()
            .map(|sc| (sc, None))
            .chain(steered_scenarios().into_iter().take(2).map(|sc| (sc, Some(&schedule))));
        for (sc, steer) in walks {
            let rec = record_steered(&setup, &policy, sc, steer);
            let input = inputs(&setup, &rec, steer);
            let rust = rust_answers(&setup, &policy, &input, ContactSource::Switches);
            let (chip_commands, [n, total, worst, calibration, state]) =
                run_on_chip(dir.path(), &elf, chip.board, &input);
            state_bytes = state;
            assert_eq!(rust.len(), chip_commands.len(), "{}", chip.name);
            let scale = 600_000.0 / calibration as f64;
            assert!((scale - INSTRUCTIONS_PER_COUNT).abs() < 1.0, "calibration: {calibration} counts");
            (steps, counts, worst_counts) = (steps + n, counts + total, worst_counts.max(worst));
            for (r, c) in rust.iter().zip(&chip_commands) {
                ticks += 1;
                exact += usize::from(same_bits(&pair(r), &pair(c)));
                assert_eq!(r.commanded.is_some(), c.commanded.is_some(), "{}: steered", chip.name);
                for (a, b) in angles(&r.targets).iter().zip(angles(&c.targets)) {
                    worst_rad = worst_rad.max(spotdog::sim::wrap_angle(a - b).abs());
                }
                for (a, b) in r.pulses_us.iter().zip(&c.pulses_us) {
                    worst_us = worst_us.max((a - b).abs());
                }
            }
        }
        let per_tick = counts as f64 / steps as f64 * INSTRUCTIONS_PER_COUNT;
        eprintln!(
            "{}: {exact} of {ticks} commands bit-identical, largest difference {worst_rad:.2e} rad and {worst_us:.2e} µs; \
             spotdog.c {code_bytes} bytes of code, its state {state_bytes} bytes of RAM; {per_tick:.0} instructions per \
             tick on average, {} at most",
            chip.name,
            worst_counts as f64 * INSTRUCTIONS_PER_COUNT
        );
        assert!(ticks > 8 * 2500, "{ticks}");
        // Within today's float bound in both builds; the double build differs from the
        // host only where newlib's libm rounds a last bit otherwise than glibc's.
        assert!(worst_rad < 1e-3, "{}: {worst_rad} rad", chip.name);
        if chip.name.ends_with("double") {
            assert!(worst_rad < 1e-12, "{}: {worst_rad} rad", chip.name);
        }
        // A tick is far inside the 4 ms budget: under 100 000 instructions.
        assert!(per_tick > 1000.0 && per_tick < 100_000.0, "{per_tick}");
    }
}
