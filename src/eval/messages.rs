//! What OpenSCAD 2021.01 does to its message stream before printing it.

use crate::diag::Diagnostic;

/// Drops each WARNING, ERROR or TRACE line that equals all of the last five such lines printed,
/// as 2021.01's `PRINT_NOCACHE` does ("suppress output after 5 equal ERROR or WARNING outputs"):
/// a warning in a loop is printed five times, however often the loop runs. Other lines (ECHO,
/// DEPRECATED, ...) pass and do not count, except that a DEPRECATED line is printed only once, as
/// 2021.01's `LOG` keeps a set of the deprecations printed (message and location).
/// `diagnostics` (indices into `log`) follow the lines that stay; those of dropped lines go too.
pub fn suppress_repeats(
    log: Vec<String>,
    diagnostics: Vec<(usize, Diagnostic)>,
) -> (Vec<String>, Vec<(usize, Diagnostic)>) {
    const KEEP: usize = 5;
    let counted = |l: &str| {
        l.starts_with("WARNING: ") || l.starts_with("ERROR: ") || l.starts_with("TRACE: ")
    };
    // The last counted lines printed, oldest first (at most KEEP).
    let mut last: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut kept = Vec::with_capacity(log.len());
    // For each line of `log`, its index in `kept` (None if dropped).
    let mut new_index = Vec::with_capacity(log.len());
    let mut deprecations = std::collections::HashSet::new();
    for line in log {
        if line.starts_with("DEPRECATED: ") && !deprecations.insert(line.clone()) {
            new_index.push(None);
            continue;
        }
        if counted(&line) {
            if last.len() == KEEP && last.iter().all(|&i| kept[i] == line) {
                new_index.push(None);
                continue;
            }
            if last.len() == KEEP {
                last.pop_front();
            }
            last.push_back(kept.len());
        }
        new_index.push(Some(kept.len()));
        kept.push(line);
    }
    let diagnostics = diagnostics
        .into_iter()
        .filter_map(|(i, d)| Some((new_index.get(i).copied().flatten()?, d)))
        .collect();
    (kept, diagnostics)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_equal_warnings_then_silence() {
        let mut log = vec!["ECHO: 1".to_string()];
        for _ in 0..8 {
            log.push("WARNING: w".into());
            log.push("ECHO: undef".into());
        }
        log.push("WARNING: x".into());
        log.push("WARNING: w".into());
        let (kept, _) = suppress_repeats(log, Vec::new());
        assert_eq!(kept.iter().filter(|l| *l == "WARNING: w").count(), 6);
        assert_eq!(kept.iter().filter(|l| *l == "ECHO: undef").count(), 8);
        assert_eq!(kept.last().unwrap(), "WARNING: w");
    }

    #[test]
    fn a_deprecation_is_printed_once() {
        let log: Vec<String> = ["DEPRECATED: d", "ECHO: 1", "DEPRECATED: d", "DEPRECATED: e"]
            .map(String::from)
            .into();
        let (kept, _) = suppress_repeats(log, Vec::new());
        assert_eq!(kept, ["DEPRECATED: d", "ECHO: 1", "DEPRECATED: e"]);
    }
}
