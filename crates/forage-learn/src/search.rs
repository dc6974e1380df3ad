//! [`Search`]: any ask/tell strategy behind one object-safe interface, with
//! its state written into a run folder, so that a training loop runs every
//! strategy of the [`crate::registry`] without knowing which it is.

use crate::cmaes::CmaEs;
use crate::state::{save_json, JsonState};
use crate::strategy::AskTell;
use std::path::Path;

/// A strategy's error, whichever strategy it is.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// An ask/tell search whose state can be saved into a run folder.
pub trait Search: Send {
    /// The candidates of the next generation.
    fn ask(&mut self) -> Vec<Vec<f64>>;
    /// Updates the search from the fitness of the last `ask`'s candidates (lower is better).
    fn tell(&mut self, fitness: &[f64]) -> Result<(), BoxError>;
    /// The distribution's centre.
    fn mean(&self) -> &[f64];
    /// True when candidates 2k and 2k + 1 are a mirrored pair m ± δ_k.
    fn mirrored(&self) -> bool;
    /// Completed generations.
    fn generation(&self) -> u64;
    /// The state after generation `it`, written into `dir` under a name of
    /// its own (a kill while writing leaves the previous state whole);
    /// returns that name, which the registry's `load` reads back.
    fn save_in(&self, dir: &Path, it: usize) -> Result<String, BoxError>;
    /// Once the caller's record names the file [`Search::save_in`] returned:
    /// delete files of `dir` this state no longer needs.
    fn remove_stale(&self, _dir: &Path) {}
}

/// Every JSON strategy: one `checkpoint-K.json` a generation.
impl<T: AskTell + JsonState + Send> Search for T {
    fn ask(&mut self) -> Vec<Vec<f64>> {
        AskTell::ask(self)
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), BoxError> {
        Ok(AskTell::tell(self, fitness)?)
    }

    fn mean(&self) -> &[f64] {
        AskTell::mean(self)
    }

    fn mirrored(&self) -> bool {
        AskTell::mirrored(self)
    }

    fn generation(&self) -> u64 {
        AskTell::generation(self)
    }

    fn save_in(&self, dir: &Path, it: usize) -> Result<String, BoxError> {
        let file = format!("checkpoint-{it:05}.json");
        save_json(&dir.join(&file), self)?;
        Ok(file)
    }
}

/// CMA-ES keeps its eigenbasis in a file of its own, rewritten only when it
/// changes (every 121 generations at n = 4,803): 92 MB a generation, not 369.
impl Search for CmaEs {
    fn ask(&mut self) -> Vec<Vec<f64>> {
        CmaEs::ask(self)
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), BoxError> {
        Ok(CmaEs::tell(self, fitness)?)
    }

    fn mean(&self) -> &[f64] {
        CmaEs::mean(self)
    }

    fn mirrored(&self) -> bool {
        false
    }

    fn generation(&self) -> u64 {
        CmaEs::generation(self)
    }

    fn save_in(&self, dir: &Path, it: usize) -> Result<String, BoxError> {
        let file = format!("checkpoint-{it:05}.cma");
        self.save_with_basis(dir.join(&file), Some(dir.join(basis_name(self))))?;
        Ok(file)
    }

    fn remove_stale(&self, dir: &Path) {
        let keep = basis_name(self);
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("eigenbasis-") && name.ends_with(".cma") && name != keep {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// The eigenbasis file of CMA-ES's current decomposition.
fn basis_name(es: &CmaEs) -> String {
    format!("eigenbasis-{:05}.cma", es.eigen_count())
}

/// Delete every strategy state file (`checkpoint-*.cma`, `eigenbasis-*.cma`,
/// `checkpoint-*.json`) of a finished run folder.
pub fn remove_state_files(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let cma = name.starts_with("checkpoint-") || name.starts_with("eigenbasis-");
        let json = name.starts_with("checkpoint-") && name.ends_with(".json");
        if cma && name.ends_with(".cma") || json {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
