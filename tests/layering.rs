//! The house keeps its layers: every module of the library uses only the modules before
//! it in the order `src/lib.rs` states (so there are no import circles), and that order
//! names every module.

use std::path::Path;

/// The modules, lowest first, as `src/lib.rs` lists them.
const ORDER: [&str; 27] = [
    "io",
    "seeds",
    "cluster",
    "rundir",
    "plot",
    "obs",
    "kinematics",
    "gait",
    "steer",
    "config",
    "sim",
    "estimate",
    "policy",
    "onboard",
    "env",
    "eval",
    "pid",
    "grid",
    "claims",
    "ars",
    "train",
    "select",
    "sweep",
    "replay",
    "web",
    "export",
    "report",
];

/// The `crate::NAME` paths a source file's code (not its comments, not its tests) uses.
fn uses(text: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or(text);
    let mut out = Vec::new();
    for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            out.push(name);
        }
    }
    out
}

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_module_uses_only_the_modules_before_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut seen = std::collections::BTreeSet::new();
    for file in all {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_string();
        if ["lib", "main", "cli", "show"].contains(&top.as_str()) {
            continue; // the crate root and the binary's own modules
        }
        let rank = ORDER.iter().position(|m| *m == top).unwrap_or_else(|| panic!("{top} is not in the order"));
        seen.insert(top.clone());
        for used in uses(&std::fs::read_to_string(&file).unwrap()) {
            let Some(r) = ORDER.iter().position(|m| *m == used) else { continue };
            assert!(r <= rank, "{} uses crate::{used}, a later module than {top}", rel.display());
        }
    }
    assert_eq!(seen.len(), ORDER.len(), "modules in the order but not in src/: {:?}", ORDER);
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let mut at = 0;
    for m in ORDER {
        let here = lib[at..].find(&format!("[`{m}`]")).unwrap_or_else(|| panic!("lib.rs does not state {m} in order"));
        at += here;
    }
}
