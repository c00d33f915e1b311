"""Rank-count independence and restarts (2D dam break: atoms migrate between ranks)."""
from pathlib import Path

import numpy as np
import pytest

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import read_dump, read_thermo

FULL = "dump_modify     d sort id format float %.17g"
NSTEPS = 300  # 0.12 s of simulated time at dt <= 5e-4: the front crosses the 2- and 4-rank cuts


def short_deck(extra_top="", nsteps=NSTEPS, dump=NSTEPS):
    deck = scenes.dam_break(dim=2, a=0.1, t_end=1.0, thermo=50, dump=dump)
    deck = deck.replace("variable        nsteps index", "variable        nsteps_unused index")
    deck = deck.replace("run             ${nsteps}", f"run             {nsteps}")
    # every digit (the dump's default %g keeps 6, too few for the 1e-8 l bounds below)
    deck = deck.replace("dump_modify     d sort id", FULL)
    return extra_top + deck


def restart_deck(restart, nsteps, top=""):
    """A deck that reads `restart` (written by short_deck), defines the groups, `top` and the
    scene's styles again (fix ID sph: it finds its per-atom V in the file), dumps at the end
    and runs nsteps more. It defines no lattice."""
    lines = scenes.dam_break(dim=2, a=0.1, t_end=1.0, thermo=50, dump=nsteps).splitlines()
    keep = lines[lines.index(next(l for l in lines if l.startswith("pair_style"))):]
    body = "\n".join(l for l in keep if not l.startswith(("run", "timestep"))).replace("dump_modify     d sort id", FULL)
    return ("variable l equal 0.005\nvariable h equal 0.006\nvariable nsteps index 0\n"
            f"read_restart {restart}\ngroup fluid type 1\ngroup wall type 2\n"
            + top + body + f"\nrun {nsteps}\n")


def final_state(workdir, dim=2):
    """Final (x, y, vx, vy, p) ((x, y, z, vx, vy, vz, p) for dim 3) ordered by each atom's
    initial lattice position: create_atoms numbers atoms by rank, so IDs differ between rank
    counts. Also the last frame."""
    dump = next(Path(workdir).glob("dump.*"))
    first, fr = read_dump(dump, 0), read_dump(dump, -1)
    assert np.array_equal(first["id"], fr["id"])
    order = np.lexsort([np.round(first[c] / 1e-4) for c in "xyz"[:dim]][::-1])
    cols = ["x", "y", "z"][:dim] + ["vx", "vy", "vz"][:dim] + ["c_sph[4]"]
    return np.stack([fr[c] for c in cols], axis=1)[order], fr


def test_rank_count_independence(tmp_path):
    states, thermo = {}, {}
    for np_ in (1, 2, 4):
        d = tmp_path / f"np{np_}"
        # cut along x so that fluid crosses subdomain boundaries as the front advances
        _, log, out = run_deck(short_deck("processors * 1 1\n"), d, np=np_)
        states[np_], fr = final_state(d)
        thermo[np_] = read_thermo(log)[-1]
    assert states[1].shape[0] == 1406
    # atoms migrated: the box spans x = -0.02 .. 0.52, so 4 ranks cut it at 0.115, 0.25, 0.385
    # and 2 ranks at 0.25; all fluid starts at x < 0.101 (rank 0), and by the end 259 fluid
    # atoms are beyond 0.115 and 10 beyond 0.25 (measured): they moved to other ranks
    xf = fr["x"][fr["type"] == 1]
    print("fluid atoms beyond x = 0.115:", (xf > 0.115).sum(), "beyond 0.25:", (xf > 0.25).sum())
    assert (xf > 0.115).sum() >= 50 and (xf > 0.25).sum() >= 5
    for np_ in (2, 4):
        # identical iteration counts, and state equal to round-off: summation order differs
        # between decompositions (1e-16 per operation); 300 steps amplify that to ~1e-10 of
        # the spacing, so 1e-8 l separates round-off from a real ghost-exchange error
        # (a missing forward comm gives differences of order l).
        assert np.array_equal(thermo[np_]["f_sph[1]"], thermo[1]["f_sph[1]"])
        dx = np.abs(states[np_][:, :2] - states[1][:, :2]).max()
        dv = np.abs(states[np_][:, 2:4] - states[1][:, 2:4]).max()
        assert dx < 1e-8 * 0.005, f"{np_} ranks: max |dx| = {dx:.3g}"
        # velocities ~0.1-1 m/s: 1e-6 m/s is 1e5 times the measured round-off (1e-11) and far
        # below the order-1 difference of a missed exchange
        assert dv < 1e-6, f"{np_} ranks: max |dv| = {dv:.3g}"


