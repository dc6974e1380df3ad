use super::checkpoint::{write_arrays_atomic, BasisHeader, Header, Reader, Stored};
use super::*;
use crate::test_util::{in_pool, rosenbrock, sphere};
use std::path::Path;

/// Evaluations until f < 1e-8 (or `None` after `max_evals`).
fn evals_to_target(
    f: fn(&[f64]) -> f64,
    n: usize,
    mode: CmaMode,
    seed: u64,
    max_evals: u64,
) -> Option<u64> {
    let mut es = CmaEs::new(
        vec![0.5; n],
        0.5,
        CmaOptions {
            popsize: None,
            mode,
            seed,
        },
    )
    .unwrap();
    while es.evaluations() < max_evals {
        let pop = es.ask();
        let fit: Vec<f64> = pop.iter().map(|x| f(x)).collect();
        es.tell(&fit).unwrap();
        if es.best().1 < 1e-8 {
            return Some(es.evaluations());
        }
    }
    None
}

fn median_evals(f: fn(&[f64]) -> f64, n: usize, mode: CmaMode, seeds: u64, max_evals: u64) -> u64 {
    let mut v: Vec<u64> = (0..seeds)
        .map(|s| evals_to_target(f, n, mode, s, max_evals).unwrap_or(u64::MAX))
        .collect();
    v.sort();
    v[v.len() / 2]
}

/// Median within 1.5× of pycma's (measured here), and not suspiciously
/// better either (that would mean the test function is wrong).
fn assert_close_to_pycma(got: u64, pycma: f64, what: &str) {
    let r = got as f64 / pycma;
    eprintln!("{what}: median {got} evaluations (pycma ≈ {pycma}, ratio {r:.2})");
    assert!(
        (1.0 / 1.5..=1.5).contains(&r),
        "{what}: median {got} evaluations, pycma ≈ {pycma} (ratio {r:.2})"
    );
}

#[test]
fn default_parameters_match_the_tutorial() {
    let p = StrategyParams::new(10, 10, CmaMode::Full);
    assert_eq!(p.mu, 5);
    assert_eq!(p.weights.len(), 10);
    assert!((p.weights[..5].iter().sum::<f64>() - 1.0).abs() < 1e-15);
    assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
    assert!(p.weights[4] > 0.0 && p.weights[5] < 0.0);
    // Hand-computed for n = 10, λ = 10: w' = ln 5.5 − ln i.
    let raw: Vec<f64> = (1..=5).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
    let s: f64 = raw.iter().sum();
    let mueff = s * s / raw.iter().map(|w| w * w).sum::<f64>();
    assert!((p.mueff - mueff).abs() < 1e-12);
    assert!((p.mueff - 3.1672).abs() < 1e-3);
    assert!((p.c_sigma - (mueff + 2.0) / (mueff + 15.0)).abs() < 1e-15);
    assert!((p.c1 - 2.0 / (11.3f64.powi(2) + mueff)).abs() < 1e-15);
    let cmu = 2.0 * (mueff - 2.0 + 1.0 / mueff) / (144.0 + mueff);
    assert!((p.cmu - cmu).abs() < 1e-15);
    // Negative weights: raw ln 5.5 − ln i for i = 6..10, scaled to sum to
    // −min(1 + c₁/c_μ, 1 + 2μ⁻_eff/(μ_eff + 2), (1 − c₁ − c_μ)/(n c_μ)).
    let neg: Vec<f64> = (6..=10).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
    let ns: f64 = neg.iter().sum();
    let mueff_neg = ns * ns / neg.iter().map(|w| w * w).sum::<f64>();
    let alpha = (1.0 + p.c1 / cmu)
        .min(1.0 + 2.0 * mueff_neg / (mueff + 2.0))
        .min((1.0 - p.c1 - cmu) / (10.0 * cmu));
    assert!((p.weights[5..].iter().sum::<f64>() + alpha).abs() < 1e-12);
    assert!((p.weights[9] - alpha * neg[4] / -ns).abs() < 1e-15);
    assert_eq!(
        CmaEs::new(vec![0.0; 10], 1.0, CmaOptions::default())
            .unwrap()
            .popsize(),
        10
    );
    assert_eq!(
        CmaEs::new(
            vec![0.0; 4803],
            1.0,
            CmaOptions {
                mode: CmaMode::Sep,
                ..Default::default()
            }
        )
        .unwrap()
        .popsize(),
        4 + 25
    );
    // n = 4803, λ = 8: the lazy gap is a hundred-odd generations.
    let p = StrategyParams::new(4803, 8, CmaMode::Full);
    assert!((50..400).contains(&p.eigen_gap), "gap {}", p.eigen_gap);
    let s = StrategyParams::new(4803, 8, CmaMode::Sep);
    assert!((s.c1 / p.c1 - 4805.0 / 3.0).abs() < 1e-6);
}

#[test]
fn sphere_10_and_30_like_pycma() {
    assert_close_to_pycma(
        median_evals(sphere, 10, CmaMode::Full, 5, 20_000),
        1300.0,
        "Sphere-10",
    );
    assert_close_to_pycma(
        median_evals(sphere, 30, CmaMode::Full, 3, 50_000),
        3500.0,
        "Sphere-30",
    );
}

