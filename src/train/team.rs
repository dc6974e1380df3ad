//! The processes one training run is spread over (issue #20): one process
//! (the default, [`Solo`]), the ranks of an MPI world (`--features mpi`,
//! [`mpi_world::MpiTeam`]), or threads standing in for ranks ([`LocalTeam`],
//! for tests without MPI).
//!
//! Every rank runs the same optimiser on the same numbers and so holds the
//! same state; only the episodes of a generation (and of every validation)
//! are split between the ranks, and only their results travel — a few
//! integers and floats per episode, never parameter vectors. The results are
//! gathered in episode order, so the run is bit-identical to the one-process
//! run for any number of ranks. Rank 0 alone writes files and prints.
use std::ops::Range;
use std::sync::{Arc, Barrier, Mutex};

use anyhow::bail;

/// The ranks of one run. Collective calls ([`Team::all_gather`] and what is
/// built on it) must be made by every rank, in the same order.
pub trait Team: Sync {
    /// This process's rank, 0..size.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `mine`, concatenated in rank order, on every rank.
    fn all_gather(&self, mine: &[u64]) -> anyhow::Result<Vec<u64>>;
    /// Rank 0: the one that writes the run folder and prints.
    fn is_root(&self) -> bool {
        self.rank() == 0
    }
}

/// One process: the default.
pub struct Solo;

impl Team for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, mine: &[u64]) -> anyhow::Result<Vec<u64>> {
        Ok(mine.to_vec())
    }
}

/// The jobs `0..n` that rank `rank` of `size` runs: a contiguous block, so
/// that gathering in rank order gives the jobs in order.
pub fn share(n: usize, rank: usize, size: usize) -> Range<usize> {
    n * rank / size..n * (rank + 1) / size
}

/// `data` from rank 0 on every rank (what the others pass is ignored).
pub fn from_root(team: &dyn Team, data: &[u64]) -> anyhow::Result<Vec<u64>> {
    if team.size() == 1 {
        return Ok(data.to_vec());
    }
    let n = team.all_gather(&[if team.is_root() { data.len() as u64 } else { 0 }])?[0] as usize;
    let mine = if team.is_root() { data } else { &[] };
    let all = team.all_gather(mine)?;
    Ok(all[..n].to_vec())
}

/// Check that every rank holds the same `value` (a count, a hash of the
/// optimiser state): ranks that disagree would silently train different
/// runs, so this is an error naming the first rank that differs.
pub fn agree(team: &dyn Team, value: u64, what: &str) -> anyhow::Result<()> {
    if team.size() == 1 {
        return Ok(());
    }
    let all = team.all_gather(&[value])?;
    if let Some(r) = all.iter().position(|&v| v != all[0]) {
        bail!(
            "rank {r} of {} disagrees with rank 0 on {what} ({} vs {}): the ranks must run the \
             same build on the same kind of CPU, and read the run folder from a file system \
             every rank sees",
            team.size(),
            all[r],
            all[0]
        );
    }
    Ok(())
}

/// A hash of the bit patterns of `v` (FNV-1a), for [`agree`].
pub fn hash_f64s(v: &[f64]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for x in v {
        h ^= x.to_bits();
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Ranks as threads of one process: what [`mpi_world::MpiTeam`] does, without
/// MPI, so that splitting a run between ranks is tested in the default build.
pub struct LocalTeam {
    rank: usize,
    shared: Arc<Shared>,
}

struct Shared {
    barrier: Barrier,
    slots: Mutex<Vec<Vec<u64>>>,
}

impl LocalTeam {
    /// The `size` ranks of a new team, one for each thread to run.
    pub fn new(size: usize) -> Vec<LocalTeam> {
        let shared = Arc::new(Shared {
            barrier: Barrier::new(size),
            slots: Mutex::new(vec![Vec::new(); size]),
        });
        (0..size)
            .map(|rank| LocalTeam {
                rank,
                shared: shared.clone(),
            })
            .collect()
    }
}

impl Team for LocalTeam {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.shared.slots.lock().expect("no rank panicked").len()
    }
    fn all_gather(&self, mine: &[u64]) -> anyhow::Result<Vec<u64>> {
        self.shared.slots.lock().expect("no rank panicked")[self.rank] = mine.to_vec();
        self.shared.barrier.wait();
        let all = self.shared.slots.lock().expect("no rank panicked").concat();
        // Nobody overwrites a slot before every rank has read them all.
        self.shared.barrier.wait();
        Ok(all)
    }
}

/// Run `f` on the team this process belongs to: the MPI world when built
/// with `--features mpi` and started by an MPI launcher (`mpirun`, `srun`),
/// else one process. Under MPI an error or a panic on any rank ends the whole
/// run (`MPI_Abort`) after printing it, since the other ranks would otherwise
/// wait for it for ever (a panic unwinding into `MPI_Finalize` would hang
/// too). A rank that dies outright (killed, out of memory) is the launcher's
/// to notice: `mpirun` then ends every rank, `srun` does with
/// `--kill-on-bad-exit=1` (docs/CLUSTER.md).
pub fn with_team<T>(f: impl FnOnce(&dyn Team) -> anyhow::Result<T>) -> anyhow::Result<T> {
    #[cfg(feature = "mpi")]
    if mpi_world::launched() {
        let team = mpi_world::MpiTeam::init()?;
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&team)));
        if team.size() > 1 {
            match &r {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => {
                    eprintln!("error: rank {} of {}: {e:#}", team.rank(), team.size());
                    team.abort(1);
                }
                // The panic message is already on stderr (the panic hook).
                Err(_) => {
                    eprintln!(
                        "error: rank {} of {} panicked: ending the run",
                        team.rank(),
                        team.size()
                    );
                    team.abort(101);
                }
            }
        }
        return match r {
            Ok(r) => r,
            Err(p) => std::panic::resume_unwind(p),
        };
    }
    if let Some(n) = launcher_size().filter(|&n| n > 1) {
        bail!(
            "started as one of {n} MPI processes, but this forage was built without MPI: \
             rebuild it with `cargo build --release --features mpi` (docs/CLUSTER.md), or run \
             it without mpirun"
        );
    }
    f(&Solo)
}

