"""γ against the cap's aspect ratio k: the small model (scenarios/small_k2.toml) run at
k = 0.5, 1 and 2 from Python, the band's angles read from each run, and plotted.

    python examples/k_sweep.py              # the whole model: 18,000 compressive steps a run
    python examples/k_sweep.py --steps 3000 # shorter (the band may not have formed yet)

Writes the runs into out/k_sweep/k<k>/ (cleared first) and the plot to k_sweep.png; the
table is printed whether or not matplotlib is there for the plot.
"""

import argparse
import sys
from pathlib import Path

import cbdem

REPO = Path(__file__).resolve().parents[1]
KS = [0.5, 1.0, 2.0]


def fmt(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=None, help="compressive steps a run (default: the whole model)")
    p.add_argument("--out", default="out/k_sweep", help="folder of the runs (default out/k_sweep)")
    p.add_argument("--plot", default="k_sweep.png", help="the plot's file (default k_sweep.png)")
    args = p.parse_args()

    base = cbdem.Scene.load(REPO / "scenarios" / "small_k2.toml")
    results = []
    for k in KS:
        scene = base.with_({"cap.k": k, "name": f"small_k{k:g}"})
        print(f"k = {k:g}: {scene.name}", file=sys.stderr)
        run = cbdem.run(scene, out=Path(args.out) / f"k{k:g}", steps=args.steps,
                        frames_every=0, force=True)
        band, summary = run.band, run.summary
        results.append({
            "k": k,
            "limbs": band["limb_gamma_deg"],
            "arms": band["arm_gamma_deg"],
            "onset": band["onset"]["sigma_yy"],
            "compactions": summary["compactions"],
            "steps": summary["compressive_steps"],
            "dir": run.dir,
        })

    print(f"{'k':>4}  {'limbs γ (°)':>11}  {'arms γ (°)':>10}  {'onset σyy (MPa)':>15}  {'compactions':>11}  {'steps':>6}  folder")
    for r in results:
        onset = None if r["onset"] is None else r["onset"] / 1e6
        print(f"{r['k']:>4g}  {fmt(r['limbs']):>11}  {fmt(r['arms']):>10}  {fmt(onset, 2):>15}  "
              f"{r['compactions']:>11}  {r['steps']:>6}  {r['dir']}")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for key, marker, label in (("limbs", "o", "limbs γ"), ("arms", "s", "arms γ (first 48)")):
        pts = [(r["k"], r[key]) for r in results if r[key] is not None]
        if pts:
            ax.plot(*zip(*pts), marker=marker, label=label)
    ax.set_xscale("log", base=2)
    ax.set_xticks(KS, [f"{k:g}" for k in KS])
    ax.set_xlabel("cap aspect ratio k")
    ax.set_ylabel("γ (°)")
    steps = results[0]["steps"]
    ax.set_title(f"small model, {steps} compressive steps")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    else:
        ax.text(0.5, 0.5, "no band measured yet", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
