"""Shared fixtures: the repository root and the `forage` binary the CLI tests run."""
import os
import pathlib
import struct
import subprocess
import zlib

import numpy as np

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def forage_bin() -> str:
    """`$FORAGE_BIN`, else `$CARGO_TARGET_DIR/release/forage`, else `target/release/forage`."""
    cands = []
    if os.environ.get("FORAGE_BIN"):
        cands.append(pathlib.Path(os.environ["FORAGE_BIN"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(pathlib.Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "forage")
    cands.append(ROOT / "target" / "release" / "forage")
    for c in cands:
        if c.is_file():
            return str(c)
    pytest.fail(f"no forage binary at {[str(c) for c in cands]}: run `cargo build --release` first")


def run_cli(forage_bin, *args, cwd=ROOT):
    """Run the CLI, failing the test with its stderr if it exits non-zero."""
    p = subprocess.run([forage_bin, *args], cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        pytest.fail(f"forage {' '.join(args)} exited {p.returncode}:\n{p.stderr}")
    return p


def read_png(path) -> np.ndarray:
    """Decode an 8-bit RGB, non-interlaced PNG (what `forage render` writes) into a
    (height, width, 3) uint8 array, with numpy only: the test venv has no imaging
    library, and the comparison must be pixel-exact."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    i, idat = 8, b""
    while i < len(data):
        n, kind = struct.unpack(">I4s", data[i:i + 8])
        chunk = data[i + 8:i + 8 + n]
        i += 12 + n
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunk)
            assert (depth, colour, interlace) == (8, 2, 0), f"{path}: not 8-bit RGB"
        elif kind == b"IDAT":
            idat += chunk
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 3 * w + 1)
    out = np.zeros((h, 3 * w), np.uint8)
    prev = np.zeros(3 * w, np.int64)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int64)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) % 256
        elif f == 1:
            # Sub: each byte adds the byte 3 before it, i.e. a running sum per channel.
            cur = (np.cumsum(line.reshape(w, 3), axis=0) % 256).reshape(-1)
        else:
            cur = np.zeros(3 * w, np.int64)
            for x in range(3 * w):
                a = cur[x - 3] if x >= 3 else 0
                b, c = prev[x], (prev[x - 3] if x >= 3 else 0)
                if f == 3:
                    pred = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + pred) % 256
        out[y] = cur
        prev = cur
    return out.reshape(h, w, 3)
