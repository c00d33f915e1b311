"""Volume control (ALGORITHM.md 2): a bucket of fluid contracts and expands on schedule."""
from pathlib import Path

import numpy as np
import pytest

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import fill_volume, read_dump, read_thermo

# 150 % -> 100 % -> 160 %, with holds: 160 % stays inside the bucket so that the fill height
# measures the volume (the paper's 200 % overflows; examples/bucket runs that)
SCHED = [(0.0, 1.5), (0.3, 1.5), (0.8, 1.0), (1.2, 1.0), (1.6, 1.6), (2.0, 1.6)]
PROBES = {0.3: 1.5, 1.2: 1.0, 2.0: 1.6}  # end of each hold: settled



def full(deck):
    """The deck with its dump at every digit (%.17g): the default %g keeps 6, too few for the
    1e-8 l bounds of these tests."""
    return deck.replace("dump_modify     d sort id", "dump_modify     d sort id format float %.17g")

def bucket_run(workdir, np_=1, t_end=2.0, **kw):
    deck = full(scenes.bucket(dim=2, schedule=SCHED, t_end=t_end, thermo=20, dump=50, **kw))
    return run_deck(deck, workdir, np=np_)


def test_bucket_follows_schedule(workdir):
    _, log, _ = bucket_run(workdir)
    th = read_thermo(log)[-1]
    dump = next(workdir.glob("dump.*"))
    n_frames = open(dump).read().count("ITEM: TIMESTEP")
    frames = [read_dump(dump, k) for k in range(n_frames)]
    steps = th["Step"]
    x0, Wb = scenes.bucket_x0(schedule=SCHED), 0.2
    for t_probe, r in PROBES.items():
        # frame nearest the probe time (thermo gives the time of each step)
        k = int(np.argmin(np.abs(th["Time"] - t_probe)))
        step = steps[k]
        fr = min(frames, key=lambda f: abs(f["_step"] - step))
        target = r * th["f_sph[5]"][0] / SCHED[0][1]
        vol, H, l = fill_volume(fr, x0, x0 + Wb)
        # issue 3: within 2 % + half a spacing (in fill height) once the ramp has settled
        tol = 0.02 + 0.5 * l / H
        print(f"t={t_probe}: r={r} measured/target = {vol / target:.4f} (tol {tol:.4f})")
        assert abs(vol / target - 1) < tol
        # and the solver's own sum of V is the schedule exactly
        assert th["f_sph[5]"][k] == pytest.approx(th["v_target"][k], rel=1e-12)
    # mean density error below the tolerance throughout, ramps included
    assert th["f_sph[2]"].max() < 0.01
    assert th["f_sph[6]"][-1] < 4.0


def test_bucket_rank_count_independence(tmp_path):
    # a running schedule (contraction ramp) on 1, 2 and 4 ranks, 0.2 s (400 steps of 5e-4 s)
    res = {}
    for np_ in (1, 2, 4):
        d = tmp_path / f"np{np_}"
        sched = [(0.0, 1.5), (0.05, 1.5), (0.25, 1.0)]
        deck = full(scenes.bucket(dim=2, schedule=sched, t_end=0.2, thermo=50, dump=400))
        deck = "processors * 1 1\n" + deck
        _, log, _ = run_deck(deck, d, np=np_)
        dump = next(d.glob("dump.*"))
        first, last = read_dump(dump, 0), read_dump(dump, -1)
        # the frame compared is the run's end, not the initial lattice (equal on any rank count)
        assert last["_step"] == 400, last["_step"]
        order = np.lexsort((np.round(first["y"] / 1e-5), np.round(first["x"] / 1e-5)))
        res[np_] = (np.stack([last["x"], last["y"], last["c_sph[1]"]], 1)[order], read_thermo(log)[-1])
    for np_ in (2, 4):
        assert np.array_equal(res[np_][1]["f_sph[1]"], res[1][1]["f_sph[1]"])
        # round-off only (see test_mpi_restart): 1e-8 of the spacing
        assert np.abs(res[np_][0][:, :2] - res[1][0][:, :2]).max() < 1e-8 * 0.005
        # V comes from the schedule's variable at each step's time, the same on every rank:
        # equal to the bit in practice, 1e-12 allows for the evaluation's order
        assert np.abs(res[np_][0][:, 2] - res[1][0][:, 2]).max() < 1e-12 * res[1][0][:, 2].max()


