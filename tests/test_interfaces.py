"""Heterogeneous volumes (ALGORITHM.md 3, 5; paper Sec. 5): Rayleigh-Taylor interface quality
with the volume-weighted density and force against the unweighted form of Solenthaler &
Pajarola 2008, and the two-layer column."""
import numpy as np
import pytest

from conftest import run_deck
from vcsph import scenes
from vcsph.analysis import _pairs_within, interface_measures, read_dump, read_thermo


@pytest.fixture(scope="module")
def rt_runs(tmp_path_factory):
    out = {}
    for density in ("weighted", "unweighted"):
        d = tmp_path_factory.mktemp(density)
        run_deck(scenes.rayleigh_taylor(density=density, dump=250), d)
        dump = next(d.glob("dump.*"))
        n = dump.read_text().count("ITEM: TIMESTEP")
        out[density] = [read_dump(dump, k) for k in range(n)]
    return out


def test_rt_lower_layer_rises(rt_runs):
    # the expanded (lighter) lower layer must rise: its mean height ends above the upper's
    for density, frames in rt_runs.items():
        f0, f = frames[0], frames[-1]
        lo, up = f["type"] == 1, f["type"] == 3
        assert f0["y"][f0["type"] == 1].mean() < f0["y"][f0["type"] == 3].mean()
        assert f["y"][lo].mean() > f["y"][up].mean() - 0.02, density


def test_rt_interface_quality(rt_runs):
    # crowding = l_s / median nearest-small-neighbour distance of interface particles.
    # Measured (2D, l = 5 mm, frames at t = 1.0 and 1.5 s): weighted 1.28-1.33, unweighted
    # 1.83-1.88; a disordered bulk gives 1.19. The bound 1.5 sits between with 0.17 margin
    # on each side: the test tells the two forms apart (paper Fig. 4b against 4c).
    for k in (8, 12):  # steps 2000 and 3000
        w = interface_measures(rt_runs["weighted"][k])
        u = interface_measures(rt_runs["unweighted"][k])
        print(k, "weighted", w, "unweighted", u)
        assert w["n_interface"] > 100 and u["n_interface"] > 100
        assert w["crowding"] < 1.5
        assert u["crowding"] > 1.5
    # weighted: no small-large pair closer than half the small spacing while the interface
    # is an interface (ramp, instability and plume growth, steps <= 1750, t <= ~0.87 s).
    # Later, in the mixed state, one pair of 800 reached 0.17 l_s once (t ~ 1.0 s): a zero-
    # pressure pocket near the surface, reported in the issue; counted here, at most one.
    for f in rt_runs["weighted"][1:]:
        P = np.stack([f["x"], f["y"]], 1)
        d = _pairs_within(P[f["type"] == 3], P[f["type"] == 1], 0)
        if f["_step"] <= 1750:
            assert d.min() > 0.5 * 0.005, f"step {f['_step']}: {d.min() / 0.005:.2f} l_s"
        else:
            assert (d < 0.5 * 0.005).sum() <= 1
