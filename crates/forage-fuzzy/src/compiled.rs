//! An engine flattened for evaluation: [`Engine::compile`] turns the variables and
//! rule trees into flat tables, so an evaluation is a straight pass over arrays
//! instead of a walk over variables, terms and trees.
//!
//! *Why:* a swarm evaluates its rule base 30 times per macro step, and with the
//! physics made cheap the interpreted [`Engine::process`] (≈ 5.5 k instructions per
//! call on `rules/paper.fll`: per-call variable and term lookups, a recursive tree
//! walk, hedge slices) was a third of an episode. The rule base is fixed per
//! episode, so that work is done once here.
//!
//! The compiled form has three tables:
//! - the membership functions, per input, with their kind resolved and their
//!   parameters inline (Ramp, Triangle and Trapezoid call their formula in
//!   [`crate::term`] directly; the other kinds go through the same [`shape`] as the
//!   interpreter), and each term's degree at a NaN input precomputed;
//! - *derived degrees*: every hedged proposition and every sub-expression that is
//!   not on a rule's chain of product `and`s (e.g. `(dist is far or dist is med)`),
//!   computed once per evaluation after the memberships and shared by every rule
//!   that uses it (the six avoidance rules of `rules/paper.fll` share one);
//! - the rules, each a product chain over degree slots: `weight × ((d₀·d₁)·d₂…)`.
//!
//! Every degree is computed with the same operations on the same operands as the
//! interpreter (the formulas are shared, [`crate::term`] and [`crate::ops`]), so the
//! outputs are the same bits; `tests/compiled.rs` checks that on random inputs, NaN
//! and out-of-range values included. What the compiled engine skips cannot change an
//! output: rules of disabled blocks, conclusions on disabled outputs, rules with a
//! proposition on a disabled input in their product chain, and the rest of a product
//! chain once its partial product is 0 (the result is then ±0 or NaN, 0·∞ or 0·NaN,
//! and neither fires; the interpreter's degree may be NaN where this stops, but the
//! outputs are the same). It does not record firing strengths (use
//! [`Engine::process`] and [`Engine::firing_strengths`] for those).
mod prepared;

use crate::engine::{Defuzzifier, Engine, Node, Rule, RuleBlock};
use crate::ops::{apply_hedges, Hedge, SNorm, TNorm, MACHEPS};
#[cfg(doc)]
use crate::term::shape;
use crate::term::{Term, TermKind};
use prepared::{Bounds, Mf};

/// Whether a rule of degree `d` fires: fuzzylite's `is_gt(d, 0.0)`, which is
/// `d >= macheps` (`d − 0 = d`, so `is_eq(d, 0)` is `d == 0 || |d| < macheps`; NaN
/// fails both).
#[inline]
fn fires(d: f64) -> bool {
    d >= MACHEPS
}

#[derive(Clone, Copy, Debug)]
struct In {
    lock_range: bool,
    bounds: Bounds,
    /// Its terms' slots in the degree table.
    first: u32,
    end: u32,
}

/// A derived degree: computed after the memberships from earlier slots.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Derived {
    /// A proposition on a disabled input (0, whatever its hedges).
    Zero,
    /// Slot `0` with the hedges `hedges[1..2]`.
    Hedged(u32, u32, u32),
    /// `left and right` (NaN without an operator).
    And(Option<TNorm>, u32, u32),
    /// `left or right` (NaN without an operator).
    Or(Option<SNorm>, u32, u32),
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
    /// The degree slot of its product chain's first operand.
    first: u32,
    /// The slots of the other operands, `factors[start..end]`.
    rest: (u32, u32),
    /// `Some((output, z))` when the rule's only conclusion is an unhedged Constant
    /// (every rule of `rules/paper.fll`): added without the conclusion loop.
    simple: Option<(u32, f64)>,
    conclusions: (u32, u32),
}

#[derive(Clone, Copy, Debug)]
struct Out {
    enabled: bool,
    lock_range: bool,
    bounds: Bounds,
    average: bool,
    default: f64,
    lock_previous: bool,
}

