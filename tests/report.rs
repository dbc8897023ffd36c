//! Figures and the report: every file is written, non-empty, and the PNGs decode with the
//! expected dimensions; the PID keeps the body closer to the slope than the open loop on 5°.

use std::path::Path;

use spotdog::config::Setup;
use spotdog::env::Scenario;
use spotdog::eval::{self, OpenLoop};
use spotdog::pid::{Pid, PidConfig};
use spotdog::plot::SIZE;
use spotdog::policy::LinearPolicy;
use spotdog::report;
use spotdog::sim::terrain::TerrainKind;

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn report_writes_every_figure_and_the_markdown() {
    let dir = tempfile::tempdir().unwrap();
    let setup = Setup::builtin();
    let seeds = spotdog::seeds::parse_seeds(spotdog::claims::DEFAULT_SEEDS).unwrap();
    // A small grid and two hills: the section and its figures, not their numbers.
    let beyond = spotdog::claims::BeyondWalks {
        coarse: (vec![-7.0, 7.0], vec![0.0, 90.0]),
        fine: (vec![-5.0, 5.0, 9.0], vec![0.0, 120.0, 240.0]),
        grid_seed: 1,
        hills_seeds: vec![1, 2],
        seconds: spotdog::claims::WALK_S,
        fine_after_coarse: false,
    };
    let r = report::report(&report::Request {
        setup: &setup,
        policy: report::NamedPolicy { policy: &LinearPolicy::zeros(false), name: "W = 0 (the open loop)" },
        pid: &PidConfig::builtin(),
        out: dir.path(),
        setup_source: "the built-in configs/",
        run_dir: None,
        claim_seeds: &seeds,
        beyond: Some(&beyond),
    })
    .unwrap();
    for name in [
        "fig4_attitude_0deg",
        "fig5_attitude_5deg",
        "fig6_attitude_11deg_ramp",
        "fig7_distance_5deg",
        "fig8_distance_11deg",
    ] {
        let png = dir.path().join(format!("{name}.png"));
        let svg = dir.path().join(format!("{name}.svg"));
        let panels = if name.contains("attitude") { 2 } else { 1 };
        assert_eq!(png_size(&png), (SIZE.0, SIZE.1 * panels), "{name}");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.contains("time (s)"), "{name}.svg lacks its axis label");
    }
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains("| 5° plane | policy |")
            && md.contains("| 11° ramp | pid |")
            && md.contains("fig5_attitude_5deg.png")
            && md.contains("The policy walked: W = 0 (the open loop). The robot and world: the built-in configs/.")
    );
    // The command grid: every speed × rate × slope, the policy beside the PID.
    assert!(md.contains("## Steering") && md.contains("| 0.30 m/s | +30°/s | 11° |"), "{md}");
    // The policy's three headline walks as 3-D replay pages, linked from the report.
    for name in ["replay_policy_5deg.html", "replay_policy_11deg.html", "replay_policy_11deg_ramp.html"] {
        let walk = replay_data(&dir.path().join(name));
        assert_eq!(walk["frames"].as_array().unwrap().len(), 500, "{name}");
        assert!(md.contains(&format!("- [{name}]({name})")), "{name} is not linked from report.md");
    }
    // The claims table puts the paper's numbers beside ours, one row per claim.
    assert!(
        md.contains("## The paper's claims")
            && md.contains(
                "| max roll / pitch deviation, 5° up (worst of 20; walks within) | within 2° (19 of 20 walks) |"
            )
            && md.contains("| max roll / pitch deviation, 11° up (worst of 20; walks within) | within 3.5° |")
            && md.contains("ARS better than PID, 11° up")
            && md.contains("up by more than 70%"),
        "{md}"
    );
    assert_eq!(r.rows.len(), 8);
    // Beyond the paper: pass counts of every controller, the heat map and the hills walk.
    assert!(
        md.contains("## Beyond the paper")
            && md.contains("| coarse grid: slopes -7, 7° × headings 0, 90° | ")
            && md.contains("| hills, seeds 1–2 | ")
            && md.contains("![heading grid](fig_heading_grid.png)")
            && md.contains("![hills](fig_hills.png)"),
        "{md}"
    );
    let row = md.lines().find(|l| l.starts_with("| fine grid:")).unwrap();
    assert_eq!(row.matches("/9 |").count(), 3, "three controllers × 9 fine walks: {row}");
    assert_eq!(png_size(&dir.path().join("fig_hills.png")), (SIZE.0, SIZE.1 * 3));
    let heat = std::fs::read_to_string(dir.path().join("fig_heading_grid.svg")).unwrap();
    assert!(heat.contains("heading from the uphill fall line") && heat.contains("open-loop:"), "heat map labels");
    assert_eq!(md.matches("fig_hills.png").count(), 1, "each figure shown once");
}

