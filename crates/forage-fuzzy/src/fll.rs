//! FuzzyLite Language (FLL) reader and writer.
//!
//! The reader is line based like fuzzylite's `FllImporter`: `#` starts a comment anywhere,
//! blank lines are skipped, each statement is `key: value`, and the sections `Engine:`,
//! `InputVariable:`, `OutputVariable:` and `RuleBlock:` collect the properties that follow.
//! Rules are resolved after the whole file is read, so blocks may precede variables.
use std::fmt::Write as _;

use crate::engine::{
    Conclusion, Defuzzifier, Engine, InputVariable, Node, OutputVariable, Rule, RuleBlock,
    WeightedType,
};
use crate::ops::{Hedge, SNorm, TNorm};
use crate::term::{Term, TermKind};

/// A FLL parse error: 1-based line and column and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct FllError {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column (in characters) of the offending token.
    pub column: usize,
    /// What was found and what was expected.
    pub message: String,
}

/// Words that cannot name a variable or term because the rule grammar uses them.
const RESERVED: [&str; 12] = [
    "if",
    "then",
    "is",
    "and",
    "or",
    "with",
    "not",
    "very",
    "somewhat",
    "extremely",
    "seldom",
    "any",
];

/// Deepest parenthesis nesting accepted in a rule (keeps recursion bounded).
const MAX_DEPTH: usize = 64;
/// Most propositions accepted in one rule (keeps recursion bounded).
const MAX_PROPS: usize = 512;

/// One source line with helpers to turn sub-slices into columns.
#[derive(Clone, Copy)]
struct Src<'a> {
    no: usize,
    text: &'a str,
}

impl<'a> Src<'a> {
    /// Column of a sub-slice of this line (1-based, in characters).
    fn col_of(&self, sub: &str) -> usize {
        let start = self.text.as_ptr() as usize;
        let p = sub.as_ptr() as usize;
        let byte = p.saturating_sub(start).min(self.text.len());
        // `sub` comes from `text`, so `byte` is a char boundary; fall back safely anyway.
        self.text.get(..byte).map_or(1, |s| s.chars().count() + 1)
    }
    fn err(&self, sub: &str, msg: impl Into<String>) -> FllError {
        FllError {
            line: self.no,
            column: self.col_of(sub),
            message: msg.into(),
        }
    }
}

/// Where the statements currently go.
#[derive(Clone, Copy)]
enum Section {
    None,
    Engine,
    Input(usize),
    Output(usize),
    Block(usize),
}

struct PendingRule<'a> {
    block: usize,
    src: Src<'a>,
    text: &'a str,
}

fn parse_bool(src: Src, v: &str) -> Result<bool, FllError> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(src.err(v, format!("expected 'true' or 'false', found '{v}'"))),
    }
}

