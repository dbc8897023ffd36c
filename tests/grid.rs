//! `spotdog eval --grid` as a user meets it: slopes × headings × conditions walked by each
//! controller, a table, CSV and JSON, hills over seeds, unknown conditions refused.

mod common;

use common::spotdog;

#[test]
fn eval_grid_writes_table_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let (ok, text, err) = spotdog(&[
        "eval",
        "--grid",
        "--grid-slopes=-5,5",
        "--grid-headings",
        "0,180",
        "--seconds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        text.contains("policy: passed")
            && text.contains("pid: passed")
            && text.contains("open-loop: passed")
            && text.contains("heading   180°"),
        "{text}"
    );
    let csv = std::fs::read_to_string(out.join("grid.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2, "header + 3 controllers × 2 slopes × 2 headings");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("grid.json")).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), 12);
    assert!(json[0]["metrics"]["distance_m"].is_number());
    assert_eq!(std::fs::read_to_string(out.join("grid.txt")).unwrap().lines().next(), text.lines().next());
}

#[test]
fn eval_grid_under_conditions_tabulates_each_and_refuses_unknown_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let (ok, text, err) = spotdog(&[
        "eval",
        "--grid",
        "--grid-slopes=5",
        "--grid-headings=0",
        "--conditions=nominal,friction-0.5,push-5N",
        "--seconds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(text.contains("policy [friction-0.5]: passed") && text.contains("per condition"), "{text}");
    let csv = std::fs::read_to_string(out.join("grid.csv")).unwrap();
    assert!(csv.starts_with("controller,condition,"), "{csv}");
    assert_eq!(csv.lines().count(), 1 + 3 * 3, "header + 3 controllers × 3 conditions");
    assert_eq!(csv.lines().filter(|l| l.contains(",push-5N,")).count(), 3, "{csv}");

    let (ok, _, err) = spotdog(&["eval", "--grid", "--conditions=mud", "--out", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("mud") && err.contains("friction-0.5") && err.contains("all"), "{err}");
}

#[test]
fn eval_grid_walks_one_controller_on_hills_over_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let (ok, text, err) = spotdog(&[
        "eval",
        "--grid",
        "--controller",
        "policy",
        "--terrain",
        "hills",
        "--grid-slopes=0",
        "--grid-headings=0",
        "--grid-seeds",
        "1-3",
        "--seconds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(text.contains("policy: passed") && text.contains("of 3 seeds") && !text.contains("pid"), "{text}");
    let csv = std::fs::read_to_string(out.join("grid.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for (row, seed) in rows.iter().zip(1..) {
        assert!(row.starts_with(&format!("policy,nominal,hills,0,0,{seed},")), "{row}");
    }
    // Three different fields: the walks differ.
    assert!(rows[0].split(',').nth(8) != rows[1].split(',').nth(8), "{csv}");

    let (ok, _, err) = spotdog(&["eval", "--grid", "--terrain", "ramp", "--out", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("--grid") && err.contains("ramp") && err.contains("hills"), "{err}");
}
