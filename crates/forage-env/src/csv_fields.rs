//! How numbers look in forage's CSV files: as Rust prints them (`125`, `0.5`,
//! `NaN`), not serde's float form (`125.0`), so a file reads like a table and
//! stays the same text it always was. Use with `#[serde(serialize_with = ...)]`
//! on fields of the row structs written by the `csv` crate.
use serde::Serializer;

/// A float as `Display` prints it.
pub fn display<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// An optional float as `Display` prints it; an empty field when absent.
pub fn display_opt<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) => s.collect_str(v),
        None => s.serialize_str(""),
    }
}
