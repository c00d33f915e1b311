"""Examples: decks match their builders, and shortened runs reproduce the reference logs
column by column (in the manner of LAMMPS's tools/regression-tests)."""

import numpy as np
import pytest

from conftest import ROOT, reference_log, run_deck
from vcsph import scenes
from vcsph.analysis import read_thermo

EXAMPLES = sorted(scenes.EXAMPLES)


@pytest.mark.parametrize("rel", EXAMPLES)
def test_deck_matches_builder(rel):
    assert (ROOT / rel).read_text() == scenes.EXAMPLES[rel](), f"rerun `make examples` for {rel}"


@pytest.mark.parametrize("rel", EXAMPLES)
def test_example_against_reference_log(rel, tmp_path):
    deck = ROOT / rel
    name = deck.name[3:]
    log_ref = reference_log(deck.parent, name)
    assert log_ref, f"no reference log for {rel}"
    ref = read_thermo(log_ref)[-1]
    nshort = int(ref["Step"][min(4, len(ref["Step"]) - 1)])  # the first few thermo rows
    _, log, _ = run_deck(deck.read_text(), tmp_path, variables={"nsteps": nshort})
    new = read_thermo(log)[-1]
    n = len(new["Step"])
    assert n >= 3 and np.array_equal(new["Step"], ref["Step"][:n])
    for col, vals in new.items():
        r = ref[col][:n]
        # same build on the same kind of machine is bitwise equal; the tolerance admits
        # another compiler's round-off over a few hundred steps (relative 1e-6 of the column's
        # scale, so near-zero entries of a column are judged against its largest value)
        scale = max(np.abs(r).max(), 1e-300)
        assert np.allclose(vals, r, rtol=1e-6, atol=1e-6 * scale), f"{rel}: column {col}"


# Whole runs, where they are cheap (each under ~6 s) and their flow does not splash or mix:
# there round-off stays round-off to the end, so every row of the reference log must come back
# (a claims check found the bucket and Rayleigh-Taylor logs stale, which the first rows above
# could not see). Those two, whose splash and mixing turn summation order into 10-40 % of the
# final kinetic energy, and the 19 s 3D instant snow keep the shortened comparison only.
WHOLE = ["examples/channel/in.channel", "examples/channel/in.channel-couette",
         "examples/cohesive-cut/in.cohesive-cut", "examples/cohesive-cut/in.cohesive-cut-tall",
         "examples/column-collapse/in.column-collapse", "examples/dam-break/in.dam-break",
         "examples/dam-break/in.dam-break-3d", "examples/hydrostatic/in.hydrostatic",
         "examples/hydrostatic/in.hydrostatic-3d", "examples/instant-snow/in.instant-snow",
         "examples/sand-pile/in.sand-pile", "examples/sloshing/in.sloshing",
         "examples/snow-compaction/in.snow-compaction", "examples/snow-compaction/in.snow-compaction-cohesive",
         "examples/two-layer-column/in.two-layer-column"]


@pytest.mark.parametrize("rel", WHOLE)
def test_whole_example_run_against_reference_log(rel, tmp_path):
    deck = ROOT / rel
    ref_blocks = read_thermo(reference_log(deck.parent, deck.name[3:]))
    _, log, _ = run_deck(deck.read_text(), tmp_path)
    new_blocks = read_thermo(log)
    assert len(new_blocks) == len(ref_blocks)
    for new, ref in zip(new_blocks, ref_blocks):
        assert np.array_equal(new["Step"], ref["Step"]), rel
        for col, vals in new.items():
            # 1e-6 of the column's scale admits another compiler's round-off, which in these
            # laminar and settling flows stays far below it to the end: the logs of 13-14 Dec
            # come back from today's build, after the summation-order change that parted the
            # splashing bucket at step 1870, bit for bit but for the 3D column (2.9e-9) and the
            # 2D instant snow (5.3e-10)
            scale = max(np.abs(ref[col]).max(), 1e-300)
            assert np.allclose(vals, ref[col], rtol=1e-6, atol=1e-6 * scale), f"{rel}: column {col}"
