//! The FLL statement reader: sections, properties and terms; rules are handed to
//! the rule grammar once every variable is known.
use super::num::parse_num;
use super::rule::parse_rule;
use super::{FllError, Src, RESERVED};
use crate::engine::{
    Defuzzifier, Engine, InputVariable, OutputVariable, RuleBlock, Variable, WeightedType,
};
use crate::ops::{SNorm, TNorm};
use crate::term::{Term, TermKind};

/// Where the statements currently go.
#[derive(Clone, Copy)]
enum Section {
    None,
    Engine,
    Input(usize),
    Output(usize),
    Block(usize),
}

/// A rule line kept until every variable is declared, with where it stood for errors.
struct PendingRule<'a> {
    block: usize,
    src: Src<'a>,
    text: &'a str,
}

/// `true` or `false`, nothing else (fuzzylite's spelling).
fn parse_bool(src: Src, v: &str) -> Result<bool, FllError> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(src.err(v, format!("expected 'true' or 'false', found '{v}'"))),
    }
}

/// A variable or term name must be one rule token and not a grammar word.
fn check_name(src: Src, name: &str, what: &str) -> Result<(), FllError> {
    if name.is_empty() {
        return Err(src.err(name, format!("expected a {what} name")));
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
    {
        return Err(src.err(
            name,
            format!("invalid {what} name '{name}' (use letters, digits, '_' or '.')"),
        ));
    }
    if RESERVED.contains(&name) {
        return Err(src.err(
            name,
            format!("'{name}' is a reserved word and cannot name a {what}"),
        ));
    }
    Ok(())
}

/// The error for a key the section does not know, listing the keys it does.
fn unknown_key(src: Src, key: &str, section: &str, allowed: &str) -> FllError {
    src.err(
        key,
        format!("unknown property '{key}' in {section} (expected one of: {allowed})"),
    )
}

/// Parse `range: a b`.
fn parse_range(src: Src, v: &str) -> Result<(f64, f64), FllError> {
    let toks: Vec<&str> = v.split_whitespace().collect();
    if toks.len() != 2 {
        return Err(src.err(
            v,
            format!(
                "expected two numbers 'min max' after 'range:', found {} value(s)",
                toks.len()
            ),
        ));
    }
    Ok((parse_num(src, toks[0])?, parse_num(src, toks[1])?))
}

/// Parse `term: name Kind p1 p2 … [height]`.
fn parse_term(src: Src, v: &str, output: bool) -> Result<Term, FllError> {
    let toks: Vec<&str> = v.split_whitespace().collect();
    if toks.len() < 2 {
        return Err(src.err(
            v,
            "expected 'term: name Type parameters...' (a term name and a term type)",
        ));
    }
    let name = toks[0];
    check_name(src, name, "term")?;
    let kind = TermKind::from_name(toks[1]).ok_or_else(|| {
        let all: Vec<&str> = TermKind::ALL.iter().map(|k| k.name()).collect();
        src.err(
            toks[1],
            format!(
                "unknown term type '{}' (expected one of: {})",
                toks[1],
                all.join(", ")
            ),
        )
    })?;
    if output && !matches!(kind, TermKind::Constant | TermKind::Linear) {
        return Err(src.err(
            toks[1],
            format!(
                "output term '{name}' is a {}; this Takagi-Sugeno engine expects Constant or Linear output terms",
                kind.name()
            ),
        ));
    }
    if !output && kind == TermKind::Linear {
        return Err(src.err(
            toks[1],
            "Linear terms belong to output variables (they are Takagi-Sugeno consequents)",
        ));
    }
    let mut params = Vec::with_capacity(toks.len() - 2);
    for t in &toks[2..] {
        params.push(parse_num(src, t)?);
    }
    let mut height = 1.0;
    if let Some(n) = kind.n_params() {
        let with_height = kind.has_height() && params.len() == n + 1;
        if params.len() != n && !with_height {
            let h = if kind.has_height() {
                " (+ optional height)"
            } else {
                ""
            };
            let at = toks
                .get(2 + n.min(params.len()))
                .copied()
                .unwrap_or(toks[1]);
            return Err(src.err(
                at,
                format!(
                    "{} takes {n} parameter(s){h}, found {}",
                    kind.name(),
                    params.len()
                ),
            ));
        }
        if with_height {
            height = params.pop().unwrap_or(1.0);
        }
    } else if params.is_empty() {
        return Err(src.err(toks[1], "Linear takes its coefficients, found none"));
    }
    Ok(Term::new(name, kind, params, height))
}

/// `WeightedAverage|WeightedSum [TakagiSugeno|Automatic]`; the type word is kept for writing back.
fn parse_defuzzifier(src: Src, v: &str) -> Result<Defuzzifier, FllError> {
    let toks: Vec<&str> = v.split_whitespace().collect();
    let Some(&first) = toks.first() else {
        return Err(src.err(
            v,
            "expected WeightedAverage or WeightedSum after 'defuzzifier:'",
        ));
    };
    let ty = match toks.get(1).copied() {
        None => WeightedType::Unspecified,
        Some("TakagiSugeno") => WeightedType::TakagiSugeno,
        Some("Automatic") => WeightedType::Automatic,
        Some(t) => {
            return Err(src.err(
                t,
                format!("unsupported defuzzifier type '{t}' (expected TakagiSugeno or Automatic)"),
            ))
        }
    };
    if let Some(extra) = toks.get(2) {
        return Err(src.err(
            extra,
            format!("unexpected '{extra}' after the defuzzifier type"),
        ));
    }
    match first {
        "WeightedAverage" => Ok(Defuzzifier::WeightedAverage(ty)),
        "WeightedSum" => Ok(Defuzzifier::WeightedSum(ty)),
        _ => Err(src.err(
            first,
            format!(
                "unsupported defuzzifier '{first}' (this Takagi-Sugeno engine supports WeightedAverage and WeightedSum)"
            ),
        )),
    }
}

/// A T-norm name, or `none` / nothing for no operator.
fn parse_tnorm(src: Src, v: &str) -> Result<Option<TNorm>, FllError> {
    parse_operator(src, v, "T-norm", &TNorm::ALL, TNorm::name)
}

/// An S-norm name, or `none` / nothing for no operator.
fn parse_snorm(src: Src, v: &str) -> Result<Option<SNorm>, FllError> {
    parse_operator(src, v, "S-norm", &SNorm::ALL, SNorm::name)
}

/// An operator of `kind` looked up by FLL class name among `all`, or `none` / nothing for none.
fn parse_operator<T: Copy>(
    src: Src,
    v: &str,
    kind: &str,
    all: &[T],
    name: fn(T) -> &'static str,
) -> Result<Option<T>, FllError> {
    if v == "none" || v.is_empty() {
        return Ok(None);
    }
    all.iter()
        .copied()
        .find(|&k| name(k) == v)
        .map(Some)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&k| name(k)).collect();
            src.err(
                v,
                format!(
                    "unknown {kind} '{v}' (expected none or one of: {})",
                    names.join(", ")
                ),
            )
        })
}

