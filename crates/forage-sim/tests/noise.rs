//! Noise statistics match the models; noise off is exact.
mod common;
use forage_sim::noise::{lidar_reading, noisy_wheels, wheel_bias, SimRng};
use forage_sim::{LidarNoiseConfig, PhysicsEngine, Pose, World, WorldConfig};
use rand::SeedableRng;

const N: usize = 200_000;

/// Mean of the exponential truncated to [0, z]: 1/λ − z·e^{−λz}/(1 − e^{−λz}).
fn short_mean(lambda: f64, z: f64) -> f64 {
    1.0 / lambda - z * (-lambda * z).exp() / (1.0 - (-lambda * z).exp())
}

#[test]
fn lidar_mixture_statistics() {
    let cfg = LidarNoiseConfig::default();
    let (z_true, zmax) = (2.0, 4.0);
    let mut rng = SimRng::seed_from_u64(7);
    let xs: Vec<f64> = (0..N)
        .map(|_| lidar_reading(&cfg, z_true, zmax, &mut rng))
        .collect();
    assert!(xs.iter().all(|&x| (0.0..=zmax).contains(&x)));

    // Overall mean equals the mixture's analytic mean.
    let mean = xs.iter().sum::<f64>() / N as f64;
    let want = cfg.z_hit * z_true
        + cfg.z_short * short_mean(cfg.lambda_short, z_true)
        + cfg.z_max * zmax
        + cfg.z_rand * zmax / 2.0;
    // Std of the mean ≲ 0.5 m / √N ≈ 1.1 mm; allow 5 mm.
    assert!((mean - want).abs() < 5e-3, "mean {mean} vs model {want}");

    // Max-range dropouts: fraction z_max (binomial σ ≈ 0.0004).
    let f_max = xs.iter().filter(|&&x| x == zmax).count() as f64 / N as f64;
    assert!(
        (f_max - cfg.z_max).abs() < 0.002,
        "dropouts {f_max} vs {}",
        cfg.z_max
    );

    // The hit component: readings near the true range have the model's spread.
    let sigma = cfg.sigma_hit + cfg.sigma_hit_rel * z_true;
    let near: Vec<f64> = xs
        .iter()
        .copied()
        .filter(|x| (x - z_true).abs() < 4.0 * sigma)
        .collect();
    let m = near.iter().sum::<f64>() / near.len() as f64;
    let sd = (near.iter().map(|x| (x - m).powi(2)).sum::<f64>() / near.len() as f64).sqrt();
    assert!((m - z_true).abs() < 5e-4, "hit mean {m}");
    // A ±4σ window holds 99.99 % of a Gaussian; its sd is 0.9989σ. Allow 3 %.
    assert!((sd / sigma - 1.0).abs() < 0.03, "hit sd {sd} vs σ {sigma}");
    let f_near = near.len() as f64 / N as f64;
    assert!((f_near - cfg.z_hit).abs() < 0.01, "hit fraction {f_near}");

    // Short readings (below the hit window) are about z_short + the z_rand share.
    let f_short = xs.iter().filter(|&&x| x < z_true - 4.0 * sigma).count() as f64 / N as f64;
    let want_short = cfg.z_short + cfg.z_rand * (z_true - 4.0 * sigma) / zmax;
    assert!(
        (f_short - want_short).abs() < 0.003,
        "short {f_short} vs {want_short}"
    );
}

