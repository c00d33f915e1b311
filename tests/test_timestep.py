"""Adaptive time step (ALGORITHM.md 9): the first choice takes the estimate, later ones grow
by at most 1.2x per step; the predictions stay inside the neighbour list."""
import re

import numpy as np

from conftest import run_deck, run_python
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


COLLIDE = """
units si
dimension 2
boundary p p p
atom_style atomic
atom_modify map array
lattice sq 0.01 origin 0.5 0.5 0.0
region box block 0 0.4 0 0.1 -0.005 0.005 units box
create_box 1 box
region a block 0.02 0.16 INF INF INF INF units box
region b block 0.22 0.36 INF INF INF INF units box
create_atoms 1 region a
create_atoms 1 region b
mass * 0.1
group a region a
group b region b
displace_atoms b move -0.003 0 0 units box
velocity a set 2.4 0 0 units box
velocity b set -2.4 0 0 units box
pair_style vcsph 0.012
pair_coeff * *
neighbor ${skin} bin
neigh_modify every 1 delay 0 check yes
fix sph all vcsph tol 0.01
timestep 0.001
thermo_style custom step ke f_sph[2]
thermo_modify format float %.15g
thermo 1
run 40
"""


def test_predictions_never_outrun_the_neighbour_list(workdir):
    # Two blocks meet head-on at 2 x 2.4 m/s, dt v = 0.24 skin for skin = l: LAMMPS rebuilds the
    # list once an atom has moved skin/2 (every third step), but x* = x + dt v* lies one step
    # further, so on its own the list would lack pairs that close in from beyond 2h + skin (with
    # LAMMPS's trigger alone this deck's ke differed by 2.7e-2 from a run with skin 4 l, which
    # covers every pair, after 10 builds). Fix vcsph asks for the build a step early, so both
    # skins give the same pairs and the runs differ by the summation order only (measured 7e-14
    # in ke, 7e-16 in the mean density error; bounds 1e-9 and 1e-12, far below a missed pair's
    # 1e-2 and 2e-4), after 15 builds (asserted >= 12; LAMMPS's own trigger gave 10), and no
    # prediction went beyond the list (no warning). On 2 ranks (the blocks meet across the rank
    # boundary) the same to round-off, and no rank waits for another (the reach is reduced).
    rows, builds = {}, {}
    for skin, np_ in ((0.01, 1), (0.04, 1), (0.01, 2)):
        deck = COLLIDE if np_ == 1 else COLLIDE.replace("create_box 1 box", "processors 2 1 1\ncreate_box 1 box")
        _, log, out = run_deck(deck, workdir / f"{skin}-{np_}", np=np_, variables={"skin": skin})
        rows[skin, np_] = read_thermo(log)[-1]
        builds[skin, np_] = int(re.search(r"Neighbor list builds = (\d+)", log).group(1))
        assert "skin closer" not in out
    b = rows[0.04, 1]
    for key in ((0.01, 1), (0.01, 2)):
        a = rows[key]
        assert len(a["Step"]) == 41
        assert np.max(np.abs(a["KinEng"] - b["KinEng"]) / b["KinEng"]) < 1e-9
        assert np.max(np.abs(a["f_sph[2]"] - b["f_sph[2]"])) < 1e-12
    print(builds, [float(np.max(np.abs(rows[k]["KinEng"] - b["KinEng"]) / b["KinEng"])) for k in ((0.01, 1), (0.01, 2))])
    assert builds[0.01, 1] >= 12


def test_a_step_too_long_for_the_skin_is_warned_but_a_drift_is_not(workdir):
    # dt v = 0.6 skin: two blocks closing in at 2 x 6 m/s bring atoms 1.2 skin closer within
    # one prediction, more than any list can hold: this step's predictions went beyond the
    # list (first WARNING) and the next ones would even from a fresh list (second). The same
    # blocks drifting together at 6 m/s keep every pair distance, so no warning (a common
    # drift costs nothing). 3 steps: the blocks meet at step 5, where this step length blows
    # up (reported as an instability).
    fast = COLLIDE.replace("2.4 0 0", "6 0 0").replace("run 40", "run 3")    # both blocks
    _, _, out = run_deck(fast, workdir / "collide", variables={"skin": 0.01})
    assert "predictions x* brought atoms up to 1.2 skin closer" in out
    assert "may bring two atoms 1.2 skin closer even with a fresh neighbour list" in out
    drift = fast.replace("velocity b set -6 0 0", "velocity b set 6 0 0")
    _, _, out = run_deck(drift, workdir / "drift", variables={"skin": 0.01})
    assert "skin closer" not in out


