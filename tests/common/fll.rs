//! Comparing rule bases (FLL text) up to their numbers.

/// The lines of `text` that `keep` accepts, trimmed, with every number taken
/// out: two rule bases with the same result differ only in numbers.
pub fn without_numbers(text: &str, keep: fn(&str) -> bool) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .filter(|l| keep(l))
        .map(|l| {
            l.split_whitespace()
                .filter(|w| w.parse::<f64>().is_err())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}
