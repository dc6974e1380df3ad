//! Every strategy on the [`AskTell`] interface solves small test functions,
//! resumes exactly from its state file and ignores the thread count.

use crate::cmaes::{CmaEs, CmaMode, CmaOptions};
use crate::openai_es::{OpenAiEs, OpenAiEsOptions, OpenAiEsParams};
use crate::pgpe::{Pgpe, PgpeOptions, PgpeParams};
use crate::snes::{Snes, SnesOptions, SnesParams};
use crate::strategy::AskTell;
use crate::test_util::{in_pool, rosenbrock, sphere};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Runs `gens` generations on `f` plus Gaussian noise of standard deviation
/// `noise` (0 = none); returns the noiseless f at the final mean.
fn solve<S: AskTell>(s: &mut S, f: fn(&[f64]) -> f64, gens: usize, noise: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..gens {
        let pop = s.ask();
        let fit: Vec<f64> = pop
            .iter()
            .map(|x| {
                let z: f64 = StandardNormal.sample(&mut rng);
                f(x) + noise * z
            })
            .collect();
        s.tell(&fit).unwrap();
    }
    f(s.mean())
}

fn es(popsize: usize, sigma: f64, lr: f64, wd: f64, seed: u64) -> OpenAiEsOptions {
    OpenAiEsOptions {
        popsize,
        sigma,
        seed,
        params: OpenAiEsParams {
            learning_rate: lr,
            weight_decay: wd,
        },
    }
}

fn pgpe(popsize: usize, stdev: f64, vmax: f64, seed: u64) -> PgpeOptions {
    PgpeOptions {
        popsize,
        stdev_init: stdev,
        seed,
        params: PgpeParams {
            max_speed: vmax,
            ..PgpeParams::default()
        },
    }
}

fn snes(popsize: Option<usize>, sigma: f64, seed: u64) -> SnesOptions {
    SnesOptions {
        popsize,
        sigma_init: sigma,
        seed,
        params: SnesParams::default(),
    }
}

fn sep(popsize: Option<usize>, seed: u64) -> CmaOptions {
    CmaOptions {
        popsize,
        mode: CmaMode::Sep,
        seed,
    }
}

#[test]
fn every_strategy_solves_the_sphere() {
    let x0 = vec![1.0; 20];
    let f0 = sphere(&x0);
    for seed in 1..=3 {
        let mut a = OpenAiEs::new(x0.clone(), es(40, 0.05, 0.05, 0.0, seed)).unwrap();
        let fa = solve(&mut a, sphere, 300, 0.0);
        assert!(fa < 1e-2 * f0, "OpenAI-ES seed {seed}: {fa}");
        let mut p = Pgpe::new(x0.clone(), pgpe(40, 0.1, 0.2, seed)).unwrap();
        let fp = solve(&mut p, sphere, 300, 0.0);
        assert!(fp < 1e-2 * f0, "PGPE seed {seed}: {fp}");
        let mut c = CmaEs::new(x0.clone(), 0.3, sep(None, seed)).unwrap();
        let fc = solve(&mut c, sphere, 300, 0.0);
        assert!(fc < 1e-6 * f0, "sep-CMA-ES seed {seed}: {fc}");
        let mut n = Snes::new(x0.clone(), snes(None, 0.3, seed)).unwrap();
        let fn_ = solve(&mut n, sphere, 300, 0.0);
        assert!(fn_ < 1e-6 * f0, "SNES seed {seed}: {fn_}");
    }
}