def test_restart_continues_run(tmp_path):
    half = NSTEPS // 2
    ref = tmp_path / "ref"
    run_deck(short_deck(), ref)
    a = tmp_path / "a"
    deck = short_deck(nsteps=half, dump=0) + "write_restart restart.half\n"
    run_deck(deck, a)
    # second half: read the restart, redefine the styles (fix ID sph keeps its per-atom V);
    # no timestep: dt (adaptive here) comes from the restart file
    b = tmp_path / "b"
    run_deck(restart_deck("../a/restart.half", half), b)
    # same rank count and IDs carried by the restart: compare atom by atom (dumps sorted by id)
    fa = read_dump(next(ref.glob("dump.*")))
    fb = read_dump(next(b.glob("dump.*")))
    assert np.array_equal(fa["id"], fb["id"]) and fa["x"].size == 1406
    s_ref = np.stack([fa["x"], fa["y"], fa["vx"], fa["vy"]], axis=1)
    s_b = np.stack([fb["x"], fb["y"], fb["vx"], fb["vy"]], axis=1)
    assert np.abs(s_ref[:, :2] - np.stack([read_dump(next(ref.glob("dump.*")), 0)[k] for k in "xy"], 1)).max() > 0.01
    # restart writes exact doubles; only the re-sorted neighbour order differs (round-off)
    assert np.abs(s_b[:, :2] - s_ref[:, :2]).max() < 1e-8 * 0.005
    assert np.abs(s_b[:, 2:4] - s_ref[:, 2:4]).max() < 1e-6  # m/s: as the rank test above


@pytest.mark.parametrize("np_", [1, 2])
def test_second_run_starts_with_the_last_steps_output(tmp_path, np_):
    # `run 100` twice: the thermo row and dump frame written at the second run's setup show the
    # pressure, density error and iterations of the last step (as one long run would at that
    # step), not the p = 0 / e(x^n) that the first run's setup reports. The trajectory is not
    # involved (p restarts from 0 every step); only the output at run boundaries is.
    deck = short_deck(nsteps=100, dump=100)
    deck = deck.replace("thermo_style    custom step time ke", "compute         pmax fluid reduce max c_sph[4]\n"
                        "thermo_style    custom step time ke c_pmax")
    deck = deck.replace("thermo          50", "thermo          100")
    # a dump defined between the runs writes its first frame at the second run's setup
    deck += "dump d2 fluid custom 100 setup.txt id c_sph[4]\nrun 100\n"
    # 2 ranks (processors 2 1 1): the right-hand rank starts without fluid
    _, log, _ = run_deck(("processors 2 1 1\n" if np_ == 2 else "") + deck, tmp_path, np=np_)
    first, second = read_thermo(log)[-2:]
    end, start = {k: v[-1] for k, v in first.items()}, {k: v[0] for k, v in second.items()}
    assert start["Step"] == end["Step"] == 100
    assert end["c_pmax"] > 100.0  # a real pressure (the old build showed 0 at the next setup)
    for col in end:
        if col not in ("f_sph[6]", "f_sph[7]"):  # mean iterations and failures of *this* run
            assert start[col] == end[col], col
    at_setup = read_dump(tmp_path / "setup.txt", 0)
    assert at_setup["_step"] == 100
    # the dump's 6 significant digits
    assert at_setup["c_sph[4]"].max() == pytest.approx(end["c_pmax"], rel=1e-5)


