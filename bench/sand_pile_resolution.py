"""Sand pile (2D): does the final flank angle converge with resolution? The heap of
bench/sand_pile_angle.py (9 cm high, released at phi + 6 deg, or built 4 deg below phi) at
particle spacings 3, 2 and 1.5 mm, same h/l, default 3 iterations, with the stress kept
between steps (`stressmemory yes`, the default) and restarted every step (`no`). Prints a
table, writes bench/sand_pile_resolution.md (about 8 minutes).

  .venv/bin/python bench/sand_pile_resolution.py [--phis 30] [--spacings 0.003,0.002,0.0015]
"""
import argparse
import sys
import tempfile
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import scenes  # noqa: E402
from benchlib import run_heap, write_table  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--phis", default="30")
    ap.add_argument("--spacings", default="0.003,0.002,0.0015")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for phi in [float(x) for x in args.phis.split(",")]:
            for theta0, mem in ((phi + 6.0, "yes"), (phi + 6.0, "no"), (phi - 4.0, "yes"), (phi - 4.0, "no")):
                for l in [float(x) for x in args.spacings.split(",")]:
                    d = Path(tmp) / f"p{phi}t{theta0}l{l}m{mem}"
                    r = run_heap(scenes.sand_pile(phi=phi, theta0=theta0, l=l, extra_fix=f" stressmemory {mem}"), d)
                    r.update(phi=phi, theta0=theta0, mem=mem, l=l)
                    rows.append(r)
                    print(r, flush=True)
    lines = ["| phi (deg) | initial flanks (deg) | stressmemory | l (mm) | H / l | atoms | final flanks L / R (deg) | mean | steps | wall s | iterations |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['phi']:g} | {r['theta0']:g} | {r['mem']} | {1e3 * r['l']:g} | {0.09 / r['l']:.0f} | {r['atoms']} | "
                     f"{r['left']:.1f} / {r['right']:.1f} | {r['angle']:.1f} | {r['steps']} | {r['wall']:.1f} | {r['iters']:.2f} |")
    write_table(
        lines, "sand_pile_resolution.md",
        "# Sand pile: final flank angle against resolution (2D, C = 0, dpfit shear, 3 iterations)\n\n"
        "Written by `bench/sand_pile_resolution.py`; 1 rank, this machine (2 cores); heap 9 cm high, "
        "Wendland C2, h = 1.3 l, t = 1.5 s; atoms include the wall. A converged granular model would "
        "give the same angle at every spacing.\n\n")


if __name__ == "__main__":
    main()
