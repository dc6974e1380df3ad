//! The FLL writer: every property spelled out, so the text parses back to an equal engine.
use std::fmt::Write as _;

use super::num::fmt_num;
use super::rule_text;
use crate::engine::{Defuzzifier, Engine, Variable, WeightedType};
use crate::term::Term;

/// The section header and the properties both variable kinds have; terms come last, after
/// the output-only properties, so the caller writes them.
fn write_variable(s: &mut String, section: &str, v: &Variable) {
    let _ = writeln!(s, "{section}: {}", v.name);
    if !v.description.is_empty() {
        let _ = writeln!(s, "  description: {}", v.description);
    }
    let _ = writeln!(s, "  enabled: {}", onoff(v.enabled));
    let _ = writeln!(s, "  range: {} {}", fmt_num(v.min), fmt_num(v.max));
    let _ = writeln!(s, "  lock-range: {}", onoff(v.lock_range));
}

/// One `term:` line; the height only when it is not the default 1.
fn write_term(s: &mut String, t: &Term) {
    let _ = write!(s, "  term: {} {}", t.name, t.kind.name());
    for p in &t.params {
        let _ = write!(s, " {}", fmt_num(*p));
    }
    if t.kind.has_height() && !(t.height == 1.0) {
        let _ = write!(s, " {}", fmt_num(t.height));
    }
    s.push('\n');
}

/// FLL's spelling of a boolean.
fn onoff(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

/// The type word after a weighted defuzzifier, with its leading space, as it was read.
fn weighted_type(t: WeightedType) -> &'static str {
    match t {
        WeightedType::Unspecified => "",
        WeightedType::Automatic => " Automatic",
        WeightedType::TakagiSugeno => " TakagiSugeno",
    }
}

/// Write an engine as FLL (comments are not preserved).
pub fn write(e: &Engine) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Engine: {}", e.name);
    if !e.description.is_empty() {
        let _ = writeln!(s, "description: {}", e.description);
    }
    for v in &e.inputs {
        write_variable(&mut s, "InputVariable", &v.var);
        for t in &v.var.terms {
            write_term(&mut s, t);
        }
    }
    for v in &e.outputs {
        write_variable(&mut s, "OutputVariable", &v.var);
        let _ = writeln!(
            s,
            "  aggregation: {}",
            v.aggregation.map_or("none", |a| a.name())
        );
        let d = match v.defuzzifier {
            Defuzzifier::WeightedAverage(t) => format!("WeightedAverage{}", weighted_type(t)),
            Defuzzifier::WeightedSum(t) => format!("WeightedSum{}", weighted_type(t)),
        };
        let _ = writeln!(s, "  defuzzifier: {d}");
        let _ = writeln!(s, "  default: {}", fmt_num(v.default));
        let _ = writeln!(s, "  lock-previous: {}", onoff(v.lock_previous));
        for t in &v.var.terms {
            write_term(&mut s, t);
        }
    }
    for b in &e.blocks {
        let _ = writeln!(s, "RuleBlock: {}", b.name);
        if !b.description.is_empty() {
            let _ = writeln!(s, "  description: {}", b.description);
        }
        let _ = writeln!(s, "  enabled: {}", onoff(b.enabled));
        let _ = writeln!(
            s,
            "  conjunction: {}",
            b.conjunction.map_or("none", |t| t.name())
        );
        let _ = writeln!(
            s,
            "  disjunction: {}",
            b.disjunction.map_or("none", |t| t.name())
        );
        let _ = writeln!(
            s,
            "  implication: {}",
            b.implication.map_or("none", |t| t.name())
        );
        let _ = writeln!(
            s,
            "  activation: {}",
            if b.activation_general {
                "General"
            } else {
                "none"
            }
        );
        for r in &b.rules {
            let _ = writeln!(s, "  rule: {}", rule_text(e, r));
        }
    }
    s
}
