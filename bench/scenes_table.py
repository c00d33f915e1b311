"""Per-scene numbers (issue 3): particles, wall time per step, mean PCISPH iterations, mean and
max density error, from the examples' reference logs (1 rank, this machine). Rerun an example
to refresh its log; this script only reads them.

  .venv/bin/python bench/scenes_table.py   -> prints a Markdown table, writes bench/scenes_table.md
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from vcsph.analysis import group_count, loop_time, read_thermo  # noqa: E402
from benchlib import write_table  # noqa: E402

PAPER = {"bucket-3d": "39k, 0.091 s, 3.9", "rayleigh-taylor": "48k, 0.093 s, 3.1 (3D)"}


def main():
    rows = ["| scene | particles (fluid + wall) | steps | wall s / step | mean iterations | mean density error (avg over run / max) | max density error | paper Table 1 (particles, s/step, iterations) |",
            "|---|---|---|---|---|---|---|---|"]
    for log in sorted(ROOT.glob("examples/*/log.*.g++.1")):
        name = log.name.split(".")[2]
        text = log.read_text()
        th = read_thermo(text)[-1]
        loop, _, steps, _ = loop_time(text)
        # a deck whose thermo lacks a column (the channel decks print no f_sph[6]) gets n/a there
        def col(key, fmt):
            return fmt(th[key]) if key in th else "n/a"
        rows.append(f"| {name} | {group_count(text, 'fluid')} + {group_count(text, 'wall')} | {steps} | {loop / steps:.2e} | "
                    f"{col('f_sph[6]', lambda c: f'{c[-1]:.2f}')} | "
                    f"{col('f_sph[2]', lambda c: f'{c[1:].mean():.2e} / {c[1:].max():.2e}')} | "
                    f"{col('f_sph[3]', lambda c: f'{c[1:].max():.2e}')} | {PAPER.get(name, '')} |")
    write_table(rows, "scenes_table.md",
                "# Scenes: speed and solver health (1 rank, 2-core machine, reference logs of examples/)\n\n"
                "Written by `bench/scenes_table.py`. Paper numbers: GeForce 560 Ti GPU.\n\n")


if __name__ == "__main__":
    main()
