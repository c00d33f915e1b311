#!/usr/bin/env python
"""What sets the 2D dam-break front: one numerical or physical choice changed at a time.

Runs the Martin & Moyce dam break of vcsph.scenes.dam_break (column a = 0.1 m wide, 2a
high, l = a/20, Wendland C2, h = 1.2 l, tol 1 %, adaptive dt up to 5e-4 s, water viscosity,
free-slip floor) to t = 0.23 s (T = t sqrt(2g/a) = 3.2), then again with one change each:
resolution a/l = 10, 40 and 80, the cubic spline, h = 1.5 l (also at a/l = 10 and 40, and h = 2 l at 40), tol 0.3 %, a 5 times smaller dt
cap, no viscosity, viscosities 100 and 1000 times water's, a no-slip floor and walls (pair vcsph
`wall noslip`, also at a/l = 40), `surface relative` and `tolmax 1 %`
(fix vcsph keywords), and a gate that holds the column and is lifted at 2, 4, 8 or 16 m/s
(U / sqrt(g a) = 2.0 / 4.0 / 8.1 / 16.2; the plate's bottom passes the column's top after
100 / 50 / 25 / 12.5 ms, T = 1.4 / 0.70 / 0.35 / 0.18; dt capped at l / (4 U)), the mechanism
usually blamed for the experiments' late start. Last, LAMMPS's own weakly compressible SPH
(sph/taitwater, the scene of bench/dam_break_speed_error.py: same particles, c = 20 m/s,
dt = 0.125 h/c) at artificial viscosities alpha = 0.1 (that bench's), 0.05 and 0.02 (0.01
lost an atom near t = 0.2 s), and at 0.1 between fluid pairs only (none against the walls).
For every run it prints

  * the front's relative error against Martin & Moyce (2.25 in column) at the tabulated
    T = 1.22, 2.00, 2.55 (the issue's window [1, 3]) and against Koshizuka & Oka at T = 1.15,
  * the experiment's time lag behind the simulation (vcsph.analysis.front_lags): for each
    Martin & Moyce point in T = [0.8, 2.6], T_exp minus the simulated T at which the front
    reached the same Z. Equal lags mean the simulated front runs at the experiment's speed
    and only started earlier; drifting lags mean a wrong speed.

Writes bench/dam_break_front.{md,png} (the plot: Z(T) of the default and a/l = 40 runs, the
default shifted by its mean lag, the WCSPH runs at alpha 0.1 and 0.02, and both experiments).
About 50 s on 1 rank.

  .venv/bin/python bench/dam_break_front.py [--keep DIR]
"""
import argparse
import tempfile
from pathlib import Path

import numpy as np

from benchlib import fmt, run_measured, write_table
from dam_break_speed_error import wcsph_deck
from vcsph import analysis, scenes

HERE = Path(__file__).resolve().parent
A = 0.1
T_END = 0.23
MM = analysis.reference_front("martin-moyce-1952", "2.25in")
KO = analysis.reference_front("koshizuka-oka-1996", "0.146m")
SERIES = {"Martin & Moyce 2.25 in": ("martin-moyce-1952", "2.25in"),
          "Martin & Moyce 1.125 in": ("martin-moyce-1952", "1.125in"),
          "Koshizuka & Oka": ("koshizuka-oka-1996", "0.146m")}

