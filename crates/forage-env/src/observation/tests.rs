use super::*;

/// A scenario of two numbers, to test the table machinery alone.
struct Toy {
    a: f64,
    b: f64,
}

const TOY: &[ObsTerm<Toy>] = &[
    ObsTerm {
        name: "a",
        unit: "m",
        doc: "the first number",
        how: "a",
        bounds: |_| (0.0, 2.0),
        compute: |t| t.a,
    },
    ObsTerm {
        name: "b_half",
        unit: "1",
        doc: "half the second",
        how: "b / 2",
        bounds: |t| (-t.b.abs(), 1.0 / 3.0),
        compute: |t| t.b / 2.0,
    },
];

#[test]
fn observe_bounds_and_names_follow_the_table() {
    let t = Toy { a: 1.5, b: -3.0 };
    let mut obs = [0.0; 2];
    observe(TOY, &t, &mut obs);
    assert_eq!(obs, [1.5, -1.5]);
    assert_eq!(bounds(TOY, &t), (vec![0.0, -3.0], vec![2.0, 1.0 / 3.0]));
    assert_eq!(names(TOY), ["a", "b_half"]);
    const B: usize = index_of(TOY, "b_half");
    assert_eq!(B, 1);
    assert_eq!(record(TOY), serde_json::json!(["a", "b_half"]));
}

#[test]
fn markdown_has_one_row_per_term() {
    let md = markdown(TOY, &Toy { a: 0.0, b: 1.0 });
    let rows: Vec<&str> = md.lines().collect();
    assert_eq!(rows.len(), 2 + TOY.len(), "{md}");
    assert_eq!(
        rows[3],
        "| 1 | `b_half` | `obs_b_half` | 1 | [-1, 0.3333] | half the second | b / 2 |"
    );
}

fn policy(observation: Option<serde_json::Value>) -> PolicyFile {
    let m = crate::policy::Mlp::new(&[2, 3]);
    let meta = match observation {
        Some(o) => serde_json::json!({ "algorithm": "test", POLICY_KEY: o }),
        None => serde_json::json!({ "algorithm": "test" }),
    };
    PolicyFile::new(&m, None, meta)
}

#[test]
fn a_policy_on_other_terms_is_refused_by_name() {
    check_policy(&policy(Some(record(TOY))), TOY).unwrap();
    let e = check_policy(&policy(Some(serde_json::json!(["a", "b"]))), TOY)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("[a, b]") && e.contains("[a, b_half]") && e.contains("entry 1"),
        "{e}"
    );
    // A record that is not a list of names says so.
    let e = check_policy(&policy(Some(serde_json::json!("a"))), TOY).unwrap_err();
    assert!(e.to_string().contains("metadata.observation"), "{e}");
    let e = check_policy(&policy(Some(serde_json::json!(["a", 2]))), TOY).unwrap_err();
    assert!(e.to_string().contains("metadata.observation[1]"), "{e}");
}

#[test]
fn a_policy_without_the_record_reads_as_the_legacy_terms() {
    let old = policy(None);
    assert_eq!(policy_terms(&old).unwrap(), LEGACY_TERMS);
    // ... so it does not fit a scenario observing anything else.
    assert!(check_policy(&old, TOY).is_err());
}
