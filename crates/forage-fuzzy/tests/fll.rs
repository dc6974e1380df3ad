//! FLL reading and writing: round trips, line-numbered errors, random mutations.
use forage_fuzzy::Engine;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn paper_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../rules/paper.fll");
    std::fs::read_to_string(path).expect("rules/paper.fll")
}

/// Every feature the reader knows, in one file.
const RICH: &str = "# every feature
Engine: rich engine
description: all the things: colons too
InputVariable: a
  description: first
  enabled: true
  range: -1.5 2.25
  lock-range: true
  term: t1 Triangle -1 0 1
  term: t2 Trapezoid -1 -0.5 0.5 1 0.75
  term: t3 Rectangle 0 1
  term: t4 Ramp 2 0.1
  term: t5 Gaussian 0.3 0.2
  term: t6 GaussianProduct 0 0.1 0.5 0.2 0.9
InputVariable: b
  enabled: false
  range: -inf inf
  term: u1 Bell 0 1 2
  term: u2 Sigmoid 0.5 -10
  term: u3 PiShape 0 0.2 0.4 0.6
  term: u4 SShape 0 1
  term: u5 ZShape 0 1 0.5
  term: u6 Constant 0.25
OutputVariable: y
  description: out
  enabled: true
  range: -10 10
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: true
  term: c Constant 0.1
  term: l Linear 1e-7 -2 0.3333333333333333
OutputVariable: z
  range: 0 1
  aggregation: Maximum
  defuzzifier: WeightedSum
  default: -0
  term: k Constant 1e21
RuleBlock: first block
  description: d
  enabled: true
  conjunction: Minimum
  disjunction: BoundedSum
  implication: AlgebraicProduct
  activation: General
  rule: if a is t1 and (b is u1 or b is very not u2) then y is c and z is somewhat k with 0.5
  rule: if (a is t2 or a is t3) and (a is t4 or (b is u3 and b is extremely u4)) then y is l
  rule: if a is t5 and (a is t6 and b is seldom u5) then y is c
  rule: if a is t1 or (a is t2 or a is t3) then y is c with nan
RuleBlock:
  conjunction: EinsteinProduct
  disjunction: NilpotentMaximum
  activation: none
  rule: if b is u6 then z is k
";

fn assert_round_trip(text: &str) {
    let e1 = Engine::from_fll(text).unwrap_or_else(|e| panic!("{e}"));
    let w1 = e1.to_fll();
    let e2 = Engine::from_fll(&w1).unwrap_or_else(|e| panic!("{e}\n{w1}"));
    assert_eq!(e1, e2, "parse -> write -> parse differs:\n{w1}");
    assert_eq!(w1, e2.to_fll(), "writing is not idempotent");
    // Same numbers, bit for bit, on a spread of inputs.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut s1, mut s2) = (e1.scratch(), e2.scratch());
    let mut y1 = vec![0.0; e1.n_outputs()];
    let mut y2 = y1.clone();
    for _ in 0..200 {
        let x: Vec<f64> = (0..e1.n_inputs())
            .map(|_| rng.random_range(-2.0..5.0))
            .collect();
        e1.process(&mut s1, &x, &mut y1);
        e2.process(&mut s2, &x, &mut y2);
        for (a, b) in y1.iter().zip(&y2) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
    }
}

#[test]
fn paper_round_trips() {
    assert_round_trip(&paper_text());
}

#[test]
fn rich_file_round_trips() {
    assert_round_trip(RICH);
    let e = Engine::from_fll(RICH).unwrap();
    assert_eq!(e.name(), "rich engine");
    assert_eq!(e.description(), "all the things: colons too");
    assert_eq!(e.n_rules(), 5);
    assert!(e.outputs()[0].default_value().is_nan());
    assert_eq!(e.inputs()[0].terms()[1].height(), 0.75);
    // Written numbers keep every digit.
    assert!(e.to_fll().contains("0.3333333333333333"));
    assert!(e.to_fll().contains("with 0.5"));
}

#[test]
fn structure_changing_parentheses_survive_writing() {
    let e = Engine::from_fll(RICH).unwrap();
    let t = e.rule_text(1).unwrap();
    assert_eq!(
        t,
        "if (a is t2 or a is t3) and (a is t4 or b is u3 and b is extremely u4) then y is l"
    );
    assert_eq!(
        e.rule_text(2).unwrap(),
        "if a is t5 and (a is t6 and b is seldom u5) then y is c"
    );
}

