//! The engine: variables, rule blocks, compiled rules and allocation-free evaluation.
use crate::ops::{apply_hedges, bound, is_gt, Hedge, SNorm, TNorm};
use crate::term::{same, Term};

/// What input and output variables share (fuzzylite's `Variable`): name,
/// description, enabled, range and terms. [`InputVariable`] and
/// [`OutputVariable`] add what only one side has and dereference to this, so
/// `v.name()`, `v.range()`, `v.terms()` work on both.
#[derive(Clone, Debug)]
pub struct Variable {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) enabled: bool,
    pub(crate) min: f64,
    pub(crate) max: f64,
    pub(crate) lock_range: bool,
    pub(crate) terms: Vec<Term>,
}

impl PartialEq for Variable {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.description == o.description
            && self.enabled == o.enabled
            && same(self.min, o.min)
            && same(self.max, o.max)
            && self.lock_range == o.lock_range
            && self.terms == o.terms
    }
}

impl Variable {
    /// A variable as FLL declares it before any property: enabled, unbounded, no terms.
    pub(crate) fn new(name: &str) -> Variable {
        Variable {
            name: name.to_string(),
            description: String::new(),
            enabled: true,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            lock_range: false,
            terms: Vec::new(),
        }
    }
    /// The variable's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Free-text description ("" if none).
    pub fn description(&self) -> &str {
        &self.description
    }
    /// Whether the variable takes part: a disabled input makes every
    /// proposition on it 0; a disabled output keeps its previous value (NaN at
    /// first).
    pub fn enabled(&self) -> bool {
        self.enabled
    }
    /// The range `(min, max)`; `(-inf, inf)` unless given.
    pub fn range(&self) -> (f64, f64) {
        (self.min, self.max)
    }
    /// Whether values are clamped to the range: an input before fuzzification,
    /// an output's crisp value after defuzzification.
    pub fn lock_range(&self) -> bool {
        self.lock_range
    }
    /// The terms in declaration order (an output's: its consequents).
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }
    /// Index of a term by name.
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }
}

/// An input variable: a crisp value fuzzified by its terms.
#[derive(Clone, Debug, PartialEq)]
pub struct InputVariable {
    pub(crate) var: Variable,
}

impl std::ops::Deref for InputVariable {
    type Target = Variable;
    fn deref(&self) -> &Variable {
        &self.var
    }
}

/// The type word after a weighted defuzzifier's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightedType {
    /// No type word (fuzzylite infers it: Takagi–Sugeno for Constant/Linear terms).
    Unspecified,
    /// `Automatic`.
    Automatic,
    /// `TakagiSugeno`.
    TakagiSugeno,
}

/// A Takagi–Sugeno defuzzifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Defuzzifier {
    /// Σ wᵢzᵢ / Σ wᵢ.
    WeightedAverage(WeightedType),
    /// Σ wᵢzᵢ.
    WeightedSum(WeightedType),
}

/// An output variable whose terms are Constant or Linear consequents.
#[derive(Clone, Debug)]
pub struct OutputVariable {
    pub(crate) var: Variable,
    pub(crate) aggregation: Option<SNorm>,
    pub(crate) defuzzifier: Defuzzifier,
    pub(crate) default: f64,
    pub(crate) lock_previous: bool,
}

impl PartialEq for OutputVariable {
    fn eq(&self, o: &Self) -> bool {
        self.var == o.var
            && self.aggregation == o.aggregation
            && self.defuzzifier == o.defuzzifier
            && same(self.default, o.default)
            && self.lock_previous == o.lock_previous
    }
}

impl std::ops::Deref for OutputVariable {
    type Target = Variable;
    fn deref(&self) -> &Variable {
        &self.var
    }
}