#[test]
fn every_strategy_goes_down_rosenbrocks_valley() {
    // From the origin (f = 9) toward (1, …, 1); weight decay off, since it
    // pulls toward 0.
    let x0 = vec![0.0; 10];
    for seed in 1..=3 {
        let mut a = OpenAiEs::new(x0.clone(), es(40, 0.02, 0.01, 0.0, seed)).unwrap();
        let fa = solve(&mut a, rosenbrock, 1500, 0.0);
        assert!(fa < 1.0, "OpenAI-ES seed {seed}: {fa}");
        let mut p = Pgpe::new(x0.clone(), pgpe(40, 0.05, 0.02, seed)).unwrap();
        let fp = solve(&mut p, rosenbrock, 1500, 0.0);
        assert!(fp < 1.0, "PGPE seed {seed}: {fp}");
        let mut c = CmaEs::new(x0.clone(), 0.3, sep(None, seed)).unwrap();
        let fc = solve(&mut c, rosenbrock, 1500, 0.0);
        // A diagonal model learns the curved valley slowly: the same bar.
        assert!(fc < 1.0, "sep-CMA-ES seed {seed}: {fc}");
        // SNES has no covariance at all, only step sizes (Schaul et al.
        // 2011 show it slow on non-separable functions): at its default
        // λ = 10 it is near f = 4.5-5 after 1,500 generations; λ = 30 and
        // 5,000 generations take it below the same bar.
        let mut n = Snes::new(x0.clone(), snes(Some(30), 0.3, seed)).unwrap();
        let fn_ = solve(&mut n, rosenbrock, 5000, 0.0);
        assert!(fn_ < 1.0, "SNES seed {seed}: {fn_}");
    }
}

#[test]
fn every_strategy_solves_a_noisy_sphere() {
    // Noise of standard deviation 1 against f(x0) = 20: near the optimum the
    // ranking is almost pure noise, so only the average direction helps.
    let x0 = vec![1.0; 20];
    let f0 = sphere(&x0);
    for seed in 1..=3 {
        let mut a = OpenAiEs::new(x0.clone(), es(100, 0.1, 0.03, 0.0, seed)).unwrap();
        let fa = solve(&mut a, sphere, 300, 1.0);
        assert!(fa < 0.1 * f0, "OpenAI-ES seed {seed}: {fa}");
        let mut p = Pgpe::new(x0.clone(), pgpe(100, 0.1, 0.1, seed)).unwrap();
        let fp = solve(&mut p, sphere, 300, 1.0);
        assert!(fp < 0.1 * f0, "PGPE seed {seed}: {fp}");
        let mut c = CmaEs::new(x0.clone(), 0.3, sep(Some(100), seed)).unwrap();
        let fc = solve(&mut c, sphere, 300, 1.0);
        assert!(fc < 0.1 * f0, "sep-CMA-ES seed {seed}: {fc}");
        let mut n = Snes::new(x0.clone(), snes(Some(100), 0.3, seed)).unwrap();
        let fn_ = solve(&mut n, sphere, 300, 1.0);
        assert!(fn_ < 0.1 * f0, "SNES seed {seed}: {fn_}");
    }
}

