"""``forage.train``: the Rust trainers from Python (issue #37).

The trainers live in the ``forage`` binary's crate, which the extension module
does not link (it is built on ``forage-env`` alone), so ``train`` runs
``forage train`` as a child process: the same options, the same run folder
(``best.json``, ``log.csv``, ``checkpoint.json``, ...), the same numbers for the
same seed, resumable. Python waits in ``subprocess`` (the GIL is free while the
run trains); Ctrl-C stops the run, which keeps its last checkpoint, and raises
``KeyboardInterrupt`` with the command that continues it.
"""
from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess
import sys
from typing import Optional, Sequence

from .policy import Policy

#: `forage train`'s plain progress line (stderr is a pipe): "train K/N: ...".
_PROGRESS = re.compile(r"^train(?: ppo)? (\d+)/(\d+): (.*)$")


def forage_binary(binary: "Optional[str | os.PathLike[str]]" = None) -> str:
    """The ``forage`` executable: ``binary``, else ``$FORAGE_BIN``, else ``forage``
    on the ``PATH``, else ``target/release/forage`` under the current folder."""
    cands = [binary, os.environ.get("FORAGE_BIN"), shutil.which("forage"), "target/release/forage"]
    for c in cands:
        if c and pathlib.Path(c).is_file():
            return os.fspath(c)
    raise FileNotFoundError(
        "no forage binary: pass binary=, set FORAGE_BIN, or install it "
        "(`cargo install --path .` in a forage checkout, or `cargo build --release` there)"
    )


def _flags(options: dict) -> list:
    """``forage train`` flags from keywords: ``max_sim_steps=1e6`` -> ``--max-sim-steps 1000000``,
    ``True`` -> the bare flag, a list -> comma-separated (``hidden=[64, 64]``)."""
    out = []
    for k, v in options.items():
        if v is None or v is False:
            continue
        flag = "--" + k.replace("_", "-")
        if v is True:
            out.append(flag)
        elif isinstance(v, (list, tuple)):
            out += [flag, ",".join(str(x) for x in v)]
        elif isinstance(v, float) and v.is_integer():
            out += [flag, str(int(v))]
        else:
            out += [flag, os.fspath(v) if isinstance(v, os.PathLike) else str(v)]
    return out


def train(
    out: "str | os.PathLike[str]",
    *,
    algo: Optional[str] = None,
    seed: int = 1,
    resume: bool = False,
    progress: bool = True,
    binary: "Optional[str | os.PathLike[str]]" = None,
    extra_args: Sequence[str] = (),
    **options,
) -> Policy:
    """Train a policy with ``forage train`` into the run folder ``out``; returns its ``best.json``.

    ``algo`` is ``forage train --algo`` (default: the Rust default, sep-CMA-ES);
    every other keyword is the ``forage train`` flag of the same name
    (``max_sim_steps=``, ``iterations=``, ``engine="fast"``, ``controller="end-to-end"``,
    ``robots=``, ``box_mass=``, ``randomize="robots=2..10"``, ``hidden=[64, 64]``,
    ``threads=``, ...; ``forage train --help`` lists them). ``resume=True`` continues
    the run in ``out`` (with the same options). ``progress`` draws a tqdm bar when
    tqdm is installed, else prints the binary's progress lines.
    """
    exe = forage_binary(binary)
    out = pathlib.Path(out)
    cmd = [exe, "train", "--out", os.fspath(out), "--seed", str(int(seed)), "--progress-every", "1"]
    if algo is not None:
        cmd += ["--algo", algo]
    if resume:
        cmd.append("--resume")
    cmd += _flags(options) + list(extra_args)
    bar = _bar() if progress else None
    tail: list = []
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:
            line = line.rstrip("\n")
            m = _PROGRESS.match(line)
            if m and bar is not None:
                bar(int(m.group(1)), int(m.group(2)), m.group(3))
            elif progress and not m and line:
                print(line, file=sys.stderr)
            tail = (tail + [line])[-20:]
        proc.communicate()
    except KeyboardInterrupt:
        # The child got the same Ctrl-C; let it stop, then say how to go on.
        proc.wait()
        raise KeyboardInterrupt(
            f"forage train stopped; its run folder {out} keeps the last checkpoint: "
            f"forage.train({os.fspath(out)!r}, resume=True, ...) with the same options continues it"
        ) from None
    finally:
        if bar is not None:
            bar(None, None, None)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}:\n" + "\n".join(tail))
    return Policy.load(out / "best.json")


def _bar():
    """A progress callback (position, total, text); (None, ...) closes it."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        def plain(k, n, text):
            if k is not None:
                print(f"train {k}/{n}: {text}", file=sys.stderr)
        return plain
    state = {}

    def update(k, n, text):
        if k is None:
            if "bar" in state:
                state["bar"].close()
            return
        if "bar" not in state:
            state["bar"] = tqdm(total=n, unit=" macro steps", unit_scale=True, desc="forage train")
        b = state["bar"]
        b.n = k
        b.set_postfix_str(text, refresh=True)

    return update