#[test]
fn the_claims_are_judged_over_the_seeds_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let (setup, pid, zero) = (Setup::builtin(), PidConfig::builtin(), LinearPolicy::zeros(false));
    let seeds = spotdog::seeds::parse_seeds("3,7-8").unwrap();
    assert_eq!(seeds, [3, 7, 8]);
    let request = |seeds| report::Request {
        setup: &setup,
        policy: report::NamedPolicy { policy: &zero, name: "W = 0" },
        pid: &pid,
        out: dir.path(),
        setup_source: "the built-in configs/",
        run_dir: None,
        claim_seeds: seeds,
        beyond: None,
    };
    report::report(&request(&seeds)).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains("(worst of 3; walks within)")
            && md.contains("sensor seeds 3, 7–8;")
            && md.contains("(mean paired difference ± s.e. over 3 seeds)"),
        "{md}"
    );
    // W = 0 is the open loop: its paired difference to the PID on 5° is the open loop's
    // larger deviation, so the sign of the row is known.
    let row = md.lines().find(|l| l.starts_with("| ARS − PID, 5° up")).unwrap();
    assert!(row.contains("| +"), "{row}");
    let err = report::report(&request(&[])).unwrap_err();
    assert!(err.to_string().contains("at least one sensor seed"), "{err}");
}

#[test]
fn reward_curve_is_drawn_from_a_run_log() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("log.csv"),
        "iteration,stage,rollout_mean,rollout_max,rollout_min,sigma_r,update_norm,eval_mean,eval_5deg,eval_11deg,eval_distance_m,eval_falls,env_steps,elapsed_s\n\
         0,gentle,NaN,NaN,NaN,NaN,0,100,110,90,0.5,0,100,0.1\n\
         1,gentle,101,105,99,2,0.3,120,125,115,0.6,0,400,0.2\n\
         2,steep,111,115,109,2,0.3,140,150,130,0.7,0,700,0.3\n",
    )
    .unwrap();
    let [png, svg] = report::reward_curve(dir.path()).unwrap();
    assert_eq!(png_size(&png), SIZE);
    assert!(std::fs::read_to_string(svg).unwrap().contains("ARS iteration"));
    std::fs::write(dir.path().join("log.csv"), "nonsense\n1,2\n").unwrap();
    let err = report::reward_curve(dir.path()).unwrap_err().to_string();
    assert!(err.contains("log.csv"), "{err}");
}

#[test]
fn pid_keeps_the_body_closer_to_the_slope_than_open_loop_on_five_degrees() {
    let setup = Setup::builtin();
    let scenario = Scenario { terrain: TerrainKind::Plane, slope_rad: 5f64.to_radians(), heading_rad: 0.0, seed: 1 };
    let open = eval::evaluate(&setup.robot, &setup.sim, scenario, 10.0, &mut OpenLoop, false).unwrap().metrics;
    let pid = eval::evaluate(&setup.robot, &setup.sim, scenario, 10.0, &mut Pid::new(PidConfig::builtin()), false)
        .unwrap()
        .metrics;
    assert!(
        pid.rms_roll_dev_deg < open.rms_roll_dev_deg,
        "roll rms: pid {} vs open {}",
        pid.rms_roll_dev_deg,
        open.rms_roll_dev_deg
    );
    assert!(
        pid.rms_pitch_dev_deg < open.rms_pitch_dev_deg,
        "pitch rms: pid {} vs open {}",
        pid.rms_pitch_dev_deg,
        open.rms_pitch_dev_deg
    );
}