/// A number as fuzzylite writes them: decimal, exponent, `nan`, `inf`, `-inf`.
fn parse_num(src: Src, tok: &str) -> Result<f64, FllError> {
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

fn parse_tnorm(src: Src, v: &str) -> Result<Option<TNorm>, FllError> {
    if v == "none" || v.is_empty() {
        return Ok(None);
    }
    TNorm::from_name(v).map(Some).ok_or_else(|| {
        let all: Vec<&str> = TNorm::ALL.iter().map(|k| k.name()).collect();
        src.err(
            v,
            format!(
                "unknown T-norm '{v}' (expected none or one of: {})",
                all.join(", ")
            ),
        )
    })
}

fn parse_snorm(src: Src, v: &str) -> Result<Option<SNorm>, FllError> {
    if v == "none" || v.is_empty() {
        return Ok(None);
    }
    SNorm::from_name(v).map(Some).ok_or_else(|| {
        let all: Vec<&str> = SNorm::ALL.iter().map(|k| k.name()).collect();
        src.err(
            v,
            format!(
                "unknown S-norm '{v}' (expected none or one of: {})",
                all.join(", ")
            ),
        )
    })
}

fn new_input(name: &str) -> InputVariable {
    InputVariable {
        name: name.to_string(),
        description: String::new(),
        enabled: true,
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        lock_range: false,
        terms: Vec::new(),
    }
}

fn new_output(name: &str) -> OutputVariable {
    OutputVariable {
        name: name.to_string(),
        description: String::new(),
        enabled: true,
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        lock_range: false,
        aggregation: None,
        defuzzifier: Defuzzifier::WeightedAverage(WeightedType::Unspecified),
        default: f64::NAN,
        lock_previous: false,
        terms: Vec::new(),
    }
}

/// Parse FLL text into an engine.
pub fn parse(text: &str) -> Result<Engine, FllError> {
    let mut e = Engine {
        name: String::new(),
        description: String::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        blocks: Vec::new(),
        term_offset: Vec::new(),
    };
    let mut section = Section::None;
    let mut seen_engine = false;
    let mut rules: Vec<PendingRule> = Vec::new();
    // Where each output was declared and whether it set a defuzzifier.
    let mut out_decl: Vec<(Src, &str, bool)> = Vec::new();
    // Where each Linear term was declared: (output, term, line, token).
    let mut linear_decl: Vec<(usize, usize, Src, &str)> = Vec::new();

    for (i, raw) in text.split('\n').enumerate() {
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        let content = raw.split('#').next().unwrap_or("");
        let src = Src {
            no: i + 1,
            text: raw,
        };
        if content.trim().is_empty() {
            continue;
        }
        let Some((k, v)) = content.split_once(':') else {
            let t = content.trim();
            return Err(src.err(t, format!("expected 'key: value', found '{t}'")));
        };
        let key = k.trim();
        let value = v.trim();
        match key {
            "Engine" => {
                if seen_engine {
                    return Err(src.err(key, "a second 'Engine:' (one engine per file)"));
                }
                seen_engine = true;
                e.name = value.to_string();
                section = Section::Engine;
                continue;
            }
            "InputVariable" | "OutputVariable" => {
                check_name(src, value, "variable")?;
                if e.inputs.iter().any(|x| x.name == value)
                    || e.outputs.iter().any(|x| x.name == value)
                {
                    return Err(src.err(value, format!("variable '{value}' is defined twice")));
                }
                if key == "InputVariable" {
                    e.inputs.push(new_input(value));
                    section = Section::Input(e.inputs.len() - 1);
                } else {
                    e.outputs.push(new_output(value));
                    out_decl.push((src, value, false));
                    section = Section::Output(e.outputs.len() - 1);
                }
                continue;
            }
            "RuleBlock" => {
                e.blocks.push(RuleBlock {
                    name: value.to_string(),
                    description: String::new(),
                    enabled: true,
                    conjunction: None,
                    disjunction: None,
                    implication: None,
                    activation_general: false,
                    rules: Vec::new(),
                });
                section = Section::Block(e.blocks.len() - 1);
                continue;
            }
            _ => {}
        }
        match section {
            Section::None | Section::Engine => match key {
                "description" => e.description = value.to_string(),
                _ => {
                    return Err(unknown_key(
                        src,
                        key,
                        "Engine",
                        "description, InputVariable, OutputVariable, RuleBlock",
                    ))
                }
            },
            Section::Input(ix) => {
                let var = &mut e.inputs[ix];
                match key {
                    "description" => var.description = value.to_string(),
                    "enabled" => var.enabled = parse_bool(src, value)?,
                    "range" => (var.min, var.max) = parse_range(src, value)?,
                    "lock-range" => var.lock_range = parse_bool(src, value)?,
                    "term" => {
                        let t = parse_term(src, value, false)?;
                        if var.term_index(&t.name).is_some() {
                            return Err(src.err(
                                value,
                                format!("term '{}' is defined twice in '{}'", t.name, var.name),
                            ));
                        }
                        var.terms.push(t);
                    }
                    _ => {
                        return Err(unknown_key(
                            src,
                            key,
                            "InputVariable",
                            "description, enabled, range, lock-range, term",
                        ))
                    }
                }
            }
            Section::Output(ix) => {
                let var = &mut e.outputs[ix];
                match key {
                    "description" => var.description = value.to_string(),
                    "enabled" => var.enabled = parse_bool(src, value)?,
                    "range" => (var.min, var.max) = parse_range(src, value)?,
                    "lock-range" => var.lock_range = parse_bool(src, value)?,
                    "aggregation" | "accumulation" => {
                        var.aggregation = parse_snorm(src, value)?
                    }
                    "defuzzifier" => {
                        var.defuzzifier = parse_defuzzifier(src, value)?;
                        out_decl[ix].2 = true;
                    }
                    "default" => var.default = parse_num(src, value)?,
                    "lock-previous" | "lock-valid" => var.lock_previous = parse_bool(src, value)?,
                    "term" => {
                        let t = parse_term(src, value, true)?;
                        if var.term_index(&t.name).is_some() {
                            return Err(src.err(
                                value,
                                format!("term '{}' is defined twice in '{}'", t.name, var.name),
                            ));
                        }
                        if t.kind == TermKind::Linear {
                            let tok = value.split_whitespace().nth(1).unwrap_or(value);
                            linear_decl.push((ix, var.terms.len(), src, tok));
                        }
                        var.terms.push(t);
                    }
                    _ => {
                        return Err(unknown_key(
                            src,
                            key,
                            "OutputVariable",
                            "description, enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous, term",
                        ))
                    }
                }
            }
            Section::Block(ix) => {
                let b = &mut e.blocks[ix];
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
                    "rule" => {
                        // Point into the original line so columns are exact.
                        let text = v.trim();
                        rules.push(PendingRule {
                            block: ix,
                            src,
                            text,
                        });
                    }
                    _ => {
                        return Err(unknown_key(
                            src,
                            key,
                            "RuleBlock",
                            "description, enabled, conjunction, disjunction, implication, activation, rule",
                        ))
                    }
                }
            }
        }
    }

    for (src, name, has) in &out_decl {
        if !has {
            return Err(src.err(
                name,
                format!(
                    "output variable '{name}' has no 'defuzzifier:' (expected WeightedAverage or WeightedSum)"
                ),
            ));
        }
    }
    let n_in = e.inputs.len();
    for (o, t, src, tok) in &linear_decl {
        let term = &e.outputs[*o].terms[*t];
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
    for p in &rules {
        let rule = parse_rule(&e, &e.blocks[p.block], p.src, p.text)?;
        e.blocks[p.block].rules.push(rule);
    }
    let mut off = Vec::with_capacity(n_in + 1);
    let mut acc = 0;
    for v in &e.inputs {
        off.push(acc);
        acc += v.terms.len();
    }
    off.push(acc);
    e.term_offset = off;
    Ok(e)
}

/// Split a rule into tokens, parentheses separate.
fn rule_tokens(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    for word in text.split_whitespace() {
        let mut rest = word;
        while !rest.is_empty() {
            if let Some(i) = rest.find(['(', ')']) {
                if i > 0 {
                    out.push(&rest[..i]);
                }
                out.push(&rest[i..i + 1]);
                rest = &rest[i + 1..];
            } else {
                out.push(rest);
                break;
            }
        }
    }
    out
}

struct RuleParser<'a, 'e> {
    e: &'e Engine,
    block: &'e RuleBlock,
    src: Src<'a>,
    text: &'a str,
    toks: Vec<&'a str>,
    pos: usize,
    nodes: Vec<Node>,
    props: usize,
}

impl<'a, 'e> RuleParser<'a, 'e> {
    fn peek(&self) -> Option<&'a str> {
        self.toks.get(self.pos).copied()
    }
    /// Error at the current token, or at the end of the rule if there is none.
    fn err_here(&self, msg: String) -> FllError {
        match self.peek() {
            Some(t) => self.src.err(t, msg),
            None => {
                let end = &self.text[self.text.len()..];
                self.src.err(end, msg)
            }
        }
    }
    fn found(&self) -> String {
        match self.peek() {
            Some(t) => format!("found '{t}'"),
            None => "the rule ended".to_string(),
        }
    }

    fn or_expr(&mut self, depth: usize) -> Result<usize, FllError> {
        let mut left = self.and_expr(depth)?;
        while self.peek() == Some("or") {
            let at = self.peek().unwrap_or("");
            if self.block.disjunction.is_none() {
                return Err(self.src.err(
                    at,
                    "rule uses 'or' but its RuleBlock has 'disjunction: none'",
                ));
            }
            self.pos += 1;
            let right = self.and_expr(depth)?;
            self.nodes.push(Node::Or(left, right));
            left = self.nodes.len() - 1;
        }
        Ok(left)
    }

    fn and_expr(&mut self, depth: usize) -> Result<usize, FllError> {
        let mut left = self.primary(depth)?;
        while self.peek() == Some("and") {
            let at = self.peek().unwrap_or("");
            if self.block.conjunction.is_none() {
                return Err(self.src.err(
                    at,
                    "rule uses 'and' but its RuleBlock has 'conjunction: none'",
                ));
            }
            self.pos += 1;
            let right = self.primary(depth)?;
            self.nodes.push(Node::And(left, right));
            left = self.nodes.len() - 1;
        }
        Ok(left)
    }

    fn primary(&mut self, depth: usize) -> Result<usize, FllError> {
        match self.peek() {
            Some("(") => {
                if depth >= MAX_DEPTH {
                    return Err(
                        self.err_here(format!("parentheses nested deeper than {MAX_DEPTH}"))
                    );
                }
                self.pos += 1;
                let n = self.or_expr(depth + 1)?;
                if self.peek() != Some(")") {
                    return Err(self.err_here(format!("expected ')', {}", self.found())));
                }
                self.pos += 1;
                Ok(n)
            }
            Some(name) if !RESERVED.contains(&name) && name != ")" => {
                self.props += 1;
                if self.props > MAX_PROPS {
                    return Err(
                        self.err_here(format!("more than {MAX_PROPS} propositions in one rule"))
                    );
                }
                let Some(input) = self.e.input_index(name) else {
                    let msg = if self.e.output_index(name).is_some() {
                        format!("'{name}' is an output variable; antecedents take input variables (chained output propositions are not supported)")
                    } else {
                        let all: Vec<&str> =
                            self.e.inputs.iter().map(|v| v.name.as_str()).collect();
                        format!(
                            "unknown variable '{name}' (expected an input variable: {})",
                            all.join(", ")
                        )
                    };
                    return Err(self.err_here(msg));
                };
                self.pos += 1;
                let (term, hedges) = self.is_hedges_term(self.e.inputs[input].terms(), name)?;
                self.nodes.push(Node::Prop {
                    input,
                    term,
                    hedges,
                });
                Ok(self.nodes.len() - 1)
            }
            _ => Err(self.err_here(format!(
                "expected an input variable or '(', {}",
                self.found()
            ))),
        }
    }

    /// `is [hedges] term` after a variable name.
    fn is_hedges_term(
        &mut self,
        terms: &[Term],
        var: &str,
    ) -> Result<(usize, Vec<Hedge>), FllError> {
        if self.peek() != Some("is") {
            return Err(self.err_here(format!("expected 'is' after '{var}', {}", self.found())));
        }
        self.pos += 1;
        let mut hedges = Vec::new();
        while let Some(h) = self.peek().and_then(Hedge::from_name) {
            hedges.push(h);
            self.pos += 1;
        }
        match self.peek() {
            Some(t) => match terms.iter().position(|x| x.name == t) {
                Some(i) => {
                    self.pos += 1;
                    Ok((i, hedges))
                }
                None => {
                    let all: Vec<&str> = terms.iter().map(|x| x.name.as_str()).collect();
                    Err(self.err_here(format!(
                        "unknown term '{t}' of variable '{var}' (expected one of: {})",
                        all.join(", ")
                    )))
                }
            },
            None => Err(self.err_here(format!(
                "expected a term of '{var}' after 'is', {}",
                self.found()
            ))),
        }
    }

    fn conclusion(&mut self) -> Result<Conclusion, FllError> {
        let Some(name) = self.peek() else {
            return Err(
                self.err_here("expected an output variable after 'then', the rule ended".into())
            );
        };
        let Some(output) = self.e.output_index(name) else {
            let msg = if self.e.input_index(name).is_some() {
                format!("'{name}' is an input variable; consequents take output variables")
            } else {
                let all: Vec<&str> = self.e.outputs.iter().map(|v| v.name.as_str()).collect();
                format!(
                    "unknown variable '{name}' (expected an output variable: {})",
                    all.join(", ")
                )
            };
            return Err(self.err_here(msg));
        };
        self.pos += 1;
        let (term, hedges) = self.is_hedges_term(self.e.outputs[output].terms(), name)?;
        Ok(Conclusion {
            output,
            term,
            hedges,
        })
    }
}

