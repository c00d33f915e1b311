"""The first sloshing mode of a 2D tank against linear theory, omega0 = sqrt(g k tanh(kH)),
k = pi/W (vcsph.scenes.sloshing: water settled under a fix viscous, then given the linear
mode's velocity; omega from a damped-cosine fit of the fluid's mean x velocity,
vcsph.analysis.oscillation_fit). Rows vary one thing at a time from W = 0.2 m, H = 0.1 m
(kH = pi/2), A k = 0.1, l = H/20: the spacing, the amplitude, the tank's shape, the kernel,
the smoothing length, the free-surface treatment, the iterations per step and a periodic
channel without side walls; then LAMMPS's weakly compressible SPH on
the same particles (sph/taitwater at c = 20 and 40 m/s, dt = 0.125 h/c; alpha = 0.02 lost atoms,
as in the dam break). Prints a Markdown table and writes bench/sloshing.md and
bench/sloshing.png (about 3 minutes).

  .venv/bin/python bench/sloshing.py
"""
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import analysis, scenes  # noqa: E402
from benchlib import replace_line, run_measured, wcsph_styles, write_table  # noqa: E402

CASES = [  # (label, builder keywords, extra fix words)
    ("default: W 0.2, H 0.1, l 0.005, A k 0.1", {}, ""),
    ("l 0.01", dict(l=0.01), ""),
    ("l 0.0025", dict(l=0.0025), ""),
    ("l 0.00125", dict(l=0.00125), ""),
    ("A k 0.025", dict(steepness=0.025), ""),
    ("A k 0.05", dict(steepness=0.05), ""),
    ("A k 0.15", dict(steepness=0.15), ""),
    ("W 0.1 (kH = pi), l 0.0025", dict(W=0.1, l=0.0025), ""),
    ("W 0.4 (kH = pi/4), l 0.0025", dict(W=0.4, l=0.0025), ""),
    ("H 0.05 (kH = pi/4), l 0.0025", dict(H=0.05, l=0.0025), ""),
    ("h 1.0 l", dict(hfac=1.0), ""),
    ("h 1.5 l", dict(hfac=1.5), ""),
    ("h 2.0 l", dict(hfac=2.0), ""),
    ("h 1.5 l, l 0.01", dict(hfac=1.5, l=0.01), ""),
    ("h 1.5 l, l 0.0025", dict(hfac=1.5, l=0.0025), ""),
    ("cubic spline", dict(kernel="cubic"), ""),
    ("no viscosity", dict(mu=0.0), ""),
    ("tol 0.1 %", dict(tol=0.001), ""),
    ("adapt dtmax 2.5e-4", dict(adapt=(2.5e-4, 0.25)), ""),
    ("surface relative", {}, " surface relative"),
    ("iter 10 50 (10 iterations a step)", {}, " iter 10 50"),
    ("periodic channel 2W, floor only (no side walls)", dict(periodic=True), ""),
    ("LAMMPS WCSPH (sph/taitwater), c 20 m/s, alpha 0.1", dict(wcsph=(20.0, 0.1)), ""),
    ("LAMMPS WCSPH (sph/taitwater), c 40 m/s, alpha 0.1", dict(wcsph=(40.0, 0.1)), ""),
]


def wcsph(deck, c, alpha, hfac, l):
    """The same scene with LAMMPS's SPH package (benchlib.wcsph_styles, as
    bench/dam_break_speed_error.py does for the dam break): sph/taitwater (Lucy kernel, support
    2h, Tait EOS, Monaghan artificial viscosity alpha), fixed dt = 0.125 h/c; the fix halts end
    the settling and the wave run in time, as with PCISPH."""
    dt = 0.125 * hfac * l / c
    lines = wcsph_styles(deck.splitlines(), scenes.RHO_WATER, c, alpha, 2.0 * hfac * l, 2)
    replace_line(lines, "compute         sph fluid vcsph/atom", [])
    replace_line(lines, "timestep", [f"timestep        {dt:.6g}"])
    replace_line(lines, "thermo_style", ["thermo_style    custom step time ke c_umean"])
    replace_line(lines, "thermo          ", [f"thermo          {max(1, round(2.5e-3 / dt))}"])
    # the step counts only bound the runs: fix halt ends them
    for key in ("nsteps", "nsettle"):
        replace_line(lines, f"variable        {key} index", [f"variable        {key} index 100000000"])
    return "\n".join(lines) + "\n"


