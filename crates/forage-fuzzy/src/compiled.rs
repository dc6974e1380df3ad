//! An engine flattened for evaluation: [`Engine::compile`] turns the rule trees into
//! one postfix program over a table of membership degrees, so an evaluation is a
//! straight pass over flat arrays instead of a walk over variables, terms and trees.
//!
//! *Why:* a swarm evaluates its rule base 30 times per macro step, and with the
//! physics made cheap the interpreted [`Engine::process`] (≈ 5.5 k instructions per
//! call on `rules/paper.fll`: per-call variable and term lookups, a recursive tree
//! walk, hedge slices) was a third of an episode. The rule base is fixed per
//! episode, so that work is done once here.
//!
//! The program computes the same operations in the same order as the interpreter
//! (the membership formulas are shared, [`crate::term`]), so the outputs are the
//! same bits; `tests/compiled.rs` checks that on random inputs, NaN and out-of-range
//! values included. What it skips cannot change an output: rules of disabled blocks
//! and conclusions on disabled outputs. It does not record firing strengths (use
//! [`Engine::process`] and [`Engine::firing_strengths`] for those).
use crate::engine::{Defuzzifier, Engine, Node, Rule, RuleBlock};
use crate::ops::{apply_hedges, bound, is_gt, Hedge, SNorm, TNorm};
use crate::term::{ramp, shape, RampDir, Term, TermKind};

/// One step of a rule's postfix program.
#[derive(Clone, Copy, Debug)]
enum Op {
    /// Push membership degree `mu[i]`.
    Mu(u32),
    /// Push `mu[i]` with the hedges `hedges[start..end]`.
    Hedged(u32, u32, u32),
    /// Push 0 (a proposition on a disabled input).
    Zero,
    /// Pop right, pop left, push `left and right` (NaN without an operator).
    And(Option<TNorm>),
    /// Pop right, pop left, push `left or right` (NaN without an operator).
    Or(Option<SNorm>),
    /// If the top is 0, the rule cannot fire: stop with degree 0. Emitted after each
    /// operand on the root's chain of AlgebraicProduct `and`s, whose product is then
    /// ±0 or NaN (0·∞, 0·NaN), and neither fires; the interpreter's degree may be
    /// NaN where this gives 0, but the outputs are the same.
    Cut,
}

/// A membership function of one (input, term) pair.
#[derive(Clone, Copy, Debug)]
struct Mf {
    kind: TermKind,
    params: [f64; 4],
    height: f64,
    /// A Ramp's direction, decided once.
    ramp: Option<RampDir>,
}

#[derive(Clone, Copy, Debug)]
struct In {
    lock_range: bool,
    min: f64,
    max: f64,
    /// Its terms' slots in the degree table.
    first: u32,
    end: u32,
}

/// A conclusion's consequent value.
#[derive(Clone, Copy, Debug)]
enum Z {
    Constant(f64),
    /// Index into [`Compiled::linear`].
    Linear(u32),
}

#[derive(Clone, Copy, Debug)]
struct Conclusion {
    output: u32,
    z: Z,
    /// Hedges `hedges[start..end]` on the rule's degree.
    hedges: (u32, u32),
}

#[derive(Clone, Copy, Debug)]
struct CRule {
    weight: f64,
    /// A rule whose antecedent is one unhedged proposition: its degree slot
    /// (most of a Takagi–Sugeno rule base), evaluated without the program.
    single: Option<u32>,
    ops: (u32, u32),
    conclusions: (u32, u32),
}

#[derive(Clone, Copy, Debug)]
struct Out {
    enabled: bool,
    lock_range: bool,
    min: f64,
    max: f64,
    average: bool,
    default: f64,
    lock_previous: bool,
}

/// An [`Engine`] compiled for evaluation ([`Engine::compile`]); evaluate with
/// [`Compiled::process`] and buffers from [`Compiled::scratch`].
#[derive(Clone, Debug)]
pub struct Compiled {
    inputs: Vec<In>,
    mfs: Vec<Mf>,
    ops: Vec<Op>,
    hedges: Vec<Hedge>,
    rules: Vec<CRule>,
    conclusions: Vec<Conclusion>,
    /// The Linear consequents (evaluated over all input values).
    linear: Vec<Term>,
    outputs: Vec<Out>,
    /// Deepest the operand stack gets.
    depth: usize,
}

/// Evaluation buffers for one [`Compiled`] (one per robot or thread).
#[derive(Clone, Debug)]
pub struct CompiledScratch {
    values: Vec<f64>,
    mu: Vec<f64>,
    stack: Vec<f64>,
    sum_wz: Vec<f64>,
    sum_w: Vec<f64>,
    fired: Vec<bool>,
    last: Vec<f64>,
    prev: Vec<f64>,
}

