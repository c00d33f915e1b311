"""Vertical cohesive cuts of 0.25 to 2.8 times the Mohr-Coulomb critical height H_c (issue 4,
item 4): C = 200 Pa, phi = 30 deg, H_c = 4 C / (rho g) tan(45 + phi/2) = 0.141 m, width a =
0.05 m, no cohesion loss. Each height with the default settings and with `pressurememory yes`
(vcsph.scenes.cohesive_cut). Front advance (front(t) - front(0))/a at 0.3 s and at the end (1.5 s below
H_c, 0.6 s from H_c on), its rate over the last 0.5 s of the short cuts, particles, steps,
mean iterations, wall time; the front advance is counted from the front at t = 0 (the fluid
sits at the wall's rest standoff, 0.006-0.009 a beyond x = a). Prints a table and writes bench/cohesive_cut_height.md, the
front-against-time plot bench/cohesive_cut_height.png, and the picture of the two example
decks (0.5 and 2 H_c, pressurememory yes) examples/cohesive-cut/cohesive-cut.png.

  .venv/bin/python bench/cohesive_cut_height.py     (about 30 s)
"""
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph import analysis, scenes  # noqa: E402
from benchlib import run_measured, write_table  # noqa: E402

A = 0.05
HEIGHTS = (0.25, 0.5, 0.6, 0.65, 0.75, 1.0, 2.0, 2.8)


def t_end(height):
    return 1.5 if height < 1.0 else 0.6


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = ["| H / H_c | setting | particles | steps | iterations | front advance / a at 0.3 s | at the end "
             "| rate over the last 0.5 s (a/s) | wall (s) |", "|---|---|---|---|---|---|---|---|---|"]
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4), sharey=True)
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, memory) in enumerate((("default", False), ("pressurememory yes", True))):
            for height in HEIGHTS:
                deck = scenes.cohesive_cut(height=height, memory=memory, t_end=t_end(height), thermo=100)
                out, th, (wall, _, steps, atoms) = run_measured(deck, Path(tmp) / f"c{k}-{height}")
                # advance since t = 0: (front - a)/a starts at the wall standoff (0.006-0.009 a)
                t, front = th["Time"], (th["v_front"] - th["v_front"][0]) / A
                at03 = front[np.argmin(np.abs(t - 0.3))]
                rate = "-"
                if height < 1.0:
                    late = t >= t[-1] - 0.5
                    rate = f"{np.polyfit(t[late], front[late], 1)[0]:.3f}"
                nfl = analysis.group_count(out, "fluid")
                lines.append(f"| {height:g} | {label} | {nfl} | {steps} | {np.mean(th['f_sph[1]'][1:]):.2f} "
                             f"| {at03:.3f} | {front[-1]:.3f} (t = {t[-1]:.2f} s) | {rate} | {wall:.1f} |")
                axes[k].plot(t, np.maximum(front, 1e-3), label=f"{height:g} H_c")
            axes[k].set_title(f"{label}")
            axes[k].set_xlabel("t (s)")
            axes[k].set_yscale("log")
            axes[k].axhline(0.1, color="0.5", lw=0.8, ls=":")
        axes[0].set_ylabel("front advance / a")
        axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.suptitle("vertical cut, C = 200 Pa, phi = 30 deg, H_c = 0.141 m (dotted: 0.1 a)")
        fig.tight_layout()
        fig.savefig(ROOT / "bench" / "cohesive_cut_height.png", dpi=110)
        plt.close(fig)

        # the example decks' final states, side by side
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), gridspec_kw={"width_ratios": [1, 2.2]})
        for ax, (rel, title) in zip(axes, (("in.cohesive-cut", "0.5 H_c at t = 1.5 s: stands"),
                                          ("in.cohesive-cut-tall", "2 H_c at t = 0.5 s: fails"))):
            deck = (ROOT / "examples" / "cohesive-cut" / rel).read_text()
            deck += "\nwrite_dump all custom dump.final id type x y z c_sph[4]\n"
            d = Path(tmp) / rel
            run_measured(deck, d)
            fr = analysis.read_dump(d / "dump.final")
            wall = fr["type"] == 2
            ax.scatter(fr["x"][wall], fr["y"][wall], s=1, c="0.6")
            sc = ax.scatter(fr["x"][~wall], fr["y"][~wall], s=2, c=fr["c_sph[4]"][~wall], cmap="viridis")
            ax.axvline(A, color="r", lw=0.8, ls="--")
            ax.set_aspect("equal")
            ax.set_xlim(-0.02, 0.3 if "tall" not in rel else 0.75)
            ax.set_ylim(-0.02, 0.1 if "tall" not in rel else 0.3)
            ax.set_title(title)
            fig.colorbar(sc, ax=ax, label="p (Pa)", shrink=0.8)
        fig.tight_layout()
        fig.savefig(ROOT / "examples" / "cohesive-cut" / "cohesive-cut.png", dpi=110)
        plt.close(fig)
    write_table(lines, "cohesive_cut_height.md",
                "# Cohesive cut against height (bench/cohesive_cut_height.py)\n\n"
                "Front advance (front(t) - front(0))/a of a vertical cut released at t = 0, C = 200 Pa, phi = 30 deg,\n"
                "H_c = 0.141 m, a = 0.05 m, l = a / ceil(12 a / min(a, H)) (scenes.column_collapse); iterations: mean of the thermo samples of f_sph[1]; 1 rank, this machine. Plot: cohesive_cut_height.png.\n\n")


if __name__ == "__main__":
    main()
