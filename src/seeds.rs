//! Lists of seeds as a user writes them: `1-20`, `101,103,110-115`.

/// Parses a list of sensor seeds: comma-separated seeds and inclusive ranges, e.g.
/// `1-20`, `101,103,110-115`. Every seed at most once, at most 10 000 of them.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    const MAX: usize = 10_000;
    let allowed = "seeds are whole numbers and ranges FIRST-LAST, comma-separated, e.g. 1-20 or 101,103,110-115";
    let num = |t: &str| t.trim().parse::<u64>().map_err(|_| format!("`{}` is not a seed: {allowed}", t.trim()));
    let (mut out, mut seen) = (Vec::new(), std::collections::HashSet::new());
    for item in text.split(',') {
        let (first, last) = match item.split_once('-') {
            Some((a, b)) => (num(a)?, num(b)?),
            None => {
                let k = num(item)?;
                (k, k)
            }
        };
        if first > last {
            return Err(format!("`{}` is an empty range (FIRST > LAST): {allowed}", item.trim()));
        }
        if out.len() as u64 + (last - first) >= MAX as u64 {
            return Err(format!("`{text}` is more than {MAX} seeds"));
        }
        for k in first..=last {
            if !seen.insert(k) {
                return Err(format!("seed {k} is given twice in `{text}`: each seed is one walk"));
            }
            out.push(k);
        }
    }
    Ok(out)
}

/// A list of seeds as text, runs of consecutive seeds as ranges: `1–20, 101`.
pub fn seeds_label(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j > i { format!("{}–{}", seeds[i], seeds[j]) } else { seeds[i].to_string() });
        i = j + 1;
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_lists_and_ranges_and_print_back_as_ranges() {
        assert_eq!(parse_seeds("1-20").unwrap(), (1..=20).collect::<Vec<u64>>());
        assert_eq!(parse_seeds(" 101, 103,110-112 ").unwrap(), [101, 103, 110, 111, 112]);
        assert_eq!(parse_seeds("4").unwrap(), [4]);
        assert_eq!(seeds_label(&parse_seeds("1-20,25,30-31").unwrap()), "1–20, 25, 30–31");
        assert_eq!(seeds_label(&parse_seeds(crate::claims::DEFAULT_SEEDS).unwrap()), "1–20");
        for (bad, why) in [
            ("", "`` is not a seed"),
            ("1,,2", "`` is not a seed"),
            ("-3", "`` is not a seed"),
            ("3-1", "empty range"),
            ("1-3,2", "seed 2 is given twice"),
            ("0-20000", "more than 10000 seeds"),
            ("1.5", "`1.5` is not a seed"),
        ] {
            let err = parse_seeds(bad).unwrap_err();
            assert!(err.contains(why), "{bad:?}: {err}");
        }
    }
}