impl Engine {
    /// Flatten the engine for fast evaluation; the result gives the same outputs as
    /// [`Engine::process`], bit for bit.
    pub fn compile(&self) -> Compiled {
        let mut c = Compiled {
            inputs: Vec::new(),
            mfs: Vec::new(),
            ops: Vec::new(),
            hedges: Vec::new(),
            rules: Vec::new(),
            conclusions: Vec::new(),
            linear: Vec::new(),
            outputs: Vec::new(),
            depth: 1,
        };
        for v in &self.inputs {
            let first = c.mfs.len() as u32;
            for t in &v.var.terms {
                c.mfs.push(Mf {
                    kind: t.kind,
                    params: t.shape_params(),
                    height: t.height,
                    ramp: (t.kind == TermKind::Ramp)
                        .then(|| RampDir::of(t.shape_params()[0], t.shape_params()[1])),
                });
            }
            c.inputs.push(In {
                lock_range: v.var.lock_range,
                min: v.var.min,
                max: v.var.max,
                first,
                end: c.mfs.len() as u32,
            });
        }
        for o in &self.outputs {
            c.outputs.push(Out {
                enabled: o.var.enabled,
                lock_range: o.var.lock_range,
                min: o.var.min,
                max: o.var.max,
                average: matches!(o.defuzzifier, Defuzzifier::WeightedAverage(_)),
                default: o.default,
                lock_previous: o.lock_previous,
            });
        }
        for b in self.blocks.iter().filter(|b| b.enabled) {
            for r in &b.rules {
                let start = c.ops.len() as u32;
                let depth = c.emit(self, b, r, r.root, true);
                c.depth = c.depth.max(depth);
                let ops = (start, c.ops.len() as u32);
                let cstart = c.conclusions.len() as u32;
                for k in &r.conclusions {
                    let out = &self.outputs[k.output];
                    if !out.var.enabled {
                        continue;
                    }
                    let term = &out.var.terms[k.term];
                    let z = match term.kind {
                        TermKind::Linear => {
                            c.linear.push(term.clone());
                            Z::Linear(c.linear.len() as u32 - 1)
                        }
                        // Constant; any other kind is NaN, as `linear_value` gives.
                        _ => Z::Constant(term.linear_value(&[])),
                    };
                    let hedges = c.push_hedges(&k.hedges);
                    c.conclusions.push(Conclusion {
                        output: k.output as u32,
                        z,
                        hedges,
                    });
                }
                let single = match c.ops[ops.0 as usize..ops.1 as usize] {
                    [Op::Mu(i)] => Some(i),
                    _ => None,
                };
                c.rules.push(CRule {
                    weight: r.weight,
                    single,
                    ops,
                    conclusions: (cstart, c.conclusions.len() as u32),
                });
            }
        }
        c
    }
}

impl Compiled {
    fn push_hedges(&mut self, h: &[Hedge]) -> (u32, u32) {
        let start = self.hedges.len() as u32;
        self.hedges.extend_from_slice(h);
        (start, self.hedges.len() as u32)
    }

    /// Emit node `n` of rule `r` in postfix order; returns the stack depth it needs.
    /// `chain`: the node is the root or the left operand of a product `and` on the
    /// root's chain, so its own product `and`s' left operands may cut ([`Op::Cut`]).
    fn emit(&mut self, e: &Engine, b: &RuleBlock, r: &Rule, n: usize, chain: bool) -> usize {
        match &r.nodes[n] {
            Node::Prop {
                input,
                term,
                hedges,
            } => {
                let op = if !e.inputs[*input].var.enabled {
                    Op::Zero
                } else {
                    let mu = (e.term_offset[*input] + term) as u32;
                    if hedges.is_empty() {
                        Op::Mu(mu)
                    } else {
                        let (s, t) = self.push_hedges(hedges);
                        Op::Hedged(mu, s, t)
                    }
                };
                self.ops.push(op);
                1
            }
            Node::And(l, rt) => {
                let left_chain = chain && b.conjunction == Some(TNorm::AlgebraicProduct);
                let dl = self.emit(e, b, r, *l, left_chain);
                if left_chain {
                    self.ops.push(Op::Cut);
                }
                let dr = self.emit(e, b, r, *rt, false);
                self.ops.push(Op::And(b.conjunction));
                dl.max(dr + 1)
            }
            Node::Or(l, rt) => {
                let dl = self.emit(e, b, r, *l, false);
                let dr = self.emit(e, b, r, *rt, false);
                self.ops.push(Op::Or(b.disjunction));
                dl.max(dr + 1)
            }
        }
    }

