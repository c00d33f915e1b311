"""The main demo: 2D dam break (a few minutes at most on 2 cores).

python -m vcsph.demo --out out/demo  leaves log, dump and a PNG of the final state there.
"""
import argparse
import os
import subprocess
import sys
from pathlib import Path

from . import analysis, scenes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out/demo")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    deck = scenes.dam_break(dim=2, dump=250)
    (out / "in.dam-break").write_text(deck)
    bindir = Path(sys.executable).parent
    cmd = [str(bindir / "lmp"), "-in", "in.dam-break", "-log", "log.dam-break"]
    if args.np > 1:
        cmd = [str(bindir / "mpirun"), "-np", str(args.np)] + cmd
    print("running:", " ".join(cmd), "in", out, flush=True)
    subprocess.run(cmd, cwd=out, check=True, stdout=subprocess.DEVNULL)
    frame = analysis.read_dump(out / "dump.dam-break.lammpstrj")
    analysis.plot_particles(frame, out / "dam-break.png", title="2D dam break, pressure (Pa)")
    th = analysis.read_thermo(out / "log.dam-break")[-1]
    T, Z = analysis.front_ZT(th, 0.1)
    print(f"simulated t = {th['Time'][-1]:.3f} s, front x/a = {Z[-1]:.2f} at T = {T[-1]:.2f}, "
          f"mean PCISPH iterations {th['f_sph[6]'][-1]:.2f}")
    print("output:", os.path.abspath(out), "(log.dam-break, dump.dam-break.lammpstrj, dam-break.png)")


if __name__ == "__main__":
    main()
