//! The engine against hand-computed Takagi–Sugeno values.
use forage_fuzzy::{Engine, EvalError};

/// Two inputs a, b on [0, 1] with `lo` (falling) and `hi` (rising) ramps, one output y.
fn engine(conj: &str, disj: &str, defuzz: &str, out_extra: &str, rules: &str) -> Engine {
    let text = format!(
        "Engine: t
InputVariable: a
  range: 0 1
  term: lo Ramp 1 0
  term: hi Ramp 0 1
InputVariable: b
  range: 0 1
  term: lo Ramp 1 0
  term: hi Ramp 0 1
OutputVariable: y
  range: -100 100
  defuzzifier: {defuzz}
  default: nan
  term: z0 Constant 0
  term: z1 Constant 1
  term: z2 Constant 2
  term: lin Linear 2 -1 0.5
{out_extra}
RuleBlock: r
  conjunction: {conj}
  disjunction: {disj}
  activation: General
{rules}
"
    );
    Engine::from_fll(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The common case: AlgebraicProduct / AlgebraicSum, WeightedAverage, nothing extra on the output.
fn product_engine(rules: &str) -> Engine {
    engine(
        "AlgebraicProduct",
        "AlgebraicSum",
        "WeightedAverage",
        "",
        rules,
    )
}

fn eval(e: &Engine, x: &[f64]) -> f64 {
    let mut s = e.scratch();
    let mut y = [0.0];
    e.process(&mut s, x, &mut y);
    y[0]
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

const PROD_SUM_RULES: &str = "  rule: if a is hi and b is hi then y is z2
  rule: if a is lo or b is lo then y is z0
  rule: if a is hi then y is z1 with 0.6";

#[test]
fn product_and_probabilistic_sum() {
    let e = engine(
        "AlgebraicProduct",
        "AlgebraicSum",
        "WeightedAverage TakagiSugeno",
        "",
        PROD_SUM_RULES,
    );
    // hi(a) = 0.6, hi(b) = 0.3, lo(a) = 0.4, lo(b) = 0.7:
    // w1 = 0.18, w2 = 0.4 + 0.7 - 0.28 = 0.82, w3 = 0.6 * 0.6 = 0.36.
    let y = eval(&e, &[0.6, 0.3]);
    close(y, (0.18 * 2.0 + 0.36 * 1.0) / (0.18 + 0.82 + 0.36));
    let mut s = e.scratch();
    e.process(&mut s, &[0.6, 0.3], &mut [0.0]);
    let f = e.firing_strengths(&s);
    close(f[0], 0.18);
    close(f[1], 0.82);
    close(f[2], 0.36);
}

#[test]
fn minimum_and_maximum() {
    let e = engine("Minimum", "Maximum", "WeightedAverage", "", PROD_SUM_RULES);
    // w1 = min(0.6, 0.3) = 0.3, w2 = max(0.4, 0.7) = 0.7, w3 = 0.36.
    close(
        eval(&e, &[0.6, 0.3]),
        (0.3 * 2.0 + 0.36) / (0.3 + 0.7 + 0.36),
    );
}

#[test]
fn weighted_average_vs_weighted_sum() {
    let wa = product_engine(PROD_SUM_RULES);
    let ws = engine(
        "AlgebraicProduct",
        "AlgebraicSum",
        "WeightedSum TakagiSugeno",
        "",
        PROD_SUM_RULES,
    );
    let x = [0.6, 0.3];
    close(eval(&ws, &x), 0.18 * 2.0 + 0.36 * 1.0);
    close(eval(&wa, &x), (0.18 * 2.0 + 0.36) / 1.36);
    assert!((eval(&wa, &x) - eval(&ws, &x)).abs() > 0.1);
}

#[test]
fn default_when_nothing_fires() {
    let rules = "  rule: if a is hi and b is hi then y is z2";
    let nan = product_engine(rules);
    assert!(eval(&nan, &[0.0, 0.5]).is_nan());
    let text = nan.to_fll().replace("default: nan", "default: 7.5");
    let seven = Engine::from_fll(&text).unwrap();
    assert_eq!(eval(&seven, &[0.0, 0.5]), 7.5);
    // A degree below fuzzylite's macheps (1e-6) does not fire either.
    assert_eq!(eval(&seven, &[1e-4, 1e-3]), 7.5);
    close(eval(&seven, &[0.5, 0.5]), 2.0);
}

#[test]
fn rule_weights_scale_activation() {
    let rules = "  rule: if a is hi then y is z2 with 0.5
  rule: if a is lo then y is z0";
    let e = product_engine(rules);
    // w1 = 0.5 * 0.6 = 0.3, w2 = 0.4.
    close(eval(&e, &[0.6, 0.0]), 0.3 * 2.0 / 0.7);
}

#[test]
fn hedges_not_very_somewhat() {
    let rules = "  rule: if a is not hi then y is z2
  rule: if a is hi then y is z0";
    let e = product_engine(rules);
    close(eval(&e, &[0.25, 0.0]), 2.0 * 0.75 / (0.75 + 0.25));
    let rules = "  rule: if a is very hi then y is z2
  rule: if a is somewhat lo then y is z0";
    let e = product_engine(rules);
    let (w1, w2) = (0.36f64, 0.4f64.sqrt());
    close(eval(&e, &[0.6, 0.0]), 2.0 * w1 / (w1 + w2));
    // very not hi = (1 - 0.6)^2.
    let rules = "  rule: if a is very not hi then y is z2\n  rule: if a is hi then y is z0";
    let e = product_engine(rules);
    close(eval(&e, &[0.6, 0.0]), 2.0 * 0.16 / (0.16 + 0.6));
}

#[test]
fn linear_terms_use_inputs_in_declaration_order() {
    let rules = "  rule: if a is hi then y is lin\n  rule: if a is lo then y is z0";
    let e = product_engine(rules);
    // lin = 2*0.6 - 1*0.3 + 0.5 = 1.4; y = 0.6 * 1.4 / (0.6 + 0.4).
    close(eval(&e, &[0.6, 0.3]), 0.6 * 1.4);
}

#[test]
fn two_rules_with_the_same_consequent_both_count() {
    let rules = "  rule: if a is hi then y is z2
  rule: if b is hi then y is z2
  rule: if a is lo then y is z0";
    let e = product_engine(rules);
    // Separately: (0.6*2 + 0.3*2) / (0.6 + 0.3 + 0.4); aggregated by max it would be 1.2/1.0.
    let y = eval(&e, &[0.6, 0.3]);
    close(y, 1.8 / 1.3);
    assert!((y - 1.2).abs() > 0.1);
}

#[test]
fn nan_inputs_follow_fuzzylite() {
    let rules = "  rule: if a is hi and b is hi then y is z2\n  rule: if b is lo then y is z0";
    let prod = product_engine(rules);
    // Product with NaN is NaN: rule 1 does not fire, rule 2 does.
    close(eval(&prod, &[f64::NAN, 0.3]), 0.0);
    // Minimum skips the NaN operand: rule 1 fires with 0.3.
    let min = engine("Minimum", "Maximum", "WeightedAverage", "", rules);
    close(eval(&min, &[f64::NAN, 0.3]), 2.0 * 0.3 / (0.3 + 0.7));
    // All NaN: nothing fires, default (nan).
    assert!(eval(&prod, &[f64::NAN, f64::NAN]).is_nan());
}

#[test]
fn out_of_range_inputs_are_not_clamped_unless_locked() {
    let text = "InputVariable: x
  range: 0 0.5
  lock-range: false
  term: hi Ramp 0 1
OutputVariable: y
  defuzzifier: WeightedSum
  default: 0
  term: one Constant 1
RuleBlock:
  rule: if x is hi then y is one
";
    let free = Engine::from_fll(text).unwrap();
    close(eval(&free, &[0.8]), 0.8);
    let locked = Engine::from_fll(&text.replace("lock-range: false", "lock-range: true")).unwrap();
    close(eval(&locked, &[0.8]), 0.5);
}

#[test]
fn output_lock_range_and_lock_previous() {
    let text = "InputVariable: x
  range: 0 1
  term: hi Ramp 0 1
OutputVariable: y
  range: 0 1
  lock-range: true
  defuzzifier: WeightedAverage
  default: -3
  lock-previous: true
  term: five Constant 5
RuleBlock:
  rule: if x is hi then y is five
";
    let e = Engine::from_fll(text).unwrap();
    let mut s = e.scratch();
    let mut y = [0.0];
    e.process(&mut s, &[0.5], &mut y);
    assert_eq!(y[0], 1.0, "clamped to the range");
    e.process(&mut s, &[0.0], &mut y);
    assert_eq!(y[0], 1.0, "nothing fired: previous value");
    let mut fresh = e.scratch();
    e.process(&mut fresh, &[0.0], &mut y);
    assert_eq!(y[0], 0.0, "no previous: default -3 clamped to 0");
}

#[test]
fn disabled_inputs_and_blocks() {
    let rules = "  rule: if a is not hi then y is z2\n  rule: if b is hi then y is z0";
    let e = product_engine(rules);
    let text = e.to_fll().replacen("enabled: true", "enabled: false", 1);
    let e = Engine::from_fll(&text).unwrap();
    // "a is not hi" with a disabled is 0 (not 1 - mu): only rule 2 fires.
    close(eval(&e, &[0.1, 0.5]), 0.0);
    let text = e.to_fll().replace(
        "RuleBlock: r\n  enabled: true",
        "RuleBlock: r\n  enabled: false",
    );
    let off = Engine::from_fll(&text).unwrap();
    assert!(eval(&off, &[0.1, 0.5]).is_nan());
}

#[test]
fn strict_rejects_nan_and_out_of_range() {
    let e = product_engine(PROD_SUM_RULES);
    let mut s = e.scratch();
    let mut y = [0.0];
    assert!(matches!(
        e.process_strict(&mut s, &[f64::NAN, 0.2], &mut y),
        Err(EvalError::NotANumber { ref name }) if name == "a"
    ));
    assert!(matches!(
        e.process_strict(&mut s, &[0.2, 1.5], &mut y),
        Err(EvalError::OutOfRange { ref name, .. }) if name == "b"
    ));
    assert!(matches!(
        e.process_strict(&mut s, &[0.2], &mut y),
        Err(EvalError::WrongLength { .. })
    ));
    e.process_strict(&mut s, &[0.6, 0.3], &mut y).unwrap();
    close(y[0], eval(&e, &[0.6, 0.3]));
}

#[test]
fn precedence_and_parentheses() {
    // and binds tighter than or: a is hi or (a is lo and b is hi).
    let r1 =
        "  rule: if a is hi or a is lo and b is hi then y is z2\n  rule: if b is lo then y is z0";
    let r2 =
        "  rule: if (a is hi or a is lo) and b is hi then y is z2\n  rule: if b is lo then y is z0";
    let e1 = product_engine(r1);
    let e2 = product_engine(r2);
    let (a, b) = (0.6, 0.3);
    let w1 = a + (1.0 - a) * b - a * ((1.0 - a) * b);
    let w2 = (a + (1.0 - a) - a * (1.0 - a)) * b;
    close(eval(&e1, &[a, b]), 2.0 * w1 / (w1 + 0.7));
    close(eval(&e2, &[a, b]), 2.0 * w2 / (w2 + 0.7));
}

/// Path of the shipped rule base.
fn paper() -> Engine {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../rules/paper.fll");
    let text = std::fs::read_to_string(path).expect("rules/paper.fll");
    Engine::from_fll(&text).unwrap_or_else(|e| panic!("rules/paper.fll: {e}"))
}

fn paper_eval(e: &Engine, left: f64, front: f64, right: f64, dist: f64, ang: f64) -> (f64, f64) {
    let mut x = [0.0; 5];
    for (name, v) in [
        ("left", left),
        ("front", front),
        ("right", right),
        ("dist", dist),
        ("ang", ang),
    ] {
        x[e.input_index(name).unwrap()] = v;
    }
    let mut s = e.scratch();
    let mut y = [0.0; 2];
    e.process(&mut s, &x, &mut y);
    (
        y[e.output_index("vrot").unwrap()],
        y[e.output_index("vtrans").unwrap()],
    )
}

#[test]
fn paper_rule_base_reads_like_table_1_and_turns_toward_the_target() {
    let e = paper();
    assert_eq!(e.n_rules(), 16);
    assert_eq!(e.rule_text(7).unwrap(), "if ang is medl then vrot is right");
    assert_eq!(
        e.rule_text(0).unwrap(),
        "if (dist is far or dist is med) and left is emer and right is emer and front is emer then vrot is right"
    );
    // Target on the left (CCW positive) -> turn left (vrot > 0), and vice versa.
    let (w, v) = paper_eval(&e, 4.0, 4.0, 4.0, 3.0, 1.0);
    assert!(w > 0.2, "vrot {w}");
    assert!(v > 0.2, "vtrans {v}");
    let (w, _) = paper_eval(&e, 4.0, 4.0, 4.0, 3.0, -2.5);
    assert!(w < -0.5, "vrot {w}");
    // Aligned: straight.
    let (w, _) = paper_eval(&e, 4.0, 4.0, 4.0, 3.0, 0.0);
    assert!(w.abs() < 1e-12);
    // Obstacle very close on the left, far from the target: turn right, away from it.
    let (w, _) = paper_eval(&e, 0.1, 4.0, 4.0, 3.0, 0.0);
    assert!(w < -0.3, "vrot {w}");
    let (w, _) = paper_eval(&e, 4.0, 4.0, 0.1, 3.0, 0.0);
    assert!(w > 0.3, "vrot {w}");
    // Near the target the avoidance rules are off (pushing needs contact).
    let (w, _) = paper_eval(&e, 0.1, 4.0, 4.0, 0.02, 0.0);
    assert!(w.abs() < 1e-12, "vrot {w}");
    // Arrived: stop.
    let (_, v) = paper_eval(&e, 4.0, 4.0, 4.0, 0.0, 0.0);
    assert!(v.abs() < 1e-12, "vtrans {v}");
}

#[test]
fn throughput_helper_runs() {
    let e = paper();
    let t = forage_fuzzy::measure_throughput(&e, 20_000);
    assert_eq!(t.evaluations, 20_000);
    assert!(t.per_second() > 0.0);
    eprintln!("paper.fll: {:.0} evaluations/s", t.per_second());
}
