"""Volume-schedule warnings and errors (ALGORITHM.md 1 and 2) fire when they should, and only then."""

import re

import numpy as np
import pytest

from conftest import run_deck, run_python
from vcsph.analysis import read_thermo
from test_errors import BASE

RATE = "faster than the solver follows"
LOW = "below the safe band"
PAIRS = "particles will pair up"


def sched_deck(ratio, kernel="wendland", steps=3, extra_fix=""):
    # spacing 0.01, h = 0.012: h/l = 1.2 / sqrt(r) in 2D
    return (BASE.format(style="atomic")
            + f"pair_style vcsph 0.012 kernel {kernel}\npair_coeff * *\n"
            + f"variable r equal {ratio}\n"
            + f"fix sph fluid vcsph boundary wall volume fluid v_r {extra_fix}\n"
            + f"timestep 1e-5\nrun {steps}\n")


CASES = [
    # (ratio, kernel, expected message or None, messages that must be absent)
    ("1+step/20", "wendland", RATE, [LOW, PAIRS]),          # doubling in 20 steps: too fast
    ("1+step/1000", "wendland", None, [RATE, LOW, PAIRS]),  # 0.1 % per step: fine
    ("2.1", "wendland", LOW, [PAIRS]),                      # h/l = 0.83
    ("1.9", "wendland", None, [LOW, PAIRS, RATE]),          # h/l = 0.87
    ("0.8", "cubic", PAIRS, [LOW]),                         # h/l = 1.34 with the cubic spline
    ("0.8", "wendland", None, [PAIRS, LOW]),                # Wendland does not pair
    ("0.9", "cubic", None, [PAIRS, LOW]),                   # h/l = 1.26
]


@pytest.mark.parametrize("ratio,kernel,msg,absent", CASES)
def test_schedule_warnings(workdir, ratio, kernel, msg, absent):
    # constant ratios away from 1 put the lattice far from rest: check them at setup (run 0)
    steps = 3 if "step" in ratio else 0
    rc, log, out = run_deck(sched_deck(ratio, kernel, steps=steps), workdir, check=False)
    assert rc == 0, out[-2000:]
    if msg:
        assert "WARNING: Fix vcsph" in out and msg in out
    m = re.search(r"h >= (\S+) is needed for V = (\S+)", out)
    assert bool(m) == (msg == LOW), out[-2000:]  # the band warning names the h it needs
    if m:  # the h it names meets the band at that V (rounded outward: 0.0120027 read 0.012)
        assert float(m.group(1)) / float(m.group(2)) ** 0.5 >= 0.85
    for a in absent:
        assert a not in out


@pytest.mark.parametrize("ratio,msg", [
    ("3.0", "h too small for the spacing"),                 # h/l = 0.69: the support empties
    ("-1.0", "is not positive and finite"),
    ("1.0-step", "is not positive and finite"),             # reaches 0 at step 1
])
def test_schedule_errors(workdir, ratio, msg):
    rc, log, out = run_deck(sched_deck(ratio), workdir, check=False)
    assert rc != 0 and "ERROR: Fix vcsph" in out and msg in out, out[-1500:]


def test_schedule_variable_errors(workdir):
    d = sched_deck("1.0").replace("v_r", "v_nothere")
    rc, _, out = run_deck(d, workdir / "a", check=False)
    assert rc != 0 and "volume variable nothere does not exist" in out
    d = sched_deck("1.0").replace("variable r equal 1.0", "variable r string abc")
    rc, _, out = run_deck(d, workdir / "b", check=False)
    assert rc != 0 and "must be equal- or atom-style" in out
    d = sched_deck("1.0").replace("volume fluid v_r", "volume fluid 2.0")
    rc, _, out = run_deck(d, workdir / "c", check=False)
    assert rc != 0 and "needs a variable v_name" in out