def test_a_rank_the_fluid_leaves_keeps_running(tmp_path):
    # a free 4x4x4 blob falls through the z cut of 2 ranks (box z 0..40, cut at 20, blob from
    # z = 25 at 5 sigma/tau): the upper rank first holds it, then holds no fluid atom at all,
    # owned or ghost. An earlier neighbour-row build kept the last bounding box for that empty
    # rank and aborted (std::length_error). The run must finish, the blob must have crossed
    # (measured z_max 8.5 at step 400), and 1 and 2 ranks agree to round-off: iterations equal,
    # z_max to 1e-9 of the spacing, and the sum of the densities m varphi/V over the blob to
    # 1e-12 relative (the blob moves ballistically, so only this sum sees a pair lost at the
    # rank cut while the blob straddles z = 20, steps ~170-300: a pair at r = l adds
    # 2 m W(l) = 0.15 to the sum of 0.755).
    deck = """units           lj
dimension       3
boundary        f f f
atom_style      atomic
atom_modify     map array
lattice         sc 1.0 origin 0.5 0.5 0.5
region          box block 0 14 0 14 0 40 units box
create_box      1 box
region          fluid block 5 9 5 9 25 29 units box
create_atoms    1 region fluid
mass            * 1.0
group           fluid type 1
pair_style      vcsph 1.2 kernel wendland viscosity none
pair_coeff      * *
neighbor        1.0 bin
neigh_modify    every 1 delay 0 check yes
velocity        fluid set 0 0 -5
fix             sph fluid vcsph tol 0.01
timestep        0.01
compute         zmax fluid reduce max z
compute         sph fluid vcsph/atom
compute         rs fluid reduce sum c_sph[3]
thermo_style    custom step c_zmax f_sph[1] f_sph[2] c_rs
thermo_modify   norm no format float %.12g
thermo          10
run             400
"""
    deck = deck.replace("create_box", "processors      1 1 *\ncreate_box")
    th = {}
    for np_ in (1, 2):
        _, log, out = run_deck(deck, tmp_path / f"np{np_}", np=np_)
        th[np_] = read_thermo(log)[-1]
    z = th[2]["c_zmax"]
    assert z[0] > 28 and z[-1] < 20 - 3.4, z    # below the cut by more than 2h + skin
    assert np.array_equal(th[1]["f_sph[1]"], th[2]["f_sph[1]"])
    assert np.abs(th[1]["c_zmax"] - z).max() < 1e-9
    rs1, rs2 = th[1]["c_rs"], th[2]["c_rs"]
    assert rs1.min() > 0 and np.abs(rs2 / rs1 - 1.0).max() < 1e-12


def test_restart_written_before_the_first_run_continues_alike(tmp_path):
    # the delta table's grid anchor is the fix's l^d (doc/fix_vcsph.rst); a restart file written
    # before any run must carry it, since the reading deck defines no lattice (before, the
    # reading fix fell back to h^d and interpolated the table differently: Z off by 1.5e-5
    # relative within 25 steps). Same rank count, atoms by ID: round-off only, 1e-8 l as above.
    nsteps = 100
    ref = tmp_path / "ref"
    run_deck(short_deck(nsteps=nsteps, dump=nsteps), ref)
    a = tmp_path / "a"
    run_deck(short_deck(nsteps=0, dump=0).replace("run             0", "write_restart restart.pre"), a)
    deck2 = restart_deck("../a/restart.pre", nsteps, top="timestep 0.0002\n")
    assert "lattice" not in deck2
    b = tmp_path / "b"
    run_deck(deck2, b)
    fa, fb = (read_dump(next(d.glob("dump.*"))) for d in (ref, b))
    assert np.array_equal(fa["id"], fb["id"]) and fa["_step"] == fb["_step"] == nsteps
    for k in ("x", "y"):
        assert np.abs(fa[k] - fb[k]).max() < 1e-8 * 0.005, k


