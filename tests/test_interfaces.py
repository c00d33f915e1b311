"""Heterogeneous volumes (ALGORITHM.md 3, 5; paper Sec. 5): Rayleigh-Taylor interface quality
with the volume-weighted density and force against the unweighted form of Solenthaler &
Pajarola 2008, and the two-layer column."""
import numpy as np
import pytest

from conftest import run_deck, with_pressure_average
from vcsph import scenes
from vcsph.analysis import _distances, interface_measures, read_dump, read_thermo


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
    # the expanded (lighter) lower layer must rise: its mean height ends above the upper's.
    # Measured at t_end: lower 0.168 / 0.184 m, upper 0.118 / 0.093 m (weighted / unweighted),
    # from 0.051 below 0.150 at the start; 3 cm above is most of the way (a half-finished
    # overturn, the layers level, gives 0)
    for density, frames in rt_runs.items():
        f0, f = frames[0], frames[-1]
        lo, up = f["type"] == 1, f["type"] == 3
        assert f0["y"][f0["type"] == 1].mean() < f0["y"][f0["type"] == 3].mean()
        print(density, "t_end mean y lower", f["y"][lo].mean(), "upper", f["y"][up].mean(),
              "start", f0["y"][f0["type"] == 1].mean(), f0["y"][f0["type"] == 3].mean())
        assert f["y"][lo].mean() > f["y"][up].mean() + 0.03, density


def test_rt_interface_quality(rt_runs):
    # crowding = l_s / median nearest-small-neighbour distance of interface particles.
    # Measured (2D, l = 5 mm, frames at t = 1.0 and 1.5 s, `surface relative`, three
    # trajectories with interface amplitudes A = 8, 10, 12 mm): weighted 1.26-1.31, unweighted
    # 1.55-1.85 (weighted with `surface floor` 1.25-1.35); a disordered bulk gives 1.19. The
    # bound 1.5 sits between with 0.19 and 0.05 margin (0.21 and 0.11 on the A = 10 mm
    # trajectory this test runs): it tells the two forms apart (paper Fig. 4b against 4c).
    for k in (8, 12):  # steps 2000 and 3000
        w = interface_measures(rt_runs["weighted"][k])
        u = interface_measures(rt_runs["unweighted"][k])
        print(k, "weighted", w, "unweighted", u)
        assert w["n_interface"] > 100 and u["n_interface"] > 100
        assert w["crowding"] < 1.5
        assert u["crowding"] > 1.5
    # weighted: no small-large pair closer than half the small spacing (issue 3 item 4), in
    # any of the 13 frames (every 250 steps). Measured with the deck's `surface relative`: 0 on
    # the three trajectories above (closest pair per frame: median 0.77-0.80 l_s). With `surface
    # floor` the same trajectories had 0, 2 and 1 such pairs, all within 2 h of the free surface
    # where the rising layer meets it and the floored pressure is zero (Wendland pairs such
    # particles: its gradient vanishes at r -> 0): measured, this assertion fails with `floor`.
    # "None" leaves no margin; the test runs the A = 10 mm trajectory. Small-small pairs still
    # come that close (163-195 over the frames, 315-322 with `floor`), in the small layer's own
    # packing (rates per neighbour pair printed). Also asserted: the median closest distance
    # above 0.6 l_s.
    mins, close, rate = [], 0, {"SL": [0, 0], "SS": [0, 0]}
    for f in rt_runs["weighted"][1:]:
        P = np.stack([f["x"], f["y"]], 1)
        S, L = P[f["type"] == 3], P[f["type"] == 1]
        d = _distances(S, L)
        close += int((d < 0.5 * 0.005).sum())
        mins.append(d.min() / 0.005)
        dss = _distances(S, S)[np.triu_indices(len(S), 1)]
        for key, dd in (("SL", d.ravel()), ("SS", dss)):
            rate[key][0] += int((dd < 0.5 * 0.005).sum())
            rate[key][1] += int((dd < 2 * 1.3 * 0.005).sum())
    print("closest small-large pair per frame (l_s):", np.round(mins, 2), "pairs < 0.5 l_s:", close,
          "close/neighbour pairs:", rate)
    assert close == 0
    assert np.median(mins) > 0.6


def _two_layer_frames(workdir, density, nsteps=1500, every=100, skip=500):
    """Frames of the default two-layer deck every `every` steps from step `skip` on (fluid only)."""
    run_deck(scenes.two_layer_column(dump=every, nsteps=nsteps, density=density), workdir)
    dump = next(workdir.glob("dump.*"))
    out = []
    for k in range(dump.read_text().count("ITEM: TIMESTEP")):
        f = read_dump(dump, k)
        if f["_step"] >= skip:
            fl = f["type"] != 2
            out.append({c: f[c][fl] for c in ("x", "y", "type")})
    return out


def _interface_spacing(f, l=0.01):
    """Mean nearest-neighbour spacing of each layer within 3 spacings of the interface and
    in the layer's bulk (3 to 8 spacings away), in units of that layer's V^(1/d)."""
    x, y, t = f["x"], f["y"], f["type"]
    l2 = l * np.sqrt(2)
    iface = 0.5 * (y[t == 1].max() + y[t == 3].min())
    side = (x > 3 * l) & (x < 0.2 - 3 * l)
    P = np.stack([x, y], 1)
    out = {}
    for typ, ll in ((1, l), (3, l2)):
        dist = np.abs(y - iface)
        near = (t == typ) & (dist < 3 * ll) & side
        bulk = (t == typ) & (dist > 3 * ll) & (dist < 8 * ll) & side & (y > 3 * l) & (y < y.max() - 3 * l2)
        res = []
        for sel in (near, bulk):
            d = _distances(P[sel], P[t == typ])
            d[d == 0] = np.inf
            res.append(d.min(axis=1).mean() / ll)
        out[typ] = res
    return out, iface


