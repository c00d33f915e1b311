"""The main demo: the paper's Fig. 1 bucket in 2D (150 % -> 100 % -> 200 %, overflowing);
about 6 s on 2 cores.

python -m vcsph.demo --out out/demo  leaves there: the deck, log, dump, bucket.png (three
stages of the run) and bucket-volume.png (scheduled against measured volume over time).
"""
import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from . import analysis, scenes


def measure(dump, x0, x1, thermo, schedule=scenes.PAPER_BUCKET, l0=0.005):
    """An (N, 3) array, one row (t, target, measured) per dump frame of a 2D bucket run
    (scenes.bucket with this schedule and l0; `t, target, measured = measure(...).T`); measured
    from the fill height, and NaN once the fluid leaves the bucket (it overflows late in the
    200 % ramp: use np.nanmedian and the like). The target is the schedule r(t) N V_ref at
    the frame's own time, t interpolated from thermo's (Step, Time) rows (exact where a thermo
    row is at the frame's step; between rows the adaptive dt may vary a little). Taking the
    target of the nearest thermo row instead, up to 50 steps away, put up to 3.9 % of
    schedule into the error (review)."""
    n = Path(dump).read_text().count("ITEM: TIMESTEP")
    tk, rk = zip(*schedule)
    vref = l0**2 / schedule[0][1]  # 2D: V_ref = l0^2 / r(0)
    out = []
    for k in range(n):
        fr = analysis.read_dump(dump, k)
        t = float(np.interp(fr["_step"], thermo["Step"], thermo["Time"]))
        fluid = fr["type"] != 2
        inside = fluid & (fr["x"] > x0) & (fr["x"] < x1)
        frac = inside.sum() / max(1, fluid.sum())
        vol, H, l = analysis.fill_volume(fr, x0, x1)
        out.append((t, float(np.interp(t, tk, rk)) * fluid.sum() * vref, vol if frac > 0.999 else np.nan))
    return np.array(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out/demo")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks")
    args = ap.parse_args(argv)
    out = Path(args.out)
    deck = scenes.bucket(dim=2, dump=100, thermo=100)  # a thermo row at every frame: its time
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "in.bucket").write_text(deck)
    except OSError as e:  # a message, not a traceback (Python fuzz pass)
        sys.exit(f"vcsph.demo: cannot write the demo's folder {out}: {e.strerror or e}; pass --out DIR")
    bindir = Path(sys.executable).parent
    cmd = [str(bindir / "lmp"), "-in", "in.bucket", "-log", "log.bucket"]
    if args.np > 1:
        cmd = [str(bindir / "mpirun"), "-np", str(args.np)] + cmd
    print("running:", " ".join(cmd), "in", out, flush=True)
    run = subprocess.run(cmd, cwd=out, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if run.returncode:
        log = out / "log.bucket"
        errors = [l for l in (log.read_text().splitlines() if log.exists() else []) if "ERROR" in l]
        sys.exit(f"vcsph.demo: LAMMPS failed (exit {run.returncode}): "
                 + ("\n".join(errors[-3:]) or run.stderr.strip()[-2000:] or "no message") + f"\nlog: {log}")
    th = analysis.read_thermo(out / "log.bucket")[-1]
    dump = out / "dump.bucket.lammpstrj"
    n = dump.read_text().count("ITEM: TIMESTEP")
    frames = [analysis.read_dump(dump, k) for k in (0, int(0.5 * n), n - 1)]
    analysis.plot_frames(frames, out / "bucket.png", color="c_sph[1]",
                         titles=["start: 150 %", "after contraction: 100 %", "after expansion: 200 %"])
    x0, Wb = scenes.bucket_x0(), 0.2
    m = measure(dump, x0, x0 + Wb, th)
    analysis.plot_volume(m[:, 0], m[:, 1], m[:, 2], out / "bucket-volume.png")
    ok = ~np.isnan(m[:, 2])
    err = np.abs(m[ok, 2] / m[ok, 1] - 1)
    print(f"{len(th['Step'])} thermo rows, t = {th['Time'][-1]:.2f} s, mean PCISPH iterations "
          f"{th['f_sph[6]'][-1]:.2f}, max mean density error {th['f_sph[2]'].max():.4f}")
    print(f"measured/scheduled volume (fill height, fluid inside the bucket): median |error| "
          f"{100 * np.median(err):.2f} %, max {100 * err.max():.2f} %")
    print("output:", os.path.abspath(out), "(log.bucket, dump.bucket.lammpstrj, bucket.png, bucket-volume.png)")


if __name__ == "__main__":
    main()