/// An output as FLL declares it; `defuzzifier:` must still follow (checked at the end).
fn new_output(name: &str) -> OutputVariable {
    OutputVariable {
        var: Variable::new(name),
        aggregation: None,
        defuzzifier: Defuzzifier::WeightedAverage(WeightedType::Unspecified),
        default: f64::NAN,
        lock_previous: false,
    }
}

/// Parse FLL text into an engine.
pub fn parse(text: &str) -> Result<Engine, FllError> {
    let mut reader = Reader::new();
    for (i, raw) in text.split('\n').enumerate() {
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        reader.line(Src {
            no: i + 1,
            text: raw,
        })?;
    }
    reader.finish()
}

/// A `key: value` line inside a section, and where it stands (for its errors):
/// what every section's property handler reads.
#[derive(Clone, Copy)]
struct Property<'a> {
    src: Src<'a>,
    key: &'a str,
    value: &'a str,
}

/// What has been read so far, and what can only be checked once the file has ended.
struct Reader<'a> {
    e: Engine,
    section: Section,
    seen_engine: bool,
    rules: Vec<PendingRule<'a>>,
    /// Where each output was declared and whether it set a defuzzifier.
    out_decl: Vec<(Src<'a>, &'a str, bool)>,
    /// Where each Linear term was declared: (output, term, line, token).
    linear_decl: Vec<(usize, usize, Src<'a>, &'a str)>,
}