def test_restart_continues_schedule(tmp_path):
    # 300 + 300 steps through a contraction ramp against 600 straight
    sched = [(0.0, 1.5), (0.02, 1.5), (0.3, 1.0)]
    deck = full(scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=600))
    deck = deck.replace("run             ${nsteps}", "run             600")
    run_deck(deck, tmp_path / "ref")
    first = full(scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=0))
    first = first.replace("run             ${nsteps}", "run             300\nwrite_restart   half.restart")
    run_deck(first, tmp_path / "a")
    run_deck(bucket_restart_deck(sched, "../a/half.restart"), tmp_path / "b")
    fa = assert_same_end(tmp_path / "ref", tmp_path / "b")
    assert fa["c_sph[1]"][fa["type"] == 1].mean() < 0.9 * 0.005**2  # mid-ramp: contracted


def bucket_restart_deck(sched, restart):
    """A deck that reads `restart` (of scenes.bucket with schedule sched), defines the groups and
    the scene's styles again (no timestep command: adapt's growth cap goes on from the file)
    and runs 300 more steps, with a dump at the end."""
    lines = full(scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=300)).splitlines()
    start = lines.index(next(l for l in lines if l.startswith("pair_style")))
    body = [l for l in lines[start:] if not l.startswith(("run", "timestep"))]
    h = [l for l in lines if l.startswith("variable        h ")][0]
    return (h + f"\nvariable nsteps index 0\nvariable l equal 0.005\nread_restart {restart}\n"
            "group fluid type 1 3\ngroup wall type 2\n" + "\n".join(body) + "\nrun 300\n")


def assert_same_end(ref, other):
    """The schedule went on: at step 600 the volumes are equal (from time) and the positions
    equal to round-off (1e-8 of the spacing, as test_mpi_restart). Returns the ref frame."""
    fa = read_dump(next(ref.glob("dump.*")))
    fb = read_dump(next(other.glob("dump.*")))
    assert fa["_step"] == fb["_step"] == 600
    # (V from the schedule at the step's time, the same either way: 1e-12 allows the order)
    assert np.abs(fa["c_sph[1]"] - fb["c_sph[1]"]).max() < 1e-12 * fa["c_sph[1]"].max()
    assert np.abs(fa["x"] - fb["x"]).max() < 1e-8 * 0.005
    assert np.abs(fa["y"] - fb["y"]).max() < 1e-8 * 0.005
    return fa


def contraction_run(workdir, dt, surface):
    """A small bucket (16 x 10 atoms) contracts to 70 % in 0.3 s (ratio rate ~1/s, the
    example bucket's), fixed dt; thermo every 10 steps with the fluid's mean |p| (Pa)."""
    sched = [(0.0, 1.0), (0.01, 1.0), (0.31, 0.7)]
    nsteps = int(round(0.2 / dt))
    deck = full(scenes.bucket(dim=2, l0=0.005, Wb=0.08, H150=0.05, Hb=0.08, schedule=sched, t_end=0.2,
                         dt=dt, adapt=None, thermo=max(1, int(round(1e-3 / dt))), dump=nsteps))
    deck = deck.replace(" tol 0.01 ", f" tol 0.01 surface {surface} ")
    deck = deck.replace("thermo_style    custom step time ke",
                        "variable        pa atom abs(c_sph[4])\ncompute         pabs fluid reduce ave v_pa\n"
                        "thermo_style    custom step time ke c_pabs")
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    sel = (th["Time"] > 0.12) & (th["Time"] < 0.2 + 1e-9)
    x0 = scenes.bucket_x0(l0=0.005, Wb=0.08, schedule=sched)
    vol, H, l = fill_volume(read_dump(next(Path(workdir).glob("dump.*")), -1), x0, x0 + 0.08)
    target = th["v_target"][-1]
    return th["c_pabs"][sel].mean(), th["KinEng"][sel].mean(), (vol / target - 1, 0.5 * l / H)