/// The number of processes an MPI launcher started, from its environment.
fn launcher_size() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
}

/// The MPI world through rsmpi (`--features mpi`).
#[cfg(feature = "mpi")]
pub mod mpi_world {
    use mpi::datatype::PartitionMut;
    use mpi::environment::Universe;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;
    use mpi::Threading;

    use super::Team;

    /// Whether an MPI launcher started this process (Open MPI's and MPICH's
    /// `mpirun`, or `srun` with PMI or PMIx).
    pub fn launched() -> bool {
        ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK"]
            .iter()
            .any(|v| std::env::var_os(v).is_some())
    }

    /// The ranks of `MPI_COMM_WORLD`; MPI is finalised when this is dropped.
    pub struct MpiTeam {
        world: SimpleCommunicator,
        rank: usize,
        size: usize,
        // Dropped last: MPI_Finalize.
        _universe: Universe,
    }

    // SAFETY: MPI is initialised with at least MPI_THREAD_SERIALIZED (checked in
    // `init`), and forage calls it from one thread at a time: the training loop
    // is sequential, and the episodes that run in parallel never call MPI.
    unsafe impl Sync for MpiTeam {}

    impl MpiTeam {
        /// Initialise MPI (serialized threading: the training loop may run
        /// on a rayon thread that is not the main one).
        pub fn init() -> anyhow::Result<MpiTeam> {
            let (universe, level) = mpi::initialize_with_threading(Threading::Serialized)
                .ok_or_else(|| anyhow::anyhow!("MPI was already initialised"))?;
            if !matches!(level, Threading::Serialized | Threading::Multiple) {
                anyhow::bail!(
                    "the MPI library offers thread level {level:?}; forage needs Serialized"
                );
            }
            let world = universe.world();
            let (rank, size) = (world.rank() as usize, world.size() as usize);
            Ok(MpiTeam {
                world,
                rank,
                size,
                _universe: universe,
            })
        }

        /// End every rank of the run with `code` (MPI_Abort).
        pub fn abort(&self, code: i32) -> ! {
            self.world.abort(code)
        }
    }

    impl Team for MpiTeam {
        fn rank(&self) -> usize {
            self.rank
        }
        fn size(&self) -> usize {
            self.size
        }
        fn all_gather(&self, mine: &[u64]) -> anyhow::Result<Vec<u64>> {
            let n = mpi::Count::try_from(mine.len())?;
            let mut counts = vec![0 as mpi::Count; self.size];
            self.world.all_gather_into(&n, &mut counts[..]);
            let displs: Vec<mpi::Count> = counts
                .iter()
                .scan(0, |acc, &c| {
                    let d = *acc;
                    *acc += c;
                    Some(d)
                })
                .collect();
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut all = vec![0u64; total];
            {
                let mut part = PartitionMut::new(&mut all[..], counts, &displs[..]);
                self.world.all_gather_varcount_into(mine, &mut part);
            }
            Ok(all)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_jobs_in_order() {
        for n in [0, 1, 5, 24, 200] {
            for p in 1..=7 {
                let all: Vec<usize> = (0..p).flat_map(|r| share(n, r, p)).collect();
                assert_eq!(all, (0..n).collect::<Vec<_>>(), "n {n} p {p}");
            }
        }
    }

    #[test]
    fn local_ranks_gather_broadcast_and_agree() {
        let teams = LocalTeam::new(3);
        let out: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = teams
                .iter()
                .map(|t| {
                    s.spawn(move || {
                        let r = t.rank() as u64;
                        let g = t.all_gather(&vec![r; t.rank() + 1]).unwrap();
                        let b = from_root(t, &[7, 8, 9 + r]).unwrap();
                        let same = agree(t, 5, "five").is_ok();
                        let differ = agree(t, r.min(1), "the rank").unwrap_err().to_string();
                        (g, b, same, differ)
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (g, b, same, differ) in out {
            assert_eq!(g, vec![0, 1, 1, 2, 2, 2]);
            assert_eq!(b, vec![7, 8, 9]);
            assert!(same);
            assert!(differ.starts_with("rank 1 of 3 disagrees"), "{differ}");
        }
    }
}
