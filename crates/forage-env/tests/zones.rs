//! The paper's three LiDAR zones, from synthetic scans and from a world scan.
use forage_env::sim::{Pose, World, WorldConfig};
use forage_env::swarm::zones;

const TOL: f64 = 1e-4; // m; rapier is f32

fn quiet() -> WorldConfig {
    let mut c = WorldConfig::default();
    c.noise.lidar.enabled = false;
    c.noise.actuator.enabled = false;
    c
}

fn scan_of(w: &mut World, r: forage_env::sim::RobotId) -> [f64; 13] {
    let mut s = [f64::NAN; 13];
    w.scan(r, &mut s);
    s
}

#[test]
fn zone_values_are_minima_of_their_beams() {
    let s: Vec<f64> = (0..13).map(|i| 4.0 - 0.1 * ((i * 7) % 13) as f64).collect();
    let z = zones(&s);
    let min = |a: usize, b: usize| s[a..=b].iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(z.left, min(0, 3));
    assert_eq!(z.front, min(4, 8));
    assert_eq!(z.right, min(9, 12));
    // One close reading in each zone moves only that zone.
    for (beam, which) in [(2, 0), (6, 1), (11, 2)] {
        let mut t = vec![4.0; 13];
        t[beam] = 0.3;
        let z = zones(&t);
        let got = [z.left, z.front, z.right];
        for (k, &g) in got.iter().enumerate() {
            assert_eq!(g, if k == which { 0.3 } else { 4.0 }, "beam {beam}");
        }
    }
}

#[test]
fn zones_from_world_scan() {
    let cfg = quiet();
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    w.add_box(Pose::new(0.7, 0.0, 0.0), 0.2, 1.0);
    let s = scan_of(&mut w, r);
    let z = zones(&s);
    assert!((z.front - 0.6).abs() < TOL, "{z:?}");
    assert!(
        (z.left - 2.5).abs() < TOL && (z.right - 2.5).abs() < TOL,
        "{z:?}"
    );
}