/// One output's sums over the fired rules of an evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct Acc {
    wz: f64,
    w: f64,
    fired: bool,
}

/// An [`Engine`] compiled for evaluation ([`Engine::compile`]); evaluate with
/// [`Compiled::process`] and buffers from [`Compiled::scratch`].
#[derive(Clone, Debug)]
pub struct Compiled {
    inputs: Vec<In>,
    /// One per (input, term), in the degree table's order.
    mfs: Vec<Mf>,
    /// Each term's degree at a NaN input (NaN, or a Constant's value).
    nan_mu: Vec<f64>,
    /// Slots `mfs.len()..` of the degree table, in order (operands come first).
    derived: Vec<Derived>,
    hedges: Vec<Hedge>,
    rules: Vec<CRule>,
    factors: Vec<u32>,
    conclusions: Vec<Conclusion>,
    /// The Linear consequents (evaluated over all input values).
    linear: Vec<Term>,
    outputs: Vec<Out>,
}

/// Evaluation buffers for one [`Compiled`] (one per robot or thread).
#[derive(Clone, Debug)]
pub struct CompiledScratch {
    values: Vec<f64>,
    /// The degree table: memberships, then derived degrees.
    mu: Vec<f64>,
    acc: Vec<Acc>,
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
            nan_mu: Vec::new(),
            derived: Vec::new(),
            hedges: Vec::new(),
            rules: Vec::new(),
            factors: Vec::new(),
            conclusions: Vec::new(),
            linear: Vec::new(),
            outputs: Vec::new(),
        };
        for v in &self.inputs {
            let first = c.mfs.len() as u32;
            for t in &v.var.terms {
                c.mfs.push(Mf::new(t));
                c.nan_mu.push(t.membership(f64::NAN));
            }
            c.inputs.push(In {
                lock_range: v.var.lock_range,
                bounds: Bounds::new(v.var.min, v.var.max),
                first,
                end: c.mfs.len() as u32,
            });
        }
        for o in &self.outputs {
            c.outputs.push(Out {
                enabled: o.var.enabled,
                lock_range: o.var.lock_range,
                bounds: Bounds::new(o.var.min, o.var.max),
                average: matches!(o.defuzzifier, Defuzzifier::WeightedAverage(_)),
                default: o.default,
                lock_previous: o.lock_previous,
            });
        }
        let mut chain = Vec::new();
        for b in self.blocks.iter().filter(|b| b.enabled) {
            for r in &b.rules {
                chain.clear();
                c.chain(self, b, r, r.root, &mut chain);
                // A 0 factor makes the product ±0 or NaN: the rule never fires.
                let zero = c.slot_of(Derived::Zero);
                if zero.is_some_and(|z| chain.contains(&z)) {
                    continue;
                }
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
                    let start = c.hedges.len() as u32;
                    c.hedges.extend_from_slice(&k.hedges);
                    c.conclusions.push(Conclusion {
                        output: k.output as u32,
                        z,
                        hedges: (start, c.hedges.len() as u32),
                    });
                }
                let conclusions = (cstart, c.conclusions.len() as u32);
                if conclusions.0 == conclusions.1 {
                    // Concludes only on disabled outputs: it cannot change an output.
                    continue;
                }
                let simple = match c.conclusions[cstart as usize..] {
                    [Conclusion {
                        output,
                        z: Z::Constant(z),
                        hedges: (h0, h1),
                    }] if h0 == h1 => Some((output, z)),
                    _ => None,
                };
                let fstart = c.factors.len() as u32;
                c.factors.extend_from_slice(&chain[1..]);
                c.rules.push(CRule {
                    weight: r.weight,
                    first: chain[0],
                    rest: (fstart, c.factors.len() as u32),
                    simple,
                    conclusions,
                });
            }
        }
        c
    }
}

