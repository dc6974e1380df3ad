//! Property tests of the policy JSON loader (issue #22): arbitrary and mutated
//! text never panics, every rejected text gets an error naming the file, and an
//! accepted file gives a network that evaluates.
use std::path::Path;

use forage_policy::{Mlp, PolicyFile};
use proptest::prelude::*;

const PATH: &str = "mutated.json";

/// A small valid policy file as text.
fn valid() -> String {
    let mut m = Mlp::new(&[3, 4, 2]);
    m.init(7);
    PolicyFile::new(&m, None, serde_json::json!({"note": "test"}))
        .to_json()
        .unwrap()
}

/// Pieces a mutation splices in.
const TOKENS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "1e999",
    "-0",
    "null",
    "NaN",
    "true",
    "\"x\"",
    "[]",
    "{}",
    ",",
    ":",
    "[",
    "]",
    "{",
    "}",
    "\"",
    "\\",
    "3",
    "100000000000",
    "\"tanh\"",
    "\"relu\"",
    "\"linear\"",
    "\"obs_norm\": {\"mean\": [0,0,0], \"std\": [1,0,1]},",
];

fn edits() -> impl Strategy<Value = Vec<(f64, u8, usize, usize)>> {
    prop::collection::vec((0.0..1.0f64, 0..3u8, 0..TOKENS.len(), 1..40usize), 1..6)
}

/// Apply edits: 0 = insert a token, 1 = delete a span, 2 = replace a span by a token.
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
            _ => s.replace_range(i..j, TOKENS[tok]),
        }
    }
    s
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match PolicyFile::from_json(text, Path::new(PATH)) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with(PATH), "error does not name the file: {msg}");
            prop_assert!(msg.len() > PATH.len() + 2, "no message: {msg}");
        }
        Ok(p) => {
            // Accepted means usable: the network builds and evaluates.
            let m = p
                .mlp()
                .map_err(|e| TestCaseError::fail(format!("accepted, then {e}")))?;
            let x = vec![0.5; m.sizes()[0]];
            let mut y = vec![0.0; *m.sizes().last().unwrap()];
            m.forward(&x, &mut y);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        check(&text)?;
    }

    #[test]
    fn json_like_text_never_panics(text in "[\\[\\]{}:,\" 0-9.e-]{0,80}|\\{\"format\": \"forage-policy\", \"version\": [0-9], \"arch\": \\{\"sizes\": \\[[0-9, ]{0,12}\\], \"activations\": \\[(\"tanh\"|\"linear\"|, ){0,4}\\]\\}, \"params\": \\[[0-9., e-]{0,40}\\]\\}") {
        check(&text)?;
    }

    #[test]
    fn mutated_policy_never_panics(e in edits()) {
        check(&mutate(&valid(), &e))?;
    }
}

/// Layer sizes whose parameter count overflows `usize` (here to exactly 0, so a
/// wrapping count would match an empty `params`) are an error, not a huge
/// allocation or an overflow panic.
#[test]
fn layer_sizes_that_overflow_the_parameter_count_are_rejected() {
    let text = r#"{"format": "forage-policy", "version": 1,
        "arch": {"sizes": [4294967295, 4294967296], "activations": ["linear"]},
        "params": []}"#;
    let e = PolicyFile::from_json(text, Path::new(PATH)).unwrap_err();
    assert!(e.to_string().contains("arch.sizes"), "{e}");
}
