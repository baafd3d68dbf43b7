"""A small version of the confinement study (docs/results/confinement/) from Python: the
small model's side walls held at σ3 by the servo after a hydrostatic ramp, at two k and three
confining pressures, each run's band read back and plotted against σ3. Build your own study
the same way: a base scene, `Scene.with_` for each variant, `cbdem.run`, then the `Run`'s
summary and band.

    python examples/confinement.py              # the whole model: 18,000 compressive steps a run
    python examples/confinement.py --steps 6000 # shorter (the band may not have formed yet)

Writes the runs into out/confinement_py/ (cleared first) and the plot to confinement.png; the
table is printed whether or not matplotlib is there for the plot.
"""

import argparse
import sys
from pathlib import Path

import cbdem

REPO = Path(__file__).resolve().parents[1]
KS = [0.5, 2.0]
SIGMA3 = [2e6, 5e6, 10e6]


def fmt(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=None, help="compressive steps a run (default: the whole model)")
    p.add_argument("--out", default="out/confinement_py", help="folder of the runs (default out/confinement_py)")
    p.add_argument("--plot", default="confinement.png", help="the plot's file (default confinement.png)")
    args = p.parse_args()

    base = cbdem.Scene.load(REPO / "scenarios" / "beyond" / "confined_k2.toml")
    results = []
    for k in KS:
        for s3 in SIGMA3:
            name = f"confined_k{k:g}_{s3 * 1e-6:g}MPa"
            scene = base.with_({
                "name": name,
                "cap.k": k,
                "walls.servo.sides": s3,
                # Both wall pairs ramp to σ3 first, as a triaxial cell's hydrostatic loading.
                "walls.servo.confine_steps": 2000,
            })
            print(f"k = {k:g}, σ3 = {s3 * 1e-6:g} MPa", file=sys.stderr)
            run = cbdem.run(scene, out=Path(args.out) / name, steps=args.steps, frames_every=0,
                            force=True, progress=False)
            summary = run.summary
            band = summary.get("band") or {}
            loc = band.get("localisation") or {}
            results.append({
                "k": k,
                "sigma3_mpa": s3 * 1e-6,
                "arm": run.band["arm_gamma_deg"],
                "limb": run.band["limb_gamma_deg"],
                "onset_mpa": None if run.band["onset"] is None or run.band["onset"].get("sigma_yy") is None
                else run.band["onset"]["sigma_yy"] * 1e-6,
                "band_share": loc.get("band_share"),
                "index": loc.get("index"),
            })
    print("k\tσ3 (MPa)\tarm γ\tlimb γ\tonset σ1 (MPa)\tband share\tlocalisation")
    for r in results:
        print(f"{r['k']:g}\t{r['sigma3_mpa']:g}\t{fmt(r['arm'], 0)}\t{fmt(r['limb'], 0)}\t"
              f"{fmt(r['onset_mpa'])}\t{fmt(r['band_share'], 2)}\t{fmt(r['index'], 2)}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for n, k in enumerate(KS):
        rs = [r for r in results if r["k"] == k]
        for key, style in [("arm", "-o"), ("limb", "--s")]:
            pts = [(r["sigma3_mpa"], r[key]) for r in rs if r[key] is not None]
            if pts:
                ax.plot(*zip(*pts), style, color=f"C{n}", label=f"k = {k:g}, {key}s")
    ax.set_xlabel("σ3 (MPa)")
    ax.set_ylabel("γ to σ1 (°; 90 = perpendicular)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    print(f"plot: {args.plot}", file=sys.stderr)


if __name__ == "__main__":
    main()