fn world_scans_follow_the_model_and_noise_off_is_exact(e: PhysicsEngine) {
    let mut cfg = common::on(e);
    cfg.noise.actuator.enabled = false;
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    w.reseed(3);
    let mut exact = [0.0; 13];
    w.scan_exact(r, &mut exact);
    let mut s = [0.0; 13];
    let n = 20_000;
    let mut sum6 = 0.0;
    let mut differs = 0;
    for _ in 0..n {
        w.scan(r, &mut s);
        sum6 += s[6];
        differs += s.iter().zip(&exact).filter(|(a, b)| a != b).count();
    }
    assert!(differs > n * 12, "noise on: almost every reading differs");
    let ln = &cfg.noise.lidar;
    let z = exact[6];
    let want = ln.z_hit * z
        + ln.z_short * short_mean(ln.lambda_short, z)
        + ln.z_max * 4.0
        + ln.z_rand * 2.0;
    let mean = sum6 / n as f64;
    assert!((mean - want).abs() < 0.02, "beam 6 mean {mean} vs {want}");

    let mut quiet = World::new(&common::quiet_on(e));
    let r = quiet.add_robot(Pose::new(0.0, 0.0, 0.0));
    quiet.reseed(3);
    for _ in 0..100 {
        quiet.scan(r, &mut s);
        assert_eq!(s, exact, "noise off must give the exact distances");
    }
}

#[test]
fn wheel_noise_statistics() {
    let mut cfg = WorldConfig::default().noise.actuator;
    let mut rng = SimRng::seed_from_u64(11);
    // Per-episode bias: N(0, wheel_bias_std) per wheel.
    let bs: Vec<f64> = (0..N / 2)
        .flat_map(|_| {
            let b = wheel_bias(&cfg, &mut rng);
            [b.0, b.1]
        })
        .collect();
    let m = bs.iter().sum::<f64>() / bs.len() as f64;
    let sd = (bs.iter().map(|b| (b - m).powi(2)).sum::<f64>() / bs.len() as f64).sqrt();
    assert!(m.abs() < 3e-4, "bias mean {m}");
    assert!((sd / cfg.wheel_bias_std - 1.0).abs() < 0.02, "bias sd {sd}");

    // Per-step: mean cmd·(1+bias), sd |cmd·(1+bias)|·wheel_noise_std.
    let (cmd, bias) = ((0.2, -0.1), (0.03, -0.02));
    let xs: Vec<(f64, f64)> = (0..N)
        .map(|_| noisy_wheels(&cfg, cmd, bias, &mut rng))
        .collect();
    for (k, (c, b)) in [(cmd.0, bias.0), (cmd.1, bias.1)].into_iter().enumerate() {
        let v: Vec<f64> = xs.iter().map(|p| if k == 0 { p.0 } else { p.1 }).collect();
        let m = v.iter().sum::<f64>() / N as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / N as f64).sqrt();
        let want_sd = (c * (1.0 + b)).abs() * cfg.wheel_noise_std;
        assert!((m - c * (1.0 + b)).abs() < 1e-4, "wheel {k} mean {m}");
        assert!(
            (sd / want_sd - 1.0).abs() < 0.02,
            "wheel {k} sd {sd} vs {want_sd}"
        );
    }
    cfg.enabled = false;
    assert_eq!(noisy_wheels(&cfg, cmd, bias, &mut rng), cmd);
    assert_eq!(wheel_bias(&cfg, &mut rng), (0.0, 0.0));
}

fn actuator_noise_perturbs_motion_only_when_on(e: PhysicsEngine) {
    let run = |on: bool, seed: u64| {
        let mut cfg = common::quiet_on(e);
        cfg.noise.actuator.enabled = on;
        let mut w = World::new(&cfg);
        let r = w.add_robot(Pose::new(-1.0, 0.0, 0.0));
        w.reseed(seed);
        w.set_wheel_speeds(r, 0.2, 0.2);
        for _ in 0..300 {
            w.step();
        }
        w.robot_pose(r)
    };
    let off = run(false, 1);
    assert_eq!(off, run(false, 2), "noise off: the seed must not matter");
    assert!(
        off.y.abs() < 1e-5 && off.theta.abs() < 1e-5,
        "noise off drives straight: {off:?}"
    );
    let on = run(true, 1);
    assert!(
        (on.theta - off.theta).abs() > 1e-4,
        "bias should curve the path: {on:?}"
    );
}

on_both_engines!(
    world_scans_follow_the_model_and_noise_off_is_exact,
    actuator_noise_perturbs_motion_only_when_on,
);