impl Compiled {
    /// Push node `n`'s product chain onto `out`: the slots of the operands of its
    /// chain of AlgebraicProduct `and`s, leftmost first (just `n` itself otherwise).
    fn chain(&mut self, e: &Engine, b: &RuleBlock, r: &Rule, n: usize, out: &mut Vec<u32>) {
        match r.nodes[n] {
            Node::And(l, rt) if b.conjunction == Some(TNorm::AlgebraicProduct) => {
                self.chain(e, b, r, l, out);
                let s = self.atom(e, b, r, rt);
                out.push(s);
            }
            _ => {
                let s = self.atom(e, b, r, n);
                out.push(s);
            }
        }
    }

    /// The degree slot holding node `n`'s value, derived slots added as needed.
    fn atom(&mut self, e: &Engine, b: &RuleBlock, r: &Rule, n: usize) -> u32 {
        match &r.nodes[n] {
            Node::Prop {
                input,
                term,
                hedges,
            } => match e.mu_slot(*input, *term) {
                None => self.derive(Derived::Zero),
                Some(k) if hedges.is_empty() => k as u32,
                Some(k) => self.hedged(k as u32, hedges),
            },
            Node::And(l, rt) => {
                let (l, rt) = (self.atom(e, b, r, *l), self.atom(e, b, r, *rt));
                self.derive(Derived::And(b.conjunction, l, rt))
            }
            Node::Or(l, rt) => {
                let (l, rt) = (self.atom(e, b, r, *l), self.atom(e, b, r, *rt));
                self.derive(Derived::Or(b.disjunction, l, rt))
            }
        }
    }

    /// The slot of an existing derived degree equal to `d`.
    fn slot_of(&self, d: Derived) -> Option<u32> {
        self.derived
            .iter()
            .position(|&x| x == d)
            .map(|k| (self.mfs.len() + k) as u32)
    }

    /// The slot of derived degree `d`, shared with any equal one already there.
    fn derive(&mut self, d: Derived) -> u32 {
        self.slot_of(d).unwrap_or_else(|| {
            self.derived.push(d);
            (self.mfs.len() + self.derived.len() - 1) as u32
        })
    }

    /// The slot of `hedges` applied to slot `mu`, shared like [`Compiled::derive`].
    fn hedged(&mut self, mu: u32, hedges: &[Hedge]) -> u32 {
        let found = self.derived.iter().position(|d| match *d {
            Derived::Hedged(m, h0, h1) => {
                m == mu && self.hedges[h0 as usize..h1 as usize] == *hedges
            }
            _ => false,
        });
        match found {
            Some(k) => (self.mfs.len() + k) as u32,
            None => {
                let start = self.hedges.len() as u32;
                self.hedges.extend_from_slice(hedges);
                self.derive(Derived::Hedged(mu, start, self.hedges.len() as u32))
            }
        }
    }

    /// Fresh buffers for this compiled engine.
    pub fn scratch(&self) -> CompiledScratch {
        let no = self.outputs.len();
        CompiledScratch {
            values: vec![f64::NAN; self.inputs.len()],
            mu: vec![f64::NAN; self.mfs.len() + self.derived.len()],
            acc: vec![Acc::default(); no],
            last: vec![f64::NAN; no],
            prev: vec![f64::NAN; no],
        }
    }