def test_contraction_relative_is_dt_independent(tmp_path):
    # surface relative during a contraction: the answer must not depend on dt. With surface
    # floor (ALGORITHM.md 7 as written) a particle below the floor at x^n gets the floor as its
    # target every step, so its tension is ~ floor/dt^2 with floor = (dr/dt) dt / r, i.e. grows
    # as 1/dt (on those atoms -1408 / -705 / -282 Pa at dt 1e-4 / 2e-4 / 5e-4). Measured over
    # t = 0.12 .. 0.2 s at dt 1e-4 / 2e-4 / 5e-4: floor mean |p| 960 / 585 / 367 Pa, kinetic
    # energy 3.13e-2 / 1.86e-2 / 9.8e-3 J (it fails this test by 161 % and 219 %); relative
    # 314.5 / 311.9 / 308.0 Pa, 5.07e-3 / 5.23e-3 / 4.72e-3 J. relative counts the error of such
    # a particle from its deficit at x^n, so its pull follows the schedule, not the step.
    p1, k1, v1 = contraction_run(tmp_path / "rel1", 1e-4, "relative")
    p5, k5, v5 = contraction_run(tmp_path / "rel5", 5e-4, "relative")
    print(f"relative: mean |p| {p1:.1f} / {p5:.1f} Pa, ke {k1:.3e} / {k5:.3e} J at dt 1e-4 / 5e-4")
    # the pressure is a real field (hydrostatic alone is rho g H / 2 ~ 170 Pa here)
    assert p1 > 100 and p5 > 100
    # 2.1 % and 7.5 % apart (above): 10 % and 20 % leave room for the time discretisation
    # at 5e-4 s (the kinetic energy of a sloshing bucket is the more sensitive of the two)
    assert abs(p1 / p5 - 1) < 0.10
    assert abs(k1 / k5 - 1) < 0.20
    # and the fluid follows the schedule: fill-height volume at t = 0.2 s (r = 0.81, mid-ramp)
    # within 2 % + half a spacing, the bound of test_bucket_follows_schedule
    for err, half in (v1, v5):
        print(f"fill volume / target - 1 = {err:+.4f} (bound {0.02 + half:.4f})")
        assert abs(err) < 0.02 + half


def test_restart_file_written_during_a_run_continues_schedule(tmp_path):
    # A file of the `restart` command, written at step 300 of one 600-step run under a contraction
    # ramp, read in a fresh deck and run 300 more steps, must end where the uninterrupted run ends.
    # Such a file holds LAMMPS's atime as of the last time-step change (adapt: the first steps),
    # and Integrate::init continues from it without the time since: the run went on at an earlier
    # t, the schedule put V 18.3 % away from the file's (a WARNING) and the step blew the fluid
    # apart (the run stopped with an ERROR; fuzz pass 10 saw 5-12 cm in a gentler scene). fix
    # vcsph keeps the file's time and restores it (FixVCSPH::restore_time).
    sched = [(0.0, 1.5), (0.02, 1.5), (0.3, 1.0)]
    deck = full(scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=600))
    deck = deck.replace("run             ${nsteps}", "restart         300 mid\nrun             600")
    run_deck(deck, tmp_path / "ref")
    # also with a command between read_restart and the run that initialises LAMMPS (write_data:
    # an earlier restore at init gave up there, fuzz pass 11)
    deck2 = bucket_restart_deck(sched, "../ref/mid.300").replace("\nrun 300\n", "\nwrite_data b.data\nrun 300\n")
    _, log2, out2 = run_deck(deck2, tmp_path / "b")
    assert "faster than the solver follows" not in out2 and "away from where the last run ended" not in out2
    assert read_thermo(log2)[-1]["Time"][0] > 0.1  # the run went on at the file's time
    assert_same_end(tmp_path / "ref", tmp_path / "b")
    # a time the user sets on purpose stays: reset_timestep to the file's own step, time 0
    deck3 = bucket_restart_deck(sched, "../ref/mid.300").replace(
        "read_restart ../ref/mid.300\n", "read_restart ../ref/mid.300\nreset_timestep 300 time 0\n")
    _, log3, _ = run_deck(deck3.replace("\nrun 300\n", "\nrun 0\n"), tmp_path / "c")
    assert read_thermo(log3)[-1]["Time"][0] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_bucket_fluid_starts_at_the_rest_standoff_from_every_wall(tmp_path, dim):
    # scenes place the fluid one spacing plus the rest gap (ALGORITHM.md 6) from each wall it
    # touches. The 3D bucket's far-y shift moved the tank's outer wall instead of the bucket's
    # own, leaving the fluid 2 gaps too close to that side (a review: 9.45 against 10.55 mm):
    # the closest fluid-wall distance of the whole scene must be l + gap on every side
    deck = full(scenes.bucket(dim=dim)).replace("run             ${nsteps}",
                                          "write_dump all custom dump.0 id type x y z modify format float %.15g\n"
                                          "run 0")
    run_deck(deck, tmp_path)
    fr = read_dump(tmp_path / "dump.0")
    cols = ["x", "y"] if dim == 2 else ["x", "y", "z"]
    P = np.stack([fr[c] for c in cols], axis=1)
    fl, wl = P[fr["type"] != 2], P[fr["type"] == 2]
    var = {s.split()[1]: s.split()[3] for s in deck.splitlines() if s.startswith("variable") and
           s.split()[1] in ("l", "gap")}
    l, gap = float(var["l"]), float(var["gap"])
    # per axis and side: the fluid atoms of the outermost layer, and the axial distance to the
    # wall atoms across (those within l/2 in the other coordinates; the fluid's own shift by
    # the gap in them is less)
    for k in range(dim):
        other = [c for c in range(dim) if c != k]
        for sgn, edge in ((-1, fl[:, k].min()), (1, fl[:, k].max())):
            if k == dim - 1 and sgn == 1:
                continue  # the free surface: no wall above
            gaps = []
            for p in fl[np.abs(fl[:, k] - edge) < 1e-9]:
                across = (np.abs(wl[:, other] - p[other]) < 0.5 * l).all(axis=1) & (sgn * (wl[:, k] - p[k]) > 0)
                if across.any():
                    gaps.append(np.abs(wl[across, k] - p[k]).min())
            assert gaps, (cols[k], sgn)
            assert min(gaps) == pytest.approx(l + gap, abs=1e-9), (cols[k], sgn, min(gaps))


