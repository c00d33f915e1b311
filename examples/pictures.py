#!/usr/bin/env python
"""Draw the pictures of the granular examples and the bubbles from fresh runs of their decks.

Each deck of examples/<name>/ runs as it is, with one more dump whose frames come at fixed
simulated times (`dump_modify every/time`: the first step at or after each time, also under
`adapt`); the frames are drawn side by side with vcsph.analysis.plot_frames, titled with
what the README quotes (the flank angles of the sand pile by vcsph.analysis.heap_angles, the
volume ratio of the instant snow, the bubbles' and the snow layer's mean height). Writes examples/<name>/<name>.png;
about 20 s in all.

  .venv/bin/python examples/pictures.py [sand-pile] [column-collapse] [instant-snow] [bubbles] [snow-compaction]
"""
import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from vcsph import analysis

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def sand_pile_titles(frames, times):
    out = ["t = 0 (36 deg flanks)"]
    for fr, t in zip(frames[1:], times[1:]):
        left, right, _ = analysis.heap_angles(fr)
        out.append(f"t = {t:g} s: {left:.1f} / {right:.1f} deg")
    return out


def snow_titles(frames, times):
    r = [np.mean(fr["c_sph[1]"][fr["type"] != 2]) / np.mean(frames[0]["c_sph[1]"][frames[0]["type"] != 2])
         for fr in frames]
    return ["t = 0", f"t = {times[1]:g} s (collapsed, V x{r[1]:.1f})", f"t = {times[2]:g} s (V x{r[2]:.1f}), colour: V"]


def compaction_titles(frames, times):
    yb = [np.mean(fr["y"][fr["type"] != 2]) for fr in frames]
    return [f"t = {t:g} s: mean height {100 * y:.2f} cm" + (", colour: p" if k == len(times) - 1 else "")
            for k, (t, y) in enumerate(zip(times, yb))]


def bubble_titles(frames, times):
    yb = [np.mean(fr["y"][fr["type"] == 3]) for fr in frames]
    return [f"t = {t:g} s: bubbles at {100 * y:.1f} cm" + (", colour: V" if k == len(times) - 1 else "")
            for k, (t, y) in enumerate(zip(times, yb))]


# name: (times of the frames, colour column, titles from (frames, times))
SCENES = {
    "sand-pile": ((0.0, 0.75, 1.5), "c_sph[4]", sand_pile_titles),
    "column-collapse": ((0.0, 0.5, 1.0), "c_sph[4]",
                        lambda fr, t: ["t = 0 (a = 2)", f"t = {t[1]:g} s", f"t = {t[2]:g} s (at rest), colour: pressure"]),
    "instant-snow": ((0.0, 0.4, 1.6), "c_sph[1]", snow_titles),
    "bubbles": ((0.0, 0.75, 1.5), "c_sph[1]", bubble_titles),
    "snow-compaction": ((0.0, 0.5, 1.5), "c_sph[4]", compaction_titles),
}


def draw(name, workdir):
    times, color, titles = SCENES[name]
    every = min(t for t in times if t > 0)
    assert all(abs(t / every - round(t / every)) < 1e-9 for t in times), "times: multiples of the first"
    deck = (HERE / name / f"in.{name}").read_text()
    pic = (f"dump            pic all custom 1 dump.pic id type x y z c_sph[1] c_sph[4]\n"
           f"dump_modify     pic sort id every/time {every} first yes\n")
    assert deck.count("\nrun ") == 1
    (workdir / f"in.{name}").write_text(deck.replace("\nrun ", "\n" + pic + "run ", 1))
    subprocess.run([str(BIN / "lmp"), "-in", f"in.{name}", "-log", "log.pic", "-nocite"], cwd=workdir,
                   check=True, stdout=subprocess.DEVNULL)
    frames = [analysis.read_dump(workdir / "dump.pic", int(round(t / every))) for t in times]
    path = HERE / name / f"{name}.png"
    analysis.plot_frames(frames, path, color=color, titles=titles(frames, times))
    print(f"{path.relative_to(HERE.parent)}: {' | '.join(titles(frames, times))}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help=f"any of {', '.join(SCENES)} (default: all)")
    args = ap.parse_args()
    bad = [n for n in args.names if n not in SCENES]
    if bad:
        ap.error(f"no picture for {', '.join(bad)}; choose from {', '.join(SCENES)}")
    root = Path(tempfile.mkdtemp(prefix="vcsph_pictures_"))
    try:
        for name in args.names or list(SCENES):
            (root / name).mkdir()
            draw(name, root / name)
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
