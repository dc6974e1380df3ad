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

/// One field of a row whose columns are only known at run time (a trace's
/// per-robot columns): numbers as [`display`] prints them, empty when absent.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// A float, as `Display` prints it.
    Num(f64),
    /// An integer.
    Int(u64),
    /// A word.
    Text(&'static str),
    /// An empty field (a figure that does not exist at this row).
    Empty,
}

impl Serialize for Cell {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Cell::Num(x) => s.collect_str(x),
            Cell::Int(i) => s.serialize_u64(*i),
            Cell::Text(t) => s.serialize_str(t),
            Cell::Empty => s.serialize_str(""),
        }
    }
}

/// Rows of [`Cell`]s under a `header` built at run time, as CSV text.
pub fn table_to_csv(header: &[String], rows: &[Vec<Cell>]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header)
        .expect("writing to memory cannot fail");
    for r in rows {
        w.serialize(r).expect("a row of cells serialises to CSV");
    }
    let bytes = w.into_inner().expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("the csv crate writes UTF-8")
}
