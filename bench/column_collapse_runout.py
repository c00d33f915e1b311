"""Granular column collapse (2D planar, phi = 30 deg, no cohesion): normalised runout
(L_f - L_0)/L_0 against aspect ratio a = H/L_0, log-log, with the two power laws of the
granular-collapse literature: 1.2 a for small a, and 1.9 a^(2/3) for large a (Lube et al.
2005 for the planar case; Lajeunesse et al. 2005 report the same regimes, crossover a ~ 3).
Prints a table, writes bench/column_collapse_runout.md and .png.

  .venv/bin/python bench/column_collapse_runout.py [--aspects 0.5,1,2,4,8]
"""
import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import scenes  # noqa: E402
from vcsph.analysis import group_count  # noqa: E402
from benchlib import run_measured, write_table  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--aspects", default="0.5,1,2,4,8")
    ap.add_argument("--phi", type=float, default=30.0)
    args = ap.parse_args()
    a0 = 0.05
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for a in [float(x) for x in args.aspects.split(",")]:
            d = Path(tmp) / f"a{a}"
            out, th, (wall, _, steps, _) = run_measured(scenes.column_collapse(a=a0, aspect=a, phi=args.phi, t_end=1.5), d)
            run = (th["v_front"][-1] - a0) / a0
            rows.append(dict(a=a, runout=run, n=group_count(out, "fluid"), steps=steps, wall=wall,
                             iters=th["f_sph[6]"][-1], ke=th["KinEng"][-1] / max(th["KinEng"].max(), 1e-300)))
            print(rows[-1], flush=True)
    lines = ["| aspect a | particles | runout (L_f-L_0)/L_0 | 1.2 a | 1.9 a^(2/3) | steps | wall s | iterations | KE end / peak |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['a']:g} | {r['n']} | {r['runout']:.2f} | {1.2 * r['a']:.2f} | {1.9 * r['a'] ** (2 / 3):.2f} | "
                     f"{r['steps']} | {r['wall']:.1f} | {r['iters']:.2f} | {r['ke']:.1e} |")
    write_table(
        lines, "column_collapse_runout.md",
        f"# Granular column collapse: runout against aspect ratio (2D, phi = {args.phi:g} deg, C = 0)\n\n"
        "Written by `bench/column_collapse_runout.py`; 1 rank, this machine (2 cores); t = 1.5 s; "
        "l = min(L_0, H)/12; Wendland C2, h = 1.3 l; experimental granular mode of fix vcsph.\n\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    A = np.array([r["a"] for r in rows])
    R = np.array([r["runout"] for r in rows])
    aa = np.logspace(np.log10(0.3), np.log10(12), 50)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.loglog(A, R, "o-", label="VCSPH granular")
    ax.loglog(aa, 1.2 * aa, "--", label="1.2 a")
    ax.loglog(aa, 1.9 * aa ** (2 / 3), ":", label="1.9 a^(2/3)")
    ax.set_xlabel("aspect ratio a = H / L_0")
    ax.set_ylabel("runout (L_f - L_0) / L_0")
    ax.legend()
    fig.tight_layout()
    fig.savefig(ROOT / "bench" / "column_collapse_runout.png", dpi=120)


if __name__ == "__main__":
    main()