fn err(text: &str) -> forage_fuzzy::FllError {
    match Engine::from_fll(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

const BASE: &str = "Engine: e
InputVariable: x
  range: 0 1
  term: lo Ramp 1 0
  term: hi Ramp 0 1
OutputVariable: y
  defuzzifier: WeightedAverage
  default: 0
  term: a Constant 1
RuleBlock: r
  conjunction: AlgebraicProduct
  disjunction: AlgebraicSum
  activation: General
  rule: if x is lo then y is a
";

/// Replace `from` in BASE by `to` and expect an error on `line` mentioning `words`.
fn expect(from: &str, to: &str, line: usize, words: &str) {
    assert!(BASE.contains(from), "{from}");
    let text = BASE.replacen(from, to, 1);
    let e = err(&text);
    assert_eq!(e.line, line, "{e}");
    assert!(e.column >= 1, "{e}");
    assert!(
        e.message.contains(words),
        "message '{}' lacks '{words}'",
        e.message
    );
    assert!(e.to_string().starts_with(&format!("line {line}, column ")));
}

#[test]
fn malformed_files_give_line_numbered_errors() {
    // (replace, by, line, the message contains)
    #[rustfmt::skip]
    let cases: &[(&str, &str, usize, &str)] = &[
        ("term: lo Ramp 1 0", "term: lo Ramp 1 O", 4, "expected a number, found 'O'"),
        ("term: lo Ramp 1 0", "term: lo Ramps 1 0", 4, "unknown term type 'Ramps'"),
        ("term: lo Ramp 1 0", "term: lo Ramp 1", 4, "takes 2 parameter"),
        ("term: a Constant 1", "term: a Triangle 0 1 2", 9, "Constant or Linear"),
        ("term: a Constant 1", "term: a Linear 1 2 3", 9, "expected 2"),
        ("range: 0 1", "range: 0", 3, "two numbers"),
        ("range: 0 1", "range 0 1", 3, "expected 'key: value'"),
        ("default: 0", "default: zero", 8, "expected a number"),
        ("  default: 0", "  defualt: 0", 8, "unknown property 'defualt'"),
        ("defuzzifier: WeightedAverage", "defuzzifier: Centroid 100", 7, "unsupported defuzzifier"),
        ("if x is lo then", "if z is lo then", 14, "unknown variable 'z'"),
        ("if x is lo then", "if x is low then", 14, "unknown term 'low'"),
        ("if x is lo then", "if x lo then", 14, "expected 'is'"),
        ("then y is a", "then x is a", 14, "input variable"),
        ("then y is a", "then y is b", 14, "unknown term 'b'"),
        ("if x is lo then", "if (x is lo then", 14, "expected ')'"),
        ("if x is lo then", "if x is lo) then", 14, "expected 'and', 'or' or 'then'"),
        ("y is a\n", "y is a with w\n", 14, "expected a number"),
        ("y is a\n", "y is a extra\n", 14, "end of the rule"),
        ("conjunction: AlgebraicProduct", "conjunction: Product", 11, "unknown T-norm"),
        ("InputVariable: x", "InputVariable: y", 6, "defined twice"),
        ("InputVariable: x", "InputVariable: if", 2, "reserved"),
    ];
    for &(from, to, line, words) in cases {
        expect(from, to, line, words);
    }
    let text = BASE
        .replace("conjunction: AlgebraicProduct", "conjunction: none")
        .replace("if x is lo then", "if x is lo and x is hi then");
    let e = err(&text);
    assert_eq!((e.line, e.column), (14, "  rule: if x is lo ".len() + 1));
    assert!(e.message.contains("conjunction: none"), "{e}");
    let e = err(&BASE.replace("  defuzzifier: WeightedAverage\n", ""));
    assert_eq!(e.line, 6);
    assert!(e.message.contains("no 'defuzzifier:'"), "{e}");
}

#[test]
fn error_columns_point_at_the_token() {
    let text = BASE.replacen("term: lo Ramp 1 0", "term: lo Ramp 1 O", 1);
    let e = err(&text);
    assert_eq!(e.line, 4);
    assert_eq!(e.column, "  term: lo Ramp 1 ".len() + 1);
    let text = BASE.replacen("if x is lo then", "if x is low then", 1);
    let e = err(&text);
    assert_eq!(e.column, "  rule: if x is ".len() + 1);
}

#[test]
fn truncated_files_are_errors_not_panics() {
    let text = paper_text();
    let cut = text.find("then vrot is hleft").unwrap() + "then vrot is".len();
    let e = err(&text[..cut]);
    assert!(e.message.contains("expected a term"), "{e}");
    let cut = text.find("term: near Trapezoid").unwrap() + "term: near Trap".len();
    let e = err(&text[..cut]);
    assert!(e.message.contains("unknown term type"), "{e}");
    // Cutting at every 97th byte never panics.
    for i in (0..text.len()).step_by(97) {
        if text.is_char_boundary(i) {
            let _ = Engine::from_fll(&text[..i]);
        }
    }
}

/// Token-aware and character-level random edits of a valid file.
fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    const ALPHABET: &[char] = &[
        ' ', '\n', ':', '#', '(', ')', '-', '.', '0', '1', '9', 'e', 'x', 'é', '\t', '\r', 'n',
    ];
    const WORDS: &[&str] = &[
        "and",
        "or",
        "if",
        "then",
        "is",
        "not",
        "very",
        "with",
        "(",
        ")",
        "nan",
        "inf",
        "-inf",
        "1e308",
        "Linear",
        "Constant",
        "Triangle",
        "RuleBlock:",
        "InputVariable:",
        "rule:",
        "term:",
        "far",
        "near",
        "dist",
        "vrot",
        "0",
        "-0",
        "1e-400",
    ];
    let mut chars: Vec<char> = text.chars().collect();
    for _ in 0..rng.random_range(1..4) {
        if chars.is_empty() {
            break;
        }
        let n = chars.len();
        match rng.random_range(0..6) {
            0 => {
                chars.remove(rng.random_range(0..n));
            }
            1 => {
                let c = ALPHABET[rng.random_range(0..ALPHABET.len())];
                chars.insert(rng.random_range(0..=n), c);
            }
            2 => {
                let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
                chars.swap(i, j);
            }
            _ => {
                // Work on whitespace-separated tokens of one line.
                let s: String = chars.iter().collect();
                let mut lines: Vec<String> = s.split('\n').map(str::to_string).collect();
                let li = rng.random_range(0..lines.len());
                let mut toks: Vec<String> = lines[li].split(' ').map(str::to_string).collect();
                let k = toks.len();
                match rng.random_range(0..4) {
                    0 if k > 1 => {
                        toks.remove(rng.random_range(0..k));
                    }
                    1 => {
                        let w = WORDS[rng.random_range(0..WORDS.len())];
                        toks.insert(rng.random_range(0..=k), w.to_string());
                    }
                    2 => {
                        let (i, j) = (rng.random_range(0..k), rng.random_range(0..k));
                        toks.swap(i, j);
                    }
                    _ => {
                        // Duplicate or drop a whole line.
                        let l = lines[li].clone();
                        if rng.random_bool(0.5) {
                            lines.insert(li, l);
                        } else {
                            lines.remove(li);
                        }
                        chars = lines.join("\n").chars().collect();
                        continue;
                    }
                }
                lines[li] = toks.join(" ");
                chars = lines.join("\n").chars().collect();
            }
        }
    }
    chars.into_iter().collect()
}

#[test]
fn random_mutations_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let sources = [paper_text(), RICH.to_string()];
    let (mut ok, mut bad) = (0usize, 0usize);
    for i in 0..4000 {
        let text = mutate(&mut rng, &sources[i % 2]);
        match Engine::from_fll(&text) {
            Ok(e) => {
                ok += 1;
                // Whatever parses must evaluate and round-trip without panicking.
                let mut s = e.scratch();
                let mut y = vec![0.0; e.n_outputs()];
                let x: Vec<f64> = (0..e.n_inputs())
                    .map(|_| rng.random_range(-1.0..5.0))
                    .collect();
                e.process(&mut s, &x, &mut y);
                let _ = e.process_strict(&mut s, &x, &mut y);
                let back = Engine::from_fll(&e.to_fll()).expect("written FLL must parse");
                assert_eq!(back, e);
            }
            Err(err) => {
                bad += 1;
                assert!(err.line >= 1 && err.column >= 1, "{err}");
                assert!(!err.message.is_empty());
            }
        }
    }
    // The mutations must actually exercise both paths.
    assert!(ok > 100 && bad > 1000, "ok {ok}, bad {bad}");
}

#[test]
fn pathological_inputs() {
    let deep = format!(
        "{}rule: if {}x is lo{} then y is a\n",
        BASE.replace("  rule: if x is lo then y is a\n", ""),
        "(".repeat(10_000),
        ")".repeat(10_000)
    );
    assert!(err(&deep).message.contains("nested"));
    let long = format!(
        "{}rule: if x is lo{} then y is a\n",
        BASE.replace("  rule: if x is lo then y is a\n", ""),
        " and x is hi".repeat(5_000)
    );
    assert!(err(&long).message.contains("propositions"));
    for t in ["", "\n\n", ":", "#", "Engine:", "é:é", "\u{0}", "rule: if"] {
        let _ = Engine::from_fll(t);
    }
}