# (label, scenes.dam_break keyword arguments): one change each against the default
RUNS = [
    ("default (a/l 20)", {}),
    ("a/l 10", dict(l=A / 10)),
    ("a/l 40", dict(l=A / 40)),
    ("a/l 80", dict(l=A / 80)),
    ("cubic spline", dict(kernel="cubic")),
    ("h = 1.5 l", dict(hfac=1.5)),
    ("a/l 10, h = 1.5 l", dict(l=A / 10, hfac=1.5)),
    ("a/l 40, h = 1.5 l", dict(l=A / 40, hfac=1.5)),
    ("a/l 40, h = 2 l", dict(l=A / 40, hfac=2.0)),
    ("tol 0.3 %", dict(tol=0.003)),
    ("dt cap 1e-4 s", dict(adapt=(1.0e-4, 0.25), dt=5.0e-5)),  # dt: the first step, and the step budget
    ("no viscosity", dict(mu=0.0)),
    ("mu 0.1 Pa s", dict(mu=0.1)),
    ("mu 1 Pa s", dict(mu=1.0)),
    ("no-slip floor and walls", dict(wall="noslip")),
    ("a/l 40, no-slip floor and walls", dict(l=A / 40, wall="noslip")),
    ("surface relative", dict(fix_extra="surface relative")),
    ("tolmax 1 %", dict(fix_extra="tolmax 0.01")),
    ("gate lifted at 2 m/s", dict(gate=2.0)),
    ("gate lifted at 4 m/s", dict(gate=4.0)),
    ("gate lifted at 8 m/s", dict(gate=8.0)),
    ("gate lifted at 16 m/s", dict(gate=16.0)),
    # LAMMPS WCSPH: (alpha between fluid pairs, alpha against the walls)
    ("LAMMPS WCSPH, alpha 0.1", ("wcsph", 0.1, 0.1)),
    ("LAMMPS WCSPH, alpha 0.1, none at walls", ("wcsph", 0.1, 0.0)),
    ("LAMMPS WCSPH, alpha 0.02", ("wcsph", 0.02, 0.02)),
    ("LAMMPS WCSPH, alpha 0.05", ("wcsph", 0.05, 0.05)),
]
WC_C = 20.0    # sound speed (m/s): Mach 0.1 at the front's 2 m/s
WC_H = 1.2     # h / l, as in the VCSPH default


def wcsph(alpha, wall_alpha):
    """The default scene on sph/taitwater (dam_break_speed_error.wcsph_deck, its stable
    dt = 0.125 h/c), thermo every 2.5 ms like the VCSPH runs; the wall types (2 against fluid
    types 1 and 3) get wall_alpha."""
    l = A / 20
    dt = 0.125 * WC_H * l / WC_C
    lines = wcsph_deck(A, l, T_END, WC_C, alpha, dt, round(2.5e-3 / dt), hfac=WC_H).split("\n")
    i = next(k for k, s in enumerate(lines) if s.startswith("pair_coeff"))
    lines[i + 1:i + 1] = [f"pair_coeff      {t} {fmt(scenes.RHO_WATER)} {fmt(WC_C)} {fmt(wall_alpha)} {fmt(2 * WC_H * l)}"
                          for t in ("1 2", "2 3")]
    return "\n".join(lines)


