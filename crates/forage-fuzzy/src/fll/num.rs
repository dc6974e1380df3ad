//! How FLL spells a number, both ways: what the reader accepts and what the writer
//! prints (its own file so that the reader, the rule grammar and the writer share it
//! without importing one another).
use super::{FllError, Src};

/// A number the way FLL tools read it back exactly: Rust's shortest round-trip `{}`,
/// with fuzzylite's spellings of the specials.
pub fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x == f64::INFINITY {
        "inf".to_string()
    } else if x == f64::NEG_INFINITY {
        "-inf".to_string()
    } else {
        format!("{x}")
    }
}

/// A number as fuzzylite writes them: decimal, exponent, `nan`, `inf`, `-inf`.
pub(super) fn parse_num(src: Src, tok: &str) -> Result<f64, FllError> {
    // Rust's parser also accepts these spellings; restrict to what FLL tools write.
    let ok_chars = tok
        .chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'));
    let special = matches!(
        tok.to_ascii_lowercase().as_str(),
        "nan" | "inf" | "-inf" | "+inf" | "infinity" | "-infinity" | "+infinity"
    );
    if ok_chars || special {
        if let Ok(x) = tok.parse::<f64>() {
            return Ok(x);
        }
    }
    Err(src.err(tok, format!("expected a number, found '{tok}'")))
}