def test_dump_every_time_follows_the_adaptive_step(tmp_path):
    # dump_modify every/time (LAMMPS 2022 and later) turns the next frame's time into a step
    # count with the current dt, and adapt changes dt: the fix tells LAMMPS's output as fix
    # dt/reset does. Seeded with 1e-12 s, the frame after step 0 was scheduled 5e9 steps away
    # and none came (measured); each frame must be the first step at or past k * 0.005 s
    every = 0.005
    # dtmax 2e-3 s: the depth and speed limits set dt, which then changes from step to step
    deck = _deck("timestep 1e-12").replace("adapt 0.0005 0.25", "adapt 0.002 0.25").replace(
        "run             ${nsteps}",
        f"dump d all custom 1 dump.t id\ndump_modify d every/time {every} time yes\nrun ${{nsteps}}")
    _, log, _ = run_deck(deck, tmp_path, variables={"nsteps": 120})
    th = read_thermo(log)[-1]
    step, time = th["Step"].astype(int), th["Time"]
    assert len(np.unique(th["f_sph[4]"][1:])) > 10  # dt does change
    lines = (tmp_path / "dump.t").read_text().splitlines()
    frames = [int(lines[i + 1]) for i, l in enumerate(lines) if l == "ITEM: TIMESTEP"]
    want = [0]
    for k in range(1, int(time[-1] / every) + 1):
        # LAMMPS's own rule: the first step whose time reaches k*every (to 1e-6 dt, its EPSDT)
        first = step[np.argmax(time >= k * every - 1e-6 * th["f_sph[4]"])]
        want.append(int(first))
    assert frames == want


def test_other_integrators_move_with_the_steps_dt(tmp_path):
    # adapt sets each step's dt before the step (end_of_step of the one before, as fix
    # dt/reset does), so a free atom under fix nve covers v t exactly while dt changes every
    # step. When dt changed inside the step, fix nve had already moved it with the old dt:
    # x - x0 - v t = v (dt_0 - dt_last), 5e-5 m here
    u = 0.5
    deck = _deck("timestep 0.0002").replace("adapt 0.0005 0.25", "adapt 0.0005 0.05").replace(
        "run             ${nsteps}",
        "create_atoms    2 single 0.3 0.3 0.0 units box\nvariable        n equal count(all)\n"
        "group           tracer id ${n}\nvelocity        tracer set " + repr(u) + " 0 0 units box\n"
        "fix             free tracer nve\nvariable        xt equal x[${n}]\n"
        "thermo_style    custom step time f_sph[4] v_xt\nthermo_modify   format float %.15g\n"
        "run             ${nsteps}")
    _, log, out = run_deck(deck, tmp_path, variables={"nsteps": 150})
    # no word from adapt; the tracer, in neither group, is named once (it takes no part in SPH)
    warnings = [l for l in out.splitlines() if l.startswith("WARNING: Fix vcsph")]
    assert len(warnings) == 1 and "1 atoms (the first: atom 1407) are in neither" in warnings[0], warnings
    th = read_thermo(log)[-1]
    assert len(np.unique(th["f_sph[4]"][1:])) > 20  # the cfl limit changes dt
    # the free atom's path against the run's time, to round-off of the sums (1e-16 m per step)
    assert np.allclose(th["v_xt"] - 0.3, u * th["Time"], rtol=0, atol=1e-12)


def _dts(tmp_path, name, between, first=50, second=5, lines=()):
    deck = _deck("timestep 0.0002").replace("run             ${nsteps}",
                                             f"run {first}\n{between}run {second}\n")
    for old, new in lines:
        deck = deck.replace(old, new)
    _, log, out = run_deck(deck, tmp_path / name)
    blocks = read_thermo(log)
    return blocks, out


