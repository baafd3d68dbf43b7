#!/usr/bin/env python3
"""The counterfactual-k table from runs' decisions.json (written by `cbdem tip RUN --decisions`).

    python3 scripts/decisions_table.py RUN_DIR [RUN_DIR ...] > table.md

One row per run: its non-seed compactions, its decision points (and how many are distinct up to
the lattice's mirrors), their k* (median and range), the share decided by k at the onset, in
mid-band and near a wall, and for each k' of 0.5, 0.75, 1, 1.5, 2, ∞ the share of the run's
compactions that would have gone through another contact at k' from the same force state.
Standard library only."""
import json
import os
import sys

KS = ["0.5", "0.75", "1", "1.5", "2", "∞"]


def pct(a, b):
    return "—" if b == 0 else f"{100.0 * a / b:.0f} %"


def row(run):
    s = json.load(open(os.path.join(run, "decisions.json")))
    cf = s["counterfactual"]
    n = len(cf)
    # Distinct decisions up to mirror images: one per element orbit and compaction number.
    distinct = {(d["orbit"], d["number"]) for d in s["decisions"]}
    ks = sorted(d["k_star"] for d in s["decisions"] if d["k_star"] is not None)
    kstar = (
        f"{ks[len(ks) // 2]:.2f} ({ks[0]:.2f}–{ks[-1]:.2f})" if ks else "—"
    )
    other = [
        pct(sum(1 for c in cf if c["winners"][j] and c["winners"][j] != c["trigger"]), n)
        for j in range(len(KS))
    ]
    shares = [
        f"{s[r]['decided_by_k']}/{s[r]['compactions']}" for r in ("onset", "mid_band", "wall")
    ]
    return (
        [s["scene"], s["k_label"], str(n), f"{len(s['decisions'])} ({len(distinct)})", kstar]
        + shares
        + other
    )


def main(runs):
    head = [
        "run",
        "k",
        "compactions",
        "decision points (distinct)",
        "k* median (range)",
        "decided by k: onset",
        "mid-band",
        "near a wall",
    ] + [f"other contact at k = {k}" for k in KS]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in runs:
        print("| " + " | ".join(row(r)) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
