//! `report.md`: the claims, every walk's metrics, the walks beyond the paper, the figures.

use std::path::{Path, PathBuf};

use crate::claims::WALK_S;
use crate::eval::Metrics;
use crate::seeds::seeds_label;

/// `report.md`: the policy's name and where the robot and world came from, the claims
/// table, every walk of the figures, the section beyond the paper and the figures not
/// shown in it.
pub fn report_md(
    (policy_name, setup_source): (&str, &str),
    claims: &str,
    beyond: &str,
    rows: &[(String, Metrics)],
    files: &[PathBuf],
    out: &Path,
    seeds: &[u64],
) -> String {
    let mut s = String::from("# spotdog report\n\n");
    s += &format!("The policy walked: {policy_name}. The robot and world: {setup_source}.\n\n");
    s += "## The paper's claims\n\n";
    s += claims;
    s += &format!(
        "\nEach claim is judged over {} {WALK_S} s walks per slope and controller (sensor seeds {}; the figures and the table below walk seed 1). A deviation is the largest over seconds 1–{WALK_S} of a walk; a limit is met when the walks its claim asks are within it (one in 20 may exceed the 5° limit: parity with the paper's one walk); 'better' needs both a lower mean largest deviation and a higher mean reward; ± is one standard error of the mean paired difference.\n\n## Every walk\n\n",
        seeds.len(),
        seeds_label(seeds)
    );
    s += &format!(
        "All walks are {WALK_S} s with the default sensor noise (seed 1); metrics after the first second.\n\n"
    );
    s += "| terrain | controller | outcome | distance (m) | speed (m/s) | lateral drift (m) | yaw drift (°) | max roll dev (°) | max pitch dev (°) | rms roll / pitch dev (°) |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (t, m) in rows {
        s += &format!(
            "| {t} | {} | {} | {:.2} | {:.3} | {:+.3} | {:+.1} | {:.2} | {:.2} | {:.2} / {:.2} |\n",
            m.controller,
            m.outcome,
            m.distance_m,
            m.speed_mps,
            m.lateral_drift_m,
            m.yaw_drift_deg,
            m.max_roll_dev_deg,
            m.max_pitch_dev_deg,
            m.rms_roll_dev_deg,
            m.rms_pitch_dev_deg
        );
    }
    s += "\n";
    s += beyond;
    let pages: Vec<_> = files.iter().filter(|f| f.extension().is_some_and(|e| e == "html")).collect();
    if !pages.is_empty() {
        s += "## The walks in 3-D\n\nOpen in a browser (offline; drag to turn the view, the slider or the charts to move in time):\n\n";
        for f in pages {
            let rel = f.strip_prefix(out).unwrap_or(f);
            s += &format!("- [{}]({})\n", rel.display(), rel.display());
        }
        s += "\n";
    }
    s += "## Figures\n\n";
    let in_section = |f: &&PathBuf| beyond.contains(&*f.file_name().unwrap_or_default().to_string_lossy());
    for f in files.iter().filter(|f| f.extension().is_some_and(|e| e == "png")).filter(|f| !in_section(f)) {
        let rel = f.strip_prefix(out).unwrap_or(f);
        s += &format!("![{}]({})\n\n", rel.display(), rel.display());
    }
    s
}