impl OutputVariable {
    /// Aggregation S-norm (parsed; unused by the weighted defuzzifiers, as in fuzzylite ≥ 6).
    pub fn aggregation(&self) -> Option<SNorm> {
        self.aggregation
    }
    /// The defuzzifier.
    pub fn defuzzifier(&self) -> Defuzzifier {
        self.defuzzifier
    }
    /// Value when no rule fires (may be NaN).
    pub fn default_value(&self) -> f64 {
        self.default
    }
    /// Whether the previous value replaces the default when no rule fires.
    pub fn lock_previous(&self) -> bool {
        self.lock_previous
    }
}

/// A node of a rule's antecedent tree; children are indices into the rule's node list.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// `input is [hedges] term`.
    Prop {
        /// Input variable index.
        input: usize,
        /// Term index within that variable.
        term: usize,
        /// Hedges in written order.
        hedges: Vec<Hedge>,
    },
    /// `left and right`.
    And(usize, usize),
    /// `left or right`.
    Or(usize, usize),
}

/// One conclusion `output is [hedges] term`.
#[derive(Clone, Debug, PartialEq)]
pub struct Conclusion {
    /// Output variable index.
    pub output: usize,
    /// Term index within that variable.
    pub term: usize,
    /// Hedges in written order (applied to the activation degree).
    pub hedges: Vec<Hedge>,
}

/// A rule resolved to indices at parse time.
#[derive(Clone, Debug)]
pub struct Rule {
    pub(crate) nodes: Vec<Node>,
    pub(crate) root: usize,
    pub(crate) conclusions: Vec<Conclusion>,
    pub(crate) weight: f64,
}

impl PartialEq for Rule {
    fn eq(&self, o: &Self) -> bool {
        same(self.weight, o.weight)
            && self.conclusions == o.conclusions
            && node_eq(self, self.root, o, o.root)
    }
}

/// Structural equality of two antecedent subtrees (node numbering may differ).
fn node_eq(a: &Rule, i: usize, b: &Rule, j: usize) -> bool {
    match (a.nodes.get(i), b.nodes.get(j)) {
        (Some(Node::Prop { .. }), Some(Node::Prop { .. })) => a.nodes[i] == b.nodes[j],
        (Some(Node::And(l1, r1)), Some(Node::And(l2, r2)))
        | (Some(Node::Or(l1, r1)), Some(Node::Or(l2, r2))) => {
            node_eq(a, *l1, b, *l2) && node_eq(a, *r1, b, *r2)
        }
        _ => false,
    }
}

impl Rule {
    /// The rule weight (`with w`, 1 by default).
    pub fn weight(&self) -> f64 {
        self.weight
    }
    /// The antecedent's nodes; [`Rule::root`] is the top one.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// Index of the antecedent's top node.
    pub fn root(&self) -> usize {
        self.root
    }
    /// The conclusions, in written order.
    pub fn conclusions(&self) -> &[Conclusion] {
        &self.conclusions
    }
}

/// A rule block: operators and rules.
#[derive(Clone, Debug)]
pub struct RuleBlock {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) enabled: bool,
    pub(crate) conjunction: Option<TNorm>,
    pub(crate) disjunction: Option<SNorm>,
    pub(crate) implication: Option<TNorm>,
    pub(crate) activation_general: bool,
    pub(crate) rules: Vec<Rule>,
}

impl PartialEq for RuleBlock {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.description == o.description
            && self.enabled == o.enabled
            && self.conjunction == o.conjunction
            && self.disjunction == o.disjunction
            && self.implication == o.implication
            && self.activation_general == o.activation_general
            && self.rules == o.rules
    }
}

impl RuleBlock {
    /// The block's name ("" allowed).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Free-text description.
    pub fn description(&self) -> &str {
        &self.description
    }
    /// Disabled blocks fire no rules.
    pub fn enabled(&self) -> bool {
        self.enabled
    }
    /// The `and` operator.
    pub fn conjunction(&self) -> Option<TNorm> {
        self.conjunction
    }
    /// The `or` operator.
    pub fn disjunction(&self) -> Option<SNorm> {
        self.disjunction
    }
    /// The implication operator (parsed; unused by Takagi–Sugeno inference).
    pub fn implication(&self) -> Option<TNorm> {
        self.implication
    }
    /// The rules in written order.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }
}

