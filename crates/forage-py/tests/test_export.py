"""`forage export` (issue #21): the ONNX model passes onnx's checker and computes,
in onnxruntime and in onnx's reference evaluator, what forage's own policy
computes (`forage.Policy.act`) on random observations; the safetensors file holds
the policy's parameters exactly."""
import json
import struct

import numpy as np
import onnx
import onnx.reference
import onnxruntime
import pytest

import forage
from conftest import run_cli


def _export(forage_bin, policy, tmp_path):
    onnx_path, st_path = tmp_path / "p.onnx", tmp_path / "p.safetensors"
    run_cli(forage_bin, "export", "--policy", str(policy), "--onnx", str(onnx_path),
            "--safetensors", str(st_path))
    return onnx_path, st_path


def _normalised_policy(root, tmp_path):
    """The shipped policy with an observation normalisation (clip active on some inputs)."""
    doc = json.loads((root / "policies" / "paper.json").read_text())
    doc["obs_norm"] = {"mean": [0.1, -0.2, 0.3, 0.0, 0.5, -0.6],
                       "std": [0.5, 1.0, 2.0, 0.25, 1.5, 0.75], "clip": 1.5}
    p = tmp_path / "normalised.json"
    p.write_text(json.dumps(doc))
    return p


@pytest.fixture(params=["shipped", "normalised"])
def policy_path(request, root, tmp_path):
    if request.param == "shipped":
        return root / "policies" / "paper.json"
    return _normalised_policy(root, tmp_path)


def test_onnx_checks_and_matches_forage(forage_bin, policy_path, tmp_path):
    onnx_path, _ = _export(forage_bin, policy_path, tmp_path)
    model = onnx.load(str(onnx_path))
    onnx.checker.check_model(model, full_check=True)
    assert [i.name for i in model.graph.input] == ["obs"]
    assert [o.name for o in model.graph.output] == ["action"]
    assert {o.domain: o.version for o in model.opset_import} == {"": 17}

    x = np.random.default_rng(0).uniform(-1.5, 1.5, size=(512, 6))
    want = forage.Policy.load(policy_path).act(x)
    # Far from zero: the comparison is not of near-zero outputs.
    assert np.abs(want).max() > 0.5

    sess = onnxruntime.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = sess.run(["action"], {"obs": x.astype(np.float32)})[0]
    assert got.shape == (512, 3) and got.dtype == np.float32
    # float32 weights and arithmetic against forage's float64.
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-4)

    ref = onnx.reference.ReferenceEvaluator(model).run(None, {"obs": x.astype(np.float32)})[0]
    np.testing.assert_allclose(ref, want, rtol=1e-4, atol=1e-4)


def _read_safetensors(path):
    """The format is 8 bytes of header length, a JSON header, then the raw tensors."""
    data = path.read_bytes()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    body = data[8 + n:]
    meta = header.pop("__metadata__")
    tensors = {}
    for name, info in header.items():
        assert info["dtype"] == "F64", name
        a, b = info["data_offsets"]
        tensors[name] = np.frombuffer(body[a:b], dtype="<f8").reshape(info["shape"])
    return meta, tensors


def test_safetensors_holds_the_parameters(forage_bin, root, tmp_path):
    policy_path = _normalised_policy(root, tmp_path)
    _, st_path = _export(forage_bin, policy_path, tmp_path)
    meta, t = _read_safetensors(st_path)
    doc = json.loads(policy_path.read_text())
    assert meta["format"] == "forage-policy"
    assert json.loads(meta["arch"]) == doc["arch"]
    assert float(meta["obs_norm.clip"]) == 1.5
    sizes = doc["arch"]["sizes"]
    flat = np.concatenate([np.concatenate([t[f"layers.{l}.weight"].ravel(), t[f"layers.{l}.bias"]])
                           for l in range(len(sizes) - 1)])
    np.testing.assert_array_equal(flat, forage.Policy.load(policy_path).params)
    assert t["layers.0.weight"].shape == (sizes[1], sizes[0])
    np.testing.assert_array_equal(t["obs_norm.std"], doc["obs_norm"]["std"])


def test_export_needs_an_output_and_a_readable_policy(forage_bin, tmp_path):
    import subprocess
    p = subprocess.run([forage_bin, "export"], capture_output=True, text=True)
    assert p.returncode != 0 and "--onnx" in p.stderr
    p = subprocess.run([forage_bin, "export", "--policy", str(tmp_path / "nope.json"),
                        "--onnx", str(tmp_path / "x.onnx")], capture_output=True, text=True)
    assert p.returncode != 0 and "nope.json" in p.stderr
    assert not (tmp_path / "x.onnx").exists()