@pytest.mark.parametrize("vgroup", ["wall", "none", "fluid", "dyn"])
def test_a_schedule_whose_group_holds_no_fluid_warns(workdir, vgroup):
    # `volume wall v_r` (or an empty group) ran with no schedule and no word (a review); the
    # fluid group's own schedule is the control: it changes the volume and is silent
    d = (sched_deck("1.0+step/100", steps=0).replace("volume fluid v_r", f"volume {vgroup} v_r")
         .replace("variable r equal", "group none empty\nregion far block 1 2 1 2 INF INF units box\n"
                  "group dyn dynamic fluid region far\nvariable r equal")
         .replace("run 0", "compute c fluid vcsph/atom\ncompute vs fluid reduce sum c_c[1]\n"
                  "thermo_style custom step c_vs\nthermo_modify format float %.10g\nrun 5\nrun 5"))
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-1500:]
    msg = (f"WARNING: Fix vcsph: at the start volume group {vgroup} holds no atom of the fluid group fluid, "
           "so its schedule v_r changes no volume")
    vs = read_thermo(log)[-1]["c_vs"][-1]
    if vgroup == "fluid":
        assert "holds no atom" not in out
        assert vs == pytest.approx(1e-2 * 1.10, rel=1e-9)  # 100 x 1e-4 x (1 + 10/100)
    elif vgroup == "dyn":  # a dynamic group may fill later: no word (here it stays empty)
        assert "holds no atom" not in out
        assert vs == pytest.approx(1e-2, rel=1e-9)
    else:
        assert out.count(msg) == 1, out[-1500:]  # once per fix, over two runs
        assert vs == pytest.approx(1e-2, rel=1e-9)