/// A Takagi–Sugeno fuzzy engine read from (and writable to) FLL.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) inputs: Vec<InputVariable>,
    pub(crate) outputs: Vec<OutputVariable>,
    pub(crate) blocks: Vec<RuleBlock>,
    /// Start of each input's memberships in [`Scratch::mu`]; last entry = total.
    pub(crate) term_offset: Vec<usize>,
}

/// Reusable evaluation buffers; make one per thread with [`Engine::scratch`].
#[derive(Clone, Debug)]
pub struct Scratch {
    values: Vec<f64>,
    mu: Vec<f64>,
    strength: Vec<f64>,
    sum_wz: Vec<f64>,
    sum_w: Vec<f64>,
    fired: Vec<bool>,
    last: Vec<f64>,
    prev: Vec<f64>,
}

impl Scratch {
    /// Whether output `o` had at least one fired rule in the last evaluation.
    pub fn fired(&self, o: usize) -> bool {
        self.fired.get(o).copied().unwrap_or(false)
    }
    /// The input values used in the last evaluation (after lock-range clamping).
    pub fn input_values(&self) -> &[f64] {
        &self.values
    }
}

/// Why [`Engine::process_strict`] refused an input vector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// Wrong number of inputs or outputs.
    #[error("expected {expected} {what}, got {got}")]
    WrongLength {
        /// "inputs" or "outputs".
        what: &'static str,
        /// Engine's count.
        expected: usize,
        /// Slice length given.
        got: usize,
    },
    /// An input is NaN.
    #[error("input '{name}' is NaN")]
    NotANumber {
        /// The input variable.
        name: String,
    },
    /// An input lies outside its range.
    #[error("input '{name}' = {value} is outside its range [{min}, {max}]")]
    OutOfRange {
        /// The input variable.
        name: String,
        /// The value given.
        value: f64,
        /// Range minimum.
        min: f64,
        /// Range maximum.
        max: f64,
    },
}

/// Why an engine is not a usable rule base ([`Engine::check_ready`]): every
/// problem found, each saying what is missing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("not a usable rule base: {}", .problems.join("; "))]
pub struct NotReady {
    /// One entry per problem, e.g. "no rules (no `RuleBlock:` section)".
    pub problems: Vec<String>,
}

