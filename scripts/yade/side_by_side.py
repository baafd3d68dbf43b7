#!/usr/bin/env python3
"""YADE and cbdem timed in one run on the same machine, with the ratio table.

    python3 scripts/yade/side_by_side.py [--cbdem target/release/cbdem] [--rounds 2]

Each round runs, one after the other (never side by side: the machine has two
cores and both codes use them):

* YADE (`yade -n -jN -x scripts/yade/small_lattice.py STEPS`, small_lattice.py
  beside this file) at 618 elements (20,000 steps) and at 2579 (5,000 steps),
  with one and with two OpenMP threads;
* `cbdem bench --steps 200` (200 compressive steps, 10,000 time steps per
  configuration; the fast path and the twin in f64 and f32 on one and two
  threads, at both sizes).

It prints every measurement, then a markdown table of element-steps per
second (min–max over the rounds) and the ratios of cbdem's best round to
YADE's best thread count, each code at its own best. Nothing is asserted.
"""

import argparse
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LATTICES = [("13×48", 618, 13, 48, 20000), ("27×96", 2579, 27, 96, 5000)]


def yade(rows, columns, steps, threads):
    env = dict(os.environ, YADE_ROWS=str(rows), YADE_COLUMNS=str(columns))
    out = subprocess.run(
        ["yade", "-n", f"-j{threads}", "-x", os.path.join(HERE, "small_lattice.py"), str(steps)],
        env=env, capture_output=True, text=True, check=True,
    ).stdout
    line = next(l for l in out.splitlines() if l.startswith("yade "))
    return float(re.search(r"element_steps_per_s=(\S+)", line).group(1))


def cbdem(binary):
    """{(elements, 'fast f64', threads): element-steps/s} from `cbdem bench`'s table."""
    out = subprocess.run(
        [binary, "bench", "--steps", "200"], capture_output=True, text=True, check=True
    ).stdout
    rates = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not cells[1].isdigit():
            continue
        m = re.match(r"cpu (fast )?(f64|f32) ×(\d) threads?", cells[2])
        if m:
            kind = ("fast " if m.group(1) else "twin ") + m.group(2)
            rates[(int(cells[1]), kind, int(m.group(3)))] = float(cells[5])
    return rates


def sci(v):
    mantissa, exponent = f"{v:.2e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def span(values):
    lo, hi = min(values), max(values)
    return sci(lo) if lo == hi else f"{sci(lo)}–{sci(hi)}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cbdem", default="target/release/cbdem")
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    ys, cs = {}, {}
    for r in range(a.rounds):
        for name, n, rows, cols, steps in LATTICES:
            for j in (1, 2):
                v = yade(rows, cols, steps, j)
                ys.setdefault((n, j), []).append(v)
                print(f"round {r + 1}: YADE {name} -j{j}: {v:.3e} element-steps/s", flush=True)
        for k, v in cbdem(a.cbdem).items():
            cs.setdefault(k, []).append(v)
        print(f"round {r + 1}: cbdem bench --steps 200 done", flush=True)
    print()
    print("| lattice | YADE -j1 | YADE -j2 | cbdem fast f64 ×1 | ×2 | cbdem fast f32 ×1 | ×2 "
          "| fast f64 / best YADE | fast f32 / best YADE |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, n, *_ in LATTICES:
        best_yade = max(max(ys[(n, 1)]), max(ys[(n, 2)]))
        cells = [f"{name} ({n})", span(ys[(n, 1)]), span(ys[(n, 2)])]
        ratios = []
        for kind in ("fast f64", "fast f32"):
            best = 0.0
            for t in (1, 2):
                vals = cs.get((n, kind, t))
                if not vals:
                    sys.exit(f"cbdem bench printed no row for {n} elements, {kind} ×{t}")
                cells.append(span(vals))
                best = max(best, max(vals))
            ratios.append(f"{best / best_yade:.1f}")
        print("| " + " | ".join(cells + ratios) + " |")


if __name__ == "__main__":
    main()
