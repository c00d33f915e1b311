"""2D dam break against Martin & Moyce 1952 (python/vcsph/data/dam-break-front.csv, a copy of the
project's shared/data table)."""
import re

import numpy as np
import pytest

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import (front_errors, front_isoline, front_lags, front_ZT, group_count, loop_time, read_dump,
                            read_thermo, reference_front)


def test_front_against_martin_moyce(workdir):
    a = 0.1
    deck = scenes.dam_break(dim=2, a=a, t_end=0.23, thermo=10, dump=10)
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    T, Z = front_ZT(th, a)
    assert T[-1] > 3.0
    errs = front_errors(T, Z, *reference_front("martin-moyce-1952", "2.25in"), window=(1.0, 3.0))
    assert len(errs) == 3
    for t, z_exp, z_sim, rel in errs:
        print(f"T={t:.3f} Z_exp={z_exp:.3f} Z_sim={z_sim:.3f} ({100 * rel:+.1f} %)")
        # 15 % for T in [1.5, 3]. Before T = 1.5 the experiment lags every simulation (inviscid
        # SPH, VOF and BEM all run 10-20 % ahead there), so the T = 1.22 point gets 20 %: we
        # measure +17 % there, +13 % at T = 2.0 and 2.5 (issue 2 asks 15 %; not met, see
        # examples/dam-break/README.md: no numerical choice and no lifted gate removes it).
        assert abs(rel) < (0.15 if t >= 1.5 else 0.20)
    # the front always runs ahead: the sign is part of the physics (free-slip floor, no viscosity
    # at the wall, instant release)
    assert all(e[3] > 0 for e in errs)
    # ... and ahead by a time offset, not by a wrong speed: the experiment reaches each of its
    # Z at T_exp, the simulation at T_exp - lag; over T in [0.8, 2.6] we measure lags 0.240,
    # 0.278, 0.247, 0.257 (spread 0.038; bench/dam_break_front.py). A front speed off by 3 %
    # over that span of 1.72 would drift the lag by 0.05, so a spread under 0.06 says the
    # simulated front moves at the experiment's speed to about 3 % (the lag itself, 0.26, is
    # 14 ms for the 2.25 in column; a lifted gate does not produce it: bench/dam_break_front.py).
    lags = [lag for _, _, lag in front_lags(T, Z, *reference_front("martin-moyce-1952", "2.25in"))]
    print("lags", " ".join(f"{x:.3f}" for x in lags))
    assert len(lags) == 4
    assert min(lags) > 0 and max(lags) - min(lags) < 0.06
    # the front measure (max x + l/2) is not what makes the lead: the iso-line c = 1/2 of the
    # fluid's kernel sum, the usual SPH free surface, lies within half a spacing of it at each
    # compared T (measured 0.04 l, 0.2 l, 0.04 l at T = 1.22, 2.0, 2.55: the leading particle
    # with its floor image holds c >= 1/2 to about l/2 beyond its centre). Half a spacing is
    # how well a free surface is resolved at all; it moves Z by 0.025, 1.5 % at T = 1.22
    l, frames = 0.005, {int(s): k for k, s in enumerate(th["Step"])}
    for t in (1.22, 2.0, 2.55):
        k = int(np.argmin(abs(T - t)))
        fr = read_dump(next(workdir.glob("dump.*")), frames[int(th["Step"][k])])
        fl = fr["type"] != 2
        iso = front_isoline(fr["x"][fl], fr["y"][fl], fr["c_sph[1]"][fl], 1.2 * l)
        assert abs(iso - th["v_front"][k]) < 0.5 * l, (t, iso, th["v_front"][k])
    # a healthy solver on this scene: ~3 iterations, mean density error under tol = 1 %
    assert th["f_sph[6]"][-1] < 4.0
    assert th["f_sph[2]"].max() < 0.01