def periodic(deck, W, H):
    """The same mode without side walls: a channel periodic in x, 2W long, with only the floor;
    the standing wave cos(kx), k = pi/W, has the tank's mode shape on [0, W] (its walls sit at
    antinodes of u, where u = 0), so c_umean is the mean x velocity over 0 < x < W (over the
    whole channel it is 0)."""
    lines = deck.splitlines()
    replace_line(lines, "boundary", ["boundary        p fm p"])
    replace_line(lines, "region          box", [
        f"region          box block 0 {2 * W!r} $(-v_nb-v_l) {1.5 * H * 1.5!r} $(-0.5*v_l) $(0.5*v_l) units box"])
    replace_line(lines, "region          fluid", [f"region          fluid block 0.0 {2 * W!r} 0.0 {H!r} INF INF units box"])
    replace_line(lines, "region          inner", [])
    replace_line(lines, "region          outer", [])
    replace_line(lines, "region          wall", ["region          wall block INF INF -${nb} 0 INF INF units box"])
    replace_line(lines, "displace_atoms  fluid", ["displace_atoms  fluid move 0 ${gap} 0 units box"])
    for key in ("region          farx", "group           farxr", "group           farx ", "displace_atoms  farx"):
        replace_line(lines, key, [])
    replace_line(lines, "variable        xr atom", ["variable        xr atom v_kk*x"])
    replace_line(lines, "compute         umean", [
        f"region          half block 0 {W!r} INF INF INF INF units box",
        "compute         umean fluid reduce/region half ave vx"])
    return "\n".join(lines) + "\n"


def run(kw, extra, workdir):
    if kw.get("periodic"):
        kw = {k: v for k, v in kw.items() if k != "periodic"}
        deck = periodic(scenes.sloshing(**kw), kw.get("W", 0.2), kw.get("H", 0.1))
    elif "wcsph" in kw:
        kw = dict(kw)
        c, alpha = kw.pop("wcsph")
        deck = wcsph(scenes.sloshing(**kw), c, alpha, kw.get("hfac", 1.2), kw.get("l", 0.005))
    else:
        deck = scenes.sloshing(**kw)
    if extra:
        deck = deck.replace("boundary wall tol 0.01", "boundary wall tol 0.01" + extra)
    _, th, (wall, _, steps, atoms) = run_measured(deck, workdir)
    W, H = kw.get("W", 0.2), kw.get("H", 0.1)
    w0 = scenes.sloshing_omega(W, H)
    w, g, amp, rms = analysis.oscillation_fit(th["Time"], th["c_umean"], w0)
    return dict(ratio=w / w0, decay=g, fit=rms / amp, wall=wall, atoms=atoms, steps=steps,
                err=th["f_sph[2]"][1:].mean() if "f_sph[2]" in th else float("nan"))


def main():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, kw, extra) in enumerate(CASES):
            rows.append((label, kw, run(kw, extra, Path(tmp) / f"c{k}")))
            print(label, f"{rows[-1][2]['ratio']:.4f}", flush=True)
    lines = ["| run | atoms | omega / omega0 | decay (1/s) | fit rms / amplitude | mean density error | wall s (wave run) |",
             "|---|---|---|---|---|---|---|"]
    for label, _, r in rows:
        err = "n/a" if r["err"] != r["err"] else f"{r['err']:.2e}"
        lines.append(f"| {label} | {r['atoms']} | {r['ratio']:.4f} | {r['decay']:.2f} | {r['fit']:.3f} | "
                     f"{err} | {r['wall']:.1f} |")
    heading = ("# First sloshing mode against linear theory (bench/sloshing.py)\n\n"
               "omega0 = sqrt(g k tanh(kH)), k = pi/W; omega from a damped-cosine fit of the fluid's mean x\n"
               "velocity over 1.6 linear periods after a 1 s settling under fix viscous; one change per row\n"
               "against the default; 1 rank. Wall time is the wave run's (the last run's Loop time).\n"
               "WCSPH rows: LAMMPS's sph/taitwater on the same particles (Lucy kernel, support 2h, Tait EOS,\n"
               "artificial viscosity alpha, density by continuity, dt = 0.125 h/c), settled the same way.\n\n")
    write_table(lines, "sloshing.md", heading)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
    res = [(kw.get("l", 0.005), r["ratio"]) for lbl, kw, r in rows
           if set(kw) <= {"l"} and not lbl.startswith(("surface", "iter"))]
    res.sort()
    ax[0].semilogx([0.1 / a for a, _ in res], [b for _, b in res], "o-")
    ax[0].set_xlabel("H / l")
    ax[0].set_ylabel("omega / omega0")
    ax[0].axhline(1.0, color="k", lw=0.5)
    amp = [(kw.get("steepness", 0.1), r["ratio"]) for _, kw, r in rows if set(kw) <= {"steepness"}]
    amp.sort()
    ax[1].plot([a for a, _ in amp], [b for _, b in amp], "o-")
    ax[1].set_xlabel("A k (l = H/20)")
    ax[1].axhline(1.0, color="k", lw=0.5)
    fig.tight_layout()
    fig.savefig(Path(__file__).resolve().parent / "sloshing.png", dpi=120)


if __name__ == "__main__":
    main()