def test_each_run_chooses_its_first_step_from_the_state_then(tmp_path):
    # a run's first dt is chosen at its setup from the state then: what changed between the
    # runs counts (here the speed: 4 m/s asks for cfl l / v = 3.1e-4 s against the 5e-4 s cap).
    # Taking the last step's end_of_step choice instead ran 8.3e-4 s and blew up (fuzz pass)
    blocks, _ = _dts(tmp_path, "v", "velocity fluid set 4 0 0 units box\n")
    assert blocks[0]["f_sph[4]"][-1] == 5e-4
    assert blocks[1]["f_sph[4]"][1] <= 0.25 * 0.005 / 4.0 * (1 + 1e-12)
    # unchanged state: the split run is the uninterrupted one, to the last digit
    split, _ = _dts(tmp_path, "split", "")
    whole, _ = _dts(tmp_path, "whole", "", first=55, second=0)
    assert np.array_equal(split[1]["KinEng"][-1], whole[0]["KinEng"][-1])
    assert np.array_equal(split[1]["f_sph[4]"], whole[0]["f_sph[4]"][-len(split[1]["f_sph[4]"]):])


def test_run_0_leaves_the_first_choice_to_the_first_step(tmp_path):
    # `run 0` takes no step, so a timestep command after it still only seeds adapt: the first
    # step takes the estimate (5e-4 s, the cap) as without `run 0`; it grew from 2e-4 s by 1.2x
    # per step when run 0 counted as the first choice (fuzz pass)
    blocks, _ = _dts(tmp_path, "r0", "timestep 0.0002\n", first=0, second=5)
    assert blocks[1]["f_sph[4]"][1] == 5e-4
    assert blocks[1]["f_sph[4]"][0] == 2e-4  # the setup row shows the deck's dt, as without run 0


def test_a_timestep_command_between_runs_is_bounded_also_without_setup(tmp_path):
    # `run pre no` skips the setup; the timestep command tells the fixes (reset_dt, LAMMPS 2022
    # and later) and adapt bounds that dt at once: 8 x the 5e-4 s cap ran as given and blew up
    # (fuzz pass). A small one is where the ramp grows from (1.2x per step)
    blocks, out = _dts(tmp_path, "big", "timestep 0.004\n", second=3, lines=(("run 3\n", "run 3 pre no\n"),))
    assert blocks[1]["f_sph[4]"][1] <= 5e-4 and "WARNING: Fix vcsph" not in out
    blocks, out = _dts(tmp_path, "small", "timestep 0.0001\n", second=3, lines=(("run 3\n", "run 3 pre no\n"),))
    assert np.allclose(blocks[1]["f_sph[4]"][1:], [1.2e-4, 1.44e-4, 1.728e-4], rtol=1e-12)


def test_atoms_created_in_a_step_bound_its_dt(tmp_path):
    # fix deposit creates atoms in the step's pre_exchange, after adapt chose the step's dt at
    # the end of the step before: that dt shrinks to what they ask for (cfl l / |v| = 1.04e-4 s
    # for a drop thrown at 12 m/s); with the choice made without them the run stopped at
    # step 1 ("instability ... atom 1407", fuzz pass)
    deck = _deck("timestep 0.0002").replace(
        "run             ${nsteps}",
        "region          top block 0.3 0.32 0.25 0.27 -0.001 0.001 units box\n"
        "fix             dp fluid deposit 1 1 10 12345 region top vy -12 -12 units box\n"
        "run             ${nsteps}")
    _, log, out = run_deck(deck, tmp_path, variables={"nsteps": 12})
    th = read_thermo(log)[-1]
    assert "atoms created in step 1 (fix deposit) ask for a time step" in out
    assert "walls that other fixes move" not in out  # none do here
    dt = th["f_sph[4]"]
    assert dt[1] <= 0.25 * 0.005 / 12.0 * (1 + 1e-9)
    # the time is the sum of the steps' dt, the shrunk one included
    assert np.isclose(th["Time"][-1], dt[1:].sum(), rtol=1e-12)


