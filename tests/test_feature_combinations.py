"""Features together, on 1 and 2 ranks: each feature has its own rank-count test, but their
code paths meet (the no-slip wall velocities with moving walls, volume schedules and the
unweighted density; the virial with all of them). On the 2D dam break cut across its height
(processors 1 * 1, 1 1 * in 3D: the column's top falls through the cut), 200 steps, the 2-rank run must be
the 1-rank run to round-off, as in tests/test_mpi_restart.py."""
import re

import numpy as np
import pytest

from conftest import run_deck
from test_mpi_restart import final_state
from vcsph import scenes
from vcsph.analysis import read_dump, read_thermo

NSTEPS = 200
L = 0.005  # the deck's spacing (a / 20)


def combo_deck(wall="noslip", visc="standard", kernel="wendland", fix_extra="", gate=None, top="", dim=2):
    # 3D at l = a/10 (1000 fluid atoms), so that it costs what the 2D runs do
    deck = scenes.dam_break(dim=dim, a=0.1, l=L if dim == 2 else 2 * L, t_end=1.0, thermo=50, dump=NSTEPS,
                            wall=wall, kernel=kernel, fix_extra=fix_extra, gate=gate)
    deck = deck.replace("variable        nsteps index", "variable        nsteps_unused index")
    deck = deck.replace("run             ${nsteps}", f"run             {NSTEPS}")
    # every digit: the dump's default %g keeps 6, too few for the 1e-8 l bound
    deck = deck.replace("dump_modify     d sort id", "dump_modify     d sort id format float %.17g")
    if visc != "standard":
        assert "viscosity standard" in deck
        deck = deck.replace("viscosity standard", f"viscosity {visc}")
    return ("processors 1 * 1\n" if dim == 2 else "processors 1 1 *\n") + deck.replace("fix             sph ", top + "fix             sph ", 1)


# a schedule 0.5 %/0.01 s (2.5e-4 per step: below tol, no rate warning)
RAMP = "variable r equal 1.0+0.5*time\n"

COMBOS = {
    "noslip + volume schedule": dict(fix_extra=" volume fluid v_r", top=RAMP),
    "noslip + gate (moving walls)": dict(gate=4.0),
    "noslip laplacian + cubic + unweighted + surface relative":
        dict(visc="laplacian", kernel="cubic", fix_extra=" density unweighted surface relative"),
    "noslip laplacian + schedule + gate + virial": dict(visc="laplacian", fix_extra=" volume fluid v_r",
                                                         top=RAMP, gate=4.0),
    "slip + schedule + unweighted + virial": dict(wall="slip", fix_extra=" volume fluid v_r density unweighted",
                                                  top=RAMP),
    "3D noslip laplacian + schedule + virial": dict(dim=3, visc="laplacian", fix_extra=" volume fluid v_r", top=RAMP),
}


@pytest.mark.parametrize("name", list(COMBOS))
def test_feature_combinations_are_rank_count_independent(tmp_path, name):
    kw = COMBOS[name]
    dim = kw.get("dim", 2)
    deck = combo_deck(**kw)
    virial = "virial" in name
    if virial:
        # the virial part alone (press holds the kinetic part, which is never 0: test audit)
        deck = deck.replace("thermo_style", "fix_modify      sph virial yes\ncompute pv all pressure NULL virial\n"
                            "thermo_style", 1).replace(" v_front\n", " v_front c_pv\n", 1)
        assert " v_front c_pv\n" in deck
    states, th, logs = {}, {}, {}
    for np_ in (1, 2):
        d = tmp_path / f"np{np_}"
        _, log, out = run_deck(deck, d, np=np_)
        assert "WARNING" not in out, out[-2000:]
        states[np_], _ = final_state(d, dim)
        th[np_], logs[np_] = read_thermo(log)[-1], log
        assert th[np_]["Step"][-1] == NSTEPS
    assert np.isfinite(states[1]).all()
    if kw.get("top") == RAMP:  # the schedule ran: the fluid's volume sum(V) is r(t) times its
        # start (thermo prints 10 digits)
        t, vol = th[1]["Time"], th[1]["f_sph[5]"]
        assert t[-1] > 0.05 and np.allclose(vol / vol[0], 1.0 + 0.5 * t, rtol=1e-9, atol=0)
    # particles changed ranks: the column's top fell through the 2-rank cut (half the box's
    # height; measured 41 to 120 fluid particles dropped below it from above, 194 in 3D)
    box = re.search(r"Created orthogonal box = \((\S+) (\S+) (\S+)\) to \((\S+) (\S+) (\S+)\)", logs[1])
    cut = 0.5 * (float(box.group(dim)) + float(box.group(3 + dim)))
    dump = next((tmp_path / "np1").glob("dump.*"))
    a, b = read_dump(dump, 0), read_dump(dump, -1)
    fl, up = a["type"] == 1, "yz"[dim - 2]
    crossed = ((a[up][fl] > cut) & (b[up][fl] < cut)).sum()
    print(name, "cut", cut, "crossed", crossed)
    assert crossed >= 20
    # round-off only: identical iteration counts, positions to 1e-8 l (test_mpi_restart's bound)
    assert np.array_equal(th[1]["f_sph[1]"], th[2]["f_sph[1]"])
    assert np.abs(states[1][:, :dim] - states[2][:, :dim]).max() < 1e-8 * L
    # velocities to 1e-6 m/s: about 1e-4 of the column's speeds (~1e-2 m/s), 1e5 times the
    # measured round-off (1e-11), as in test_mpi_restart
    assert np.abs(states[1][:, dim:2 * dim] - states[2][:, dim:2 * dim]).max() < 1e-6
    if virial:
        # the SPH virial (fix pressure force and pair viscosity, with fix gravity's none) on 1
        # and 2 ranks: the same pair sums split between ranks, to the printed 10 digits
        p1, p2 = th[1]["c_pv"], th[2]["c_pv"]
        assert np.abs(p1[1:]).min() > 0 and np.allclose(p1, p2, rtol=1e-8, atol=1e-8 * np.abs(p1).max())