    /// [`Engine::process`] on the flattened tables: the same outputs, bit for bit,
    /// and the same state carried between calls (`lock-previous`). Allocates nothing
    /// unless `s` was made for another engine (it is then rebuilt).
    pub fn process(&self, s: &mut CompiledScratch, inputs: &[f64], outputs: &mut [f64]) {
        if s.values.len() != self.inputs.len()
            || s.mu.len() != self.mfs.len() + self.derived.len()
            || s.last.len() != self.outputs.len()
        {
            *s = self.scratch();
        }
        let (terms, derived) = s.mu.split_at_mut(self.mfs.len());
        for (i, (v, value)) in self.inputs.iter().zip(s.values.iter_mut()).enumerate() {
            let raw = inputs.get(i).copied().unwrap_or(f64::NAN);
            let x = if v.lock_range {
                v.bounds.apply(raw)
            } else {
                raw
            };
            *value = x;
            let span = v.first as usize..v.end as usize;
            let mu = &mut terms[span.clone()];
            if x.is_nan() {
                mu.copy_from_slice(&self.nan_mu[span]);
            } else {
                for (d, m) in mu.iter_mut().zip(&self.mfs[span]) {
                    *d = m.at(x);
                }
            }
        }
        let nt = self.mfs.len();
        for (k, d) in self.derived.iter().enumerate() {
            // Operands are memberships or earlier derived degrees.
            let at = |i: u32| -> f64 {
                let i = i as usize;
                if i < nt {
                    terms[i]
                } else {
                    derived[i - nt]
                }
            };
            derived[k] = match *d {
                Derived::Zero => 0.0,
                Derived::Hedged(i, h0, h1) => {
                    apply_hedges(&self.hedges[h0 as usize..h1 as usize], at(i))
                }
                Derived::And(t, l, r) => {
                    let (a, b) = (at(l), at(r));
                    match t {
                        Some(TNorm::AlgebraicProduct) => a * b,
                        Some(t) => t.compute(a, b),
                        None => f64::NAN,
                    }
                }
                Derived::Or(t, l, r) => {
                    let (a, b) = (at(l), at(r));
                    match t {
                        Some(SNorm::AlgebraicSum) => a + b - (a * b),
                        Some(t) => t.compute(a, b),
                        None => f64::NAN,
                    }
                }
            };
        }
        s.acc.fill(Acc::default());
        let mu = &s.mu[..];
        'rules: for r in &self.rules {
            let mut p = mu[r.first as usize];
            // Most rules have one operand: no slice to make.
            let rest = if r.rest.0 == r.rest.1 {
                &[]
            } else {
                &self.factors[r.rest.0 as usize..r.rest.1 as usize]
            };
            for &k in rest {
                // A 0 partial product stays ±0 or NaN: the rule cannot fire.
                if p == 0.0 {
                    continue 'rules;
                }
                p *= mu[k as usize];
            }
            let d = r.weight * p;
            // fuzzylite triggers a rule only if its degree exceeds 0 by more than macheps.
            if !fires(d) {
                continue;
            }
            if let Some((o, z)) = r.simple {
                // The loop below for its one conclusion: w = d.
                let a = &mut s.acc[o as usize];
                a.wz += d * z;
                a.w += d;
                a.fired = true;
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
                let a = &mut s.acc[k.output as usize];
                a.wz += w * z;
                a.w += w;
                a.fired = true;
            }
        }
        for (o, v) in self.outputs.iter().enumerate() {
            if v.enabled {
                // fuzzylite remembers the last finite value as "previous" before defuzzifying.
                if s.last[o].is_finite() {
                    s.prev[o] = s.last[o];
                }
                let a = s.acc[o];
                let result = if a.fired {
                    if v.average {
                        a.wz / a.w
                    } else {
                        a.wz
                    }
                } else if v.lock_previous && !s.prev[o].is_nan() {
                    s.prev[o]
                } else {
                    v.default
                };
                s.last[o] = if v.lock_range {
                    v.bounds.apply(result)
                } else {
                    result
                };
            }
            if let Some(slot) = outputs.get_mut(o) {
                *slot = s.last[o];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::prepared::{ge_limit, key, le_limit, unkey};
    use super::*;
    use crate::ops::{bound, is_ge, is_gt, is_le};

    #[test]
    fn fires_is_fuzzylites_threshold() {
        let mut ds = vec![f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.0];
        for c in [0.0, -0.0, MACHEPS, -MACHEPS] {
            for k in -3i64..=3 {
                ds.push(unkey(key(c) + k));
            }
        }
        for d in ds {
            assert_eq!(fires(d), is_gt(d, 0.0), "{d}");
        }
    }

    #[test]
    fn prepared_bounds_match_bound() {
        let mut xs = vec![f64::NAN];
        for (lo, hi) in [(-1.5, 1.5), (0.0, 0.3), (0.0, 0.0), (-3.1, f64::INFINITY)] {
            probes(lo, &mut xs);
            probes(hi, &mut xs);
            let b = Bounds::new(lo, hi);
            for &x in &xs {
                assert_eq!(
                    b.apply(x).to_bits(),
                    bound(x, lo, hi).to_bits(),
                    "{x} in [{lo}, {hi}]"
                );
            }
        }
    }

    /// Points at and around `v` where a tolerant comparison may flip: `v`, `v ± macheps`
    /// and their neighbours a few ulps away, plus ±0 and ±∞.
    fn probes(v: f64, out: &mut Vec<f64>) {
        for c in [v, v - MACHEPS, v + MACHEPS, -v, 0.0, -0.0] {
            for k in -3i64..=3 {
                let x = unkey(key(c) + k);
                if !x.is_nan() {
                    out.push(x);
                }
            }
        }
        out.extend([f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN]);
    }

    #[test]
    fn keys_keep_the_order_of_doubles() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -5e-324,
            -0.0,
            0.0,
            5e-324,
            1.0,
            f64::MAX,
            f64::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
        }
        for &x in &xs {
            assert_eq!(unkey(key(x)).to_bits(), x.to_bits());
        }
    }

