"""How far volume control goes: the 2D bucket expands or contracts from r = 1 to r_end
(ramp 0.5 s, hold 0.3 s) at the default h = 1.3 V_ref^(1/2), Wendland C2. For each r_end it
reports whether the run finished, the volume measured from the fill height against the
schedule, iterations, density errors and wall time. Prints a Markdown table and writes
bench/bucket_limits.md and bench/bucket_limits.png.

  .venv/bin/python bench/bucket_limits.py [--ratios 0.25,0.4,0.5,0.7,1.5,2,2.5,3,3.3,3.6]
"""
import argparse
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import analysis, scenes  # noqa: E402
from benchlib import run_lmp, write_table  # noqa: E402


def run(r, workdir, l0=0.005, H0=0.06):
    sched = [(0.0, 1.0), (0.2, 1.0), (0.7, r), (1.0, r)]
    Hb = max(1.2, 1.15 * r) * H0
    deck = scenes.bucket(dim=2, l0=l0, H150=H0, Hb=Hb, schedule=sched, t_end=1.0, thermo=20, dump=0)
    deck = deck.replace("run             ${nsteps}",
                        "dump            d all custom 100000 dump.end id type x y z c_sph[1]\n"
                        "dump_modify     d sort id\nrun             ${nsteps}\nwrite_dump all custom dump.final id type x y z c_sph[1] modify sort id")
    p = run_lmp(deck, workdir)
    out = p.stdout
    row = dict(r=r, hl=1.3 / np.sqrt(r), ok=p.returncode == 0)
    err = re.findall(r"ERROR: (.*)", out)
    row["error"] = err[0][:90] if err else ""
    row["warnings"] = len(set(re.findall(r"WARNING: Fix vcsph: ([^(]*)", out)))
    blocks = analysis.read_thermo(workdir / "log") if (workdir / "log").exists() else []
    if blocks:
        th = blocks[-1]
        row.update(iters=th["f_sph[6]"][-1], emean=th["f_sph[2]"][1:].mean(), emax=th["f_sph[3]"][1:].max(),
                   t=th["Time"][-1])
    loop = analysis.loop_time(out)
    if loop:
        row.update(wall=loop[0], steps=loop[2])
    if row["ok"] and (workdir / "dump.final").exists():
        fr = analysis.read_dump(workdir / "dump.final")
        target = r * (fr["type"] != 2).sum() * (l0**2)
        x0 = scenes.bucket_x0(2, l0, 0.2, 1.3, sched)
        vol, H, l = analysis.fill_volume(fr, x0, x0 + 0.2)
        row["vol_err"] = vol / target - 1
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ratios", default="0.25,0.4,0.5,0.7,1.5,2,2.5,3,3.3,3.6")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in [float(x) for x in a.ratios.split(",")]:
            row = run(r, Path(tmp) / f"r{r}")
            rows.append(row)
            print(row, flush=True)
    hdr = "| r_end | h/l at r_end | finished | volume error | mean iterations | mean / max density error | wall s (steps) | warnings | error |"
    lines = [hdr, "|" + "---|" * 9]
    for w in rows:
        ve = f"{100 * w['vol_err']:+.1f} %" if "vol_err" in w else "-"
        it = f"{w['iters']:.2f}" if "iters" in w else "-"
        de = f"{w['emean']:.2e} / {w['emax']:.2e}" if "emean" in w else "-"
        wt = f"{w['wall']:.1f} ({w['steps']})" if "wall" in w else "-"
        lines.append(f"| {w['r']:g} | {w['hl']:.2f} | {'yes' if w['ok'] else 'no'} | {ve} | {it} | {de} | {wt} | {w['warnings']} | {w['error']} |")
    write_table(lines, "bucket_limits.md",
                "# Bucket: largest expansion and contraction (2D, default h = 1.3 V_ref^(1/2), Wendland C2)\n\n"
                  "Written by `bench/bucket_limits.py`; 1 rank on this machine (2 cores). Schedule 1 -> r_end over "
                  "0.5 s, hold 0.3 s; volume error from the fill height at the end against r_end N V_ref.\n\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [w for w in rows if "vol_err" in w]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.semilogx([w["r"] for w in ok], [100 * w["vol_err"] for w in ok], "o-")
    ax.axhline(0, c="0.7")
    ax.set_xlabel("volume ratio r_end")
    ax.set_ylabel("volume error (%)")
    fig.tight_layout()
    fig.savefig(ROOT / "bench" / "bucket_limits.png", dpi=120)
    print("wrote", ROOT / "bench" / "bucket_limits.md")


if __name__ == "__main__":
    main()
