//! A run split between ranks (issue #20) ships the one-process run's bytes:
//! `LocalTeam` stands in for MPI ranks (threads of this process), so the
//! splitting, gathering and rank-0-only writing are tested without MPI.
//! (`scripts/mpi-test.sh` runs the same under `mpirun` with `--features mpi`.)
mod common;
use common::{strip_wall, tiny_options};
use std::path::Path;

use forage::config::Config;
use forage::train::sessions::{train_sessions, train_sessions_on};
use forage::train::team::{LocalTeam, Team};
use forage::train::{train, train_on, TrainOptions};

fn tiny() -> (Config, TrainOptions) {
    let (c, o) = tiny_options(TrainOptions::default());
    let o = TrainOptions {
        iterations: 4,
        seed: 11,
        // 5 candidates × 2 episodes = 10 jobs: 2 and 3 ranks get unequal shares.
        popsize: 5,
        validate_episodes: 3,
        ..o
    };
    (c, o)
}

/// `f` on every rank of a `size`-rank [`LocalTeam`], one thread each; every
/// rank's result (a panic is an `Err`).
fn on_ranks<T: Send>(
    size: usize,
    f: impl Fn(&dyn Team) -> T + Sync,
) -> Vec<std::thread::Result<T>> {
    let teams = LocalTeam::new(size);
    std::thread::scope(|s| {
        let hs: Vec<_> = teams.iter().map(|t| s.spawn(|| f(t))).collect();
        hs.into_iter().map(|h| h.join()).collect()
    })
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The files a finished run folder ships, and whose bytes must not depend on
/// the number of ranks (log.csv has the wall time, so it is compared by rows).
const SHIPPED: [&str; 5] = [
    "best.json",
    "mean.json",
    "finalists.csv",
    "config.toml",
    "train.json",
];

#[test]
fn two_and_three_ranks_ship_the_one_process_bytes_and_resume_on_one() {
    let tmp = std::env::temp_dir().join(format!("forage-team-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (c, o) = tiny();
    let solo = tmp.join("solo");
    let log1 = train(&c, &o, &solo, false, &mut |_: &_, _| {}).unwrap();
    assert_eq!(log1.len(), 4);
    for p in [2, 3] {
        let dir = tmp.join(format!("p{p}"));
        let logs = on_ranks(p, |t| {
            train_on(t, &c, &o, &dir, false, &mut |_: &_, _| {}).unwrap()
        });
        for (r, l) in logs.into_iter().enumerate() {
            // Every rank holds the same run, not only rank 0.
            assert_eq!(
                strip_wall(&l.unwrap()),
                strip_wall(&log1),
                "P = {p}, rank {r}"
            );
        }
        for f in SHIPPED {
            assert!(
                read(&solo.join(f)) == read(&dir.join(f)),
                "P = {p}: {f} differs"
            );
        }
    }
    // Killed after iteration 2 on 3 ranks (every rank at the same point, after
    // rank 0 wrote the checkpoint), resumed on one process: the same bytes.
    let cut = tmp.join("cut");
    let killed = on_ranks(3, |t| {
        train_on(t, &c, &o, &cut, false, &mut |_: &_, it| {
            assert!(it < 2, "killed after iteration {it}");
        })
    });
    assert!(killed.iter().all(|r| r.is_err()), "every rank was killed");
    let resumed = train(&c, &o, &cut, true, &mut |_: &_, _| {}).unwrap();
    assert_eq!(strip_wall(&resumed), strip_wall(&log1));
    for f in SHIPPED {
        assert!(
            read(&solo.join(f)) == read(&cut.join(f)),
            "resumed: {f} differs"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn sessions_on_two_ranks_select_the_one_process_winner() {
    let tmp = std::env::temp_dir().join(format!("forage-team-sessions-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (c, mut o) = tiny();
    o.iterations = 2;
    let (solo, two) = (tmp.join("solo"), tmp.join("two"));
    let want = train_sessions(&c, &o, 2, &solo, false, &mut |_: &_, _| {}).unwrap();
    let got = on_ranks(2, |t| {
        train_sessions_on(t, &c, &o, 2, &two, false, &mut |_: &_, _| {}).unwrap()
    });
    for g in got {
        assert_eq!(g.unwrap(), want);
    }
    for f in ["best.json", "sessions.csv", "config.toml"] {
        assert!(read(&solo.join(f)) == read(&two.join(f)), "{f} differs");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn ranks_that_train_different_runs_stop_with_an_error() {
    let tmp = std::env::temp_dir().join(format!("forage-team-differ-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (c, o) = tiny();
    let dir = tmp.join("run");
    // Rank 1 was given another seed: caught before the first generation, on
    // every rank (none waits for ever for the others).
    let errs = on_ranks(2, |t| {
        let o = TrainOptions {
            seed: o.seed + t.rank() as u64,
            ..o.clone()
        };
        train_on(t, &c, &o, &dir, false, &mut |_: &_, _| {})
            .unwrap_err()
            .to_string()
    });
    for e in errs {
        let e = e.unwrap();
        assert!(
            e.contains("rank 1 of 2 disagrees with rank 0 on the optimiser's mean at the start"),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