impl<'a> Reader<'a> {
    fn new() -> Reader<'a> {
        Reader {
            e: Engine {
                name: String::new(),
                description: String::new(),
                inputs: Vec::new(),
                outputs: Vec::new(),
                blocks: Vec::new(),
                term_offset: Vec::new(),
            },
            section: Section::None,
            seen_engine: false,
            rules: Vec::new(),
            out_decl: Vec::new(),
            linear_decl: Vec::new(),
        }
    }

    /// One line: comments and blank lines are skipped, a section header opens a section,
    /// any other `key: value` goes to the section it stands in.
    fn line(&mut self, src: Src<'a>) -> Result<(), FllError> {
        let content = src.text.split('#').next().unwrap_or("");
        if content.trim().is_empty() {
            return Ok(());
        }
        let Some((k, v)) = content.split_once(':') else {
            let t = content.trim();
            return Err(src.err(t, format!("expected 'key: value', found '{t}'")));
        };
        let key = k.trim();
        let value = v.trim();
        match key {
            "Engine" => self.engine_header(src, key, value),
            "InputVariable" | "OutputVariable" => self.variable_header(src, key, value),
            "RuleBlock" => {
                self.rule_block_header(value);
                Ok(())
            }
            _ => {
                let p = Property { src, key, value };
                match self.section {
                    Section::None | Section::Engine => engine_property(&mut self.e, p),
                    Section::Input(ix) => input_property(&mut self.e.inputs[ix], p),
                    Section::Output(ix) => self.output_property(ix, p),
                    Section::Block(ix) => self.rule_block_property(ix, p),
                }
            }
        }
    }

    /// `Engine: name`; one per file.
    fn engine_header(&mut self, src: Src, key: &str, value: &str) -> Result<(), FllError> {
        if self.seen_engine {
            return Err(src.err(key, "a second 'Engine:' (one engine per file)"));
        }
        self.seen_engine = true;
        self.e.name = value.to_string();
        self.section = Section::Engine;
        Ok(())
    }

    /// `InputVariable: name` or `OutputVariable: name`; inputs and outputs share one
    /// namespace because rules name them without saying which.
    fn variable_header(&mut self, src: Src<'a>, key: &str, value: &'a str) -> Result<(), FllError> {
        check_name(src, value, "variable")?;
        let e = &self.e;
        if e.inputs.iter().any(|x| x.var.name == value)
            || e.outputs.iter().any(|x| x.var.name == value)
        {
            return Err(src.err(value, format!("variable '{value}' is defined twice")));
        }
        if key == "InputVariable" {
            self.e.inputs.push(InputVariable {
                var: Variable::new(value),
            });
            self.section = Section::Input(self.e.inputs.len() - 1);
        } else {
            self.e.outputs.push(new_output(value));
            self.out_decl.push((src, value, false));
            self.section = Section::Output(self.e.outputs.len() - 1);
        }
        Ok(())
    }

    /// `RuleBlock: name` (any name, "" included).
    fn rule_block_header(&mut self, value: &str) {
        self.e.blocks.push(RuleBlock {
            name: value.to_string(),
            description: String::new(),
            enabled: true,
            conjunction: None,
            disjunction: None,
            implication: None,
            activation_general: false,
            rules: Vec::new(),
        });
        self.section = Section::Block(self.e.blocks.len() - 1);
    }

    /// A property of output `ix`; remembers what [`Reader::finish`] checks later.
    fn output_property(&mut self, ix: usize, p: Property<'a>) -> Result<(), FllError> {
        let Property { src, key, value } = p;
        let var = &mut self.e.outputs[ix];
        match key {
            "aggregation" | "accumulation" => var.aggregation = parse_snorm(src, value)?,
            "defuzzifier" => {
                var.defuzzifier = parse_defuzzifier(src, value)?;
                self.out_decl[ix].2 = true;
            }
            "default" => var.default = parse_num(src, value)?,
            "lock-previous" | "lock-valid" => var.lock_previous = parse_bool(src, value)?,
            _ => {
                if !variable_property(&mut var.var, src, key, value, true)? {
                    return Err(unknown_key(
                        src,
                        key,
                        "OutputVariable",
                        "description, enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous, term",
                    ));
                }
                // Linear arity depends on inputs that may come later: check it at the end.
                let terms = &var.var.terms;
                if key == "term" && terms.last().is_some_and(|t| t.kind == TermKind::Linear) {
                    let tok = value.split_whitespace().nth(1).unwrap_or(value);
                    self.linear_decl.push((ix, terms.len() - 1, src, tok));
                }
            }
        }
        Ok(())
    }

    /// A property of rule block `ix`; rules are kept as text until every variable is known.
    fn rule_block_property(&mut self, ix: usize, p: Property<'a>) -> Result<(), FllError> {
        let Property { src, key, value } = p;
        let b = &mut self.e.blocks[ix];
        match key {
            "description" => b.description = value.to_string(),
            "enabled" => b.enabled = parse_bool(src, value)?,
            "conjunction" => b.conjunction = parse_tnorm(src, value)?,
            "disjunction" => b.disjunction = parse_snorm(src, value)?,
            "implication" => b.implication = parse_tnorm(src, value)?,
            "activation" => match value {
                "General" => b.activation_general = true,
                "none" | "" => b.activation_general = false,
                _ => {
                    return Err(src.err(
                        value,
                        format!("unsupported activation '{value}' (expected General or none)"),
                    ))
                }
            },
            // `value` points into the original line, so rule error columns are exact.
            "rule" => self.rules.push(PendingRule {
                block: ix,
                src,
                text: value,
            }),
            _ => {
                return Err(unknown_key(
                    src,
                    key,
                    "RuleBlock",
                    "description, enabled, conjunction, disjunction, implication, activation, rule",
                ))
            }
        }
        Ok(())
    }

    /// The checks that need the whole file, then the rules and the membership layout.
    fn finish(mut self) -> Result<Engine, FllError> {
        self.check_defuzzifiers()?;
        self.check_linear_terms()?;
        for p in &self.rules {
            let rule = parse_rule(&self.e, &self.e.blocks[p.block], p.src, p.text)?;
            self.e.blocks[p.block].rules.push(rule);
        }
        self.e.term_offset = term_offsets(&self.e.inputs);
        Ok(self.e)
    }

    /// Every output needs a `defuzzifier:` line (this engine has no default for it).
    fn check_defuzzifiers(&self) -> Result<(), FllError> {
        for (src, name, has) in &self.out_decl {
            if !has {
                return Err(src.err(
                    name,
                    format!(
                        "output variable '{name}' has no 'defuzzifier:' (expected WeightedAverage or WeightedSum)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A Linear term needs one coefficient per input plus a constant, and inputs may be
    /// declared after it, so this waits for the end of the file.
    fn check_linear_terms(&self) -> Result<(), FllError> {
        let n_in = self.e.inputs.len();
        for (o, t, src, tok) in &self.linear_decl {
            let term = &self.e.outputs[*o].var.terms[*t];
            if term.params.len() != n_in + 1 {
                return Err(src.err(
                    tok,
                    format!(
                        "Linear term '{}' has {} coefficient(s); expected {} (one per input variable in declaration order, then a constant)",
                        term.name,
                        term.params.len(),
                        n_in + 1
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A property in the `Engine:` section (or before any section).
fn engine_property(e: &mut Engine, p: Property) -> Result<(), FllError> {
    let Property { src, key, value } = p;
    match key {
        "description" => e.description = value.to_string(),
        _ => {
            return Err(unknown_key(
                src,
                key,
                "Engine",
                "description, InputVariable, OutputVariable, RuleBlock",
            ))
        }
    }
    Ok(())
}

/// A property of an `InputVariable:` section.
fn input_property(var: &mut InputVariable, p: Property) -> Result<(), FllError> {
    let Property { src, key, value } = p;
    if variable_property(&mut var.var, src, key, value, false)? {
        return Ok(());
    }
    Err(unknown_key(
        src,
        key,
        "InputVariable",
        "description, enabled, range, lock-range, term",
    ))
}

/// A property both variable kinds have; `Ok(false)` if `key` is not one of them.
fn variable_property(
    var: &mut Variable,
    src: Src,
    key: &str,
    value: &str,
    output: bool,
) -> Result<bool, FllError> {
    match key {
        "description" => var.description = value.to_string(),
        "enabled" => var.enabled = parse_bool(src, value)?,
        "range" => (var.min, var.max) = parse_range(src, value)?,
        "lock-range" => var.lock_range = parse_bool(src, value)?,
        "term" => {
            let t = parse_term(src, value, output)?;
            if var.term_index(&t.name).is_some() {
                return Err(src.err(
                    value,
                    format!("term '{}' is defined twice in '{}'", t.name, var.name),
                ));
            }
            var.terms.push(t);
        }
        _ => return Ok(false),
    }
    Ok(true)
}

/// Where each input's memberships start in the evaluation buffer; the last entry is the total.
fn term_offsets(inputs: &[InputVariable]) -> Vec<usize> {
    let mut off = Vec::with_capacity(inputs.len() + 1);
    let mut acc = 0;
    for v in inputs {
        off.push(acc);
        acc += v.var.terms.len();
    }
    off.push(acc);
    off
}