def measure(label, kw, workdir):
    deck = (wcsph(*kw[1:]) if isinstance(kw, tuple)
            else scenes.dam_break(dim=2, a=A, t_end=T_END, thermo=5, **kw))
    _, th, (wall, _, steps, atoms) = run_measured(deck, workdir)
    T, Z = analysis.front_ZT(th, A)
    mm = analysis.front_errors(T, Z, *MM, window=(1.0, 3.0))
    ko = analysis.front_errors(T, Z, *KO, window=(1.1, 1.2))
    lags = [lag for _, _, lag in analysis.front_lags(T, Z, *MM)]
    return dict(label=label, T=T, Z=Z, mm=[e[3] for e in mm], ko=ko[0][3], lags=lags,
                wall=wall, steps=steps, atoms=atoms)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--keep", help="run in this folder and keep it")
    args = ap.parse_args()
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="dam_front_"))
    res = []
    for i, (label, kw) in enumerate(RUNS):
        res.append(measure(label, kw, root / f"run{i}"))
        r = res[-1]
        print(f"{label}: MM {' '.join(f'{100 * e:+.1f}' for e in r['mm'])} %, "
              f"lags {' '.join(f'{x:.3f}' for x in r['lags'])}", flush=True)
    mm_T = [t for t, _ in zip(*MM) if 1.0 <= t <= 3.0]
    lag_T = [t for t in MM[0] if 0.8 <= t <= 2.6]
    head = ("| run | atoms | steps | wall s | "
            + " | ".join(f"MM T={t:.2f}" for t in mm_T)
            + " | KO T=1.15 | lag at T=" + "/".join(f"{t:.2f}" for t in lag_T)
            + " | mean lag | lag spread |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in res:
        lines.append(f"| {r['label']} | {r['atoms']} | {r['steps']} | {r['wall']:.1f} | "
                     + " | ".join(f"{100 * e:+.1f} %" for e in r["mm"])
                     + f" | {100 * r['ko']:+.1f} % | " + " / ".join(f"{x:.3f}" for x in r["lags"])
                     + f" | {np.mean(r['lags']):.3f} | {np.ptp(r['lags']):.3f} |")
    # resolution: the T = 1.22 error at a/l = 10, 20, 40, 80 and a geometric extrapolation of
    # its increments (they shrink by a near-constant factor) to the converged inviscid model
    byres = {r["label"]: r["mm"][0] for r in res}
    seq = [byres["a/l 10"], byres["default (a/l 20)"], byres["a/l 40"], byres["a/l 80"]]
    inc = np.diff(seq)
    q = float(np.mean(inc[1:] / inc[:-1]))
    lines += ["", "T = 1.22 error at a/l = 10 / 20 / 40 / 80: " + " / ".join(f"{100 * e:+.1f} %" for e in seq)
              + f"; increments shrink by {q:.2f} per doubling, so the converged model would be near "
              f"{100 * (seq[-1] + inc[-1] * q / (1 - q)):+.1f} % (geometric extrapolation)."]
    # the default run against every tabulated series in T = [1, 3] (the experiments differ too)
    base = res[0]
    lines += ["", "Default run against every series with points in T = [1, 3]:", "",
              "| series | T | Z experiment | Z VCSPH | error |", "|---|---|---|---|---|"]
    for name, (src, ser) in SERIES.items():
        for t, z, zs, e in analysis.front_errors(base["T"], base["Z"], *analysis.reference_front(src, ser)):
            lines.append(f"| {name} | {t:.3f} | {z:.3f} | {zs:.3f} | {100 * e:+.1f} % |")
    write_table(lines, "dam_break_front.md",
                "# Dam-break front: what sets it (bench/dam_break_front.py)\n\n"
                "Relative front error against Martin & Moyce 1952 (2.25 in, MM) and Koshizuka & "
                "Oka 1996 (KO), and the experiment's lag behind the simulation in T = t "
                "sqrt(2g/a) (T_exp - T_sim at equal Z, Martin & Moyce points in [0.8, 2.6]). "
                "One change per row against the default 2D deck, t = 0.23 s, 1 rank.\n\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 4.2))
    base, fine = res[0], res[2]
    lag = float(np.mean(base["lags"]))
    ax.plot(base["T"], base["Z"], "C0-", label="VCSPH, a/l = 20")
    ax.plot(fine["T"], fine["Z"], "C1--", label="VCSPH, a/l = 40")
    ax.plot(base["T"] + lag, base["Z"], "C0:", label=f"a/l = 20 started {lag:.2f} later")
    for lab, st in (("LAMMPS WCSPH, alpha 0.1", "C3-."), ("LAMMPS WCSPH, alpha 0.02", "C2-.")):
        r = next(x for x in res if x["label"] == lab)
        ax.plot(r["T"], r["Z"], st, lw=1, label=lab)
    ax.plot(*MM, "ks", mfc="none", label="Martin & Moyce 1952 (2.25 in)")
    ax.plot(*KO, "k^", mfc="none", label="Koshizuka & Oka 1996")
    ax.set_xlim(0, 3.4)
    ax.set_ylim(1, 4.5)
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = x_front / a")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "dam_break_front.png", dpi=120)


if __name__ == "__main__":
    main()