@pytest.mark.parametrize("ratio,warns", [("1.0-0.3*elapsed/400", True), ("1.0+0.3*elapsed/400", False)])
def test_a_schedule_that_shrinks_granular_particles_warns(workdir, ratio, warns):
    # unilateral pressure, tension cut-off (ALGORITHM.md 8): nothing pulls granular particles
    # together, so a free granular block under r = 1 -> 0.7 kept its size (ke 0, f_ID[2] = 0)
    # with no word (a review); the fluid control follows the contraction. Growth is silent
    d = (BASE.format(style="atomic") + "pair_style vcsph 0.012\npair_coeff * *\n"
         f"variable r equal {ratio}\n"
         "fix sph fluid vcsph boundary wall volume fluid v_r surface relative granular fluid 30 500 0\n"
         "variable xx atom x*x\ncompute xm fluid reduce ave x v_xx\n"
         "variable w equal sqrt(c_xm[2]-c_xm[1]^2)\nthermo_style custom step v_w f_sph[2]\n"
         "thermo_modify format float %.10g\nthermo 100\ntimestep 5e-4\nrun 400\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-1500:]
    msg = "WARNING: Fix vcsph: the volume schedule shrinks granular particles (atom"
    assert (out.count(msg) == 1) if warns else (msg not in out), out[-1500:]
    if warns:
        # what the warning says: the block (no gravity) does not contract (w: the spread of x)
        # while the schedule asks for sqrt(0.7) = 0.84 of its width, and the solver's error
        # shows nothing
        th = read_thermo(log)[-1]
        assert th["v_w"][-1] > 0.97 * th["v_w"][0]  # measured 0.993
        assert th["f_sph[2]"][-1] == 0.0
        rc, log, _ = run_deck(d.replace(" granular fluid 30 500 0", ""), workdir / "fluid", check=False)
        th = read_thermo(log)[-1]
        assert rc == 0 and th["v_w"][-1] < 0.9 * th["v_w"][0]  # the fluid follows: 0.80 measured


def test_table_extends_when_volume_leaves_it(workdir):
    # V grows by 5 % per step for 3 steps (with the rate warning): the table (+-4.4 % at
    # first) follows
    rc, log, out = run_deck(sched_deck("1+0.05*step"), workdir, check=False)
    assert rc == 0, out[-2000:]
    assert "delta table extended" in out and RATE in out
    rc, log, out = run_deck(sched_deck("1+0.05*step", extra_fix="vrange 1 2"), workdir / "b", check=False)
    assert rc == 0 and "delta table extended" not in out  # vrange built it wide enough up front


@pytest.mark.parametrize("between,warns", [("", False), ("reset_timestep 0\n", True)])
def test_schedule_jump_between_runs_warns(workdir, between, warns):
    # V = V_ref (1 + 0.3 step/100): 0.26 % per step, below tol = 1 %, so the runs themselves
    # never warn; a second run that continues the step count starts where the first ended
    # (|ln(V'/V)| = 0 at its setup), one after reset_timestep 0 starts at r = 1 against the
    # 1.3 reached, a 30 % jump (ln 1.3 = 0.26 > tol) that the first step must absorb
    d = sched_deck("1+0.3*step/100", steps=100) + between + "run 5\n"
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    assert RATE not in out    # no step of either run is too fast
    assert ("away from where the last run ended" in out) == warns, out[-2000:]
    if warns:
        assert "at the start of this run (step 0)" in out and "V 30 % away" in out


@pytest.mark.parametrize("ratio2,warns", [("1+0.3*step/100", False), ("1.0", True)])
def test_schedule_jump_after_read_restart_warns(workdir, ratio2, warns):
    # the same check across write_restart / read_restart: the file records that its fix had
    # stepped, so the reading fix compares the schedule's V at its setup with the file's V.
    # The same schedule continues (no jump); r = 1 against the 1.3 reached is a 30 % jump
    first = sched_deck("1+0.3*step/100", steps=100) + "write_restart vc.restart\n"
    rc, _, out = run_deck(first, workdir, check=False, name="in.first")
    assert rc == 0, out[-2000:]
    second = ("read_restart vc.restart\npair_style vcsph 0.012 kernel wendland\npair_coeff * *\n"
              f"variable r equal {ratio2}\nfix sph fluid vcsph boundary wall volume fluid v_r\n"
              "timestep 1e-5\nrun 5\n")
    rc, _, out = run_deck(second, workdir, check=False, name="in.second")
    assert rc == 0, out[-2000:]
    assert ("away from where the last run ended" in out) == warns, out[-2000:]
    assert RATE not in out


def test_atom_style_schedule_reads_the_current_volume(workdir):
    # a feedback schedule r = V^n / V_ref * 1.001 (compute vcsph/atom column 1 in the variable)
    # grows V by 0.1 % per evaluation: the setup and 100 steps give V = l^2 1.001^101 exactly
    # (to the rounding of 101 products). The variables saw V_ref instead of V^n, so V stayed
    # at 1.001 l^2
    d = (BASE.format(style="atomic") + "pair_style vcsph 0.012\npair_coeff * *\n"
         + "compute c fluid vcsph/atom\nvariable r atom c_c[1]/1e-4*1.001\n"
         + "fix sph fluid vcsph boundary wall volume fluid v_r\n"
         + "compute vmin fluid reduce min c_c[1]\ncompute vmax fluid reduce max c_c[1]\n"
         + "thermo_style custom step c_vmin c_vmax\nthermo_modify format float %.15g\n"
         + "timestep 1e-5\nrun 100\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    th = read_thermo(log)[-1]
    want = 1e-4 * 1.001 ** 101
    assert th["c_vmin"][-1] == pytest.approx(want, rel=1e-12) and th["c_vmax"][-1] == pytest.approx(want, rel=1e-12)


def test_rate_warning_names_the_atom(workdir):
    # a constant schedule r = 1.3 on V_ref = l^2/1.3 (V = l^2 throughout) is silent until fix
    # deposit adds a fluid atom: it starts at V_ref (from the vref variable at its first volume
    # update) and the schedule scales it by 1.3 in that step. The
    # warning said only "changes V by 30 %", with the schedule constant; it must name the new
    # atom (ID 140: 100 fluid + 39 wall atoms before it) and say that such atoms start at V_ref
    d = sched_deck("1.3", steps=5).replace("volume fluid v_r", "vref v_vr volume fluid v_r")
    d = d.replace("variable r equal 1.3\n", "variable r equal 1.3\nvariable vr equal 1e-4/1.3\n")
    d += ("region dep block 0.02 0.08 0.12 0.14 -0.001 0.001 units box\n"
          "fix dp fluid deposit 1 1 3 1234 region dep\nrun 5\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    warn = [l for l in out.splitlines() if RATE in l]
    assert len(warn) == 1 and "(atom 140; atoms were created in this step, and a new atom starts at V_ref)" \
        in warn[0], out[-2000:]
    assert "changes V by 30 %" in warn[0]
    # a schedule that is itself too fast names its atom and says nothing of created atoms
    rc, log, out = run_deck(sched_deck("1+step/20"), workdir / "fast", check=False)
    warn = [l for l in out.splitlines() if RATE in l]
    assert rc == 0 and len(warn) == 1 and "(atom 1)" in warn[0], out[-2000:]


# a fluid with V_ref = 0.9 l^2 from a vref variable, its volume range in thermo
VREF_DECK = (BASE.format(style="atomic") + "pair_style vcsph 0.012\npair_coeff * *\n"
             "variable vr equal 0.9e-4\nfix sph fluid vcsph boundary wall vref v_vr\n"
             "compute c fluid vcsph/atom\ncompute vmin fluid reduce min c_c[1]\n"
             "compute vmax fluid reduce max c_c[1]\n")


def test_atoms_deposited_in_a_run_take_v_ref_from_the_vref_variable(workdir):
    # fix deposit into a fluid whose V_ref comes from a vref variable (0.9 l^2): the new atom
    # got V = l^2 (11 % more than the fluid: a lower rest density) and, outside the delta
    # table built for 0.9 l^2, stopped the run (fuzz pass). It must take the variable's value
    # in the step it is created, with no volume schedule in the deck
    d = (VREF_DECK + "thermo_style custom step atoms c_vmin c_vmax\nthermo 1\nthermo_modify format float %.17g\n"
         "region dep block 0.02 0.08 0.12 0.14 -0.001 0.001 units box\n"
         "fix dp fluid deposit 2 1 3 1234 region dep\ntimestep 1e-5\nrun 6\n")
    _, log, out = run_deck(d, workdir)
    th = read_thermo(log)[-1]
    assert th["Atoms"][-1] == th["Atoms"][0] + 2, out[-2000:]  # both deposits happened
    assert np.all(th["c_vmin"] == 0.9e-4) and np.all(th["c_vmax"] == 0.9e-4)
    assert "WARNING" not in out.replace("WARNING: Using 'neigh_modify every 1 delay 0 check yes'", "")


def test_impulsive_ramp_names_the_schedule_in_the_convergence_warning(tmp_path):
    # The lower Rayleigh-Taylor layer doubling linearly in 0.1 s from t = 0.005 s changes V by
    # at most 0.5 % per step (no rate warning), yet 3 iterations leave a growing error behind
    # (lifting the 20 kg/m upper layer is a slow long-wavelength mode) until step 15 does not
    # converge in 50 iterations (measured; doc/fix_vcsph.rst "Volume schedule"). The warning
    # then names the schedule's change in that step. The same ramp over 0.5 s converges at
    # every step: no such warning.
    from vcsph import scenes
    hint = "the volume schedule changes V by"
    for ramp, fails in (((0.005, 0.105), True), ((0.005, 0.505), False)):
        deck = scenes.rayleigh_taylor(ramp=ramp, t_end=0.012)
        rc, log, out = run_deck(deck, tmp_path / f"r{ramp[1]}", check=False)
        assert rc == 0, out[-2000:]
        assert RATE not in out
        assert ("PCISPH not converged" in out) == fails
        assert (hint in out) == fails


RECOVER = r"""
import lammps
L = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
L.file("in.deck")                       # 20 steps at r = 1
v0 = L.extract_fix("sph", 0, 1, 4)      # f_sph[5], the fluid's volume
try:
    L.command("run 20")                 # r = -1 from step 26: the run stops there
    print("NOERROR")
except Exception as e:
    print("ERR", str(e).splitlines()[0])
L.command("variable r delete")
L.command("variable r equal 1.0")
for k in range(2):
    L.command("run 5")
    print("V", v0, L.extract_fix("sph", 0, 1, 4))
"""


def test_run_after_a_failed_schedule_step_continues(tmp_path):
    # a schedule that drives V <= 0 stops the run at that step with V left <= 0; a Python
    # driver that catches the error and mends the variable runs on: setup takes V from V_ref
    # again (the setup check read V <= 0 as "no volume, no spacing" and refused every later run)
    (tmp_path / "in.deck").write_text(sched_deck("1-2*(step>25)", steps=20))
    (tmp_path / "run.py").write_text(RECOVER)
    p = run_python(["run.py"], tmp_path)
    assert p.returncode == 0, p.stdout[-3000:]
    assert "ERR" in p.stdout and "is not positive and finite at step 26" in p.stdout, p.stdout[-3000:]
    rows = [l.split()[1:] for l in p.stdout.splitlines() if l.startswith("V ")]
    assert len(rows) == 2
    for v0, v in rows:
        # r = 1 again: the volume of the first run, to the last bit (V = V_ref r)
        assert float(v) == float(v0) > 0.0


RECOVER_GRANULAR = r"""
import lammps
from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
L = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
L.file("in.deck")                       # 20 steps at r = 1, granular
L.command("compute c fluid vcsph/atom")
L.command("run 0")
def cols():
    a = L.numpy.extract_compute("c", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)
    return [float(a[:, k].sum()) for k in (0, 6, 7, 8)]    # V, beta, yielded, s_xx
print("BEFORE", *cols())
try:
    L.command("run 20")                 # r = -1 from step 26: the run stops there
except Exception as e:
    print("ERR", str(e).splitlines()[0])
print("AFTER", *cols())
"""


def test_granular_columns_survive_a_failed_schedule_step(tmp_path):
    # after the failed step V <= 0 until the next setup; compute vcsph/atom skipped every
    # column but V for such atoms, so a driver that caught the error read beta, the yield flag
    # and the stress as 0 (a review), though the fix kept them
    deck = sched_deck("1-2*(step>25)", steps=20, extra_fix="granular fluid 30 10 1")
    (tmp_path / "in.deck").write_text(deck.replace("timestep 1e-5", "fix g fluid gravity 9.81 vector 0 -1 0\n"
                                                   "timestep 1e-4"))
    (tmp_path / "run.py").write_text(RECOVER_GRANULAR)
    p = run_python(["run.py"], tmp_path)
    assert p.returncode == 0 and "is not positive and finite at step 26" in p.stdout, p.stdout[-3000:]
    before = [float(x) for x in next(l for l in p.stdout.splitlines() if l.startswith("BEFORE")).split()[1:]]
    after = [float(x) for x in next(l for l in p.stdout.splitlines() if l.startswith("AFTER")).split()[1:]]
    assert before[0] > 0 > after[0]  # V: r = -1 was applied
    # the state of step 26 against that of step 20 (measured: sum beta 99.81 -> 99.76, all
    # 100 yielded, sum s_xx -5431 -> -5347 Pa): the six steps between change beta by 6e-4 an
    # atom at rate 1 and the stress by a few %, while the old readout gave 0 for all three
    assert after[1] == pytest.approx(before[1], rel=0.01)
    assert after[2] == before[2] == 100.0
    assert after[3] == pytest.approx(before[3], rel=0.1)


def test_a_redefined_schedule_variable_is_read_by_name_under_run_pre_no(workdir):
    # `run ... pre no` skips init, where the fix looked its variables up: after `variable r
    # delete` and a new r the index of r pointed at the next variable (zz, V x1.001 instead
    # of 1.005), and once zz was deleted too at whatever came next (Python-driver fuzz pass)
    d = sched_deck("1.0", steps=5).replace("variable r equal 1.0\n", "variable r equal 1.0\nvariable zz equal 1.001\n")
    d = d.replace("fix sph fluid", "compute c fluid vcsph/atom\ncompute vm fluid reduce max c_c[1]\nfix sph fluid")
    d += ("variable r delete\nvariable r equal 1.005\nrun 5 pre no\nprint \"V1 $(c_vm/1e-4:%.15g)\"\n"
          "variable zz delete\nrun 5 pre no\nprint \"V2 $(c_vm/1e-4:%.15g)\"\n")
    _, log, out = run_deck(d, workdir)
    v = {k: float(x) for k, x in re.findall(r"^(V[12]) (\S+)", out, re.M)}
    assert v["V1"] == pytest.approx(1.005, rel=1e-12) and v["V2"] == pytest.approx(1.005, rel=1e-12), out[-1500:]
    # a schedule variable deleted for good is named
    rc, _, out = run_deck(sched_deck("1.0", steps=5) + "variable r delete\nrun 5 pre no\n", workdir / "gone", check=False)
    assert rc != 0 and "volume variable r no longer exists" in out, out[-1500:]


def test_atoms_that_join_the_fluid_under_run_pre_no_get_their_volume(workdir):
    # create_atoms + group between runs, then `run ... pre no` (no setup): the new atom had
    # V = 0 and the run stopped with "particle volumes left the delta table" (Python-driver
    # fuzz pass). It must get V_ref from the vref variable in its first step, as the setup
    # of `run` (pre yes) gives it
    d = (VREF_DECK + "compute b wall vcsph/atom\ncompute bmin wall reduce min c_b[1]\n"
         "thermo_style custom step atoms c_vmin c_vmax c_bmin\nthermo 1\ntimestep 1e-5\nrun 3\n"
         "create_atoms 1 single 0.05 0.12 0 units box\ngroup fluid type 1\n"
         # and a wall atom: its V_b (and its neighbours') must be computed, as a setup would
         "create_atoms 2 single -0.035 0.005 0 units box\ngroup wall type 2\nrun 3 pre no\n")
    _, log, out = run_deck(d, workdir)
    th = read_thermo(log)[-1]
    assert th["Atoms"][-1] == 141  # 100 fluid + 39 wall + the two new ones
    assert np.all(th["c_vmin"][1:] == 0.9e-4) and np.all(th["c_vmax"] == 0.9e-4)
    # V_b = 1 / sum_k W_bk: of the order of l^2 = 1e-4 (0.9-1.7e-4 on this wall), never 0
    assert np.all(th["c_bmin"][1:] > 0.5e-4), th["c_bmin"]


def test_walls_that_leave_the_boundary_group_under_run_pre_no_change_the_others_v_b(workdir):
    # the top half of the wall leaves the boundary group between runs, and `run ... pre no`
    # follows: the wall atoms left at its new edge have fewer neighbours, so the V_b of the
    # lower half must grow as a setup (pre yes) computes them; kept, they were those of the
    # whole wall
    d = (BASE.format(style="atomic") + "pair_style vcsph 0.012\npair_coeff * *\n"
         "region up block INF INF 0.05 INF INF INF units box\ngroup up region up\n"
         "group low subtract wall up\n"
         "fix sph fluid vcsph boundary wall\ncompute b all vcsph/atom\n"
         "compute lowsum low reduce sum c_b[1]\nthermo_style custom step atoms c_lowsum\n"
         "thermo 1\nthermo_modify format float %.17g\ntimestep 1e-5\nrun 2\n"
         "group wall subtract wall up\nrun 2 pre {}\n")
    after = {}
    for pre in ("no", "yes"):
        _, log, out = run_deck(d.format(pre), workdir / pre)
        first, second = read_thermo(log)[-2:]
        after[pre] = second["c_lowsum"][-1]
        assert after[pre] > first["c_lowsum"][-1] * 1.01, (pre, first["c_lowsum"], second["c_lowsum"])
    # the same sums over the same walls (their order may differ): round-off only
    assert after["no"] == pytest.approx(after["yes"], rel=1e-12)


@pytest.mark.parametrize("order", ["shadowed", "overriding", "dynamic"])
def test_a_schedule_that_a_later_one_overrides_for_all_its_atoms_warns(workdir, order):
    # the later keyword wins per atom (doc/fix_vcsph.rst): `volume half v_b volume fluid v_r`
    # gave half's schedule no atom, silently (fuzz pass); the other order is the control, in
    # which half's atoms take 1.1 and the rest 1.0
    # a dynamic later group (control: atoms that leave it take the earlier schedule again)
    # covering the whole fluid at the start overrides nothing for good: silent (review)
    kws = {"shadowed": "volume half v_b volume fluid v_r", "overriding": "volume fluid v_r volume half v_b",
           "dynamic": "volume half v_b volume hot v_r"}[order]
    d = (sched_deck("1.0", steps=0).replace("volume fluid v_r", kws)
         .replace("variable r equal", "group half id 1:50\nvariable b equal 1.1\n"
                  "region upper block INF INF -1 1 INF INF units box\ngroup hot dynamic fluid region upper\n"
                  "variable r equal")
         .replace("run 0", "compute c fluid vcsph/atom\ncompute vs fluid reduce sum c_c[1]\n"
                  "thermo_style custom step c_vs\nthermo_modify format float %.10g\nrun 0"))
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-1500:]
    n = int(re.search(r"(\d+) atoms in group half", out).group(1))
    assert n == 50
    msg = ("WARNING: Fix vcsph: at the start every fluid atom of volume group half is also in a later volume "
           "group, whose schedule overrides v_b: it changes no volume")
    vs = read_thermo(log)[-1]["c_vs"][-1]
    if order == "shadowed":
        assert out.count(msg) == 1, out[-1500:]
        assert vs == pytest.approx(1e-2, rel=1e-9)  # 100 x 1e-4, all at v_r
    elif order == "dynamic":
        # (the volumes are not asserted: LAMMPS fills a dynamic group in its fix setup, after
        # the setup's force computation that applies the schedules)
        assert "overrides" not in out, out[-1500:]
    else:
        assert "overrides" not in out, out[-1500:]
        assert vs == pytest.approx(50e-4 * 1.1 + 50e-4, rel=1e-9)


def test_too_small_a_volume_names_the_smallest_volume_h_allows(workdir):
    # a shrinking schedule (or a small vref) past h/l = 4: the ERROR used to offer only a
    # smaller h, which moves the failure a step later (user review); it now names the smallest
    # V that this h allows, (h/4)^2 = 9e-06 for h = 0.012 in 2D (ratio 0.05: V = 5e-06)
    rc, log, out = run_deck(sched_deck("0.05", steps=0), workdir, check=False)
    assert rc != 0 and "h too large for the spacing" in out, out[-2000:]
    assert "or volumes V >= (h/4)^2 = 9e-06" in out and "keep a shrinking schedule's ratio above" in out, out[-2000:]


def test_a_schedule_jump_is_named_by_the_instability_and_the_solver_warnings(workdir):
    # +30 % in step 2 at dt 1e-3: the rate WARNING, then the step blows up; the ERROR used to
    # say "reduce the time step" (or, after a far start, blame the start), and a non-converged
    # step with a rate above tol said "below the rate warning" (user review)
    d = sched_deck("1+0.3*(step>=2)", steps=4).replace("timestep 1e-5", "timestep 1e-3")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc != 0 and RATE in out, out[-2000:]
    assert re.search(r"instability at step 2: .*the volume schedule changed V by 26\.2 % \(\|ln\(V'/V\)\|\) "
                     r"in this step, more than tol \(the rate WARNING\): ramp it more slowly", out), out[-2000:]
    # a shrink by 1/40 per step (2.6 % at step 1) does not converge at step 3 (dt 1e-5): the
    # warning says the rate is above tol
    rc, log, out = run_deck(sched_deck("1-step/40", steps=4), workdir / "slow", check=False)
    assert "PCISPH not converged" in out and "more than tol (the rate WARNING)" in out, out[-2000:]
    assert "below the rate warning" not in out, out[-2000:]