fn parse_rule(e: &Engine, block: &RuleBlock, src: Src, text: &str) -> Result<Rule, FllError> {
    let mut p = RuleParser {
        e,
        block,
        src,
        text,
        toks: rule_tokens(text),
        pos: 0,
        nodes: Vec::new(),
        props: 0,
    };
    if p.peek() != Some("if") {
        return Err(p.err_here(format!("expected 'if' to start the rule, {}", p.found())));
    }
    p.pos += 1;
    let root = p.or_expr(0)?;
    if p.peek() != Some("then") {
        return Err(p.err_here(format!("expected 'and', 'or' or 'then', {}", p.found())));
    }
    p.pos += 1;
    let mut conclusions = vec![p.conclusion()?];
    while p.peek() == Some("and") {
        p.pos += 1;
        conclusions.push(p.conclusion()?);
    }
    let mut weight = 1.0;
    if p.peek() == Some("with") {
        p.pos += 1;
        let Some(w) = p.peek() else {
            return Err(p.err_here("expected a weight after 'with', the rule ended".into()));
        };
        weight = parse_num(src, w)?;
        p.pos += 1;
    }
    if p.peek().is_some() {
        return Err(p.err_here(format!(
            "expected 'and', 'with' or the end of the rule, {}",
            p.found()
        )));
    }
    Ok(Rule {
        nodes: p.nodes,
        root,
        conclusions,
        weight,
    })
}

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