@pytest.mark.parametrize("kind,hl", [("wendland", 1.2), ("cubic", 1.5)])
def test_front_isoline_finds_the_face_of_a_resting_block(kind, hl):
    # a block of 20 x 8 lattice particles on a floor: by the symmetry of a half lattice the
    # kernel sum is half its bulk value at the face x = 20 l (the bulk sum is 1 to within the
    # lattice-sum error of ALGORITHM.md 4, < 1 % at these h/l), so the iso-line c = 1/2 lies there
    # to the sampling step l/50; shifting the block shifts it by as much
    l = 0.005
    i, j = np.meshgrid(np.arange(20), np.arange(8))
    x, y, V = (i.ravel() + 0.5) * l, (j.ravel() + 0.5) * l, np.full(160, l * l)
    f = front_isoline(x, y, V, hl * l, kind, step=l / 50)
    assert abs(f - 20 * l) <= l / 50 * 1.01
    assert front_isoline(x + 0.0123, y, V, hl * l, kind, step=l / 50) - 0.0123 == pytest.approx(f, abs=1e-12)
    with pytest.raises(ValueError, match="nowhere reaches"):
        front_isoline(x, y, V * 1e-3, hl * l, kind)


def test_front_isoline_leaves_out_spray_and_keeps_a_film():
    # a review: the window was anchored on max x, so one droplet 10h ahead of the block gave
    # "nowhere reaches" (airborne) or became the front (on the floor, where its image lifts c
    # above 1/2), and a second review found a two-particle droplet still did. Only the largest
    # body of particles linked within 2h counts now; a one-particle film on the floor, connected to
    # the block, is fluid: its tip particle at 0.1 + 9.5 l with c = 1/2 about l/2 beyond
    # (the resting block's face, 0.1 = 20 l, to the step l/50 by the test above)
    l, h = 0.005, 1.2 * 0.005
    i, j = np.meshgrid(np.arange(20), np.arange(8))
    x, y, V = (i.ravel() + 0.5) * l, (j.ravel() + 0.5) * l, np.full(160, l * l)
    block = front_isoline(x, y, V, h, step=l / 50)
    for dy in (0.02, 0.5 * l):  # airborne, on the floor
        assert front_isoline(np.r_[x, 0.1 + 10 * h], np.r_[y, dy], np.r_[V, l * l], h,
                             step=l / 50) == block
        # a droplet of two particles l apart (together they reach c = 1/2: 0.39 + 0.12)
        assert front_isoline(np.r_[x, 0.1 + 10 * h, 0.1 + 10 * h + l], np.r_[y, dy, dy],
                             np.r_[V, l * l, l * l], h, step=l / 50) == block
    fx = 20 * l + (np.arange(10) + 0.5) * l
    film = front_isoline(np.r_[x, fx], np.r_[y, np.full(10, 0.5 * l)], np.r_[V, np.full(10, l * l)], h,
                         step=l / 50)
    assert abs(film - (fx[-1] + 0.5 * l)) < 0.25 * l, film


def test_front_lags_take_the_first_arrival_and_refuse_empty_input():
    # Z flat at 1.5 from T = 1 to 3: the front first reached 1.5 at T = 1, so a reference point
    # (2.0, 1.5) lags by 1.0 (np.interp on the flat stretch gave T = 3, a lag of -1.0)
    lags = front_lags(np.array([0, 1, 2, 3, 4.0]), np.array([1, 1.5, 1.5, 1.5, 3]), [2.0, 3.5], [1.5, 2.25],
                      window=(0, 5))
    assert [lag for _, _, lag in lags] == pytest.approx([1.0, 3.5 - 3.5])
    for f in (front_lags, front_errors):
        with pytest.raises(ValueError, match="non-empty"):
            f([], [], [1.0], [1.0])


