//! Property tests of the FLL reader (issue #22): arbitrary and mutated text
//! never panics, every rejected text gets an error with a position and a
//! message, and whatever is accepted writes back to text that reads back the same.
use forage_fuzzy::{fll, Engine};
use proptest::prelude::*;

const PAPER: &str = include_str!("../../../rules/paper.fll");

/// Pieces of FLL a mutation splices in.
const TOKENS: &[&str] = &[
    "\n",
    " ",
    ":",
    "#",
    "(",
    ")",
    "-",
    ".",
    "0",
    "1e308",
    "-1e-320",
    "nan",
    "inf",
    "é",
    "\t",
    "\r",
    "and ",
    "or ",
    "if ",
    "then ",
    "is ",
    "with ",
    "not ",
    "very ",
    "any ",
    "InputVariable: q\n",
    "OutputVariable: q\n",
    "RuleBlock:\n",
    "Engine: e\n",
    "term: t Ramp 0 1\n",
    "term: c Constant 1\n",
    "range: 1 0\n",
    "rule: if ",
    "defuzzifier: WeightedSum\n",
    "lock-range: true\n",
    "enabled: false\n",
    "conjunction: none\n",
    "term: l Linear 1 2 3\n",
    "Triangle 0 0 0",
    "Gaussian 0 0",
];

/// One edit of a text: where (a fraction of its length), what, and with which token.
fn edits() -> impl Strategy<Value = Vec<(f64, u8, usize, usize)>> {
    prop::collection::vec((0.0..1.0f64, 0..4u8, 0..TOKENS.len(), 1..200usize), 1..8)
}

/// Apply edits: 0 = insert a token, 1 = delete a span, 2 = cut the text there,
/// 3 = duplicate a span.
fn mutate(base: &str, edits: &[(f64, u8, usize, usize)]) -> String {
    let mut s = base.to_string();
    for &(at, kind, tok, len) in edits {
        let mut i = ((s.len() as f64) * at) as usize;
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        let mut j = (i + len).min(s.len());
        while !s.is_char_boundary(j) {
            j -= 1;
        }
        match kind {
            0 => s.insert_str(i, TOKENS[tok]),
            1 => s.replace_range(i..j, ""),
            2 => s.truncate(i),
            _ => {
                let span = s[i..j].to_string();
                s.insert_str(j, &span);
            }
        }
    }
    s
}

/// The properties every input must have.
fn check(text: &str) -> Result<(), TestCaseError> {
    match Engine::from_fll(text) {
        Err(e) => {
            prop_assert!(e.line >= 1 && e.column >= 1, "{e:?}");
            prop_assert!(!e.message.is_empty(), "{e:?}");
            prop_assert!(e.line <= text.lines().count().max(1), "{e:?} past the end");
        }
        Ok(engine) => {
            // Accepted: it writes, and the written text reads back to the same engine.
            let written = fll::write(&engine);
            let again = Engine::from_fll(&written)
                .map_err(|e| TestCaseError::fail(format!("{e}\n--- written:\n{written}")))?;
            prop_assert_eq!(&again, &engine, "round trip of\n{}", written);
            // Readiness is a verdict, never a panic; a ready engine evaluates.
            if engine.check_ready().is_ok() {
                let mut s = engine.scratch();
                let mut y = vec![0.0; engine.n_outputs()];
                engine.process(&mut s, &vec![0.5; engine.n_inputs()], &mut y);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        check(&text)?;
    }

    #[test]
    fn fll_like_text_never_panics(text in "((InputVariable|OutputVariable|RuleBlock|term|range|rule|if|then|is|and|or|Ramp|Constant|[a-z]|[0-9.e-]|[ :#()\n])){0,120}") {
        check(&text)?;
    }

    #[test]
    fn mutated_paper_rules_never_panic(e in edits()) {
        check(&mutate(PAPER, &e))?;
    }
}
