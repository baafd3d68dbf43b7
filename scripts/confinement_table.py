#!/usr/bin/env python3
"""The confinement study's table and plot from its sweep folder.

    cbdem sweep scenarios/studies/confinement.toml --out out/confinement --jobs 2
    python3 scripts/confinement_table.py out/confinement docs/results/confinement

Reads every scene folder's resolved.toml (k, σ3) and summary.json (the band's arms, limbs,
central onset, localisation) and writes DEST/confinement.csv (one line per run),
DEST/table.md (the replicas' mean and range per k and σ3) and, where matplotlib is
installed, DEST/gamma_sigma3.png (arm and limb γ against σ3, one line per k). The standard
library alone writes the CSV and the table.
"""

import csv
import json
import sys
import tomllib
from pathlib import Path


def runs(sweep):
    for summary in sorted(Path(sweep).glob("*/summary.json")):
        s = json.loads(summary.read_text())
        scene = tomllib.loads((summary.parent / "resolved.toml").read_text())
        band = s.get("band") or {}
        onset = (band.get("central_onset") or {}).get("sigma_yy")
        sigma3 = scene["walls"]["servo"]["sides"]
        loc = band.get("localisation") or {}
        yield {
            "scene": s["scene"],
            "status": s["status"],
            "k": scene["cap"]["k"],
            "sigma3_mpa": sigma3 * 1e-6,
            "arm_gamma_deg": ((band.get("arms") or {}).get("first_48") or {}).get("arm_gamma_deg"),
            "limb_gamma_deg": (band.get("limbs") or {}).get("mean_gamma_deg"),
            "onset_sigma1_mpa": None if onset is None else onset * 1e-6,
            "onset_ratio": None if onset is None else onset / sigma3,
            "compacted": loc.get("compacted"),
            "band_share": loc.get("band_share"),
            "localisation_index": loc.get("index"),
            "wall_time_s": s.get("wall_time_s"),
        }


def spread(values, fmt):
    v = [x for x in values if x is not None]
    if not v:
        return "—"
    mean = sum(v) / len(v)
    if len(v) == 1 or max(v) == min(v):
        return fmt.format(mean)
    return f"{fmt.format(mean)} ({fmt.format(min(v))}–{fmt.format(max(v))})"


def main(sweep, dest):
    rows = list(runs(sweep))
    if not rows:
        sys.exit(f"{sweep}: no run folders with a summary.json")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with open(dest / "confinement.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    cells = {}
    for r in rows:
        cells.setdefault((r["k"], r["sigma3_mpa"]), []).append(r)
    lines = [
        "| k | σ3 (MPa) | runs | arm γ (°) | limb γ (°) | central onset σ1 (MPa) | σ1/σ3 at onset | compacted | band share | localisation index |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (k, s3), rs in sorted(cells.items()):
        done = [r for r in rs if r["status"] == "complete"]
        col = lambda key: [r[key] for r in done]
        lines.append(
            f"| {k:g} | {s3:g} | {len(done)}/{len(rs)} | {spread(col('arm_gamma_deg'), '{:.0f}')} "
            f"| {spread(col('limb_gamma_deg'), '{:.0f}')} | {spread(col('onset_sigma1_mpa'), '{:.1f}')} "
            f"| {spread(col('onset_ratio'), '{:.2f}')} | {spread(col('compacted'), '{:.0f}')} "
            f"| {spread(col('band_share'), '{:.2f}')} | {spread(col('localisation_index'), '{:.2f}')} |"
        )
    seconds = sum(r["wall_time_s"] or 0 for r in rows)
    lines.append("")
    lines.append(f"{len(rows)} runs, {seconds:.0f} s of run time summed.")
    (dest / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no gamma_sigma3.png")
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, key, title in [(axes[0], "arm_gamma_deg", "arms (first 48 compactions)"), (axes[1], "limb_gamma_deg", "limbs")]:
        for k in sorted({r["k"] for r in rows}):
            pts = sorted((s3, rs) for (kk, s3), rs in cells.items() if kk == k)
            xs, ys = [], []
            for s3, rs in pts:
                v = [r[key] for r in rs if r["status"] == "complete" and r[key] is not None]
                for y in v:
                    ax.plot(s3, y, ".", color=f"C{sorted({r['k'] for r in rows}).index(k)}", alpha=0.5)
                if v:
                    xs.append(s3)
                    ys.append(sum(v) / len(v))
            ax.plot(xs, ys, "-o", label=f"k = {k:g}", color=f"C{sorted({r['k'] for r in rows}).index(k)}")
        ax.set_xscale("log")
        ticks = sorted({r["sigma3_mpa"] for r in rows})
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
        ax.set_xlabel("σ3 (MPa)")
        ax.set_title(title)
        ax.axhline(45, color="grey", lw=0.5, ls="--")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("γ to σ1 (°; 90 = perpendicular)")
    axes[0].legend()
    fig.suptitle("small model, side walls held at σ3 (3 replicas each; line: mean)")
    fig.tight_layout()
    fig.savefig(dest / "gamma_sigma3.png", dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