impl Engine {
    /// Check that the engine can compute its outputs, like fuzzylite's
    /// `Engine::isReady`: it needs input and output variables, every output needs
    /// terms, and it needs rules (a rule block without rules is reported). Beyond
    /// fuzzylite, an output that no rule concludes is reported too: it could only
    /// ever give its default. A parse accepts such engines (a file may be read
    /// to be inspected or rewritten); code about to evaluate one should call this.
    pub fn check_ready(&self) -> Result<(), NotReady> {
        let mut problems = Vec::new();
        if self.inputs.is_empty() {
            problems.push("no input variables (no `InputVariable:` section)".to_string());
        }
        if self.outputs.is_empty() {
            problems.push("no output variables (no `OutputVariable:` section)".to_string());
        }
        for o in &self.outputs {
            if o.var.terms.is_empty() {
                problems.push(format!("output variable '{}' has no terms", o.var.name));
            }
        }
        if self.blocks.is_empty() {
            problems.push("no rules (no `RuleBlock:` section)".to_string());
        }
        for (i, b) in self.blocks.iter().enumerate() {
            if b.rules.is_empty() {
                problems.push(format!("rule block {} ('{}') has no rules", i + 1, b.name));
            }
        }
        if self.n_rules() > 0 {
            for (k, o) in self.outputs.iter().enumerate() {
                let set = self
                    .rules()
                    .any(|(_, r)| r.conclusions.iter().any(|c| c.output == k));
                if !set {
                    problems.push(format!(
                        "no rule sets output variable '{}' (it could only give its default)",
                        o.var.name
                    ));
                }
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(NotReady { problems })
        }
    }

    /// The engine's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The engine's description.
    pub fn description(&self) -> &str {
        &self.description
    }
    /// Input variables in declaration order (the order of `process`'s `inputs`).
    pub fn inputs(&self) -> &[InputVariable] {
        &self.inputs
    }
    /// Output variables in declaration order (the order of `process`'s `outputs`).
    pub fn outputs(&self) -> &[OutputVariable] {
        &self.outputs
    }
    /// Rule blocks in declaration order.
    pub fn rule_blocks(&self) -> &[RuleBlock] {
        &self.blocks
    }
    /// Index of an input variable by name.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|v| v.var.name == name)
    }
    /// Index of an output variable by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|v| v.var.name == name)
    }
    /// Number of input variables.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }
    /// Number of output variables.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    /// Total number of rules over all blocks (the length of [`Engine::firing_strengths`]).
    pub fn n_rules(&self) -> usize {
        self.blocks.iter().map(|b| b.rules.len()).sum()
    }
    /// All rules over all blocks, in order, with their block.
    pub fn rules(&self) -> impl Iterator<Item = (&RuleBlock, &Rule)> {
        self.blocks
            .iter()
            .flat_map(|b| b.rules.iter().map(move |r| (b, r)))
    }

    /// Fresh buffers sized for this engine.
    pub fn scratch(&self) -> Scratch {
        let no = self.outputs.len();
        Scratch {
            values: vec![f64::NAN; self.inputs.len()],
            mu: vec![f64::NAN; *self.term_offset.last().unwrap_or(&0)],
            strength: vec![0.0; self.n_rules()],
            sum_wz: vec![0.0; no],
            sum_w: vec![0.0; no],
            fired: vec![false; no],
            last: vec![f64::NAN; no],
            prev: vec![f64::NAN; no],
        }
    }

    /// Rule activation degrees (weight × antecedent, before the firing threshold) of the
    /// last [`Engine::process`] with `s`, one per rule in file order; 0 for disabled blocks.
    pub fn firing_strengths<'a>(&self, s: &'a Scratch) -> &'a [f64] {
        &s.strength
    }

    /// Evaluate the engine: `inputs` in declaration order, `outputs` written in declaration
    /// order. Allocates nothing. Missing inputs count as NaN and extra ones are ignored;
    /// only `min(outputs.len(), n_outputs)` outputs are written. A scratch made for another
    /// engine is resized (the only case that allocates).
    pub fn process(&self, s: &mut Scratch, inputs: &[f64], outputs: &mut [f64]) {
        if s.values.len() != self.inputs.len()
            || s.mu.len() != *self.term_offset.last().unwrap_or(&0)
            || s.strength.len() != self.n_rules()
            || s.last.len() != self.outputs.len()
        {
            *s = self.scratch();
        }
        // Fuzzify every (input, term) once; rules then only look degrees up.
        for (i, v) in self.inputs.iter().enumerate() {
            let raw = inputs.get(i).copied().unwrap_or(f64::NAN);
            let x = if v.var.lock_range {
                bound(raw, v.var.min, v.var.max)
            } else {
                raw
            };
            s.values[i] = x;
            let off = self.term_offset[i];
            for (t, term) in v.var.terms.iter().enumerate() {
                s.mu[off + t] = term.membership(x);
            }
        }
        s.sum_wz.iter_mut().for_each(|x| *x = 0.0);
        s.sum_w.iter_mut().for_each(|x| *x = 0.0);
        s.fired.iter_mut().for_each(|x| *x = false);
        let mut k = 0;
        for b in &self.blocks {
            for r in &b.rules {
                if !b.enabled {
                    s.strength[k] = 0.0;
                    k += 1;
                    continue;
                }
                let d = r.weight * self.eval(b, r, r.root, s);
                s.strength[k] = d;
                k += 1;
                // fuzzylite triggers a rule only if its degree exceeds 0 by more than macheps.
                if !is_gt(d, 0.0) {
                    continue;
                }
                for c in &r.conclusions {
                    let out = &self.outputs[c.output];
                    if !out.var.enabled {
                        continue;
                    }
                    let w = apply_hedges(&c.hedges, d);
                    let z = out.var.terms[c.term].linear_value(&s.values);
                    s.sum_wz[c.output] += w * z;
                    s.sum_w[c.output] += w;
                    s.fired[c.output] = true;
                }
            }
        }
        for (o, v) in self.outputs.iter().enumerate() {
            if v.var.enabled {
                // fuzzylite remembers the last finite value as "previous" before defuzzifying.
                if s.last[o].is_finite() {
                    s.prev[o] = s.last[o];
                }
                let result = if s.fired[o] {
                    match v.defuzzifier {
                        Defuzzifier::WeightedAverage(_) => s.sum_wz[o] / s.sum_w[o],
                        Defuzzifier::WeightedSum(_) => s.sum_wz[o],
                    }
                } else if v.lock_previous && !s.prev[o].is_nan() {
                    s.prev[o]
                } else {
                    v.default
                };
                s.last[o] = if v.var.lock_range {
                    bound(result, v.var.min, v.var.max)
                } else {
                    result
                };
            }
            if let Some(slot) = outputs.get_mut(o) {
                *slot = s.last[o];
            }
        }
    }

    /// Like [`Engine::process`] but refuses (instead of silently evaluating or returning the
    /// default) a wrong-length slice, a NaN input, or an enabled input outside its range.
    pub fn process_strict(
        &self,
        s: &mut Scratch,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), EvalError> {
        if inputs.len() != self.inputs.len() {
            return Err(EvalError::WrongLength {
                what: "inputs",
                expected: self.inputs.len(),
                got: inputs.len(),
            });
        }
        if outputs.len() != self.outputs.len() {
            return Err(EvalError::WrongLength {
                what: "outputs",
                expected: self.outputs.len(),
                got: outputs.len(),
            });
        }
        for (v, &x) in self.inputs.iter().zip(inputs) {
            if !v.var.enabled {
                continue;
            }
            if x.is_nan() {
                return Err(EvalError::NotANumber {
                    name: v.var.name.clone(),
                });
            }
            if x < v.var.min || x > v.var.max {
                return Err(EvalError::OutOfRange {
                    name: v.var.name.clone(),
                    value: x,
                    min: v.var.min,
                    max: v.var.max,
                });
            }
        }
        self.process(s, inputs, outputs);
        Ok(())
    }

    /// Where `Scratch::mu` holds input `input`'s term `term` degree; `None` if the input is disabled.
    pub(crate) fn mu_slot(&self, input: usize, term: usize) -> Option<usize> {
        self.inputs[input]
            .var
            .enabled
            .then(|| self.term_offset[input] + term)
    }

    /// Activation degree of an antecedent subtree (fuzzylite's Antecedent semantics).
    fn eval(&self, b: &RuleBlock, r: &Rule, n: usize, s: &Scratch) -> f64 {
        match &r.nodes[n] {
            Node::Prop {
                input,
                term,
                hedges,
            } => match self.mu_slot(*input, *term) {
                Some(k) => apply_hedges(hedges, s.mu[k]),
                None => 0.0,
            },
            // The parser guarantees the operator exists when the rule uses it.
            Node::And(l, rt) => match b.conjunction {
                Some(t) => t.compute(self.eval(b, r, *l, s), self.eval(b, r, *rt, s)),
                None => f64::NAN,
            },
            Node::Or(l, rt) => match b.disjunction {
                Some(t) => t.compute(self.eval(b, r, *l, s), self.eval(b, r, *rt, s)),
                None => f64::NAN,
            },
        }
    }
}