ROLLBACK = r"""
import ctypes, sys
import numpy as np
import lammps

deck = open("in.deck").read()
def state(L):
    return np.hstack([np.array(L.gather_atoms(k, 1, 3)) for k in ("x", "v")])
R = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
R.commands_string(deck)
R.command("run 20")
R.command("run 20")
L = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
L.commands_string(deck)
L.command("run 20")
t20 = L.get_thermo("time")
x0, v0 = (np.array(L.gather_atoms(k, 1, 3)) for k in ("x", "v"))
L.command("variable r equal 1.2")        # V x1.2 at once: the run stops at its first step
try:
    L.command("run 3")
    print("NOERROR")
except Exception as e:
    print("ERR", str(e).splitlines()[0])
L.command("variable r equal 1.0")
L.command(f"reset_timestep 20 time {t20!r}")
for k, a in (("x", x0), ("v", v0)):
    a = np.ascontiguousarray(a)
    L.scatter_atoms(k, 1, 3, a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
L.command("run 20")
print("DIFF", np.abs(state(L) - state(R)).max())
print("DT", L.extract_fix("sph", 0, 1, 3), R.extract_fix("sph", 0, 1, 3))
"""


def test_a_run_after_a_failed_one_chooses_its_dt_from_the_state_at_its_setup(tmp_path):
    # a Python driver catches the instability of a bad schedule, rolls x and v back to step 20
    # and runs on: adapt began from the failed step's acceleration and tiny dt (5.9e-5 s,
    # growing 1.2x per step, 1.5 mm and 0.2 m/s off the clean run after 20 steps; fuzz pass).
    # A setup after a step that did not end starts as the fix's first: the rolled-back run is
    # then the clean run (measured: to the last bit; 1e-12 leaves room for other compilers)
    deck = scenes.dam_break(dim=2, a=0.05, t_end=10.0, thermo=1000)
    deck = "\n".join(l for l in deck.splitlines() if not l.startswith("run") and "halt" not in l)
    deck = deck.replace("fix             sph fluid vcsph", "variable r equal 1.0\nfix             sph fluid vcsph volume fluid v_r")
    (tmp_path / "in.deck").write_text(deck)
    (tmp_path / "run.py").write_text(ROLLBACK)
    p = run_python(["run.py"], tmp_path)
    assert p.returncode == 0, p.stdout[-3000:]
    assert "ERR" in p.stdout and "instability at step 21" in p.stdout, p.stdout[-3000:]
    diff = float(re.search(r"^DIFF (\S+)", p.stdout, re.M).group(1))
    dt = [float(x) for x in re.search(r"^DT (\S+) (\S+)", p.stdout, re.M).groups()]
    assert diff < 1e-12 and dt[0] == dt[1], p.stdout[-3000:]


def test_a_step_number_taken_again_under_run_pre_no_is_not_a_second_computation(tmp_path):
    # reset_timestep back, then `run ... pre no` (a rollback driver): the step number that the
    # last run began read as that step's second force computation ("computed a second time
    # in step 3", diff review) until the mark was cleared at the step's end
    deck = _deck("timestep 0.0002").replace("run             ${nsteps}", "run 3\nreset_timestep 2\nrun 1 pre no\n")
    rc, log, out = run_deck(deck, tmp_path, check=False)
    # (the same message for a real second computation: tests/test_errors.py, so a rewording
    # fails there first)
    assert rc == 0 and "computed a second time" not in out, out[-1500:]
    # and the re-taken step 3 is a solver step from the state at the end of the first run: it
    # starts from that state (its kinetic energy) and moves the column on (the collapse speeds
    # up: ke 2.1e-3 -> 3.6e-3 J, measured)
    first, again = read_thermo(log)[-2:]
    assert first["Step"][-1] == again["Step"][-1] == 3
    assert again["KinEng"][0] == first["KinEng"][-1]
    assert again["KinEng"][-1] > 1.2 * again["KinEng"][0], (first, again)


