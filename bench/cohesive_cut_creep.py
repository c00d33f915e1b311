"""Creep of a short cohesive cut (issue 4, item 4: "stands when short"): the 0.25 H_c column of
tests/test_granular.py (C = 200 Pa, phi = 30 deg, a = 0.05 m, H = 0.035 m, l = a/17, 12 rows in H) run for
1.5 s while one setting changes at a time: the time step cap, the stress factor, the PCISPH
iteration floor, a cohesion 100 times larger (H = 0.0025 H_c, never yields), and the kept
granular pressure (`pressurememory yes`). Front advance
(front - a)/a at the end, its rate over the last 0.5 s, the rms particle speed at the end (from
the kinetic energy), mean iterations and wall time. Prints a table, writes
bench/cohesive_cut_creep.md.

  .venv/bin/python bench/cohesive_cut_creep.py     (about 1 minute)
"""
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import scenes  # noqa: E402
from vcsph.analysis import group_count  # noqa: E402
from benchlib import run_measured, write_table  # noqa: E402

A, RHO, T_END = 0.05, 1000.0, 1.5
HC = scenes.critical_height(200.0, 30.0, rho=RHO)
H = 0.25 * HC

# (label, cohesion Pa, dt cap s, extra fix keywords)
CASES = [
    ("default (dt cap 5e-4 s, stressfactor 0.15, iter 3)", 200.0, 5.0e-4, ""),
    ("dt cap 2.5e-4 s", 200.0, 2.5e-4, ""),
    ("dt cap 1.25e-4 s", 200.0, 1.25e-4, ""),
    ("dt cap 6.25e-5 s", 200.0, 6.25e-5, ""),
    ("stressfactor 0.3", 200.0, 5.0e-4, " stressfactor 0.3"),
    ("stressfactor 0.3, iter 12", 200.0, 5.0e-4, " stressfactor 0.3 iter 12 50"),
    ("iter 12", 200.0, 5.0e-4, " iter 12 50"),
    ("cohesion x100 (never yields)", 20000.0, 5.0e-4, ""),
    ("pressurememory yes", 200.0, 5.0e-4, " pressurememory yes"),
    ("pressurememory yes, cohesion x100", 20000.0, 5.0e-4, " pressurememory yes"),
    ("pressurememory yes, dt cap 1.25e-4 s", 200.0, 1.25e-4, " pressurememory yes"),
]


def main():
    l = A / math.ceil(12.0 * A / H - 1e-9)  # the builder's spacing (scenes.column_collapse)
    mass = RHO * l * l
    lines = ["| case | front advance / a at 1.5 s | rate over the last 0.5 s (a/s) | rms speed at 1.5 s (mm/s) "
             "| iterations | wall (s) |", "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, C, dtmax, extra) in enumerate(CASES):
            deck = scenes.column_collapse(a=A, aspect=H / A, cohesion=C, rate=0.0, t_end=T_END,
                                          adapt=(dtmax, 0.25), dt=min(2.0e-4, dtmax),
                                          extra_fix=extra, thermo=100)
            out, th, (wall, _, _, _) = run_measured(deck, Path(tmp) / f"c{k}")
            t, front = th["Time"], (th["v_front"] - A) / A
            late = t >= T_END - 0.5
            rate = np.polyfit(t[late], front[late], 1)[0]
            nfluid = group_count(out, "fluid")
            vrms = math.sqrt(2.0 * th["KinEng"][-1] / (nfluid * mass))
            lines.append(f"| {label} | {front[-1]:.3f} | {rate:.3f} | {1e3 * vrms:.1f} | "
                         f"{np.mean(th['f_sph[1]'][1:]):.2f} | {wall:.1f} |")
    heading = ("# Short cohesive cut: creep against solver settings\n\n"
               "`.venv/bin/python bench/cohesive_cut_creep.py` (1 rank, this machine). The 0.25 H_c cut\n"
               "of `test_cohesive_cut_fails_near_the_critical_height`, 1.5 s. A cut that stands would\n"
               "show 0 in the first two columns.\n\n")
    write_table(lines, "cohesive_cut_creep.md", heading)


if __name__ == "__main__":
    main()
