//! The one serde path of the JSON strategies' state files: a strategy derives
//! `Serialize`/`Deserialize` on itself (floats through [`bits`], so a round
//! trip is exact and keeps ±∞), names its file format and checks what it read
//! ([`JsonState`]); [`save_json`] and [`load_json`] do the rest for all of
//! them. CMA-ES keeps its binary format (`cmaes/checkpoint.rs`): at n = 4,803
//! its covariance is 92 MB, not a JSON document.

use crate::strategy::EsError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::Path;

/// A strategy whose whole state is one JSON document.
pub trait JsonState: Serialize + DeserializeOwned {
    /// The file's `"format"` field: a file of another strategy is refused.
    const FORMAT: &'static str;
    /// Checks a state just read (lengths agree, no NaN where none can be).
    fn check(&self) -> Result<(), String>;
}

/// Write `state` to `path` as JSON with its `"format"` field, atomically
/// (temp file + rename), so a kill leaves the old file or the new one.
pub fn save_json<T: JsonState>(path: &Path, state: &T) -> Result<(), EsError> {
    let io = |error| EsError::Io {
        path: path.to_path_buf(),
        error,
    };
    let mut v = serde_json::to_value(state).map_err(|e| io(std::io::Error::other(e)))?;
    if let Some(map) = v.as_object_mut() {
        map.insert("format".into(), T::FORMAT.into());
    }
    let text = serde_json::to_string(&v).map_err(|e| io(std::io::Error::other(e)))?;
    forage_policy::write_atomic(path, text.as_bytes()).map_err(io)
}

/// Read a state written by [`save_json`] (or by the strategies' own writers
/// before issue #32: the layout is the same), refusing another format.
pub fn load_json<T: JsonState>(path: &Path) -> Result<T, EsError> {
    let text = std::fs::read_to_string(path).map_err(|error| EsError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let bad = |message: String| EsError::State {
        path: path.to_path_buf(),
        format: T::FORMAT,
        message,
    };
    let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let format = v.as_object_mut().and_then(|m| m.remove("format"));
    if format.as_ref().and_then(|f| f.as_str()) != Some(T::FORMAT) {
        return Err(bad(format!(
            "its \"format\" is {}, expected \"{}\"",
            format.map_or("missing".into(), |f| f.to_string()),
            T::FORMAT
        )));
    }
    let state: T = serde_json::from_value(v).map_err(|e| bad(e.to_string()))?;
    state.check().map_err(bad)?;
    Ok(state)
}

// The bit-exact f64 encoding lives in its own file so that strategy.rs can
// use it without importing this one (which uses strategy.rs's error).
pub use crate::bits;

/// `v` must hold `n` values, none NaN (a state file's arrays).
pub(crate) fn check_len(v: &[f64], n: usize, what: &str) -> Result<(), String> {
    if v.len() != n {
        return Err(format!("{what}: {} values, expected {n}", v.len()));
    }
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        return Err(format!("{what}[{i}] is NaN"));
    }
    Ok(())
}

/// Gives a [`JsonState`] strategy its inherent `save` and `load` methods
/// (through [`save_json`] and [`load_json`]).
macro_rules! json_state_io {
    ($t:ident) => {
        impl $t {
            #[doc = concat!("Write the whole state to `path` (JSON, atomically); [`", stringify!($t), "::load`]")]
            /// continues bit-identically.
            pub fn save(
                &self,
                path: impl AsRef<std::path::Path>,
            ) -> Result<(), $crate::strategy::EsError> {
                $crate::state::save_json(path.as_ref(), self)
            }

            #[doc = concat!("Read a state written by [`", stringify!($t), "::save`].")]
            pub fn load(path: impl AsRef<std::path::Path>) -> Result<$t, $crate::strategy::EsError> {
                $crate::state::load_json(path.as_ref())
            }
        }
    };
}
pub(crate) use json_state_io;
