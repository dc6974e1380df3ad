//! The observation as a table of named terms: each entry says what it is (name,
//! unit, one-line doc, how it is computed), where it lies (bounds) and computes
//! its value. A scenario's observation size, its bounds, the trace columns, the
//! Python observation space, a policy file's record and the docs' table all
//! derive from one table, so a new term is one entry (+ its test).
use crate::error::EnvError;
use crate::policy::PolicyFile;

/// One entry of the observation, for scenario `S`.
pub struct ObsTerm<S> {
    /// Short snake_case name: the trace column is `obs_<name>`, a policy file
    /// records it, Python shows it.
    pub name: &'static str,
    /// Unit of the value as the policy sees it (e.g. "arena side", "π rad").
    pub unit: &'static str,
    /// One line: what the term tells the policy.
    pub doc: &'static str,
    /// One line: how it is computed (for the docs' table).
    pub how: &'static str,
    /// Lower and upper bound of the value in this scenario's current config.
    pub bounds: fn(&S) -> (f64, f64),
    /// The value now.
    pub compute: fn(&S) -> f64,
}

/// Fill `obs` (at least `terms.len()` long) with every term's value, in table order.
pub fn observe<S>(terms: &[ObsTerm<S>], env: &S, obs: &mut [f64]) {
    for (o, t) in obs.iter_mut().zip(terms) {
        *o = (t.compute)(env);
    }
}

/// Every term's (lower, upper) bounds, as two vectors in table order.
pub fn bounds<S>(terms: &[ObsTerm<S>], env: &S) -> (Vec<f64>, Vec<f64>) {
    terms.iter().map(|t| (t.bounds)(env)).unzip()
}

/// The terms' names, in table order (what a policy file records).
pub fn names<S>(terms: &[ObsTerm<S>]) -> Vec<&'static str> {
    terms.iter().map(|t| t.name).collect()
}

/// The index of the term called `name`; a compile-time error (in a `const`)
/// when there is none, so drivers that decode an observation by position
/// follow the table instead of a number written by hand.
pub const fn index_of<S>(terms: &[ObsTerm<S>], name: &str) -> usize {
    let mut i = 0;
    while i < terms.len() {
        if str_eq(terms[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no observation term of that name")
}

/// `a == b` in a `const fn` (`str` equality is not const yet).
const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The term table as a markdown table (name, trace column, unit, bounds in
/// `env`'s config, what, how): docs/TRACE.md and DESIGN-DECISIONS.md can be
/// regenerated from it (`forage_env::task::foraging::observation_markdown()`).
pub fn markdown<S>(terms: &[ObsTerm<S>], env: &S) -> String {
    let mut s = String::from(
        "| # | term | trace column | unit | bounds | what | how |\n| --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (i, t) in terms.iter().enumerate() {
        let (lo, hi) = (t.bounds)(env);
        s.push_str(&format!(
            "| {i} | `{}` | `obs_{}` | {} | [{}, {}] | {} | {} |\n",
            t.name,
            t.name,
            t.unit,
            round4(lo),
            round4(hi),
            t.doc,
            t.how
        ));
    }
    s
}

/// A bound for the docs: four decimals, trailing zeros dropped.
fn round4(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The metadata key under which a policy file records its observation terms.
pub use crate::policy::OBSERVATION_KEY as POLICY_KEY;

/// The terms every policy file written before the record existed was trained
/// on (the shipped `policies/*.json`): a file without the record reads as these.
pub const LEGACY_TERMS: [&str; 6] = [
    "box_dist",
    "box_angle",
    "goal_dist",
    "goal_angle",
    "rotation",
    "scale",
];

/// The record a policy file keeps of the terms it was trained on (the value of
/// `metadata.observation`).
pub fn record<S>(terms: &[ObsTerm<S>]) -> serde_json::Value {
    serde_json::Value::from(names(terms))
}

/// The observation terms `file` was trained on: its record, or
/// [`LEGACY_TERMS`] when it has none.
pub fn policy_terms(file: &PolicyFile) -> Result<Vec<String>, EnvError> {
    Ok(file
        .observation_terms()?
        .unwrap_or_else(|| LEGACY_TERMS.iter().map(|s| s.to_string()).collect()))
}

/// Refuse a policy trained on other observation terms than `terms` (names and
/// order must match; a file without the record is read as [`LEGACY_TERMS`]).
pub fn check_policy<S>(file: &PolicyFile, terms: &[ObsTerm<S>]) -> Result<(), EnvError> {
    let got = policy_terms(file)?;
    let want = names(terms);
    if got.iter().map(String::as_str).eq(want.iter().copied()) {
        return Ok(());
    }
    let first = got
        .iter()
        .map(String::as_str)
        .zip(want.iter().copied())
        .position(|(g, w)| g != w)
        .unwrap_or(got.len().min(want.len()));
    Err(EnvError::Invalid(format!(
        "the policy was trained on the observation [{}] but this scenario observes [{}] \
         (they differ at entry {first}): retrain it for this scenario",
        got.join(", "),
        want.join(", ")
    )))
}

#[cfg(test)]
mod tests;
