#!/usr/bin/env python3
"""How often robots touch each other, the walls and the box, over fuzzy robots
and over go-to-point robots (issue #35: the paper's case for the fuzzy layer is
the reactive behaviour near obstacles, which success rates do not show).

Runs the drivers of scripts/lower_layer.py with `--trace` on the first
EPISODES held-out episodes of each cell and reads the robots' positions at
every macro step (1 s) of the traces: a robot touches another robot when their
centres are closer than two radii plus 1 cm, a wall when its centre is within a
radius plus 1 cm of it, the box when its centre is within a radius plus 1 cm of
the box's square. Sampled once a macro step, so a brief bump between samples
is missed; the figures compare the layers, they do not count every contact.

    scripts/lower_layer_contacts.py --episodes 20 --out docs/results/lower-layer
"""
import argparse
import csv
import glob
import json
import math
import os
import shutil
import sys
import tempfile

from lower_layer import DRIVERS, LAYERS, run

CELLS = [
    ("paper setting: 3 robots, 0.2 m, 1 kg", []),
    ("10 robots", ["--robots", "10"]),
    ("20 robots (configs/scale/robots-20.toml)", ["--config", "configs/scale/robots-20.toml"]),
]
TOUCH = 0.01  # m of tolerance


def box_gap(px, py, bx, by, th, side):
    """Distance from a point to an oriented square (0 inside)."""
    c, s = math.cos(-th), math.sin(-th)
    dx, dy = px - bx, py - by
    lx, ly = c * dx - s * dy, s * dx + c * dy
    h = side / 2
    ex, ey = max(abs(lx) - h, 0.0), max(abs(ly) - h, 0.0)
    return math.hypot(ex, ey)


def contacts(path):
    """(robot-instants, touching a robot, a wall, the box) of one trace."""
    n_ri = rr = rw = rb = 0
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            w, h, r = float(row["arena_width"]), float(row["arena_height"]), float(row["robot_radius"])
            xs, ys = [], []
            k = 0
            while f"robot{k}_x" in row:
                xs.append(float(row[f"robot{k}_x"]))
                ys.append(float(row[f"robot{k}_y"]))
                k += 1
            box = None
            if "box0_x" in row and row.get("box0_delivered") in ("0", "false"):
                box = tuple(float(row[f"box0_{f}"]) for f in ("x", "y", "theta", "size"))
            for i in range(k):
                n_ri += 1
                if any(math.hypot(xs[i] - xs[j], ys[i] - ys[j]) < 2 * r + TOUCH for j in range(k) if j != i):
                    rr += 1
                if abs(xs[i]) > w / 2 - r - TOUCH or abs(ys[i]) > h / 2 - r - TOUCH:
                    rw += 1
                if box is not None and box_gap(xs[i], ys[i], *box) < r + TOUCH:
                    rb += 1
    return n_ri, rr, rw, rb


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="lower-layer")
    ap.add_argument("--forage", default=os.environ.get("FORAGE_BIN", "target/release/forage"))
    a = ap.parse_args()
    rows = []
    tmp = tempfile.mkdtemp(prefix="forage-contacts-")
    try:
        for cell, cargs in CELLS:
            for driver, dargs in DRIVERS:
                res = {}
                for layer in LAYERS:
                    d = os.path.join(tmp, "tr")
                    shutil.rmtree(d, ignore_errors=True)
                    args = [*dargs, *cargs, "--controller", layer, "--episodes",
                            str(a.episodes), "--seed", str(a.seed), "--trace", d]
                    success = run(a.forage, args)["success_rate"]
                    tot = [0, 0, 0, 0]
                    for p in sorted(glob.glob(os.path.join(d, "episode_*.csv"))):
                        tot = [t + c for t, c in zip(tot, contacts(p))]
                    n = max(tot[0], 1)
                    res[layer] = {"success": success, "robot": tot[1] / n, "wall": tot[2] / n, "box": tot[3] / n}
                    print(f"{cell} | {driver} | {layer}: {res[layer]}", file=sys.stderr)
                rows.append({"cell": cell, "driver": driver, **res})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(a.out, exist_ok=True)
    cmd = f"scripts/lower_layer_contacts.py --episodes {a.episodes} --seed {a.seed} --out {a.out}"
    pc = lambda v: f"{100 * v:.1f} %"
    md = [
        "# How often robots touch, over fuzzy and over go-to-point robots",
        "",
        f"Made by `{cmd}` (rapier, evaluation seed {a.seed}, the first {a.episodes} episodes of each "
        "cell, sampled once a macro step). Each figure: the share of robot-instants at which a robot "
        "touches another robot, a wall, or the box (centres within the radii plus 1 cm).",
        "",
        "| cell | driver | layer | success | robot–robot | robot–wall | robot–box |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        for layer in LAYERS:
            x = r[layer]
            md.append(f"| {r['cell']} | {r['driver']} | {layer} | {pc(x['success'])} | "
                      f"{pc(x['robot'])} | {pc(x['wall'])} | {pc(x['box'])} |")
    for name, text in [("contacts.md", "\n".join(md) + "\n"),
                       ("contacts.json", json.dumps({"command": cmd, "rows": rows}, indent=1))]:
        p = os.path.join(a.out, name)
        with open(p + ".tmp", "w") as fh:
            fh.write(text)
        os.replace(p + ".tmp", p)
    print("\n".join(md))


if __name__ == "__main__":
    main()
