//! The compiled engine ([`Engine::compile`]) against the interpreter
//! ([`Engine::process`]): the same output bits on random inputs, for the shipped
//! rule base and for random rule bases using every term kind, norm, hedge and
//! output option, with NaN, infinite and out-of-range inputs, over sequences of
//! calls (so the `lock-previous` state is compared too).
use forage_fuzzy::Engine;

const PAPER: &str = include_str!("../../../rules/paper.fll");

/// SplitMix64: a deterministic stream for the test's random choices.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
    /// A value in [lo, hi], now and then an edge case.
    fn value(&mut self, lo: f64, hi: f64) -> f64 {
        match self.below(40) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => lo,
            4 => hi,
            5 => lo - 1.0 - 10.0 * self.unit(),
            6 => hi + 1.0 + 10.0 * self.unit(),
            _ => lo + (hi - lo) * self.unit(),
        }
    }
}

/// Outputs of both paths over `n` random input vectors, compared bit for bit.
fn compare(e: &Engine, rng: &mut Rng, n: usize, text: &str) {
    let c = e.compile();
    let (mut si, mut sc) = (e.scratch(), c.scratch());
    let no = e.n_outputs();
    let (mut yi, mut yc) = (vec![0.0; no], vec![0.0; no]);
    let mut x = vec![0.0; e.n_inputs()];
    for k in 0..n {
        for (v, xi) in e.inputs().iter().zip(x.iter_mut()) {
            let (lo, hi) = v.range();
            let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-5.0, 5.0)
            };
            *xi = rng.value(lo, hi);
        }
        e.process(&mut si, &x, &mut yi);
        c.process(&mut sc, &x, &mut yc);
        assert_same_bits(&yi, &yc, &format!("call {k}"), &x, text);
    }
}

/// The interpreter's outputs `yi` and the compiled ones `yc` are the same bits
/// (`at` and the inputs `x` say where, `text` which rule base).
fn assert_same_bits(yi: &[f64], yc: &[f64], at: &str, x: &[f64], text: &str) {
    for (o, (a, b)) in yi.iter().zip(yc).enumerate() {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{at}, output {o}: interpreter {a} compiled {b} at inputs {x:?}\n{text}"
        );
    }
}

#[test]
fn paper_rules_compile_to_the_same_bits() {
    let e = Engine::from_fll(PAPER).unwrap();
    compare(&e, &mut Rng(1), 200_000, "rules/paper.fll");
}