    #[test]
    fn limits_match_the_tolerant_comparisons() {
        let mut xs = Vec::new();
        for v in [
            0.0, -0.0, 1e-7, -1e-7, 0.12, 0.45, -1.6, 1e6, -3.5e12, 5e-324,
        ] {
            xs.clear();
            probes(v, &mut xs);
            let (l, g) = (le_limit(v), ge_limit(v));
            for &x in &xs {
                assert_eq!(is_le(x, v), x <= l, "is_le({x}, {v}), limit {l}");
                assert_eq!(is_ge(x, v), x >= g, "is_ge({x}, {v}), limit {g}");
            }
        }
    }

    /// The resolved forms against `Term::membership`, bit for bit, at and around
    /// every vertex of many random terms (and the shipped file's).
    #[test]
    fn resolved_terms_give_the_membership_bits() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut unit = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut xs = Vec::new();
        let mut fast = 0;
        for k in 0..4000 {
            // Vertices sometimes equal or within macheps of each other.
            let mut p: Vec<f64> = (0..4)
                .map(|_| match (unit() * 6.0) as u32 {
                    0 => 0.0,
                    1 => 0.5 + 1e-7 * unit(),
                    _ => 4.0 * unit() - 2.0,
                })
                .collect();
            p.sort_by(f64::total_cmp);
            if k % 2 == 0 {
                p.reverse();
            }
            let h = [1.0, 0.5, -0.25, 0.0][k % 4];
            let (kind, params) = match k % 3 {
                0 => (TermKind::Ramp, p[..2].to_vec()),
                1 => (TermKind::Triangle, {
                    let mut q = p[..3].to_vec();
                    q.sort_by(f64::total_cmp);
                    q
                }),
                _ => (TermKind::Trapezoid, {
                    let mut q = p.clone();
                    q.sort_by(f64::total_cmp);
                    q
                }),
            };
            let t = Term::new("t", kind, params.clone(), h);
            let m = Mf::new(&t);
            if !matches!(m, Mf::Other { .. }) {
                fast += 1;
            }
            xs.clear();
            for &v in &params {
                probes(v, &mut xs);
            }
            for _ in 0..20 {
                xs.push(6.0 * unit() - 3.0);
            }
            for &x in &xs {
                assert_eq!(
                    m.at(x).to_bits(),
                    t.membership(x).to_bits(),
                    "{kind:?} {params:?} h {h} at {x}: {} vs {}",
                    m.at(x),
                    t.membership(x)
                );
            }
        }
        assert!(fast > 3500, "only {fast} terms took a resolved form");
    }
}
