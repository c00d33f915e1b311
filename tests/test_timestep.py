"""Adaptive time step (ALGORITHM.md 9): the first choice takes the estimate, later ones grow
by at most 1.2x per step."""
import numpy as np

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import read_thermo


def _deck(timestep_line):
    deck = scenes.dam_break(dim=2, a=0.1, t_end=1.0, thermo=1)
    assert "timestep        0.0002" in deck
    return deck.replace("timestep        0.0002", timestep_line)


def test_initial_timestep_does_not_matter(tmp_path):
    # The deck's timestep only seeds adapt. Without the rule, a deck that forgets `timestep`
    # (LAMMPS's SI default 1e-8 s) grew dt by 1.2x per step from 1e-8 s while PCISPH removed
    # the initial packing error (2 %) within each tiny step: KE 8e6 J at step 1, measured.
    runs = {}
    for name, line in (("given", "timestep        0.0002"), ("default", ""), ("tiny", "timestep 1e-12")):
        _, log, _ = run_deck(_deck(line), tmp_path / name, variables={"nsteps": 60})
        runs[name] = read_thermo(log)[-1]
    ref = runs["given"]
    dt = ref["f_sph[4]"]
    # step 1 takes the estimate (dtmax 5e-4 here: the dam break at rest limits nothing else)
    assert dt[1] == 5e-4
    for name in ("default", "tiny"):
        th = runs[name]
        assert th["f_sph[4]"][0] != dt[0]  # the seeds differ ...
        # ... and nothing after step 0 does: same arithmetic, so equal to the last digit
        assert np.array_equal(th["f_sph[4]"][1:], dt[1:]), name
        assert np.array_equal(th["KinEng"][1:], ref["KinEng"][1:]), name
    # later choices grow by at most 1.2x per step (the column is released: v grows, dt may
    # drop, never jump up)
    assert np.all(dt[2:] <= 1.2 * dt[1:-1] * (1 + 1e-12))
    # and the released column stays sane: kinetic energy of the fall, not of an explosion
    # (m g dh for 800 particles of 0.025 kg falling < 1 cm in 0.03 s: below 2 J)
    assert ref["KinEng"].max() < 2.0
