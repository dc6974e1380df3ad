//! Rules in both directions: the rule grammar (`if … then … [with w]`) resolved to indices,
//! and the text a resolved rule is written back as.
use std::fmt::Write as _;

use super::num::{fmt_num, parse_num};
use super::{FllError, Src, RESERVED};
use crate::engine::{Conclusion, Engine, Node, Rule, RuleBlock};
use crate::ops::Hedge;
use crate::term::Term;

/// Deepest parenthesis nesting accepted in a rule (keeps recursion bounded).
const MAX_DEPTH: usize = 64;
/// Most propositions accepted in one rule (keeps recursion bounded).
const MAX_PROPS: usize = 512;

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

/// Recursive descent over one rule's tokens; antecedent nodes are pushed as they close.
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
    /// The current token, if any.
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
    /// What stands at the current position, for "expected …, found …" messages.
    fn found(&self) -> String {
        match self.peek() {
            Some(t) => format!("found '{t}'"),
            None => "the rule ended".to_string(),
        }
    }

    /// `and_expr (or and_expr)*`: `or` binds loosest and associates to the left.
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

    /// `primary (and primary)*`: `and` binds tighter than `or`.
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

    /// A parenthesised expression or one proposition `input is [hedges] term`.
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
                            self.e.inputs.iter().map(|v| v.var.name.as_str()).collect();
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

    /// One `output is [hedges] term` after `then`.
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
                let all: Vec<&str> = self.e.outputs.iter().map(|v| v.var.name.as_str()).collect();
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

/// Resolve the text after `rule:` against the engine's variables and the block's operators.
pub(super) fn parse_rule(
    e: &Engine,
    block: &RuleBlock,
    src: Src,
    text: &str,
) -> Result<Rule, FllError> {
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

/// Hedges in written order, each followed by a space.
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
            let _ = write!(s, "{} is ", v.var.name);
            write_hedges(s, hedges);
            s.push_str(&v.var.terms[*term].name);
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

/// Write `f`'s output, in parentheses if `paren`.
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
        let _ = write!(s, "{} is ", v.var.name);
        write_hedges(&mut s, &c.hedges);
        s.push_str(&v.var.terms[c.term].name);
    }
    if !(r.weight == 1.0) {
        let _ = write!(s, " with {}", fmt_num(r.weight));
    }
    s
}