/// The walk a replay page carries (the JSON inside its `walk` script).
fn replay_data(path: &std::path::Path) -> serde_json::Value {
    let html = std::fs::read_to_string(path).unwrap();
    let start = html.find(r#"<script id="walk" type="application/json">"#).expect("the walk's data") + 42;
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn the_replay_page_carries_the_walk_the_robot_and_the_terrain() {
    let dir = tempfile::tempdir().unwrap();
    let setup = Setup::builtin();
    let scenario = Scenario { terrain: TerrainKind::Ramp, slope_rad: 11f64.to_radians(), heading_rad: 0.0, seed: 1 };
    let out = eval::evaluate(&setup.robot, &setup.sim, scenario, 2.0, &mut OpenLoop, true).unwrap();
    let path = dir.path().join("walk.html");
    let info = spotdog::web::ReplayInfo::of(&out.metrics);
    spotdog::web::write_replay(&path, &setup, scenario, &out.trace, &info).unwrap();
    let html = std::fs::read_to_string(&path).unwrap();
    // Self-contained: three.js and its licence inside, nothing fetched.
    assert!(html.contains("three.js r187") && html.contains("Permission is hereby granted"));
    assert!(!html.contains("src=\"http") && !html.contains("import("), "the page loads nothing");
    let walk = replay_data(&path);
    let frames = walk["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 100, "2 s at 50 Hz");
    for (f, s) in frames.iter().zip(&out.trace) {
        let f: Vec<f64> = f.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(f.len(), 16 + 4 * 6 * 3, "{}", spotdog::web::FRAME_LAYOUT);
        assert!((f[0] - s.time_s).abs() < 1e-3);
        let p = s.body.position_m;
        assert!((f[1] - p.x).abs() < 1e-4 && (f[2] - p.y).abs() < 1e-4 && (f[3] - p.z).abs() < 1e-4);
        for leg in 0..4 {
            assert_eq!(f[12 + leg] == 1.0, s.contacts[leg]);
            // Each leg's foot (its sixth joint) is below the trunk, its hips (the first and
            // third) on it.
            let joint_z = |j: usize| f[16 + leg * 18 + 3 * j + 2];
            assert!(joint_z(5) < p.z - 0.05 && (joint_z(0) - p.z).abs() < 0.05, "leg {leg}");
        }
    }
    // The terrain as it was: the ramp's heights on the page's grid.
    let t = &walk["terrain"];
    assert_eq!(t["kind"], "ramp");
    let terrain = spotdog::sim::terrain::Terrain::new(
        scenario.terrain,
        scenario.slope_rad,
        scenario.heading_rad,
        scenario.seed,
        &setup.sim.terrain,
    );
    let (x0, y0, cell) = (t["x0"].as_f64().unwrap(), t["y0"].as_f64().unwrap(), t["cell"].as_f64().unwrap());
    let (nx, h) = (t["nx"].as_u64().unwrap() as usize, t["h"].as_array().unwrap());
    assert_eq!(h.len(), nx * t["ny"].as_u64().unwrap() as usize);
    for k in (0..h.len()).step_by(97) {
        let (i, j) = (k % nx, k / nx);
        let want = terrain.height_at(x0 + i as f64 * cell, y0 + j as f64 * cell);
        assert!((h[k].as_f64().unwrap() - want).abs() < 1e-4, "height {k}");
    }
    assert!(walk["title"].as_str().unwrap().starts_with("open-loop, ramp 11.0°"), "{}", walk["title"]);
}

#[test]
fn replay_is_an_animated_gif_of_the_walk() {
    let dir = tempfile::tempdir().unwrap();
    let setup = Setup::builtin();
    let scenario = Scenario { terrain: TerrainKind::Ramp, slope_rad: 11f64.to_radians(), heading_rad: 0.0, seed: 1 };
    let out = eval::evaluate(&setup.robot, &setup.sim, scenario, 1.0, &mut OpenLoop, true).unwrap();
    let terrain = spotdog::sim::terrain::Terrain::new(
        scenario.terrain,
        scenario.slope_rad,
        scenario.heading_rad,
        scenario.seed,
        &setup.sim.terrain,
    );
    let path = dir.path().join("walk.gif");
    spotdog::replay::animate(&path, &setup.robot, &terrain, &out.trace).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    let (w, h) = (u16::from_le_bytes([bytes[6], bytes[7]]), u16::from_le_bytes([bytes[8], bytes[9]]));
    assert_eq!((u32::from(w), u32::from(h)), spotdog::replay::FRAME);
    // A GIF decoder reads every frame at the full size: 50 control steps drawn every other
    // step are 25 frames.
    let mut decoder = gif::DecodeOptions::new().read_info(std::fs::File::open(&path).unwrap()).unwrap();
    let mut decoded = 0;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((u32::from(f.width), u32::from(f.height)), spotdog::replay::FRAME);
        decoded += 1;
    }
    assert_eq!(decoded, 25);
    assert!(!dir.path().join("walk.gif.tmp").exists());
}