/// A random rule base as FLL text (always one the reader accepts).
fn random_fll(rng: &mut Rng) -> String {
    let n_in = 1 + rng.below(3);
    let mut t = String::from("Engine: r\n");
    let mut in_terms = Vec::new();
    for i in 0..n_in {
        t += &format!("InputVariable: x{i}\n  range: 0 1\n");
        t += &format!("  enabled: {}\n", rng.below(8) != 0);
        t += &format!("  lock-range: {}\n", rng.below(2) == 0);
        let nt = 1 + rng.below(4);
        for j in 0..nt {
            let mut p: Vec<f64> = (0..4).map(|_| rng.unit() * 1.2 - 0.1).collect();
            p.sort_by(f64::total_cmp);
            let [a, b, c, d] = [p[0], p[1], p[2], p[3]];
            let shape = match rng.below(11) {
                0 => format!("Triangle {a} {b} {c}"),
                1 => format!("Trapezoid {a} {b} {c} {d}"),
                2 => format!("Rectangle {a} {c}"),
                3 => format!("Ramp {a} {c}"),
                4 => format!("Ramp {c} {a}"),
                5 => format!("Gaussian {b} {}", 0.05 + a),
                6 => format!("GaussianProduct {a} 0.1 {c} 0.2"),
                7 => format!("Bell {b} {} 2", 0.1 + a),
                8 => format!("Sigmoid {b} {}", 20.0 * (c - 0.5)),
                9 => format!("SShape {a} {c}"),
                _ => format!("PiShape {a} {b} {c} {d}"),
            };
            let h = if rng.below(4) == 0 {
                format!(" {}", rng.unit())
            } else {
                String::new()
            };
            t += &format!("  term: t{j} {shape}{h}\n");
        }
        in_terms.push(nt);
    }
    let n_out = 1 + rng.below(2);
    let mut out_terms = Vec::new();
    for o in 0..n_out {
        t += &format!("OutputVariable: y{o}\n  range: -2 2\n");
        t += &format!("  enabled: {}\n", rng.below(8) != 0);
        t += &format!("  lock-range: {}\n", rng.below(2) == 0);
        t += &format!(
            "  defuzzifier: {}\n",
            rng.pick(&["WeightedAverage", "WeightedSum TakagiSugeno"])
        );
        t += &format!("  default: {}\n", rng.pick(&["0", "nan", "-1"]));
        t += &format!("  lock-previous: {}\n", rng.below(2) == 0);
        let nt = 1 + rng.below(3);
        for j in 0..nt {
            if rng.below(3) == 0 {
                let coef: Vec<String> = (0..=n_in)
                    .map(|_| format!("{}", rng.unit() - 0.5))
                    .collect();
                t += &format!("  term: z{j} Linear {}\n", coef.join(" "));
            } else {
                t += &format!("  term: z{j} Constant {}\n", 3.0 * rng.unit() - 1.5);
            }
        }
        out_terms.push(nt);
    }
    let hedges = [
        "",
        "not ",
        "very ",
        "somewhat ",
        "extremely ",
        "seldom ",
        "very not ",
    ];
    for b in 0..1 + rng.below(2) {
        t += &format!("RuleBlock: b{b}\n  enabled: {}\n", rng.below(6) != 0);
        t += &format!(
            "  conjunction: {}\n",
            rng.pick(&[
                "Minimum",
                "AlgebraicProduct",
                "BoundedDifference",
                "DrasticProduct",
                "EinsteinProduct",
                "NilpotentMinimum"
            ])
        );
        t += &format!(
            "  disjunction: {}\n",
            rng.pick(&[
                "Maximum",
                "AlgebraicSum",
                "BoundedSum",
                "DrasticSum",
                "EinsteinSum",
                "NilpotentMaximum",
                "UnboundedSum"
            ])
        );
        t += "  activation: General\n";
        for _ in 0..1 + rng.below(8) {
            let mut ante = String::new();
            for p in 0..1 + rng.below(4) {
                if p > 0 {
                    ante += rng.pick(&[" and ", " or "]);
                }
                let i = rng.below(n_in);
                let prop = format!("x{i} is {}t{}", rng.pick(&hedges), rng.below(in_terms[i]));
                if rng.below(4) == 0 {
                    ante = format!("({ante}{prop})");
                } else {
                    ante += &prop;
                }
            }
            let mut concl = Vec::new();
            for _ in 0..1 + rng.below(2) {
                let o = rng.below(n_out);
                concl.push(format!(
                    "y{o} is {}z{}",
                    rng.pick(&hedges[..3]),
                    rng.below(out_terms[o])
                ));
            }
            let w = if rng.below(3) == 0 {
                format!(" with {}", rng.unit())
            } else {
                String::new()
            };
            t += &format!("  rule: if {ante} then {}{w}\n", concl.join(" and "));
        }
    }
    t
}

#[test]
fn random_rule_bases_compile_to_the_same_bits() {
    let mut rng = Rng(7);
    for _ in 0..400 {
        let text = random_fll(&mut rng);
        let e = Engine::from_fll(&text).unwrap_or_else(|err| panic!("{err}\n{text}"));
        compare(&e, &mut rng, 500, &text);
    }
}

/// Each input's vertices and range ends, and points within and just beyond macheps
/// of them: where a tolerant comparison flips.
fn vertex_values(e: &Engine) -> Vec<Vec<f64>> {
    e.inputs()
        .iter()
        .map(|v| {
            let (lo, hi) = v.range();
            let mut vs: Vec<f64> = v.terms().iter().flat_map(|t| t.params().to_vec()).collect();
            vs.extend([lo, hi, 0.0]);
            let mut out = Vec::new();
            for c in vs.into_iter().filter(|c| c.is_finite()) {
                for d in [
                    0.0, 1e-6, -1e-6, 0.99e-6, -0.99e-6, 1.01e-6, -1.01e-6, 1e-12, -1e-12,
                ] {
                    out.push(c + d);
                }
                out.push(f64::from_bits(c.to_bits() + 1));
                out.push(f64::from_bits(c.to_bits().wrapping_sub(1)));
            }
            out
        })
        .collect()
}

