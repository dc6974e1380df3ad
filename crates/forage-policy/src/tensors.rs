//! The policy's parameters as named tensors: what the ONNX graph's initializers
//! and the safetensors file share (names, shapes, order), and the safetensors
//! file itself (issue #21; layout in docs/POLICY.md).
//!
//! Tensors, all `F64` (exactly the policy file's numbers), row-major:
//! `layers.{l}.weight` `[out, in]`, `layers.{l}.bias` `[out]` for each layer
//! `l`, and `obs_norm.mean`, `obs_norm.std` `[in]` when the policy normalises
//! its observations. The header's `__metadata__` carries what the tensors do
//! not: `format`, `version`, `arch` (the policy file's `arch` as JSON),
//! `obs_norm.clip` (if any) and `metadata` (the policy file's metadata as JSON),
//! so the file reads back to the same policy.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::file::{Architecture, ObsNorm, PolicyError, PolicyFile};

/// One layer's parameters, borrowed from the flat vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerParams<'a> {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Weights `(outputs, inputs)` row-major.
    pub weight: &'a [f64],
    /// Biases, `outputs` values.
    pub bias: &'a [f64],
    /// Activation name ("tanh" or "linear").
    pub activation: &'a str,
}

fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> PolicyError {
    PolicyError::Invalid {
        path: path.to_path_buf(),
        field: field.into(),
        message: message.into(),
    }
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl PolicyFile {
    /// The layers' weights and biases, in the layout documented on [`crate::Mlp`].
    /// The policy must be valid ([`PolicyFile::validate`]).
    pub fn layer_tensors(&self) -> Vec<LayerParams<'_>> {
        let mut off = 0;
        self.arch
            .sizes
            .windows(2)
            .zip(&self.arch.activations)
            .map(|(w, act)| {
                let (i, o) = (w[0], w[1]);
                let weight = &self.params[off..off + i * o];
                let bias = &self.params[off + i * o..off + i * o + o];
                off += i * o + o;
                LayerParams {
                    inputs: i,
                    outputs: o,
                    weight,
                    bias,
                    activation: act,
                }
            })
            .collect()
    }

    /// The policy as a safetensors file (see the module docs).
    pub fn to_safetensors(&self) -> Result<Vec<u8>, PolicyError> {
        self.validate(Path::new(""))?;
        let mut named: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for (l, t) in self.layer_tensors().iter().enumerate() {
            named.push((
                format!("layers.{l}.weight"),
                vec![t.outputs, t.inputs],
                f64_bytes(t.weight),
            ));
            named.push((
                format!("layers.{l}.bias"),
                vec![t.outputs],
                f64_bytes(t.bias),
            ));
        }
        let mut meta = HashMap::from([
            ("format".to_string(), self.format.clone()),
            ("version".to_string(), self.version.to_string()),
            (
                "arch".to_string(),
                serde_json::to_string(&self.arch).expect("an architecture serialises"),
            ),
            ("metadata".to_string(), self.metadata.to_string()),
        ]);
        if let Some(n) = &self.obs_norm {
            named.push((
                "obs_norm.mean".into(),
                vec![n.mean.len()],
                f64_bytes(&n.mean),
            ));
            named.push(("obs_norm.std".into(), vec![n.std.len()], f64_bytes(&n.std)));
            if let Some(c) = n.clip {
                meta.insert("obs_norm.clip".into(), c.to_string());
            }
        }
        let views = named
            .iter()
            .map(|(name, shape, bytes)| {
                TensorView::new(Dtype::F64, shape.clone(), bytes).map(|v| (name.clone(), v))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| invalid(Path::new(""), "tensors", e.to_string()))?;
        safetensors::serialize(views, Some(meta))
            .map_err(|e| invalid(Path::new(""), "tensors", e.to_string()))
    }

    /// Writes [`PolicyFile::to_safetensors`] to `path` atomically.
    pub fn save_safetensors(&self, path: impl AsRef<Path>) -> Result<(), PolicyError> {
        let path = path.as_ref();
        let bytes = self.to_safetensors()?;
        crate::write_atomic(path, &bytes).map_err(|error| PolicyError::Io {
            path: path.to_path_buf(),
            error,
        })
    }

    /// Reads a policy back from safetensors bytes written by
    /// [`PolicyFile::to_safetensors`]; `path` labels the errors.
    pub fn from_safetensors(bytes: &[u8], path: &Path) -> Result<PolicyFile, PolicyError> {
        let bad = |field: &str, m: String| invalid(path, field, m);
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| bad("header", format!("not a safetensors file: {e}")))?;
        let (_, header) = SafeTensors::read_metadata(bytes)
            .map_err(|e| bad("header", format!("not a safetensors file: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let get = |k: &str| {
            meta.get(k)
                .ok_or_else(|| bad("__metadata__", format!("no `{k}` entry")))
        };
        let arch: Architecture = serde_json::from_str(get("arch")?)
            .map_err(|e| bad("__metadata__.arch", e.to_string()))?;
        let version = get("version")?
            .parse()
            .map_err(|e| bad("__metadata__.version", format!("{e}")))?;
        let metadata = serde_json::from_str(get("metadata")?)
            .map_err(|e| bad("__metadata__.metadata", e.to_string()))?;
        let read = |name: &str, shape: &[usize]| -> Result<Vec<f64>, PolicyError> {
            let t = st
                .tensor(name)
                .map_err(|_| bad(name, "missing tensor".into()))?;
            if t.dtype() != Dtype::F64 || t.shape() != shape {
                return Err(bad(
                    name,
                    format!(
                        "expected F64 {shape:?}, found {:?} {:?}",
                        t.dtype(),
                        t.shape()
                    ),
                ));
            }
            Ok(t.data()
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect())
        };
        let mut params = Vec::new();
        for (l, w) in arch.sizes.windows(2).enumerate() {
            params.extend(read(&format!("layers.{l}.weight"), &[w[1], w[0]])?);
            params.extend(read(&format!("layers.{l}.bias"), &[w[1]])?);
        }
        let n_in = arch.sizes.first().copied().unwrap_or(0);
        let obs_norm = match st.tensor("obs_norm.mean") {
            Err(_) => None,
            Ok(_) => Some(ObsNorm {
                mean: read("obs_norm.mean", &[n_in])?,
                std: read("obs_norm.std", &[n_in])?,
                clip: match meta.get("obs_norm.clip") {
                    None => None,
                    Some(c) => Some(
                        c.parse()
                            .map_err(|e| bad("__metadata__.obs_norm.clip", format!("{e}")))?,
                    ),
                },
            }),
        };
        let p = PolicyFile {
            format: get("format")?.clone(),
            version,
            arch,
            params,
            obs_norm,
            metadata,
        };
        p.validate(path)?;
        Ok(p)
    }

    /// Reads a safetensors policy file.
    pub fn load_safetensors(path: impl AsRef<Path>) -> Result<PolicyFile, PolicyError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|error| PolicyError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        PolicyFile::from_safetensors(&bytes, path)
    }
}
