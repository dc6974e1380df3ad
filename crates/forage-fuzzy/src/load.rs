//! Reading a rule base from a file, naming the file in every error: what the
//! `forage fuzzy` command and the Python `Engine.from_fll(path)` share.
use std::path::{Path, PathBuf};

use crate::{Engine, FllError, NotReady};

/// Why a rule-base file could not be used; every message starts with the file.
// The causes are fields, not `#[source]`s, and are printed in the message: a
// caller printing the error chain (anyhow's `{:#}`) would print them twice.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("reading {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// The text is not valid FLL.
    #[error("{}: {error}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and what.
        error: FllError,
    },
    /// The rule base parses but cannot compute its outputs.
    #[error("{}: {error}", path.display())]
    NotReady {
        /// The file.
        path: PathBuf,
        /// Every problem found.
        error: NotReady,
    },
}

/// Read and parse an FLL file.
pub fn load_engine(path: &Path) -> Result<Engine, LoadError> {
    let text = std::fs::read_to_string(path).map_err(|error| LoadError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    Engine::from_fll(&text).map_err(|error| LoadError::Parse {
        path: path.to_path_buf(),
        error,
    })
}

/// [`load_engine`], then refuse an engine that cannot compute its outputs (no
/// rules, an output no rule sets…; see [`Engine::check_ready`]).
pub fn load_ready_engine(path: &Path) -> Result<Engine, LoadError> {
    let engine = load_engine(path)?;
    engine.check_ready().map_err(|error| LoadError::NotReady {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(engine)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_file_and_the_cause_once() {
        let dir = std::env::temp_dir().join(format!("forage-fuzzy-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.fll");
        let e = load_ready_engine(&missing).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("reading {}: ", missing.display())),
            "{msg}"
        );
        assert!(std::error::Error::source(&e).is_none());

        let bad = dir.join("bad.fll");
        std::fs::write(&bad, "InputVariable: x\n  range: 0 one\n").unwrap();
        let msg = load_engine(&bad).unwrap_err().to_string();
        assert!(
            msg.starts_with(&format!("{}: line 2", bad.display())),
            "{msg}"
        );

        let empty = dir.join("empty.fll");
        std::fs::write(&empty, "InputVariable: x\n  range: 0 1\n").unwrap();
        assert!(load_engine(&empty).is_ok());
        let msg = load_ready_engine(&empty).unwrap_err().to_string();
        assert!(
            msg.starts_with(&format!("{}: not a usable rule base", empty.display())),
            "{msg}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
