//! Property tests of the scenario TOML loader (issue #22): arbitrary and mutated
//! text never panics, every rejected text gets an error naming the file, and an
//! accepted config builds a world and writes back to TOML that reads back the same.
use forage_env::config::Config;
use proptest::prelude::*;

const PAPER: &str = include_str!("../../../configs/paper.toml");
/// Beside `configs/paper.toml`, so its `platform = "platforms/paper.toml"` loads.
const ORIGIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/mutated.toml");
/// The platform file it names, mutated on its own below.
const PLATFORM: &str = include_str!("../../../configs/platforms/paper.toml");

/// Values a mutation puts where a value was.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "0.0",
    "-0.0",
    "1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "\"x\"",
    "true",
    "[]",
    "[1.0]",
    "{}",
    "18446744073709551616",
    "-9223372036854775809",
    "3",
    "100000",
    "0.5",
    "[-1e9, 1e9]",
    "\"\"",
    "\"rules/none.fll\"",
];

/// Edits of the text, line by line: 0 = replace the value of line k, 1 = delete
/// line k, 2 = duplicate line k, 3 = insert an unknown key or a table header.
fn edits() -> impl Strategy<Value = Vec<(usize, u8, usize)>> {
    prop::collection::vec((0..200usize, 0..4u8, 0..VALUES.len()), 1..6)
}

fn mutate(edits: &[(usize, u8, usize)]) -> String {
    mutate_text(PAPER, edits)
}

fn mutate_text(text: &str, edits: &[(usize, u8, usize)]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for &(k, kind, v) in edits {
        let k = k % lines.len();
        match kind {
            0 => {
                if let Some((key, _)) = lines[k].split_once('=') {
                    lines[k] = format!("{key}= {}", VALUES[v]);
                }
            }
            1 => {
                lines.remove(k);
            }
            2 => {
                let l = lines[k].clone();
                lines.insert(k, l);
            }
            _ => lines.insert(
                k,
                if v % 2 == 0 {
                    format!("bogus_{v} = {}", VALUES[v])
                } else {
                    "[world.nothing]".to_string()
                },
            ),
        }
    }
    lines.join("\n")
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match Config::from_toml_str(text, ORIGIN) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with(ORIGIN),
                "error does not name the file: {msg}"
            );
            prop_assert!(msg.len() > ORIGIN.len() + 2, "no message: {msg}");
        }
        Ok(cfg) => {
            // Accepted means usable: the world builds, and the TOML round trip holds.
            prop_assert!(forage_env::sim::World::try_new(&cfg.world).is_ok());
            let again = Config::from_toml_str(&cfg.to_toml(), "written.toml")
                .map_err(|e| TestCaseError::fail(format!("{e}\n{}", cfg.to_toml())))?;
            prop_assert_eq!(again, cfg);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        check(&text)?;
    }

    #[test]
    fn toml_like_text_never_panics(text in "(\\[(world|swarm|task)(\\.[a-z]+)?\\]\n|[a-z_]{1,12} = (-?[0-9.e]{1,6}|nan|inf|\"[a-z/.]{0,8}\"|true|\\[\\])\n){0,12}") {
        check(&text)?;
    }

    #[test]
    fn mutated_paper_config_never_panics(e in edits()) {
        check(&mutate(&e))?;
    }

    #[test]
    fn mutated_platform_file_never_panics(e in edits()) {
        // A platform file's text on its own: parsed, then checked in the paper's world.
        let text = mutate_text(PLATFORM, &e);
        match forage_env::sim::PlatformConfig::from_toml_str(&text, "platform.toml") {
            Err(err) => prop_assert!(err.to_string().starts_with("platform.toml"), "{err}"),
            Ok(p) => {
                let mut w = forage_env::sim::WorldConfig::default();
                w.set_platform(p);
                if w.validate().is_ok() {
                    prop_assert!(forage_env::sim::World::try_new(&w).is_ok());
                }
            }
        }
    }
}
