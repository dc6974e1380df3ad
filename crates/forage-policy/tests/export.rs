//! The policy exports (issue #21): the safetensors file reads back to the same
//! policy, and the ONNX graph — decoded and run here by a minimal interpreter of
//! its five operators — computes what the network computes. (The Python tests
//! also check it with onnx's checker and onnxruntime.)
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use forage_policy::onnx::proto::{ModelProto, NodeProto, FLOAT};
use forage_policy::{Mlp, ObsNorm, PolicyError, PolicyFile, ONNX_IR_VERSION, ONNX_OPSET};
use prost::Message;
use rand::{RngExt, SeedableRng};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("forage-export-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn policy(sizes: &[usize], seed: u64, norm: Option<ObsNorm>) -> PolicyFile {
    let mut m = Mlp::new(sizes);
    m.init(seed);
    // Non-zero biases and a last layer of ordinary size, so a bias or a
    // transposed weight mixed up would show in the outputs.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for p in m.flat_mut() {
        *p += rng.random_range(-0.5..0.5);
    }
    PolicyFile::new(
        &m,
        norm,
        serde_json::json!({"algorithm": "test", "seed": seed}),
    )
}

fn norm(clip: Option<f64>) -> ObsNorm {
    ObsNorm {
        mean: vec![0.1, -0.2, 0.3, 0.0, 0.5, -0.6],
        std: vec![0.5, 1.0, 2.0, 0.25, 1.5, 0.75],
        clip,
    }
}

/// The shipped policy, the one users export.
fn shipped() -> PolicyFile {
    PolicyFile::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../policies/paper.json"))
        .unwrap()
}

#[test]
fn safetensors_round_trip_through_a_file() {
    let d = tmpdir("st");
    for (k, p) in [
        shipped(),
        policy(&[6, 64, 64, 3], 3, Some(norm(Some(1.0)))),
        policy(&[6, 16, 3], 4, Some(norm(None))),
        policy(&[6, 8, 8, 8, 3], 5, None),
    ]
    .into_iter()
    .enumerate()
    {
        let path = d.join(format!("p{k}.safetensors"));
        p.save_safetensors(&path).unwrap();
        assert!(path.metadata().unwrap().len() > 8 * p.params.len() as u64);
        let q = PolicyFile::load_safetensors(&path).unwrap();
        assert!(q == p, "policy {k} changed in the safetensors round trip");
    }
    // Only the files: no temporary left behind.
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 4);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn safetensors_tensors_are_named_and_shaped() {
    let p = shipped();
    let bytes = p.to_safetensors().unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut names = st.names();
    names.sort();
    assert_eq!(
        names,
        [
            "layers.0.bias",
            "layers.0.weight",
            "layers.1.bias",
            "layers.1.weight",
            "layers.2.bias",
            "layers.2.weight"
        ]
    );
    let w = st.tensor("layers.1.weight").unwrap();
    assert_eq!(w.shape(), [64, 64]);
    // W_1[o][i] is params[offset_1 + o * 64 + i]; check one off the diagonal.
    let off = 6 * 64 + 64;
    let (o, i) = (3, 17);
    let at = 8 * (o * 64 + i);
    let x = f64::from_le_bytes(w.data()[at..at + 8].try_into().unwrap());
    assert_eq!(x, p.params[off + o * 64 + i]);
}

