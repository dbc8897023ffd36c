//! Policy files: the normaliser is saved with W and comes back, and a damaged or foreign
//! policy file is refused with a message that names it.

mod common;

use std::path::Path;

use common::{read, smoke, train_in};
use spotdog::config::Algorithm;
use spotdog::policy;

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
