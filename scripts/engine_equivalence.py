#!/usr/bin/env python3
"""The statistical check of issue #16: the same episodes on the rapier and the
fast engine, for the scripted baseline and a policy, at the paper's setting and
on every row of Tables 2-4; one Markdown table with each engine's success rate,
its 95 % (Wilson) interval, the two-sample z (fast - rapier) and whether each rate lies
inside the other's interval (docs/PERFORMANCE.md, "Statistical equivalence").

    scripts/engine_equivalence.py [--forage target/release/forage] \
        [--policy policies/paper.json] [--episodes 1000] [--row-episodes 100] \
        [--seed 4] [--threads 1] [--out equivalence.md] [--cache DIR] [--only ENGINE] \
        [--sweep-seeds 1,2]

--cache DIR keeps every forage report as DIR/<engine>-<what>.json and reuses it,
so the slow rapier half can run once while the fast engine changes; --only
ENGINE runs (and caches) one engine's half and prints no table; --sweep-seeds
runs every sweep once per seed (disjoint episodes) and sums each row.

Standard library only. Every forage call is printed to stderr before it runs.
"""
import argparse
import json
import math
import os
import subprocess
import sys


def run(cmd, cache=None, key=None):
    path = os.path.join(cache, key + ".json") if cache else None
    if path and os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    print("$ " + " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    if path:
        os.makedirs(cache, exist_ok=True)
        with open(path + ".tmp", "w") as f:
            f.write(out)
        os.replace(path + ".tmp", path)
    return json.loads(out)


def wilson_ci(k, n):
    # Wilson, as every forage table: the normal interval collapses to a point
    # at 0 or 100 %, where the shipped controllers now are.
    p, z = k / n, 1.96
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return p, max(0.0, c - h), min(1.0, c + h)


def row(name, n, rk, fk):
    pr, rl, rh = wilson_ci(rk, n)
    pf, fl, fh = wilson_ci(fk, n)
    pooled = (rk + fk) / (2 * n)
    se = math.sqrt(2 * pooled * (1 - pooled) / n) if 0 < pooled < 1 else 0.0
    z = (pf - pr) / se if se > 0 else 0.0
    e = 1e-9  # Wilson's bound at 100 % is 1 up to rounding
    inside = rl - e <= pf <= rh + e and fl - e <= pr <= fh + e
    cell = lambda p, lo, hi: f"{100*p:.1f} % [{100*lo:.1f}, {100*hi:.1f}]"
    return inside, z, (
        f"| {name} | {n} | {cell(pr, rl, rh)} | {cell(pf, fl, fh)} | {z:+.2f} | "
        + ("yes" if inside else "**no**")
        + " |"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--forage", default="target/release/forage")
    ap.add_argument("--policy", default="policies/paper.json")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--row-episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=4)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--cache", default=None)
    ap.add_argument("--only", choices=["rapier", "fast"], default=None)
    ap.add_argument("--sweep-seeds", default="1", help="comma-separated sweep seeds; each row sums them")
    a = ap.parse_args()
    common = ["--threads", str(a.threads), "--json"]
    lines = [
        "| setting | episodes | rapier (95 % interval) | fast (95 % interval) | z | each inside the other's |",
        "|---|---:|---:|---:|---:|:-:|",
    ]
    fails = 0
    zs = []
    engines = [a.only] if a.only else ["rapier", "fast"]
    for who, head in [("baseline", ["baseline"]), ("policy", ["eval", "--policy", a.policy])]:
        res = {}
        for e in engines:
            key = f"{e}-{who}-paper-{a.episodes}-s{a.seed}"
            res[e] = run([a.forage] + head + ["--episodes", str(a.episodes), "--seed", str(a.seed), "--engine", e] + common, a.cache, key)
        if a.only:
            continue
        ok, z, line = row(f"{who}, paper setting", a.episodes, res["rapier"]["successes"], res["fast"]["successes"])
        lines.append(line)
        fails += not ok
        zs.append(z)
    for param, unit in [("box-mass", " kg"), ("box-size", " m"), ("robots", " robots")]:
        for who, head in [("baseline", ["--baseline"]), ("policy", ["--policy", a.policy])]:
            res = {e: None for e in engines}
            for sd in [int(x) for x in a.sweep_seeds.split(",")]:
                for e in engines:
                    # Seed 1's key has no suffix (the sweeps' default seed).
                    key = f"{e}-{who}-{param}-{a.row_episodes}" + (f"-s{sd}" if sd != 1 else "")
                    cmd = [a.forage, "sweep"] + head + ["--param", param, "--episodes", str(a.row_episodes), "--seed", str(sd), "--engine", e]
                    rows = run(cmd + common, a.cache, key)["rows"]
                    if res[e] is None:
                        res[e] = [dict(r) for r in rows]
                    else:
                        for acc, r in zip(res[e], rows):
                            assert acc["value"] == r["value"]
                            acc["episodes"] += r["episodes"]
                            acc["successes"] += r["successes"]
            if a.only:
                continue
            for r, f in zip(res["rapier"], res["fast"]):
                assert r["value"] == f["value"] and r["episodes"] == f["episodes"]
                v = r["value"]
                label = f"{int(v)}{unit}" if unit == " robots" else f"{v:g}{unit}"
                ok, z, line = row(f"{who}, {label}", r["episodes"], r["successes"], f["successes"])
                lines.append(line)
                fails += not ok
                zs.append(z)
    if a.only:
        return
    lines.append("")
    big = sum(abs(z) > 1.96 for z in zs)
    lines.append(
        f"{fails} of {len(zs)} rows fail the interval check; {big} have |z| > 1.96 "
        f"(about {0.05 * len(zs):.1f} expected by chance); sum of z {sum(zs):+.2f}, "
        f"mean {sum(zs) / len(zs):+.2f}"
    )
    text = "\n".join(lines) + "\n"
    if a.out:
        with open(a.out + ".tmp", "w") as f:
            f.write(text)
        os.replace(a.out + ".tmp", a.out)
    print(text, end="")


if __name__ == "__main__":
    main()
