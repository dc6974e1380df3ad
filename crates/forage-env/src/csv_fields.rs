//! forage's CSV files: rows of a serde struct written by the `csv` crate (a
//! header from the field names, quoting where needed), and how numbers look in
//! them: as Rust prints them (`125`, `0.5`, `NaN`), not serde's float form
//! (`125.0`), so a file reads like a table and stays the text it always was.
//! Use the latter with `#[serde(serialize_with = ...)]` on a row's fields.
use serde::{Serialize, Serializer};

/// Rows as CSV text, with a header from the field names.
pub fn to_csv<T: Serialize>(rows: &[T]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        // Flat rows of numbers, strings and options always serialise.
        w.serialize(r).expect("a flat row serialises to CSV");
    }
    let bytes = w.into_inner().expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("the csv crate writes UTF-8")
}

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