/// `gens` generations on the sphere, returning the candidates of each.
fn drive<S: AskTell>(s: &mut S, gens: usize) -> Vec<Vec<Vec<f64>>> {
    (0..gens)
        .map(|_| {
            let pop = s.ask();
            let fit: Vec<f64> = pop.iter().map(|x| sphere(x)).collect();
            s.tell(&fit).unwrap();
            pop
        })
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn state_files_resume_bit_identically() {
    let dir = std::env::temp_dir().join(format!("forage-es-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let x0: Vec<f64> = (0..30).map(|i| (i as f64 * 0.37).sin()).collect();
    // OpenAI-ES: 4 generations, saved, loaded, 4 more = 8 in a row.
    let mut a = OpenAiEs::new(x0.clone(), es(10, 0.1, 0.05, 0.005, 4)).unwrap();
    let mut b = a.clone();
    let pa = drive(&mut a, 8);
    drive(&mut b, 4);
    let path = dir.join("es.json");
    b.save(&path).unwrap();
    let mut c = OpenAiEs::load(&path).unwrap();
    assert_eq!(drive(&mut c, 4), pa[4..]);
    assert_eq!(bits(c.mean()), bits(a.mean()));
    assert_eq!(c.best().1.to_bits(), a.best().1.to_bits());
    // PGPE likewise, σ included.
    let mut a = Pgpe::new(x0.clone(), pgpe(10, 0.1, 0.3, 4)).unwrap();
    let mut b = a.clone();
    let pa = drive(&mut a, 8);
    drive(&mut b, 4);
    let path = dir.join("pgpe.json");
    b.save(&path).unwrap();
    let mut c = Pgpe::load(&path).unwrap();
    assert_eq!(drive(&mut c, 4), pa[4..]);
    assert_eq!(bits(c.mean()), bits(a.mean()));
    assert_eq!(bits(c.stdev()), bits(a.stdev()));
    // SNES likewise.
    let mut a = Snes::new(x0.clone(), snes(Some(7), 0.1, 4)).unwrap();
    let mut b = a.clone();
    let pa = drive(&mut a, 8);
    drive(&mut b, 4);
    let spath = dir.join("snes.json");
    b.save(&spath).unwrap();
    let mut c = Snes::load(&spath).unwrap();
    assert_eq!(drive(&mut c, 4), pa[4..]);
    assert_eq!(bits(c.mean()), bits(a.mean()));
    assert_eq!(bits(c.stdev()), bits(a.stdev()));
    assert!(Snes::load(&path).is_err(), "a PGPE file is not SNES's");
    // A file of the other strategy, a truncated one and a missing one are
    // errors naming the file.
    let e = OpenAiEs::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("pgpe.json") && e.contains("forage-openai-es-state"),
        "{e}"
    );
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() / 2]).unwrap();
    let e = Pgpe::load(&path).unwrap_err().to_string();
    assert!(e.contains("pgpe.json"), "{e}");
    let e = Pgpe::load(dir.join("none.json")).unwrap_err().to_string();
    assert!(e.contains("none.json"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let x0 = vec![0.5; 500];
    let run = |threads: usize| {
        in_pool(threads, || {
            let mut a = OpenAiEs::new(x0.clone(), es(16, 0.1, 0.05, 0.005, 2)).unwrap();
            let mut p = Pgpe::new(x0.clone(), pgpe(16, 0.1, 0.3, 2)).unwrap();
            let mut n = Snes::new(x0.clone(), snes(Some(9), 0.1, 2)).unwrap();
            drive(&mut a, 5);
            drive(&mut p, 5);
            drive(&mut n, 5);
            (
                bits(a.mean()),
                bits(p.mean()),
                bits(p.stdev()),
                bits(n.mean()),
                bits(n.stdev()),
            )
        })
    };
    assert_eq!(run(1), run(4));
}

#[test]
fn mirrored_pairs_and_seeds_rebuild_the_candidates() {
    // Seed sharing: a worker holding only θ, σ and the seeds rebuilds the
    // population exactly.
    let x0 = vec![0.25; 40];
    let mut a = OpenAiEs::new(x0.clone(), es(6, 0.1, 0.05, 0.0, 8)).unwrap();
    drive(&mut a, 2);
    let pop = a.ask();
    let theta = a.mean().to_vec();
    for (k, s) in a.perturbation_seeds().iter().enumerate() {
        let e = crate::strategy::noise(*s, 40);
        let plus: Vec<f64> = theta.iter().zip(&e).map(|(t, x)| t + 0.1 * x).collect();
        let minus: Vec<f64> = theta.iter().zip(&e).map(|(t, x)| t - 0.1 * x).collect();
        assert_eq!(pop[2 * k], plus);
        assert_eq!(pop[2 * k + 1], minus);
    }
    // Bad arguments are refused with the reason.
    let e = OpenAiEs::new(x0.clone(), es(5, 0.1, 0.05, 0.0, 1)).unwrap_err();
    assert!(e.to_string().contains("even"), "{e}");
    let e = Pgpe::new(x0.clone(), pgpe(4, -1.0, 0.1, 1)).unwrap_err();
    assert!(e.to_string().contains("stdev_init"), "{e}");
    let e = Pgpe::new(x0, pgpe(4, 0.1, 0.1, 1))
        .unwrap()
        .tell(&[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("population of 4"), "{e}");
}

/// State files written before issue #32 (each strategy's own writer): the
/// same layout, read by the one serde path.
#[test]
fn state_files_of_the_old_writers_still_load() {
    let dir = std::env::temp_dir().join(format!("forage-old-state-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    let es = serde_json::json!({
        "format": "forage-openai-es-state",
        "options": {"popsize": 4, "sigma": 0.1, "learning_rate": 0.05, "weight_decay": 0.005, "seed": 7},
        "generation": 3,
        "theta": b(&[0.5, -0.25]),
        "adam_m": b(&[0.01, 0.02]),
        "adam_v": b(&[0.001, 0.002]),
        "adam_t": 3,
        "best_x": b(&[0.4, -0.2]),
        "best_f": f64::INFINITY.to_bits(),
    });
    let path = dir.join("es.json");
    std::fs::write(&path, es.to_string()).unwrap();
    let e = OpenAiEs::load(&path).unwrap();
    assert_eq!(e.mean(), &[0.5, -0.25]);
    assert_eq!(e.options().params.learning_rate, 0.05);
    assert_eq!((e.generation(), e.best().1), (3, f64::INFINITY));
    e.save(&path).unwrap();
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(again, es, "written back field for field");
    let pgpe = serde_json::json!({
        "format": "forage-pgpe-state",
        "options": {"popsize": 4, "stdev_init": 0.1, "max_speed": 0.7, "center_lr": null,
                    "momentum": 0.9, "stdev_lr": 0.1, "stdev_max_change": 0.2, "seed": 7},
        "generation": 2,
        "mu": b(&[0.5, -0.25]),
        "stdev": b(&[0.1, 0.2]),
        "velocity": b(&[0.0, 0.01]),
        "best_x": b(&[0.4, -0.2]),
        "best_f": 1.5f64.to_bits(),
    });
    let path = dir.join("pgpe.json");
    std::fs::write(&path, pgpe.to_string()).unwrap();
    let p = Pgpe::load(&path).unwrap();
    assert_eq!(p.stdev(), &[0.1, 0.2]);
    assert_eq!(p.best().1, 1.5);
    p.save(&path).unwrap();
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(again, pgpe, "written back field for field");
    let _ = std::fs::remove_dir_all(&dir);
}

/// SNES (issue #32) learns a policy on the toy task: a 2-8-1 network steering
/// a point to a target, scored on whole episodes like `forage train` scores
/// the formation policy.
#[test]
fn snes_learns_the_point_target_policy() {
    use crate::rollout::{evaluate, mean_returns};
    use crate::toy::PointTarget;
    use forage_policy::Mlp;
    let mut net = Mlp::new(&[2, 8, 1]);
    net.init(3);
    let mut s = Snes::new(net.flat().to_vec(), snes(None, 0.1, 5)).unwrap();
    assert_eq!(
        s.popsize(),
        4 + (3.0 * (net.n_params() as f64).ln()) as usize
    );
    let held_out: Vec<u64> = (1000..1020).collect();
    let score = |x: &[f64]| {
        let r = evaluate(|| PointTarget::new(40), &net, None, &[x], &held_out, 1000);
        let success = r[0].iter().filter(|e| e.done).count();
        (mean_returns(&r)[0], success)
    };
    let (before, _) = score(s.mean());
    for g in 0..60u64 {
        let pop = s.ask();
        let seeds: Vec<u64> = (0..4).map(|e| g * 4 + e).collect();
        let r = evaluate(|| PointTarget::new(40), &net, None, &pop, &seeds, 1000);
        let f: Vec<f64> = mean_returns(&r).iter().map(|x| -x).collect();
        s.tell(&f).unwrap();
    }
    let (after, success) = score(s.mean());
    assert!(
        after > before + 1.0,
        "mean return {before:.2} -> {after:.2}"
    );
    assert!(
        success >= 15,
        "{success} of 20 held-out episodes reach the target"
    );
}
