"""Volume control (ALGORITHM.md 2): a bucket of fluid contracts and expands on schedule."""
import numpy as np
import pytest

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import fill_volume, read_dump, read_thermo

# 150 % -> 100 % -> 160 %, with holds: 160 % stays inside the bucket so that the fill height
# measures the volume (the paper's 200 % overflows; examples/bucket runs that)
SCHED = [(0.0, 1.5), (0.3, 1.5), (0.8, 1.0), (1.2, 1.0), (1.6, 1.6), (2.0, 1.6)]
PROBES = {0.3: 1.5, 1.2: 1.0, 2.0: 1.6}  # end of each hold: settled


def bucket_run(workdir, np_=1, t_end=2.0, **kw):
    deck = scenes.bucket(dim=2, schedule=SCHED, t_end=t_end, thermo=20, dump=50, **kw)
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
    # a running schedule (contraction ramp) on 1, 2 and 4 ranks, 0.5 s
    res = {}
    for np_ in (1, 2, 4):
        d = tmp_path / f"np{np_}"
        sched = [(0.0, 1.5), (0.05, 1.5), (0.25, 1.0)]
        deck = scenes.bucket(dim=2, schedule=sched, t_end=0.2, thermo=50, dump=400)
        deck = "processors * 1 1\n" + deck
        _, log, _ = run_deck(deck, d, np=np_)
        dump = next(d.glob("dump.*"))
        first, last = read_dump(dump, 0), read_dump(dump, -1)
        order = np.lexsort((np.round(first["y"] / 1e-5), np.round(first["x"] / 1e-5)))
        res[np_] = (np.stack([last["x"], last["y"], last["c_sph[1]"]], 1)[order], read_thermo(log)[-1])
    for np_ in (2, 4):
        assert np.array_equal(res[np_][1]["f_sph[1]"], res[1][1]["f_sph[1]"])
        # round-off only (see test_mpi_restart): 1e-8 of the spacing
        assert np.abs(res[np_][0][:, :2] - res[1][0][:, :2]).max() < 1e-8 * 0.005
        assert np.abs(res[np_][0][:, 2] - res[1][0][:, 2]).max() < 1e-12 * res[1][0][:, 2].max()


def test_restart_continues_schedule(tmp_path):
    # 300 + 300 steps through a contraction ramp against 600 straight
    sched = [(0.0, 1.5), (0.02, 1.5), (0.3, 1.0)]
    deck = scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=600)
    deck = deck.replace("run             ${nsteps}", "run             600")
    run_deck(deck, tmp_path / "ref")
    first = scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=0)
    first = first.replace("run             ${nsteps}", "run             300\nwrite_restart   half.restart")
    run_deck(first, tmp_path / "a")
    lines = scenes.bucket(dim=2, schedule=sched, t_end=10.0, thermo=50, dump=300).splitlines()
    start = lines.index(next(l for l in lines if l.startswith("pair_style")))
    body = [l for l in lines[start:] if not l.startswith(("run", "timestep"))]
    h = [l for l in lines if l.startswith("variable        h ")][0]
    deck2 = (h + "\nvariable nsteps index 0\nvariable l equal 0.005\nread_restart ../a/half.restart\n"
             "group fluid type 1 3\ngroup wall type 2\n" + "\n".join(body) + "\nrun 300\n")
    _, log2, _ = run_deck(deck2, tmp_path / "b")
    fa = read_dump(next((tmp_path / "ref").glob("dump.*")))
    fb = read_dump(next((tmp_path / "b").glob("dump.*")))
    assert fa["_step"] == fb["_step"] == 600
    # the schedule went on: volumes equal (from time) and positions equal to round-off
    assert np.abs(fa["c_sph[1]"] - fb["c_sph[1]"]).max() < 1e-12 * fa["c_sph[1]"].max()
    assert fa["c_sph[1]"][fa["type"] == 1].mean() < 0.9 * 0.005**2  # mid-ramp: contracted
    assert np.abs(fa["x"] - fb["x"]).max() < 1e-8 * 0.005
    assert np.abs(fa["y"] - fb["y"]).max() < 1e-8 * 0.005