#[test]
fn rosenbrock_10_like_pycma() {
    assert_close_to_pycma(
        median_evals(rosenbrock, 10, CmaMode::Full, 5, 40_000),
        4300.0,
        "Rosenbrock-10",
    );
}

#[test]
fn rosenbrock_30_like_pycma() {
    assert_close_to_pycma(
        median_evals(rosenbrock, 30, CmaMode::Full, 3, 200_000),
        35_000.0,
        "Rosenbrock-30",
    );
}

#[test]
fn sep_solves_sphere_30() {
    let e = median_evals(sphere, 30, CmaMode::Sep, 3, 50_000);
    assert!(e < 50_000, "sep-CMA-ES did not reach 1e-8 on Sphere-30");
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let run = |seed| {
        let mut es = CmaEs::new(
            vec![0.5; 8],
            0.5,
            CmaOptions {
                seed,
                ..Default::default()
            },
        )
        .unwrap();
        for _ in 0..20 {
            let pop = es.ask();
            let f: Vec<f64> = pop.iter().map(|x| rosenbrock(x)).collect();
            es.tell(&f).unwrap();
        }
        es.mean().to_vec()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

fn drive(es: &mut CmaEs, gens: usize) -> Vec<Vec<f64>> {
    let mut all = Vec::new();
    for _ in 0..gens {
        let pop = es.ask();
        let f: Vec<f64> = pop.iter().map(|x| rosenbrock(x)).collect();
        es.tell(&f).unwrap();
        all.extend(pop);
    }
    all
}

fn checkpoint_resume_identical(mode: CmaMode) {
    let dir = std::env::temp_dir().join(format!("forage-cma-test-{}-{mode:?}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cma.ckpt");
    let opts = CmaOptions {
        popsize: Some(8),
        mode,
        seed: 11,
    };
    // Small n has an eigen gap of 1; at n = 200, λ = 8 it is 5, so the
    // stale B, D and the gap counter must survive the checkpoint.
    let n = 200;
    let mut a = CmaEs::new(vec![0.5; n], 0.3, opts.clone()).unwrap();
    let mut b = CmaEs::new(vec![0.5; n], 0.3, opts).unwrap();
    drive(&mut a, 7);
    drive(&mut b, 7);
    b.save(&path).unwrap();
    let mut c = CmaEs::load(&path).unwrap();
    let pa = drive(&mut a, 9);
    let pc = drive(&mut c, 9);
    assert!(pa == pc, "resumed run sampled different candidates");
    assert_eq!(a.mean(), c.mean());
    assert_eq!(a.sigma().to_bits(), c.sigma().to_bits());
    assert_eq!(a.best().1.to_bits(), c.best().1.to_bits());
    assert_eq!(a.generation(), c.generation());
    assert_eq!(a.eigen_count(), c.eigen_count());
    // No temp file left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    // The same through a basis file, and through the version-1 layout.
    let basis = dir.join("basis.cma");
    let mut b2 = b.clone();
    b2.save_with_basis(&path, Some(&basis)).unwrap();
    assert_eq!(basis.exists(), mode == CmaMode::Full);
    let mut c2 = CmaEs::load(&path).unwrap();
    assert!(drive(&mut b2, 9) == drive(&mut c2, 9));
    let v1 = dir.join("v1.cma");
    save_v1(&b, &v1);
    let mut c1 = CmaEs::load(&v1).unwrap();
    assert!(
        drive(&mut c1, 9) == pa,
        "a version-1 checkpoint resumed differently"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A checkpoint in the version-1 layout (C and B whole, inline).
fn save_v1(es: &CmaEs, path: &Path) {
    es.save(path).unwrap();
    let bytes = std::fs::read(path).unwrap();
    let end = bytes.iter().position(|&b| b == b'\n').unwrap();
    let mut h: Header = serde_json::from_slice(&bytes[..end]).unwrap();
    h.version = 1;
    let stored = es.stored(1, true);
    h.arrays = stored
        .iter()
        .map(|(k, v)| (k.to_string(), v.len()))
        .collect();
    let data: Vec<Stored> = stored.into_iter().map(|(_, v)| v).collect();
    write_arrays_atomic(path, &serde_json::to_string(&h).unwrap(), &data).unwrap();
}

#[test]
fn checkpoints_share_a_basis_file_until_it_changes() {
    let dir = std::env::temp_dir().join(format!("forage-cma-basis-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ck, basis) = (dir.join("ck.cma"), dir.join("basis.cma"));
    let opts = CmaOptions {
        popsize: Some(8),
        mode: CmaMode::Full,
        seed: 3,
    };
    // n = 200, λ = 8: an eigendecomposition every 5 generations.
    let mut es = CmaEs::new(vec![0.5; 200], 0.3, opts).unwrap();
    let sum_of = |p: &Path| {
        let (_, line) = Reader::open(p).unwrap();
        serde_json::from_slice::<BasisHeader>(&line)
            .unwrap()
            .checksum
    };
    let mut writes = 0;
    let mut last: Option<(String, u64)> = None;
    for _ in 0..12 {
        drive(&mut es, 1);
        let before = std::fs::metadata(&basis)
            .ok()
            .map(|m| m.modified().unwrap());
        es.save_with_basis(&ck, Some(&basis)).unwrap();
        let after = std::fs::metadata(&basis).unwrap().modified().unwrap();
        let now = (sum_of(&basis), es.eigen_count());
        if let Some((sum, count)) = &last {
            // Same eigenbasis ⇔ same checksum; the file is rewritten only
            // when the basis changed.
            assert_eq!(*count == now.1, *sum == now.0);
            if *count == now.1 {
                assert_eq!(before, Some(after), "unchanged basis was rewritten");
            }
        }
        if last.as_ref().is_none_or(|(_, c)| *c != now.1) {
            writes += 1;
        }
        last = Some(now);
    }
    assert!(
        writes >= 3,
        "expected several eigendecompositions, saw {writes}"
    );
    // The checkpoint is smaller than C and B whole: C's lower triangle only.
    let n = 200u64;
    let len = std::fs::metadata(&ck).unwrap().len();
    assert!(len < 8 * (n * (n + 1) / 2 + 6 * n) + 4096, "{len} bytes");
    // A stale or damaged basis is a clear error.
    let good = std::fs::read(&basis).unwrap();
    let mut other = CmaEs::new(vec![0.1; 200], 0.3, CmaOptions::default()).unwrap();
    drive(&mut other, 6);
    other
        .save_with_basis(dir.join("x.cma"), Some(&basis))
        .unwrap();
    let e = CmaEs::load(&ck).unwrap_err().to_string();
    assert!(e.contains("basis.cma") && e.contains("checksum"), "{e}");
    let mut bad = good.clone();
    let k = bad.len() - 4;
    bad[k] ^= 0x10;
    std::fs::write(&basis, &bad).unwrap();
    let e = CmaEs::load(&ck).unwrap_err().to_string();
    assert!(e.contains("checksum") || e.contains("NaN"), "{e}");
    std::fs::remove_file(&basis).unwrap();
    let e = CmaEs::load(&ck).unwrap_err().to_string();
    assert!(e.contains("basis.cma"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn checkpoint_resume_gives_identical_results_full() {
    checkpoint_resume_identical(CmaMode::Full);
}

#[test]
fn checkpoint_resume_gives_identical_results_sep() {
    checkpoint_resume_identical(CmaMode::Sep);
}

#[test]
fn bad_checkpoints_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("forage-cma-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cma.ckpt");
    let mut es = CmaEs::new(vec![0.5; 5], 0.3, CmaOptions::default()).unwrap();
    drive(&mut es, 2);
    es.save(&path).unwrap();
    let good = std::fs::read(&path).unwrap();
    let err_of = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        CmaEs::load(&path).unwrap_err().to_string()
    };
    let e = err_of(&good[..good.len() - 3]);
    assert!(e.contains("cma.ckpt") && e.contains("truncated"), "{e}");
    let mut longer = good.clone();
    longer.extend_from_slice(&[0; 8]);
    assert!(err_of(&longer).contains("trailing"));
    let text = String::from_utf8_lossy(&good).into_owned();
    let hdr_end = good.iter().position(|&b| b == b'\n').unwrap();
    let hdr = &text[..hdr_end];
    let swap = |from: &str, to: &str| {
        let mut v = hdr.replace(from, to).into_bytes();
        v.extend_from_slice(&good[hdr_end..]);
        v
    };
    assert!(err_of(&swap("\"version\":2", "\"version\":7")).contains("version 7"));
    assert!(err_of(&swap("\"n\":5", "\"n\":6")).contains("do not match"));
    assert!(err_of(b"garbage").contains("no header"));
    let e = CmaEs::load(dir.join("missing")).unwrap_err().to_string();
    assert!(e.contains("missing"), "{e}");
    // Save mid-generation is refused; tell needs ask and the right length.
    let _ = es.ask();
    assert!(es.save(&path).is_err());
    assert!(es.tell(&[1.0]).is_err());
    let mut fresh = CmaEs::new(vec![0.5; 5], 0.3, CmaOptions::default()).unwrap();
    assert!(fresh.tell(&vec![0.0; fresh.popsize()]).is_err());
    assert!(CmaEs::new(vec![], 1.0, CmaOptions::default()).is_err());
    assert!(CmaEs::new(vec![0.0], -1.0, CmaOptions::default()).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let run = |threads| {
        in_pool(threads, || {
            // n > ROW_BLOCK so the parallel loops really split.
            let mut es = CmaEs::new(
                vec![0.5; 600],
                0.3,
                CmaOptions {
                    popsize: Some(8),
                    ..Default::default()
                },
            )
            .unwrap();
            drive(&mut es, 3);
            (es.mean().to_vec(), es.sigma())
        })
    };
    assert_eq!(run(1), run(2));
}