/// Both paths at every combination of one input at a vertex-near value and the
/// others random, bit for bit.
fn compare_at_vertices(e: &Engine, rng: &mut Rng, text: &str) {
    let c = e.compile();
    let (mut si, mut sc) = (e.scratch(), c.scratch());
    let no = e.n_outputs();
    let (mut yi, mut yc) = (vec![0.0; no], vec![0.0; no]);
    let vv = vertex_values(e);
    for (i, values) in vv.iter().enumerate() {
        for &xv in values {
            let x: Vec<f64> = (0..e.n_inputs())
                .map(|j| {
                    if j == i {
                        xv
                    } else {
                        let k = rng.below(vv[j].len().max(1));
                        vv[j].get(k).copied().unwrap_or(0.0)
                    }
                })
                .collect();
            e.process(&mut si, &x, &mut yi);
            c.process(&mut sc, &x, &mut yc);
            assert_same_bits(&yi, &yc, "vertex", &x, text);
        }
    }
}

#[test]
fn paper_rules_agree_at_the_vertices() {
    let e = Engine::from_fll(PAPER).unwrap();
    let mut rng = Rng(3);
    for _ in 0..20 {
        compare_at_vertices(&e, &mut rng, "rules/paper.fll");
    }
}

#[test]
fn random_rule_bases_agree_at_the_vertices() {
    let mut rng = Rng(11);
    for _ in 0..300 {
        let text = random_fll(&mut rng);
        let e = Engine::from_fll(&text).unwrap_or_else(|err| panic!("{err}\n{text}"));
        compare_at_vertices(&e, &mut rng, &text);
    }
}

/// Sub-expressions the compiled engine computes once and shares (the same `or`, the
/// same hedged proposition in several rules), propositions on a disabled input in a
/// product chain (the rule is dropped) and inside an `or` (it counts 0), rules
/// weighted 0 and ∞, and a Linear consequent with hedges.
#[test]
fn shared_and_dropped_subexpressions_compile_to_the_same_bits() {
    let text = "
InputVariable: a
  range: 0 1
  term: lo Ramp 0.6 0.2
  term: mid Triangle 0.2 0.5 0.8
  term: hi Trapezoid 0.4 0.6 0.8 1.0 0.75
InputVariable: b
  range: 0 1
  lock-range: true
  term: lo Ramp 0.7 0.1
  term: hi Ramp 0.3 0.9
InputVariable: off
  enabled: false
  range: 0 1
  term: all Ramp 0 1
OutputVariable: y
  range: -1 1
  lock-range: true
  defuzzifier: WeightedAverage
  default: nan
  lock-previous: true
  term: neg Constant -0.8
  term: pos Constant 0.6
  term: lin Linear 0.5 -0.25 3 0.1
OutputVariable: z
  range: 0 2
  defuzzifier: WeightedSum
  default: 0
  term: one Constant 1
RuleBlock: r
  conjunction: AlgebraicProduct
  disjunction: AlgebraicSum
  activation: General
  rule: if (a is lo or b is hi) and b is very lo then y is neg
  rule: if (a is lo or b is hi) and a is mid then y is pos and z is one
  rule: if a is very not mid and (a is lo or b is hi) then y is somewhat lin
  rule: if b is very lo then z is very one
  rule: if a is hi and off is all then y is pos
  rule: if a is hi or off is not all then y is lin with 0.5
  rule: if a is mid then z is one with 0
  rule: if a is hi and b is hi then y is neg with 1e300
RuleBlock: s
  conjunction: Minimum
  disjunction: Maximum
  activation: General
  rule: if (a is lo or b is hi) and b is very lo then y is pos
  rule: if a is mid and b is lo and a is hi then z is one
";
    let e = Engine::from_fll(text).unwrap();
    compare(&e, &mut Rng(5), 50_000, text);
    compare_at_vertices(&e, &mut Rng(6), text);
}