def test_atoms_created_without_a_known_volume_get_a_usable_dt(tmp_path):
    # vref from a variable and no lattice when the fix is defined: a deposited atom has V = 0
    # until update_volumes gives it one, after adapt's choice for its step; that choice read
    # deltahat(0) = 0, took dt = 0 ("ask for a time step of 0") and stopped the run with an
    # instability that blamed the adapt cfl
    deck = _deck("timestep 0.0002").replace(
        "fix             sph fluid vcsph boundary wall tol 0.01 adapt 0.0005 0.25",
        "lattice none 1.0\nvariable vr equal 0.005^2\n"
        "region dreg block 0.3 0.4 0.25 0.3 -0.001 0.001 units box\n"
        "fix dep fluid deposit 5 1 20 12345 region dreg near 0.004 units box\n"
        "fix             sph fluid vcsph boundary wall tol 0.01 adapt 0.0005 0.25 vref v_vr")
    rc, log, out = run_deck(deck, tmp_path, variables={"nsteps": 45}, check=False)
    assert rc == 0, out[-1500:]
    assert "ask for a time step of 0 " not in out
    th = read_thermo(log)[-1]
    assert np.all(th["f_sph[4]"] > 0)
    natoms = [int(n) for n in re.findall(r"for 45 steps with (\d+) atoms", out)]
    assert natoms and natoms[-1] == 1406 + 3  # 1406 of the scene, deposits at steps 1, 21, 41


def test_a_force_fix_after_fix_vcsph_is_warned_of_for_the_first_step(tmp_path):
    # Modify::setup runs the fixes' setup in their order: gravity defined after fix vcsph
    # has not added its force when adapt reads the setup forces for the first step, which
    # then lacks the acceleration and depth limits (cap 0.01 s: dt 1.0e-2 instead of
    # 7.8e-4 s, 7.3 % max error at step 1, measured)
    base = _deck("timestep 0.0002").replace(" adapt 0.0005 0.25", " adapt 0.01 0.25")
    grav = "fix             grav fluid gravity 9.81 vector 0 -1 0\n"
    assert grav in base
    swapped = base.replace(grav, "").replace("compute         sph fluid vcsph/atom\n",
                                             grav + "compute         sph fluid vcsph/atom\n")
    # enforce2d after fix vcsph (the usual habit) only zeroes z components that a 2D run lacks:
    # no warning, and the same steps (user review: it warned)
    e2d = base.replace("compute         sph fluid vcsph/atom\n",
                       "fix             e2d all enforce2d\ncompute         sph fluid vcsph/atom\n")
    assert "enforce2d" in e2d
    dts, said = {}, {}
    for name, deck in (("before", base), ("after", swapped), ("e2d", e2d)):
        _, log, out = run_deck(deck, tmp_path / name, variables={"nsteps": 2})
        dts[name] = read_thermo(log)[-1]["f_sph[4]"][1]
        said[name] = "acts on the fluid but comes after fix vcsph" in out
    assert said == {"before": False, "after": True, "e2d": False}
    assert dts["after"] > 5 * dts["before"]  # the effect the warning is about (12.8x measured)
    assert dts["e2d"] == dts["before"]


def test_a_much_shorter_step_between_runs_warns_of_the_compression_it_releases(tmp_path):
    # the hydrostatic column of examples/hydrostatic at dt 1e-3 is compressed 0.5 % (mean
    # error; the steady error grows like dt^2); run on at 1e-4, the first steps remove that at
    # once and the column jumped up: ke 0.36 -> 48 J within 25 steps. Lowered by 0.7x per run
    # of 50 steps it stays below 0.46 J, with no warning
    base = scenes.hydrostatic(dim=2, nsteps=200, thermo=200)
    cut = base + "thermo 5\ntimestep 0.0001\nrun 30\n"
    steps = "".join(f"timestep {d}\nrun 50\n" for d in (7e-4, 5e-4, 3.5e-4, 2.5e-4, 1.8e-4, 1.3e-4, 1e-4))
    ramp = base + steps + "thermo 5\nrun 30\n"
    ke, said = {}, {}
    for name, deck in (("cut", cut), ("ramp", ramp)):
        _, log, out = run_deck(deck, tmp_path / name)
        blocks = read_thermo(log)
        ke[name] = (blocks[0]["KinEng"][-1], blocks[-1]["KinEng"].max())
        said[name] = out.count("times below the last step's")
    assert said == {"cut": 1, "ramp": 0}
    # the claim the warning makes: a 10x cut sets the column moving (130x measured) ...
    assert ke["cut"][1] > 20 * ke["cut"][0], ke
    # ... and the gradual cut it advises does not (1.3x measured)
    assert ke["ramp"][1] < 2 * ke["ramp"][0], ke
