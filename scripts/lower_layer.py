#!/usr/bin/env python3
"""The fuzzy layer's own contribution (issue #35, first part): the same macro
drivers (the scripted baseline and the shipped policies) over the fuzzy rules
(`--controller fuzzy`, the paper's hybrid) and over a plain go-to-point law
(`--controller go-to-point`: no obstacle avoidance), on the same held-out
episodes, rapier. Writes OUT/lower-layer.md and OUT/lower-layer.json.

    scripts/lower_layer.py --episodes 100 --out docs/results/lower-layer

No policy was retrained for the go-to-point layer: this measures what taking
the rules away does to a driver made for them, not the best a driver could do
over go-to-point robots (that comparison, at equal training budgets, is the
rest of #35). The second table is the same episodes' safety measures from
`forage eval --json` (contacts between robots and with the walls, counted and
timed every physics step; the closest approach to a wall; the peak commanded
speed within 20 cm of an obstacle).
"""
import argparse
import json
import os
import subprocess
import sys

CELLS = [
    ("paper setting: 3 robots, 0.2 m, 1 kg", []),
    ("2 robots", ["--robots", "2"]),
    ("10 robots", ["--robots", "10"]),
    ("0.4 m box", ["--box-size", "0.4"]),
    ("2 kg box", ["--box-mass", "2"]),
    ("20 robots (configs/scale/robots-20.toml)", ["--config", "configs/scale/robots-20.toml"]),
]
DRIVERS = [
    ("scripted baseline", ["baseline"]),
    ("policies/paper.json", ["eval", "--policy", "policies/paper.json"]),
    ("policies/robust.json", ["eval", "--policy", "policies/robust.json"]),
]
LAYERS = ["fuzzy", "go-to-point"]


def run(binary, args):
    out = subprocess.run([binary, "-q", *args, "--json"], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"forage {' '.join(args)}: {out.stderr.strip()}")
    return json.loads(out.stdout)


def pct(r):
    lo, hi = r["success_ci95"]
    return f"{100 * r['success_rate']:.0f} % ({100 * lo:.0f}–{100 * hi:.0f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="lower-layer")
    ap.add_argument("--forage", default=os.environ.get("FORAGE_BIN", "target/release/forage"))
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: rewrite OUT/lower-layer.md from OUT/lower-layer.json")
    a = ap.parse_args()
    rows = []
    if a.report_only:
        with open(os.path.join(a.out, "lower-layer.json")) as fh:
            rows = json.load(fh)["rows"]
    for cell, cargs in [] if a.report_only else CELLS:
        for driver, dargs in DRIVERS:
            res = {}
            for layer in LAYERS:
                args = [*dargs, *cargs, "--controller", layer,
                        "--episodes", str(a.episodes), "--seed", str(a.seed)]
                res[layer] = run(a.forage, args)
                print(f"{cell} | {driver} | {layer}: {pct(res[layer])}", file=sys.stderr)
            rows.append({"cell": cell, "driver": driver, **res})
    os.makedirs(a.out, exist_ok=True)
    cmd = f"scripts/lower_layer.py --episodes {a.episodes} --seed {a.seed} --out {a.out}"
    md = [
        "# The same drivers over fuzzy robots and over go-to-point robots",
        "",
        f"Made by `{cmd}` (rapier, evaluation seed {a.seed}, {a.episodes} episodes a cell; "
        "the same episodes for both layers). Success with its 95 % Wilson interval; "
        "steps: mean macro steps of the successes.",
        "",
        "| cell | driver | fuzzy (the paper's) | steps | go-to-point | steps |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        f, g = r["fuzzy"], r["go-to-point"]
        st = lambda x: "—" if x["mean_success_steps"] is None else f"{x['mean_success_steps']:.0f}"
        md.append(f"| {r['cell']} | {r['driver']} | {pct(f)} | {st(f)} | {pct(g)} | {st(g)} |")
    md += [
        "",
        "Safety, per episode (`safety` in the JSON; docs/TRACE.md says how each is measured): "
        "robot–robot and robot–wall contacts begun and seconds in contact (pair- and robot-seconds), "
        "the closest a robot came to a wall (the mean over episodes of each episode's closest), the "
        "peak commanded speed within 20 cm of an obstacle (all episodes' highest).",
        "",
        "| cell | driver | layer | robot–robot | s | robot–wall | s | closest to a wall | peak speed near |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        for layer in LAYERS:
            z = r[layer]["safety"]
            g = z["mean_min_wall_gap_m"]
            gap = "—" if g is None else f"{100 * max(g, 0):.1f} cm"
            md.append(f"| {r['cell']} | {r['driver']} | {layer} | {z['robot_contacts']:.1f} | "
                      f"{z['robot_contact_s']:.1f} | {z['wall_contacts']:.1f} | {z['wall_contact_s']:.1f} | "
                      f"{gap} | {z['peak_speed_near_mps']:.2f} m/s |")
    with open(os.path.join(a.out, "lower-layer.md.tmp"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    os.replace(os.path.join(a.out, "lower-layer.md.tmp"), os.path.join(a.out, "lower-layer.md"))
    with open(os.path.join(a.out, "lower-layer.json.tmp"), "w") as fh:
        json.dump({"command": cmd, "rows": rows}, fh, indent=1)
    os.replace(os.path.join(a.out, "lower-layer.json.tmp"), os.path.join(a.out, "lower-layer.json"))
    print("\n".join(md))


if __name__ == "__main__":
    main()