@pytest.mark.parametrize("kernel,hfac,column", [
    # cubic spline, h = 1.25 l (h/l = 0.88 above): its lattice pressure factors are within 1 %
    # of one at both h/l, so the raw pressure p (compute column 4) is the hydrostatic one
    ("cubic", 1.25, "f_pav[1]"),
    # the default deck (Wendland C2, h = 1.6 l): its raw p carries the kernel's lattice factor
    # (measured slopes 1.02 and 1.10), the pressure the force applies, p G / varphi^2 (column
    # 6), does not
    ("wendland", 1.6, "f_pav[2]")])
def test_two_layer_column_pressure(tmp_path, kernel, hfac, column):
    l, rho, g = 0.01, 1000.0, 9.81
    l2 = l * np.sqrt(2)
    deck = with_pressure_average(scenes.two_layer_column(dump=1000, nsteps=1000, kernel=kernel, hfac=hfac), 1000)
    _, log, _ = run_deck(deck, tmp_path)
    th = read_thermo(log)[-1]
    f = read_dump(tmp_path / "pav.txt")
    x, y, p, t = f["x"], f["y"], f[column], f["type"]
    iface = 0.5 * (y[t == 1].max() + y[t == 3].min())
    side = (x > 3 * l) & (x < 0.2 - 3 * l)
    lo = side & (t == 1) & (y > 3 * l) & (y < iface - 3 * l)
    up = side & (t == 3) & (y > iface + 3 * l2) & (y < y.max() - 3 * l2)
    b_lo = -np.polyfit(y[lo], p[lo], 1)[0]
    b_up = -np.polyfit(y[up], p[up], 1)[0]
    # issue 3: slopes rho g and rho g / 2 within 3 %; measured +1.0 % and +0.5 % (cubic),
    # +2.7 % and +2.8 % (default deck; +0.4 / +1.6 % before the delta table's anchoring at
    # l^d put both volumes on nodes: the 400-step average moves by 1-2 % with such changes);
    # pressure averaged over the last 400 steps
    print(f"slopes {b_lo / (rho * g):.4f} rho g, {b_up / (rho * g / 2):.4f} rho g / 2")
    assert b_lo == pytest.approx(rho * g, rel=0.03)
    assert b_up == pytest.approx(rho * g / 2, rel=0.03)
    # each part is linear: row averages (bins of two spacings) follow the fit. A layer's
    # pressure spans ~1 kPa over ~10 bins; R^2 > 0.99 leaves ~30 Pa rms off the line, so a kink
    # at the interface (the artefact the paper removes) or a row alternation of that size fails
    for sel, ll in ((lo, l), (up, l2)):
        c = np.polyfit(y[sel], p[sel], 1)
        edges = np.arange(y[sel].min(), y[sel].max() + 2 * ll, 2 * ll)
        idx = np.digitize(y[sel], edges)
        yb = np.array([y[sel][idx == k].mean() for k in np.unique(idx)])
        pb = np.array([p[sel][idx == k].mean() for k in np.unique(idx)])
        assert 1 - np.var(pb - np.polyval(c, yb)) / np.var(pb) > 0.99
    assert th["f_sph[2]"][1:].max() < 0.01


def test_two_layer_column_interface_spacing(tmp_path):
    # Default deck: Wendland C2, h = 1.6 l (h/l = 1.13 for the large particles).
    # Mean nearest-neighbour spacing within 3 spacings of the interface against the same
    # layer's bulk (3 to 8 spacings away), in each frame from 0.5 s to 1.5 s (11 frames),
    # averaged over the frames. The bulk is the reference, not V^(1/d) itself: the bulk density
    # error is below 1 %, yet its nearest-neighbour spacing is 0.86 V^(1/d) because the packing
    # is disordered (no lattice survives a settling column), so the bulk is what a layer "at its
    # volume" looks like. A single frame holds ~60 interface particles and scatters by +-4 %,
    # hence the average. Measured, weighted: small 0.985 (frames 0.93-1.02), large 1.018;
    # unweighted (SP08): small 0.67, large 0.99. At h = 1.3 l (8 neighbours for the large
    # particles) the weighted small side is 0.94, outside the bound.
    res = {}
    for density in ("weighted", "unweighted"):
        frames = _two_layer_frames(tmp_path / density, density)
        assert len(frames) == 11
        r = np.array([[s[t][0] / s[t][1] for t in (1, 3)]
                      for s, _ in map(_interface_spacing, frames)])
        res[density] = r.mean(axis=0)
        print(density, "near/bulk spacing, small and large, per frame:", np.round(r, 3).tolist())
    print("mean near/bulk:", res)
    # issue 3: within 5 % on each side with the volume-weighted form
    assert res["weighted"] == pytest.approx([1.0, 1.0], abs=0.05)
    # the unweighted form crowds its small particles at the interface (paper Fig. 4b): the
    # same measure must tell the two apart
    assert res["unweighted"][0] < 0.85