fn write_hedges(s: &mut String, hedges: &[Hedge]) {
    for h in hedges {
        s.push_str(h.name());
        s.push(' ');
    }
}

/// Write an antecedent subtree with just the parentheses its structure needs.
fn write_node(s: &mut String, e: &Engine, r: &Rule, n: usize) {
    let Some(node) = r.nodes.get(n) else { return };
    match node {
        Node::Prop {
            input,
            term,
            hedges,
        } => {
            let v = &e.inputs[*input];
            let _ = write!(s, "{} is ", v.name);
            write_hedges(s, hedges);
            s.push_str(&v.terms[*term].name);
        }
        Node::And(l, rt) | Node::Or(l, rt) => {
            let is_and = matches!(node, Node::And(..));
            let op = if is_and { "and" } else { "or" };
            // Left operand: only an `or` under an `and` needs parentheses (precedence).
            let lp = is_and && matches!(r.nodes.get(*l), Some(Node::Or(..)));
            // Right operand: any operator node of equal or lower precedence (left-assoc).
            let rp = match r.nodes.get(*rt) {
                Some(Node::Or(..)) => true,
                Some(Node::And(..)) => is_and,
                _ => false,
            };
            wrap(s, lp, |s| write_node(s, e, r, *l));
            let _ = write!(s, " {op} ");
            wrap(s, rp, |s| write_node(s, e, r, *rt));
        }
    }
}