    /// Fresh buffers for this compiled engine.
    pub fn scratch(&self) -> CompiledScratch {
        let no = self.outputs.len();
        CompiledScratch {
            values: vec![f64::NAN; self.inputs.len()],
            mu: vec![f64::NAN; self.mfs.len()],
            stack: vec![0.0; self.depth],
            sum_wz: vec![0.0; no],
            sum_w: vec![0.0; no],
            fired: vec![false; no],
            last: vec![f64::NAN; no],
            prev: vec![f64::NAN; no],
        }
    }

    /// [`Engine::process`] on the flattened program: the same outputs, bit for bit,
    /// and the same state carried between calls (`lock-previous`). Allocates nothing
    /// unless `s` was made for another engine (it is then rebuilt).
    pub fn process(&self, s: &mut CompiledScratch, inputs: &[f64], outputs: &mut [f64]) {
        if s.values.len() != self.inputs.len()
            || s.mu.len() != self.mfs.len()
            || s.stack.len() != self.depth
            || s.last.len() != self.outputs.len()
        {
            *s = self.scratch();
        }
        for (i, v) in self.inputs.iter().enumerate() {
            let raw = inputs.get(i).copied().unwrap_or(f64::NAN);
            let x = if v.lock_range {
                bound(raw, v.min, v.max)
            } else {
                raw
            };
            s.values[i] = x;
            for k in v.first as usize..v.end as usize {
                let m = &self.mfs[k];
                s.mu[k] = match m.ramp {
                    Some(dir) if !x.is_nan() => ramp(x, m.params[0], m.params[1], m.height, dir),
                    _ => shape(m.kind, &m.params, m.height, x),
                };
            }
        }
        s.sum_wz.fill(0.0);
        s.sum_w.fill(0.0);
        s.fired.fill(false);
        for r in &self.rules {
            let d = r.weight
                * match r.single {
                    Some(i) => s.mu[i as usize],
                    None => self.run(r.ops, s),
                };
            // fuzzylite triggers a rule only if its degree exceeds 0 by more than macheps.
            if !is_gt(d, 0.0) {
                continue;
            }
            for k in &self.conclusions[r.conclusions.0 as usize..r.conclusions.1 as usize] {
                let (h0, h1) = k.hedges;
                let w = if h0 == h1 {
                    d
                } else {
                    apply_hedges(&self.hedges[h0 as usize..h1 as usize], d)
                };
                let z = match k.z {
                    Z::Constant(z) => z,
                    Z::Linear(t) => self.linear[t as usize].linear_value(&s.values),
                };
                let o = k.output as usize;
                s.sum_wz[o] += w * z;
                s.sum_w[o] += w;
                s.fired[o] = true;
            }
        }
        for (o, v) in self.outputs.iter().enumerate() {
            if v.enabled {
                if s.last[o].is_finite() {
                    s.prev[o] = s.last[o];
                }
                let result = if s.fired[o] {
                    if v.average {
                        s.sum_wz[o] / s.sum_w[o]
                    } else {
                        s.sum_wz[o]
                    }
                } else if v.lock_previous && !s.prev[o].is_nan() {
                    s.prev[o]
                } else {
                    v.default
                };
                s.last[o] = if v.lock_range {
                    bound(result, v.min, v.max)
                } else {
                    result
                };
            }
            if let Some(slot) = outputs.get_mut(o) {
                *slot = s.last[o];
            }
        }
    }

    /// Run one rule's program over the degree table: its antecedent's degree.
    #[inline]
    fn run(&self, (start, end): (u32, u32), s: &mut CompiledScratch) -> f64 {
        let stack = &mut s.stack[..];
        let mu = &s.mu;
        let mut top = 0usize;
        for op in &self.ops[start as usize..end as usize] {
            match *op {
                Op::Mu(i) => {
                    stack[top] = mu[i as usize];
                    top += 1;
                }
                Op::Hedged(i, h0, h1) => {
                    stack[top] =
                        apply_hedges(&self.hedges[h0 as usize..h1 as usize], mu[i as usize]);
                    top += 1;
                }
                Op::Zero => {
                    stack[top] = 0.0;
                    top += 1;
                }
                Op::And(t) => {
                    top -= 1;
                    let (a, b) = (stack[top - 1], stack[top]);
                    stack[top - 1] = match t {
                        Some(TNorm::AlgebraicProduct) => a * b,
                        Some(t) => t.compute(a, b),
                        None => f64::NAN,
                    };
                }
                Op::Or(t) => {
                    top -= 1;
                    let (a, b) = (stack[top - 1], stack[top]);
                    stack[top - 1] = match t {
                        Some(SNorm::AlgebraicSum) => a + b - (a * b),
                        Some(t) => t.compute(a, b),
                        None => f64::NAN,
                    };
                }
                Op::Cut => {
                    if stack[top - 1] == 0.0 {
                        return 0.0;
                    }
                }
            }
        }
        stack[0]
    }
}