def test_bubbles_rise_and_lift_the_level_by_their_volume(tmp_path):
    # examples/bubbles to t = 1 s: 114 of the lower half's particles grow to 3 V at constant
    # mass over t = 0.1 .. 0.6 s, and a control whose bubbles keep their volume (ratio 1)
    from vcsph.analysis import group_count
    V0, W, gap = 0.005 ** 2, 0.2, 0.000898963   # the deck's particle volume, width and standoff
    out = {}
    for ratio in (3.0, 1.0):
        d = scenes.bubbles(ratio=ratio, t_end=1.0, dump=2000)
        assert f"gap equal {gap}" in d
        _, log, _ = run_deck(d, tmp_path / str(ratio))
        th = read_thermo(log)[-1]
        nb = group_count(log, "bubbles")
        frames = [read_dump(tmp_path / str(ratio) / "dump.bubbles.lammpstrj", k) for k in (0, 1)]
        level = [fill_volume(f, 0.0, W + 2 * gap)[1] for f in frames]
        # the bubbles' mean height over the water's: buoyancy lifts them through the water, while
        # the expansion alone lifts both (without gravity the bubbles rose 4.2 cm in 1 s, but
        # 2.5 cm less than the water, which the kicks threw up: a review's check)
        rel = [np.mean(f["y"][f["type"] == 3]) - np.mean(f["y"][f["type"] == 1]) for f in frames]
        out[ratio] = (th, nb, level[1] - level[0], rel[1] - rel[0])
    th, nb, dh, drel = out[3.0]
    assert nb == 114
    # the solver's volume is the schedule's: 1600 particles plus 2 V0 for each bubble, a sum
    # of exact multiples of V0 (round-off 1e-15)
    assert th["f_sph[5]"][-1] == pytest.approx((1600 + 2 * nb) * V0, rel=1e-12)
    # they rise through the water: +4.0 cm relative to its mean height in 1 s (measured), the
    # control's +0.02 cm
    assert drel > 0.03, drel
    assert abs(out[1.0][3]) < 0.005, out[1.0][3]
    # the level rises by the added volume over the tank's inner width: 0.0282 m expected,
    # 0.0289 m measured at t = 1 s, before the bubbles reach the surface (where they crowd, the
    # fill height reads up to 7 mm more, at t = 2 s, and settles back by t = 3 s); its
    # resolution is half a spacing (0.0025 m), and the control moves by -0.0015 m as it settles
    assert dh == pytest.approx(2 * nb * V0 / (W + 2 * gap), abs=0.0025), dh
    assert abs(out[1.0][2]) < 0.0025, out[1.0][2]
