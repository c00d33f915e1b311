"""Sand pile (2D): a 60 deg heap slumps to its angle of repose. Final flank angle against the
friction angle phi, at the default 3 PCISPH iterations and at a forced 12 (`iter 12 50`),
and a heap built 4 deg below phi (does it hold?). Prints a table, writes
bench/sand_pile_angle.md and .png.

  .venv/bin/python bench/sand_pile_angle.py [--phis 20,30,40]
"""
import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import analysis, scenes  # noqa: E402
from benchlib import run_measured, write_table  # noqa: E402


def run(d, deck):
    _, th, (wall, _, steps, _) = run_measured(deck, d)
    left, right, _ = analysis.heap_angles(analysis.read_dump(next(d.glob("dump.*"))))
    return dict(angle=0.5 * (left + right), left=left, right=right, steps=steps,
                wall=wall, iters=float(np.mean(th["f_sph[1]"][1:])),
                ke=th["KinEng"][-1] / max(th["KinEng"].max(), 1e-300))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--phis", default="20,30,40")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for phi in [float(x) for x in args.phis.split(",")]:
            for theta0 in (60.0, phi - 4.0):
                for it in ("", " iter 12 50"):
                    d = Path(tmp) / f"p{phi}t{theta0}{it.strip().replace(' ', '_')}"
                    r = run(d, scenes.sand_pile(phi=phi, theta0=theta0, dump=3000, extra_fix=it))
                    r.update(phi=phi, theta0=theta0, iter="12" if it else "3 (default)")
                    rows.append(r)
                    print(r, flush=True)
    lines = ["| phi (deg) | initial flanks (deg) | iterations | final flanks L / R (deg) | mean | steps | wall s | KE end / peak |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['phi']:g} | {r['theta0']:g} | {r['iter']} | {r['left']:.1f} / {r['right']:.1f} | "
                     f"{r['angle']:.1f} | {r['steps']} | {r['wall']:.1f} | {r['ke']:.1e} |")
    write_table(
        lines, "sand_pile_angle.md",
        "# Sand pile: final flank angle against the friction angle (2D, C = 0, dpfit shear)\n\n"
        "Written by `bench/sand_pile_angle.py`; 1 rank, this machine (2 cores); heap 9 cm high, "
        "l = 3 mm, Wendland C2, h = 1.3 l, t = 1.5 s; flanks fitted between 20 % and 70 % of the "
        "heap's height (`vcsph.analysis.heap_angles`).\n\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for theta, it, mk in ((60.0, "3 (default)", "o-"), (60.0, "12", "s--")):
        sel = [r for r in rows if r["theta0"] == theta and r["iter"] == it]
        ax.plot([r["phi"] for r in sel], [r["angle"] for r in sel], mk, label=f"from 60 deg, {it} iterations")
    for it, mk in (("3 (default)", "^"), ("12", "v")):
        sel = [r for r in rows if r["theta0"] != 60.0 and r["iter"] == it]
        ax.plot([r["phi"] for r in sel], [r["angle"] for r in sel], mk, label=f"from phi - 4, {it} iterations")
    p = np.array([15, 45])
    ax.plot(p, p, "k:", label="angle = phi")
    ax.set_xlabel("friction angle phi (deg)")
    ax.set_ylabel("final flank angle (deg)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(ROOT / "bench" / "sand_pile_angle.png", dpi=120)


if __name__ == "__main__":
    main()