fn wrap(s: &mut String, paren: bool, f: impl FnOnce(&mut String)) {
    if paren {
        s.push('(');
    }
    f(s);
    if paren {
        s.push(')');
    }
}

/// The FLL text of one rule (without `rule: `).
pub fn rule_text(e: &Engine, r: &Rule) -> String {
    let mut s = String::from("if ");
    write_node(&mut s, e, r, r.root);
    s.push_str(" then ");
    for (i, c) in r.conclusions.iter().enumerate() {
        if i > 0 {
            s.push_str(" and ");
        }
        let v = &e.outputs[c.output];
        let _ = write!(s, "{} is ", v.name);
        write_hedges(&mut s, &c.hedges);
        s.push_str(&v.terms[c.term].name);
    }
    if !(r.weight == 1.0) {
        let _ = write!(s, " with {}", fmt_num(r.weight));
    }
    s
}

fn onoff(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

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
        let _ = writeln!(s, "InputVariable: {}", v.name);
        if !v.description.is_empty() {
            let _ = writeln!(s, "  description: {}", v.description);
        }
        let _ = writeln!(s, "  enabled: {}", onoff(v.enabled));
        let _ = writeln!(s, "  range: {} {}", fmt_num(v.min), fmt_num(v.max));
        let _ = writeln!(s, "  lock-range: {}", onoff(v.lock_range));
        for t in &v.terms {
            write_term(&mut s, t);
        }
    }
    for v in &e.outputs {
        let _ = writeln!(s, "OutputVariable: {}", v.name);
        if !v.description.is_empty() {
            let _ = writeln!(s, "  description: {}", v.description);
        }
        let _ = writeln!(s, "  enabled: {}", onoff(v.enabled));
        let _ = writeln!(s, "  range: {} {}", fmt_num(v.min), fmt_num(v.max));
        let _ = writeln!(s, "  lock-range: {}", onoff(v.lock_range));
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
        for t in &v.terms {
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