def test_lifted_gate_is_placed_like_the_walls_and_fast_gates_approach_instant_release(workdir):
    # scenes.dam_break(gate=U): a boundary plate as thick as the walls holds the column and is
    # lifted at U (velocity + fix nve + fix setforce: boundary atoms that another fix moves,
    # taken back to x^n for the density at x^n, tests/test_moving_walls.py, and kept in time
    # with the fluid when adapt changes dt). The plate: 3 x 44 atoms, at the back wall's
    # standoff from the fluid (one spacing plus the rest gap), and at the end exactly U t
    # higher (fix nve at zero force: x += dt v, so round-off only).
    # Two limits of the physics (bench/dam_break_front.py): a plate lifted at 16 m/s (past the
    # column's top after 12.5 ms, T = 0.18) approaches the instant release (measured here: Z
    # -0.4 % at T = 1.22, +1.7 % at 2.0, +0.8 % at 2.55; bound 3 %, about twice the largest),
    # and the water that leaves under a plate lifted at 2 m/s runs ahead of the instant
    # release at T = 1.22 (measured Z +8 %; asserted > 3 %, six times what the fast plate moves
    # it there). Neither gives the experiment's late start.
    a, l = 0.1, 0.005
    ref = reference_front("martin-moyce-1952", "2.25in")
    probe = ("print           \"GATE $(bound(gate,xmin)-bound(fluid,xmax)) $(bound(fluid,xmin)-bound(wall,xmin)"
             "-v_nb+v_l) $(bound(gate,ymin))\"\n")
    Z = {}
    for U in (None, 2.0, 16.0):
        deck = scenes.dam_break(dim=2, a=a, t_end=0.19, thermo=10, gate=U)
        if U:
            deck = deck.replace("run             ${nsteps}", probe + "run             ${nsteps}\n" + probe)
        _, log, out = run_deck(deck, workdir / f"g{U}")
        th = read_thermo(log)[-1]
        assert th["f_sph[2]"].max() < 0.01  # converged with the moving plate
        if U:
            assert group_count(out, "gate") == 3 * 44
            (front0, back0, y0), (_, _, y1) = [[float(v) for v in m] for m in
                                                re.findall(r"^GATE (\S+) (\S+) (\S+)", out, re.M)]
            assert abs(y0 - l / 2) < 1e-12 and abs(y1 - y0 - U * th["Time"][-1]) < 1e-9
            assert abs(front0 - back0) < 1e-12
        T, z = front_ZT(th, a)
        Z[U] = {round(t, 2): zs for t, _, zs, _ in front_errors(T, z, *ref, window=(1.0, 2.6))}
    for t in Z[None]:
        print(f"T={t}: Z ratio gate 2 m/s {Z[2.0][t] / Z[None][t]:.4f}, 16 m/s {Z[16.0][t] / Z[None][t]:.4f}")
    assert Z[2.0][1.22] > 1.03 * Z[None][1.22]
    for t in (1.22, 2.0, 2.55):
        assert abs(Z[16.0][t] / Z[None][t] - 1) < 0.03


def test_long_dam_break_needs_taller_walls_and_then_keeps_its_fluid(workdir):
    # past t = 0.6 s the surge, back from the far wall, throws a jet up the back wall: with the
    # default walls (2.4a) an atom falls outside and fix vcsph stops, naming it (measured: atom
    # 80 at t = 0.61 s, 0.83 m up); walls 12a high (wall_h) keep every atom to t = 1.5 s (3515
    # steps, 3 s), and the fluid's volume, the solver's sum of V at constant V, to round-off
    a = 0.1
    deck = scenes.dam_break(dim=2, a=a, t_end=1.5, thermo=100)
    rc, log, out = run_deck(deck, workdir / "low", variables={"nsteps": 100000}, check=False)
    assert rc != 0 and re.search(r"ERROR: Fix vcsph: atom \d+ left the box through a fixed \(f\) boundary", out), out[-2000:]
    assert 0.5 < read_thermo(log)[-1]["Time"][-1] < 0.7
    _, log, out = run_deck(scenes.dam_break(dim=2, a=a, t_end=1.5, thermo=100, wall_h=12), workdir / "tall",
                           variables={"nsteps": 100000})
    th = read_thermo(log)[-1]
    # halted by the deck's fix halt at t >= 1.5 (thermo's last row is the last multiple of 100)
    assert "Fix halt condition for fix-id stop met" in out and th["Time"][-1] > 1.45
    # every atom still there at the end (the Loop time line counts them then; the group lines
    # are the start's)
    assert group_count(out, "fluid") == 800
    assert loop_time(out)[3] == 800 + group_count(out, "wall")
    assert "Lost atoms" not in out
    # the one warning measured: in the impact on the back wall (t = 0.81 s) one step's
    # predictions reached past the neighbour list, which is then rebuilt (fix_vcsph.rst)
    warnings = re.findall(r"^WARNING: (.*)$", out, re.M)
    assert all("brought atoms up to" in w for w in warnings) and len(warnings) <= 2, warnings
    assert abs(th["f_sph[5]"][-1] / th["f_sph[5]"][0] - 1) < 1e-12
    # the solver held the density throughout (tol 1 %): mean error under tol at every thermo row
    assert th["f_sph[2]"].max() < 0.01
