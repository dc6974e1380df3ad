//! The policy file: a JSON document holding the architecture, the flat
//! parameters, an optional observation normalisation and free-form metadata.
//!
//! ```json
//! { "format": "forage-policy", "version": 1,
//!   "arch": { "sizes": [6, 64, 64, 3], "activations": ["tanh", "tanh", "linear"] },
//!   "params": [ ... 4803 numbers, layout as in `Mlp` ... ],
//!   "obs_norm": { "mean": [...6], "std": [...6] },     // optional
//!   "metadata": { "algorithm": "cma-es", "seed": 1,
//!                 "observation": ["box_dist", ...],                // optional
//!                 ... } }
//! ```
//!
//! `metadata.observation` names the observation terms the policy was trained
//! on, one per input (the scenario's term table, `forage_env::observation`);
//! files written before it existed have none and read as the foraging task's
//! six terms.

use crate::mlp::{Activation, Mlp};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `format` tag every policy file carries.
pub const POLICY_FORMAT: &str = "forage-policy";
/// The current file version.
pub const POLICY_VERSION: u32 = 1;
/// The metadata key of the observation terms a policy was trained on.
pub const OBSERVATION_KEY: &str = "observation";

/// Why a policy file could not be read or written.
///
/// Each message is complete on its own: a wrapped lower-level error is part of
/// the text and not also a `source()`, so printing the chain (`{:#}`) never
/// says a thing twice (issue #22).
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// The file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, deliberately not a `source()`).
        error: std::io::Error,
    },
    /// The file is not valid JSON or misses a field.
    #[error("{path}: not a valid policy file: {error}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error (with line and column; in the message, not a `source()`).
        error: serde_json::Error,
    },
    /// A field has a wrong value.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The file (empty when validating in memory).
        path: PathBuf,
        /// The field path, e.g. `params[17]`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// Network shape as stored in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Architecture {
    /// Layer sizes, input first.
    pub sizes: Vec<usize>,
    /// One activation name per layer ("tanh" or "linear").
    pub activations: Vec<String>,
}

/// Observation normalisation applied before the network:
/// `(obs − mean) / std`, then clipped to `±clip` if `clip` is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsNorm {
    /// Per-dimension mean.
    pub mean: Vec<f64>,
    /// Per-dimension standard deviation (positive).
    pub std: Vec<f64>,
    /// Optional symmetric clip of the normalised values (PPO uses 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip: Option<f64>,
}

impl ObsNorm {
    /// Writes the normalised `obs` into `out`.
    pub fn apply(&self, obs: &[f64], out: &mut [f64]) {
        for (((o, x), m), s) in out.iter_mut().zip(obs).zip(&self.mean).zip(&self.std) {
            *o = (x - m) / s;
            if let Some(c) = self.clip {
                *o = o.clamp(-c, c);
            }
        }
    }
}

/// A saved policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// Always [`POLICY_FORMAT`].
    pub format: String,
    /// File version, [`POLICY_VERSION`].
    pub version: u32,
    /// The network's shape.
    pub arch: Architecture,
    /// Flat parameters (layout documented on [`Mlp`]).
    pub params: Vec<f64>,
    /// Optional observation normalisation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obs_norm: Option<ObsNorm>,
    /// Free-form metadata: config, seed, iteration, fitness, git commit, algorithm.
    #[serde(default)]
    pub metadata: serde_json::Value,
}

/// The on-disk shape before validation: numbers as raw JSON values so that a
/// `null` (how serde_json writes NaN/∞) is reported as a non-finite weight
/// with its index instead of a generic type error.
#[derive(Deserialize)]
struct RawPolicy {
    format: String,
    version: u32,
    arch: Architecture,
    params: Vec<serde_json::Value>,
    #[serde(default)]
    obs_norm: Option<RawObsNorm>,
    #[serde(default)]
    metadata: serde_json::Value,
}

#[derive(Deserialize)]
struct RawObsNorm {
    mean: Vec<serde_json::Value>,
    std: Vec<serde_json::Value>,
    #[serde(default)]
    clip: Option<f64>,
}

fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> PolicyError {
    PolicyError::Invalid {
        path: path.to_path_buf(),
        field: field.into(),
        message: message.into(),
    }
}

fn finite_numbers(
    path: &Path,
    field: &str,
    values: &[serde_json::Value],
) -> Result<Vec<f64>, PolicyError> {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(invalid(
                path,
                format!("{field}[{i}]"),
                format!("expected a finite number, found {v} (NaN and infinity are not allowed)"),
            )),
        })
        .collect()
}

impl PolicyFile {
    /// A policy file for `mlp` with the given normalisation and metadata.
    pub fn new(mlp: &Mlp, obs_norm: Option<ObsNorm>, metadata: serde_json::Value) -> PolicyFile {
        PolicyFile {
            format: POLICY_FORMAT.to_string(),
            version: POLICY_VERSION,
            arch: Architecture {
                sizes: mlp.sizes().to_vec(),
                activations: mlp
                    .activations()
                    .iter()
                    .map(|a| a.name().to_string())
                    .collect(),
            },
            params: mlp.flat().to_vec(),
            obs_norm,
            metadata,
        }
    }

    /// The observation terms the policy was trained on (`metadata.observation`,
    /// one name per input); `None` for a file written before the record existed.
    pub fn observation_terms(&self) -> Result<Option<Vec<String>>, PolicyError> {
        let field = format!("metadata.{OBSERVATION_KEY}");
        match self.metadata.get(OBSERVATION_KEY) {
            None | Some(serde_json::Value::Null) => Ok(None),
            Some(serde_json::Value::Array(v)) => v
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    n.as_str().map(str::to_string).ok_or_else(|| {
                        invalid(
                            Path::new(""),
                            format!("{field}[{i}]"),
                            format!("expected a term name (a string), found {n}"),
                        )
                    })
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(other) => Err(invalid(
                Path::new(""),
                field,
                format!("expected a list of observation term names, found {other}"),
            )),
        }
    }

    /// This file with `names` recorded as the observation it was trained on.
    pub fn with_observation_terms(mut self, names: &[&str]) -> PolicyFile {
        if !self.metadata.is_object() {
            self.metadata = serde_json::json!({});
        }
        self.metadata[OBSERVATION_KEY] = serde_json::json!(names);
        self
    }