def gate_deck(runs, dump=150, tail=""):
    """The dam break held by a gate lifted at 4 m/s (walls that fix nve moves, adapt), run as
    `runs` (e.g. "run 70\nrun 80"), with a full-precision dump at step `dump`."""
    deck = scenes.dam_break(dim=2, a=0.1, t_end=1.0, thermo=10, gate=4.0)
    top = (f"dump            d all custom {dump} dump.gate id type x y vx vy\n"
           "dump_modify     d sort id format float %.17g\n")
    return deck.replace("run             ${nsteps}", top + runs + "\n" + tail)


GATE_AFTER_RESTART = """variable l equal 0.005
read_restart ../split/restart.{split}
pair_style vcsph 0.006 kernel wendland viscosity standard 0.001
pair_coeff * *
neighbor 0.005 bin
neigh_modify every 1 delay 0 check yes
fix grav fluid gravity 9.81 vector 0 -1 0
fix sph fluid vcsph boundary wall tol 0.01 adapt 0.0003125 0.25
fix lift gate nve
fix hold gate setforce 0 0 0
dump d all custom {total} dump.gate id type x y vx vy
dump_modify d sort id format float %.17g
run 80
"""


@pytest.mark.parametrize("np_,split", [(1, 70), (2, 70), (1, 200), (2, 200)])
def test_moving_walls_split_and_restarted_runs_are_the_uninterrupted_run(tmp_path, np_, split):
    # the gate has moved 8.8 cm over the floor by step 70 (t = 0.022 s). Each run's setup took
    # the walls' V_b again where they then were (up to 29 % different near the plate), so the
    # continued run left the uninterrupted one at once: max error 12x at step 71, 3 mm and
    # 1 m/s at step 80, the front 1.15 cm off at step 150 (rank/restart review). The V_b of the
    # first setup are kept (and read from the restart file) while h, the kernel and the walls
    # are unchanged, so the three runs agree to round-off (the restart re-sorts neighbours).
    # Step 200 is not a list build: the setup wraps the shrink-wrapped top again, and a
    # changed box length along that non-periodic axis took the V_b again too (570 atoms 1.8 mm
    # and 0.49 m/s off 10 steps later; rank/restart review)
    runs = {}
    total = split + 80
    for name, runs_ in ((("whole", f"run {total}"), ("split", f"run {split}\nwrite_restart restart.{split}\nrun 80"))):
        run_deck(gate_deck(runs_, dump=total), tmp_path / name, np=np_)
        runs[name] = read_dump(tmp_path / name / "dump.gate", -1)
    run_deck(GATE_AFTER_RESTART.format(split=split, total=total), tmp_path / "restarted", np=np_)
    runs["restarted"] = read_dump(tmp_path / "restarted" / "dump.gate", -1)
    a = runs["whole"]
    first = read_dump(tmp_path / "whole" / "dump.gate", 0)
    gate = (a["type"] == 2) & (a["y"] - first["y"] > 0.05)
    assert gate.sum() > 50  # the plate did move (4 m/s for 0.047 s)
    for name in ("split", "restarted"):
        b = runs[name]
        assert np.array_equal(a["id"], b["id"])
        # round-off of the re-neighboured sums grown over 80 steps: measured below 1e-14 m and
        # 1e-11 m/s; 1e-8 l and 1e-6 m/s leave room and are far below the 3 mm and 1 m/s before
        assert np.abs(b["x"] - a["x"]).max() < 1e-8 * 0.005 and np.abs(b["y"] - a["y"]).max() < 1e-8 * 0.005, name
        assert np.abs(b["vx"] - a["vx"]).max() < 1e-6 and np.abs(b["vy"] - a["vy"]).max() < 1e-6, name
