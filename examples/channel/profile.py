#!/usr/bin/env python
"""Run the two channel decks (wall noslip, laplacian) and plot their final velocity profiles
against the analytic Poiseuille and Couette profiles; also the Poiseuille deck with the
standard form and with wall slip. Prints the profile errors; writes examples/channel/channel.png
(about 4 s).

  .venv/bin/python examples/channel/profile.py
"""
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from vcsph import analysis, scenes

HERE = Path(__file__).resolve().parent
LMP = str(Path(sys.executable).parent / "lmp")
L, N, NU, G, U = 1.0e-3, 20, 1.0e-3, 0.1, 0.005


def profile(deck, wd):
    (wd / "in.deck").write_text(deck)
    subprocess.run([LMP, "-in", "in.deck", "-log", "log.deck", "-screen", "none"], cwd=wd, check=True)
    fr = analysis.read_dump(wd / "dump.channel.lammpstrj")
    rows = np.round((fr["y"] - fr["y"].min()) / L).astype(int)
    return (np.array([fr["y"][rows == r].mean() for r in range(N)]),
            np.array([fr["vx"][rows == r].mean() for r in range(N)]))


def main():
    y0, y1 = scenes.channel_planes()
    runs = {"Poiseuille, laplacian, noslip": (scenes.channel(dump=6000), "pois"),
            "Poiseuille, standard, noslip": (scenes.channel(form="standard", dump=6000), "pois"),
            "Poiseuille, laplacian, slip": (scenes.channel(wall="slip", dump=6000), "plug"),
            "Couette, laplacian, noslip": (scenes.channel(g=0.0, top_u=U, dump=6000), "cou")}
    fig = Figure(figsize=(9, 4))
    ax1, ax2 = fig.subplots(1, 2)
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, (deck, kind)) in enumerate(runs.items()):
            wd = Path(tmp) / str(k)
            wd.mkdir()
            y, u = profile(deck, wd)
            if kind == "cou":
                ua, scale, ax = U * (y - y0) / (y1 - y0), U, ax2
            else:
                ua, ax = G / (2 * NU) * (y - y0) * (y1 - y), ax1
                scale = ua.max()
            if kind != "plug":
                print(f"{label}: rms {100 * np.sqrt(np.mean((u - ua) ** 2)) / scale:.2f} % of the peak, "
                      f"mean {100 * (u.mean() / ua.mean() - 1):+.1f} %")
            else:
                print(f"{label}: plug flow, u = {u.mean():.4g} m/s everywhere (g t = {G * 0.3:.4g})")
                continue
            ax.plot(u * 1e3, y * 1e3, "o", ms=4, label=label)
            if label.startswith(("Poiseuille, laplacian", "Couette")):
                yy = np.linspace(y0, y1, 100)
                ax.plot((G / (2 * NU) * (yy - y0) * (y1 - yy) if kind == "pois" else U * (yy - y0) / (y1 - y0)) * 1e3,
                        yy * 1e3, "k-", lw=1, label="analytic")
    for ax, title in ((ax1, "Poiseuille (g = 0.1 m/s^2), t = 0.3 s"), (ax2, "Couette (top wall 5 mm/s), t = 0.3 s")):
        ax.set_xlabel("u (mm/s)")
        ax.set_ylabel("y (mm)")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "channel.png", dpi=110)
    print("wrote", HERE / "channel.png")


if __name__ == "__main__":
    main()