    /// Checks every invariant; `path` only labels the errors.
    pub fn validate(&self, path: &Path) -> Result<(), PolicyError> {
        if self.format != POLICY_FORMAT {
            return Err(invalid(
                path,
                "format",
                format!("expected \"{POLICY_FORMAT}\", found {:?}", self.format),
            ));
        }
        if self.version != POLICY_VERSION {
            return Err(invalid(
                path,
                "version",
                format!(
                    "this build reads version {POLICY_VERSION}, found {}",
                    self.version
                ),
            ));
        }
        let sizes = &self.arch.sizes;
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(invalid(
                path,
                "arch.sizes",
                format!("need at least two positive layer sizes, found {sizes:?}"),
            ));
        }
        if self.arch.activations.len() != sizes.len() - 1 {
            return Err(invalid(
                path,
                "arch.activations",
                format!(
                    "expected {} activations (one per layer), found {}",
                    sizes.len() - 1,
                    self.arch.activations.len()
                ),
            ));
        }
        for (i, a) in self.arch.activations.iter().enumerate() {
            if Activation::from_name(a).is_none() {
                return Err(invalid(
                    path,
                    format!("arch.activations[{i}]"),
                    format!("unknown activation {a:?} (expected \"tanh\" or \"linear\")"),
                ));
            }
        }
        let Some(expected) = Mlp::checked_count_params(sizes) else {
            return Err(invalid(
                path,
                "arch.sizes",
                format!("layer sizes {sizes:?} need more parameters than memory can address"),
            ));
        };
        if self.params.len() != expected {
            return Err(invalid(
                path,
                "params",
                format!(
                    "architecture {sizes:?} needs {expected} parameters, found {}",
                    self.params.len()
                ),
            ));
        }
        if let Some(i) = self.params.iter().position(|x| !x.is_finite()) {
            return Err(invalid(
                path,
                format!("params[{i}]"),
                format!("non-finite weight {}", self.params[i]),
            ));
        }
        if let Some(n) = &self.obs_norm {
            for (name, v) in [("obs_norm.mean", &n.mean), ("obs_norm.std", &n.std)] {
                if v.len() != sizes[0] {
                    return Err(invalid(
                        path,
                        name,
                        format!(
                            "expected {} values (the input size), found {}",
                            sizes[0],
                            v.len()
                        ),
                    ));
                }
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(invalid(
                        path,
                        format!("{name}[{i}]"),
                        format!("non-finite value {}", v[i]),
                    ));
                }
            }
            if let Some(c) = n.clip {
                if !(c.is_finite() && c > 0.0) {
                    return Err(invalid(
                        path,
                        "obs_norm.clip",
                        format!("must be positive, found {c}"),
                    ));
                }
            }
            if let Some(i) = n.std.iter().position(|&s| s <= 0.0) {
                return Err(invalid(
                    path,
                    format!("obs_norm.std[{i}]"),
                    format!("must be positive, found {}", n.std[i]),
                ));
            }
        }
        let terms = self.observation_terms().map_err(|e| match e {
            PolicyError::Invalid { field, message, .. } => invalid(path, field, message),
            other => other,
        })?;
        if let Some(t) = terms {
            if t.len() != sizes[0] {
                return Err(invalid(
                    path,
                    format!("metadata.{OBSERVATION_KEY}"),
                    format!(
                        "names {} observation terms but the network has {} inputs",
                        t.len(),
                        sizes[0]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Parses and validates a policy from JSON text; `path` labels errors.
    pub fn from_json(text: &str, path: &Path) -> Result<PolicyFile, PolicyError> {
        let raw: RawPolicy = serde_json::from_str(text).map_err(|error| PolicyError::Json {
            path: path.to_path_buf(),
            error,
        })?;
        let params = finite_numbers(path, "params", &raw.params)?;
        let obs_norm = match raw.obs_norm {
            None => None,
            Some(n) => Some(ObsNorm {
                mean: finite_numbers(path, "obs_norm.mean", &n.mean)?,
                std: finite_numbers(path, "obs_norm.std", &n.std)?,
                clip: n.clip,
            }),
        };
        let p = PolicyFile {
            format: raw.format,
            version: raw.version,
            arch: raw.arch,
            params,
            obs_norm,
            metadata: raw.metadata,
        };
        p.validate(path)?;
        Ok(p)
    }

    /// Reads and validates a policy file.
    pub fn load(path: impl AsRef<Path>) -> Result<PolicyFile, PolicyError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| PolicyError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        PolicyFile::from_json(&text, path)
    }

    /// Pretty JSON text (validated first, so nothing invalid is ever written).
    pub fn to_json(&self) -> Result<String, PolicyError> {
        self.validate(Path::new(""))?;
        serde_json::to_string_pretty(self).map_err(|error| PolicyError::Json {
            path: PathBuf::new(),
            error,
        })
    }

    /// Writes the file atomically: a temporary file in the same directory,
    /// flushed to disk, then renamed over `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PolicyError> {
        let path = path.as_ref();
        let text = self.to_json().map_err(|e| match e {
            PolicyError::Invalid { field, message, .. } => PolicyError::Invalid {
                path: path.to_path_buf(),
                field,
                message,
            },
            other => other,
        })?;
        write_atomic(path, text.as_bytes()).map_err(|error| PolicyError::Io {
            path: path.to_path_buf(),
            error,
        })
    }

    /// The network these parameters describe.
    pub fn mlp(&self) -> Result<Mlp, PolicyError> {
        self.validate(Path::new(""))?;
        let acts: Vec<Activation> = self
            .arch
            .activations
            .iter()
            .filter_map(|a| Activation::from_name(a))
            .collect();
        let mut m = Mlp::with_activations(&self.arch.sizes, &acts)
            .map_err(|e| invalid(Path::new(""), "arch", e.to_string()))?;
        m.set_flat(&self.params);
        Ok(m)
    }
}

/// Writes `bytes` to `path` atomically (temp file in the same directory,
/// fsync, rename), so a reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Delete the temporary files (`.NAME.tmpPID`) that [`write_atomic`] (and
/// writers following its scheme) left in `dir` when their process was killed
/// mid-write: those of processes no longer running (on Linux, no `/proc/PID`;
/// elsewhere, any but this process's). Returns how many were deleted.
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let me = std::process::id();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let pid = name
            .strip_prefix('.')
            .and_then(|r| r.rsplit_once(".tmp"))
            .and_then(|(_, p)| p.parse::<u32>().ok());
        let Some(pid) = pid else { continue };
        let alive = pid == me || Path::new(&format!("/proc/{pid}")).exists();
        if !alive && std::fs::remove_file(e.path()).is_ok() {
            n += 1;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlp::DEFAULT_SIZES;

    fn tmpdir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("forage-policy-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn sample() -> PolicyFile {
        let mut m = Mlp::new(&DEFAULT_SIZES);
        m.init(42);
        PolicyFile::new(
            &m,
            Some(ObsNorm {
                mean: vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5],
                std: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
                clip: Some(10.0),
            }),
            serde_json::json!({"algorithm": "cma-es", "seed": 3, "iteration": 10, "fitness": -1.5,
                                "git_commit": "abc", "config": {"robots": 3}}),
        )
    }

    #[test]
    fn json_roundtrip_through_file_and_mlp() {
        let d = tmpdir("roundtrip");
        let path = d.join("p.json");
        let p = sample();
        p.save(&path).unwrap();
        let q = PolicyFile::load(&path).unwrap();
        assert!(p == q, "policy changed in the JSON round trip");
        let m = q.mlp().unwrap();
        assert_eq!(m.flat(), &p.params[..]);
        let (mut y1, mut y2) = ([0.0; 3], [0.0; 3]);
        let x = [0.3, -0.1, 0.7, 0.2, -0.5, 0.9];
        m.forward(&x, &mut y1);
        p.mlp().unwrap().forward(&x, &mut y2);
        assert_eq!(y1, y2);
        // No temporary file left behind.
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn load_text(name: &str, text: &str) -> PolicyError {
        let d = tmpdir(name);
        let path = d.join("bad.json");
        std::fs::write(&path, text).unwrap();
        let e = PolicyFile::load(&path).unwrap_err();
        std::fs::remove_dir_all(&d).unwrap();
        e
    }

    fn modified(f: impl FnOnce(&mut serde_json::Value)) -> String {
        let mut v = serde_json::to_value(sample()).unwrap();
        f(&mut v);
        v.to_string()
    }

    fn assert_invalid(e: PolicyError, want_field: &str, want_msg: &str) {
        let s = e.to_string();
        assert!(s.contains("bad.json"), "error does not name the file: {s}");
        match e {
            PolicyError::Invalid { field, message, .. } => {
                assert_eq!(field, want_field, "{s}");
                assert!(message.contains(want_msg), "{s}");
            }
            other => panic!("expected Invalid, got {other}"),
        }
    }

    #[test]
    fn rejects_wrong_param_count() {
        let e = load_text(
            "count",
            &modified(|v| {
                v["params"].as_array_mut().unwrap().pop();
            }),
        );
        assert_invalid(e, "params", "needs 4803 parameters, found 4802");
        let e = load_text(
            "sizes",
            &modified(|v| v["arch"]["sizes"] = serde_json::json!([6, 32, 64, 3])),
        );
        assert_invalid(e, "params", "needs");
    }

    #[test]
    fn rejects_non_finite_weights() {
        // serde_json writes NaN as null.
        let e = load_text(
            "nan",
            &modified(|v| v["params"][17] = serde_json::Value::Null),
        );
        assert_invalid(e, "params[17]", "finite");
        let e = load_text(
            "str",
            &modified(|v| v["params"][3] = serde_json::json!("1.0")),
        );
        assert_invalid(e, "params[3]", "finite");
        // A literal overflowing f64 is a parse error naming the file.
        let text = modified(|_| {}).replacen("\"params\":[", "\"params\":[1e999,", 1);
        let e = load_text("inf", &text);
        assert!(matches!(e, PolicyError::Json { .. }), "{e}");
        assert!(e.to_string().contains("bad.json"), "{e}");
        // Saving a non-finite policy is refused too.
        let mut p = sample();
        p.params[5] = f64::INFINITY;
        let d = tmpdir("saveinf");
        let err = p.save(d.join("x.json")).unwrap_err();
        assert!(err.to_string().contains("params[5]"), "{err}");
        assert!(!d.join("x.json").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn rejects_unknown_activation_and_bad_tags() {
        let e = load_text(
            "act",
            &modified(|v| v["arch"]["activations"][1] = serde_json::json!("relu")),
        );
        assert_invalid(e, "arch.activations[1]", "unknown activation \"relu\"");
        let e = load_text(
            "nact",
            &modified(|v| v["arch"]["activations"] = serde_json::json!(["tanh", "linear"])),
        );
        assert_invalid(e, "arch.activations", "expected 3 activations");
        let e = load_text(
            "fmt",
            &modified(|v| v["format"] = serde_json::json!("other")),
        );
        assert_invalid(e, "format", "forage-policy");
        let e = load_text("ver", &modified(|v| v["version"] = serde_json::json!(99)));
        assert_invalid(e, "version", "99");
    }

    #[test]
    fn rejects_bad_obs_norm() {
        let e = load_text(
            "normlen",
            &modified(|v| v["obs_norm"]["mean"] = serde_json::json!([0.0, 1.0])),
        );
        assert_invalid(e, "obs_norm.mean", "expected 6 values");
        let e = load_text(
            "normstd",
            &modified(|v| v["obs_norm"]["std"][2] = serde_json::json!(0.0)),
        );
        assert_invalid(e, "obs_norm.std[2]", "positive");
        let e = load_text(
            "normclip",
            &modified(|v| v["obs_norm"]["clip"] = serde_json::json!(-1.0)),
        );
        assert_invalid(e, "obs_norm.clip", "positive");
    }

    #[test]
    fn the_observation_record_round_trips_and_must_fit_the_inputs() {
        let names = ["a", "b", "c", "d", "e", "f"];
        assert_eq!(sample().observation_terms().unwrap(), None);
        let p = sample().with_observation_terms(&names);
        let q = PolicyFile::from_json(&p.to_json().unwrap(), Path::new("p.json")).unwrap();
        assert_eq!(q.observation_terms().unwrap().unwrap(), names);
        assert_eq!(
            q.metadata["algorithm"], "cma-es",
            "the rest of the metadata stays"
        );
        let e = load_text(
            "obslen",
            &modified(|v| v["metadata"][OBSERVATION_KEY] = serde_json::json!(["a", "b"])),
        );
        assert_invalid(e, "metadata.observation", "2 observation terms");
        let e = load_text(
            "obstype",
            &modified(|v| v["metadata"][OBSERVATION_KEY] = serde_json::json!([1, 2, 3, 4, 5, 6])),
        );
        assert_invalid(e, "metadata.observation[0]", "term name");
    }

    #[test]
    fn missing_file_and_garbage_name_the_file() {
        let e = PolicyFile::load("/nonexistent/forage/p.json").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/forage/p.json"), "{e}");
        let e = load_text("garbage", "{ not json");
        assert!(matches!(e, PolicyError::Json { .. }));
        assert!(e.to_string().contains("bad.json"), "{e}");
    }

    #[test]
    fn only_dead_processes_temporaries_are_removed() {
        let d = tmpdir("stale");
        // Above Linux's largest pid (2^22), so never a running process.
        let dead = d.join(".best.json.tmp999999999");
        let ours = d.join(format!(".log.csv.tmp{}", std::process::id()));
        let kept = d.join("best.json");
        let hidden = d.join(".notes");
        for p in [&dead, &ours, &kept, &hidden] {
            std::fs::write(p, "x").unwrap();
        }
        assert_eq!(remove_stale_temporaries(&d), 1);
        assert!(!dead.exists());
        assert!(ours.exists() && kept.exists() && hidden.exists());
        assert_eq!(remove_stale_temporaries(&d.join("missing")), 0);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
