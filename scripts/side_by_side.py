#!/usr/bin/env python3
"""Tables 2-4 side by side from `forage sweep` / `forage paper` CSVs.

    scripts/side_by_side.py NAME=DIR [NAME=DIR ...]

Each DIR holds box-mass.csv, box-size.csv and robots.csv as `forage sweep`
writes them (with the success_ci95_* columns). Prints one Markdown table per
parameter: the paper's success, then each NAME's success with its 95 %
(Wilson) interval, as forage computed it. Nothing is recomputed here.
"""
import csv
import sys
from pathlib import Path

TITLES = {"box-mass": "box mass (kg)", "box-size": "box size (m)", "robots": "robots"}


def rows(path):
    with open(path, newline="") as f:
        return {r["value"]: r for r in csv.DictReader(f)}


def cell(r):
    if r is None:
        return "—"
    lo, hi = r.get("success_ci95_low_pct"), r.get("success_ci95_high_pct")
    if not lo or not hi:
        sys.exit(f"{r['param']}={r['value']}: no success_ci95 columns (re-run the sweep)")
    return f"{float(r['success_pct']):.0f} % ({float(lo):.0f}–{float(hi):.0f})"


def main(argv):
    cols = []
    for a in argv:
        name, sep, d = a.partition("=")
        if not sep:
            sys.exit(f"`{a}`: expected NAME=DIR")
        cols.append((name, Path(d)))
    if not cols:
        sys.exit(__doc__)
    for param, title in TITLES.items():
        tables = []
        for name, d in cols:
            p = d / f"{param}.csv"
            if not p.exists():
                sys.exit(f"{p}: not found")
            tables.append(rows(p))
        values = list(tables[0].keys())
        paper = {v: r.get("paper_success_pct") for v, r in tables[0].items()}
        print(f"| {title} | paper | " + " | ".join(n for n, _ in cols) + " |")
        print("|---:|---:|" + "---:|" * len(cols))
        for v in values:
            ps = paper.get(v)
            ps = f"{float(ps):.0f} %" if ps else "—"
            print(f"| {v} | {ps} | " + " | ".join(cell(t.get(v)) for t in tables) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
