"""Paired particles at the end of the example scenes (free-surface pairing: doc/fix_vcsph.rst
"surface relative", doc/granular_limits.rst): each example deck as it is, and some with one
keyword changed, run to its end with a final write_dump; vcsph.analysis.close_pairs counts the
fluid particles whose nearest fluid neighbour lies closer than half their own spacing, how many
of them lie within one spacing of the top, and the closest pair. A baseline for a free-surface
model that would remove the pairing (ALGORITHM.md 7 has none). About 40 s on 1 rank.

  .venv/bin/python bench/pairing.py   -> prints a Markdown table, writes bench/pairing.md
"""
import sys
import tempfile
from pathlib import Path

from benchlib import run_measured, write_table  # noqa: E402
from vcsph import analysis, scenes  # noqa: E402

FINAL = "\nwrite_dump all custom dump.final id type x y z c_sph[1] modify sort id\n"


def fix_line_replace(deck, old, new):
    """The deck with `old` replaced by `new` on its fix vcsph line (which must hold `old`)."""
    lines = deck.split("\n")
    k = [i for i, s in enumerate(lines) if s.startswith("fix             sph ")]
    if len(k) != 1 or old not in lines[k[0]]:
        raise RuntimeError(f"no fix vcsph line holding {old!r}")
    lines[k[0]] = lines[k[0]].replace(old, new)
    return "\n".join(lines)


def cases():
    ex = {rel.split("/")[-1][3:]: fn for rel, fn in scenes.EXAMPLES.items()}
    hydro = ex["hydrostatic"]()
    snow = ex["snow-compaction"]()
    granular = " surface relative granular fluid 35.0 0.0 1.0"
    return [
        ("hydrostatic (surface floor, 1 s)", hydro),
        ("hydrostatic, surface relative", fix_line_replace(hydro, " tol 0.01", " tol 0.01 surface relative")),
        ("dam break (to t = 0.25 s)", ex["dam-break"]()),
        ("bubbles (surface relative, to 1.5 s)", ex["bubbles"]()),
        ("rayleigh-taylor (surface relative, to 1.67 s)", ex["rayleigh-taylor"]()),
        ("bucket (150 -> 100 -> 200 %)", ex["bucket"]()),
        ("snow compaction (granular, V x0.5)", snow),
        ("snow compaction as a fluid, surface floor", fix_line_replace(snow, granular, "")),
        ("snow compaction as a fluid, surface relative", fix_line_replace(snow, granular, " surface relative")),
        ("snow compaction, cohesive (C = 1000 Pa)", ex["snow-compaction-cohesive"]()),
    ]


def main():
    rows = ["| scene | fluid particles | paired (< 0.5 spacing) | of them at the top | closest pair (spacings) | median nearest neighbour (spacings) | wall s |",
            "|---|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, deck) in enumerate(cases()):
            work = Path(tmp) / str(k)
            _, _, (wall, _, _, _) = run_measured(deck + FINAL, work)
            got = analysis.close_pairs(analysis.read_dump(work / "dump.final"))  # the scenes are 2D
            rows.append(f"| {name} | {got['of']} | {got['n']} | {got['n_top']} | {got['min']:.3g} | "
                        f"{got['median']:.3f} | {wall:.1f} |")
            print(rows[-1], file=sys.stderr)
    write_table(rows, "pairing.md",
                "# Paired particles at the end of the example scenes (1 rank)\n\n"
                "Written by `bench/pairing.py`: `vcsph.analysis.close_pairs` (nearest fluid neighbour "
                "closer than half the particle's spacing V^(1/d); 'at the top': within one spacing of the "
                "highest particle) on the state where each deck ends.\n\n")


if __name__ == "__main__":
    main()