#[test]
fn safetensors_errors_name_the_file_and_field() {
    let d = tmpdir("sterr");
    let path = d.join("bad.safetensors");
    std::fs::write(&path, b"not a safetensors file").unwrap();
    let e = PolicyFile::load_safetensors(&path).unwrap_err();
    assert!(e.to_string().contains("bad.safetensors"), "{e}");
    // A truncated file.
    let p = policy(&[6, 16, 3], 1, Some(norm(None)));
    let bytes = p.to_safetensors().unwrap();
    let e = PolicyFile::from_safetensors(&bytes[..bytes.len() - 8], &path).unwrap_err();
    assert!(e.to_string().contains("bad.safetensors"), "{e}");
    // The same header metadata over a bias of the wrong length.
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    let meta = header.metadata().clone();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let short = vec![0u8; 8 * 15];
    let views: Vec<(String, safetensors::tensor::TensorView)> = st
        .tensors()
        .into_iter()
        .map(|(name, v)| {
            if name == "layers.0.bias" {
                let t = safetensors::tensor::TensorView::new(v.dtype(), vec![15], &short).unwrap();
                (name, t)
            } else {
                (name, v)
            }
        })
        .collect();
    let bad = safetensors::serialize(views, meta).unwrap();
    let e = PolicyFile::from_safetensors(&bad, &path).unwrap_err();
    match &e {
        PolicyError::Invalid { field, message, .. } => {
            assert_eq!(field, "layers.0.bias", "{e}");
            assert!(message.contains("[16]") && message.contains("[15]"), "{e}");
        }
        other => panic!("expected Invalid, got {other}"),
    }
    let e = PolicyFile::load_safetensors(d.join("missing.safetensors")).unwrap_err();
    assert!(matches!(e, PolicyError::Io { .. }), "{e}");
    assert!(e.to_string().contains("missing.safetensors"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Runs the exported graph on a batch (rows of `x`) with f32 arithmetic, as an
/// ONNX runtime would: only the operators the exporter writes.
fn run_onnx(model: &ModelProto, x: &[Vec<f32>]) -> Vec<Vec<f32>> {
    let g = model.graph.as_ref().expect("a graph");
    let mut vals: HashMap<String, (Vec<usize>, Vec<f32>)> = HashMap::new();
    for t in &g.initializer {
        assert_eq!(t.data_type, FLOAT, "{}", t.name);
        let data: Vec<f32> = t
            .raw_data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let dims: Vec<usize> = t.dims.iter().map(|&d| d as usize).collect();
        assert_eq!(dims.iter().product::<usize>(), data.len(), "{}", t.name);
        vals.insert(t.name.clone(), (dims, data));
    }
    let n = x.len();
    let w = x[0].len();
    vals.insert(
        g.input[0].name.clone(),
        (vec![n, w], x.iter().flatten().copied().collect()),
    );
    let get = |vals: &HashMap<String, (Vec<usize>, Vec<f32>)>, k: &str| {
        vals.get(k)
            .unwrap_or_else(|| panic!("value {k} used before it is defined"))
            .clone()
    };
    for NodeProto {
        input,
        output,
        op_type,
        attribute,
        ..
    } in &g.node
    {
        let a = get(&vals, &input[0]);
        let out = match op_type.as_str() {
            "Sub" | "Div" => {
                let (_, b) = get(&vals, &input[1]);
                let cols = b.len();
                let y =
                    a.1.iter()
                        .enumerate()
                        .map(|(k, v)| {
                            if op_type == "Sub" {
                                v - b[k % cols]
                            } else {
                                v / b[k % cols]
                            }
                        })
                        .collect();
                (a.0, y)
            }
            "Clip" => {
                let lo = get(&vals, &input[1]).1[0];
                let hi = get(&vals, &input[2]).1[0];
                (a.0, a.1.iter().map(|v| v.clamp(lo, hi)).collect())
            }
            "Tanh" => (a.0, a.1.iter().map(|v| v.tanh()).collect()),
            "Gemm" => {
                assert!(
                    attribute.iter().any(|t| t.name == "transB" && t.i == 1),
                    "Gemm without transB = 1"
                );
                let (wd, wt) = get(&vals, &input[1]);
                let (_, b) = get(&vals, &input[2]);
                let (rows, k) = (a.0[0], a.0[1]);
                let (o, wi) = (wd[0], wd[1]);
                assert_eq!(k, wi, "Gemm shapes");
                let mut y = vec![0f32; rows * o];
                for r in 0..rows {
                    for j in 0..o {
                        let mut s = b[j];
                        for i in 0..k {
                            s += a.1[r * k + i] * wt[j * k + i];
                        }
                        y[r * o + j] = s;
                    }
                }
                (vec![rows, o], y)
            }
            other => panic!("operator {other} not expected in the export"),
        };
        vals.insert(output[0].clone(), out);
    }
    let (dims, y) = get(&vals, &g.output[0].name);
    y.chunks(dims[1]).map(|c| c.to_vec()).collect()
}

#[test]
fn onnx_graph_computes_the_policy() {
    let d = tmpdir("onnx");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for (k, p) in [
        shipped(),
        policy(&[6, 64, 64, 3], 3, Some(norm(Some(1.0)))),
        policy(&[6, 16, 3], 4, Some(norm(None))),
    ]
    .into_iter()
    .enumerate()
    {
        let path = d.join(format!("p{k}.onnx"));
        p.save_onnx(&path).unwrap();
        let model = ModelProto::decode(std::fs::read(&path).unwrap().as_slice()).unwrap();
        assert_eq!(model.ir_version, ONNX_IR_VERSION);
        assert_eq!(model.opset_import[0].version, ONNX_OPSET);
        let g = model.graph.as_ref().unwrap();
        assert_eq!(g.input[0].name, "obs");
        assert_eq!(g.output[0].name, "action");
        let x: Vec<Vec<f64>> = (0..64)
            .map(|_| (0..6).map(|_| rng.random_range(-1.5..1.5)).collect())
            .collect();
        let xf: Vec<Vec<f32>> = x
            .iter()
            .map(|r| r.iter().map(|&v| v as f32).collect())
            .collect();
        let y = run_onnx(&model, &xf);
        let mlp = p.mlp().unwrap();
        let mut worst = 0f64;
        for (xi, yi) in x.iter().zip(&y) {
            let mut xin = xi.clone();
            if let Some(n) = &p.obs_norm {
                n.apply(xi, &mut xin);
            }
            let mut want = [0.0; 3];
            mlp.forward(&xin, &mut want);
            for (a, b) in want.iter().zip(yi) {
                worst = worst.max((a - *b as f64).abs() / (1.0 + a.abs()));
            }
        }
        // float32 weights and arithmetic against f64: ~1e-6 relative.
        assert!(worst < 1e-4, "policy {k}: ONNX differs by {worst:e}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}
