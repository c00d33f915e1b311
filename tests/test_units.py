"""No unit system is built in: a scene written in si, cgs and (awkward) lj units runs the same
flow. Every number of the deck with a dimension L^a M^b T^c is scaled by SL^a SM^b ST^c (target
units per metre, kilogram, second); in 2D a LAMMPS mass is per unit depth, so the viscosity mu is
M/T and pressure M/T^2. thermo_modify norm no: lj would divide the extensive columns by the atom count."""
import numpy as np
import pytest

from conftest import run_deck
from vcsph.analysis import read_thermo

DECK = """
units {units}
dimension 2
boundary f f p
atom_style atomic
lattice sq {lattice} origin 0.5 0.5 0.0
region box block {L[-0.05]} {L[0.18]} {L[-0.05]} {L[0.3]} {L[-0.5]} {L[0.5]} units box
create_box 2 box
region fl block {L[0]} {L[0.1]} {L[0.03]} {L[0.11]} INF INF units box
region bot block {L[-0.03]} {L[0.13]} {L[-0.03]} {L[0]} INF INF units box
region lft block {L[-0.03]} {L[0]} {L[0]} {L[0.12]} INF INF units box
region rgt block {L[0.1]} {L[0.13]} {L[0]} {L[0.12]} INF INF units box
region wl union 3 bot lft rgt
create_atoms 1 region fl
create_atoms 2 region wl
mass * {mass}
group fluid type 1
group wall type 2
velocity fluid set {vel} 0 0 units box
pair_style vcsph {L[0.012]} viscosity standard {mu}
pair_coeff * *
neighbor {L[0.01]} bin
fix g fluid gravity {g} vector 0 -1 0
fix sph fluid vcsph boundary wall tol 0.01 adapt {dtmax} 0.05
timestep {dt}
thermo_style custom step time ke f_sph[1] f_sph[2] f_sph[3] f_sph[4] f_sph[5]
thermo_modify norm no format float %.15g
thermo 10
run 200
"""

SYSTEMS = {  # units, SL, SM, ST
    "si": ("si", 1.0, 1.0, 1.0),
    "cgs": ("cgs", 100.0, 1000.0, 1.0),
    "lj": ("lj", 1.0 / 0.007, 1.0 / 0.3, 1.0 / 0.0123),
}


class _Scaled:
    def __init__(self, s):
        self.s = s

    def __getitem__(self, x):
        return repr(float(x) * self.s)


def deck(units, SL, SM, ST):
    spacing = 0.01 * SL
    # lj's lattice argument is a reduced number density, the others' a spacing
    lattice = repr(1.0 / spacing ** 2) if units == "lj" else repr(spacing)
    return DECK.format(units=units, lattice=lattice, L=_Scaled(SL), mass=repr(0.1 * SM),
                       vel=repr(0.2 * SL / ST), mu=repr(1e-3 * SM / ST), g=repr(9.81 * SL / ST ** 2),
                       dtmax=repr(2e-3 * ST), dt=repr(2e-4 * ST))


@pytest.fixture(scope="module")
def si_run(tmp_path_factory):
    _, log, _ = run_deck(deck(*SYSTEMS["si"]), tmp_path_factory.mktemp("si"))
    return read_thermo(log)[-1]


@pytest.mark.parametrize("name", ["cgs", "lj"])
def test_other_units_run_the_same_flow(tmp_path, si_run, name):
    units, SL, SM, ST = SYSTEMS[name]
    _, log, _ = run_deck(deck(units, SL, SM, ST), tmp_path)
    th = read_thermo(log)[-1]
    scale = {"Time": ST, "KinEng": SM * SL ** 2 / ST ** 2, "f_sph[1]": 1.0, "f_sph[2]": 1.0,
             "f_sph[3]": 1.0, "f_sph[4]": ST, "f_sph[5]": SL ** 2}
    assert np.array_equal(th["Step"], si_run["Step"])
    assert len(np.unique(si_run["f_sph[4]"])) > 15  # adapt's speed limit is at work
    # the iteration counts are integers: equal
    assert np.array_equal(th["f_sph[1]"], si_run["f_sph[1]"])
    for col, s in scale.items():
        ref, got = si_run[col], th[col] / s
        # the scaled inputs differ from the SI ones by round-off (x 100 is not exact in binary);
        # over these 200 steps (a thrown block falls, lands and splashes; the cfl limit sets a
        # dt that changes every step) that grows to 1.3e-10 relative (measured), and a
        # perturbation of 1e-15 in the inputs grows to a few 1e-9 in a sloshing flow (units
        # audit); a constant with units would shift a column by far more (metal's missing
        # ftm2v: 100 %)
        assert np.allclose(got, ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max()), col
