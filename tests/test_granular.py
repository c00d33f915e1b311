"""Granular mode of fix vcsph (ALGORITHM.md 8; experimental, see doc/fix_vcsph.rst)."""
import math

import numpy as np
import pytest

from conftest import run_deck
from test_momentum import periodic_deck
from vcsph import scenes
from vcsph.analysis import read_dump, read_thermo


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("coh", [0.0, 100.0])
def test_friction_force_conserves_momentum(workdir, dim, coh):
    deck = periodic_deck(dim, "none", fix_extra=f"granular all 30 {coh} 1")
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    p = np.stack([th["v_px"], th["v_py"], th["v_pz"]], axis=1)
    drift = np.abs(p - p[0]).max() / th["c_pabs"].max()
    # the stress did work: against the same deck as a fluid (pressure alone brings Sum m|v| to
    # 0.63 of its step-10 value in 2D, 0.73 in 3D), friction takes it below half of that
    # (measured 0.20 and 0.29 of the fluid's); a zero friction force would leave the fluid's
    # figure (test audit: the bound was 0.8, which the fluid alone met)
    _, log_f, _ = run_deck(periodic_deck(dim, "none"), workdir / "fluid")
    fluid = read_thermo(log_f)[-1]
    assert th["c_pabs"][-1] / th["c_pabs"][1] < 0.5 * fluid["c_pabs"][-1] / fluid["c_pabs"][1]
    # pairwise antisymmetric friction force (Eq. 11): round-off only, as for the pressure
    assert drift < 1e-12, f"momentum drift {drift:.3g}"


INCLINE = """
variable l equal 0.005
units si
dimension 2
boundary p fm p
atom_style atomic
lattice sq ${l} origin 0.5 0.5 0.0
region box block 0 0.1 -0.015 0.1 -0.5 0.5 units box
create_box 3 box
region gr block INF INF 0 0.05 INF INF units box
region fl block INF INF -0.015 0 INF INF units box
create_atoms 1 region gr
create_atoms 2 region fl
mass * $(1000*v_l^2)
group fluid type 1
group wall type 2
displace_atoms fluid move 0 0.0004 0 units box
pair_style vcsph $(1.3*v_l) kernel wendland viscosity none
pair_coeff * *
neighbor ${l} bin
neigh_modify every 1 delay 0 check yes
fix g fluid gravity 9.81 vector $(sin(THETA*PI/180)) $(-cos(THETA*PI/180)) 0
fix sph fluid vcsph boundary wall granular fluid PHI 0 1 adapt 5e-4 0.25
timestep 2e-4
variable vxm equal vcm(fluid,x)
thermo_style custom step time ke v_vxm
thermo_modify format float %.10g
thermo 250
run 2000
"""


def slope_limit(phi):
    """Infinite-slope failure angle of the Drucker-Prager cone of ALGORITHM.md 8: in simple
    shear with p = sigma_n, sqrt(J2) = tau <= 3 alpha p, so tan(theta_c) = 3 alpha."""
    t = math.tan(math.radians(phi))
    return math.degrees(math.atan(3 * t / math.sqrt(9 + 12 * t * t)))


@pytest.mark.parametrize("phi", [20.0, 30.0])
def test_layer_on_incline_holds_below_and_flows_above(workdir, phi):
    # a periodic layer, 10 particles deep, on a tilted floor; theta_c = 18.5 / 25.6 deg
    tc = slope_limit(phi)
    res = {}
    for dth in (-8.0, 8.0):
        th = tc + dth
        deck = INCLINE.replace("THETA", f"{th:.4f}").replace("PHI", f"{phi}")
        _, log, _ = run_deck(deck, workdir / f"t{th:.1f}")
        t = read_thermo(log)[-1]
        res[dth] = t["v_vxm"]
    print(f"phi {phi}: theta_c -/+ 8 deg, vxm", np.round(res[-8.0], 4), np.round(res[8.0], 3))
    # below: at most a slow creep, not accelerating (measured 0.1 mm/s at the end for phi 20
    # and 30, -0.2 to +0.2 mm/s over the run at the stress factor 0.15; 2.8 cm/s before the
    # stress memory and the wall friction on the predictions). Bound 2 mm/s: 10x the largest
    # value measured, 1/14 of the old creep. Not accelerating: the last value at most 10 %
    # above the one 0.25 s earlier plus 0.5 mm/s, since at rest the mean velocity jitters
    # around zero with both signs and a ratio of two such values means nothing.
    # Above: the layer accelerates (measured 0.99 -> 1.28 and 1.01 -> 1.21 m/s between 0.75
    # and 1 s)
    below, above = res[-8.0], res[8.0]
    assert abs(below[-1]) < 0.002 and abs(below[-1]) < 1.1 * abs(below[-3]) + 5e-4
    assert above[-1] > 0.5 and above[-1] > 1.1 * above[-3]


@pytest.mark.parametrize("phi", [30.0, 40.0])
def test_incline_at_the_friction_angle_with_dpfit_shear(workdir, phi):
    # dpfit shear: the cone that gives tau = sigma_n tan(phi) in simple shear, so the layer
    # must hold just below phi and flow just above it (issue 4 item 3), and above phi slide
    # as a Coulomb block on the floor (wall friction tan(phi), the default):
    # a = g (sin theta - tan phi cos theta), the analytic value for a rigid layer.
    res = {}
    for dth in (-4.0, 4.0):
        deck = INCLINE.replace("THETA", f"{phi + dth:.4f}").replace("PHI", f"{phi}")
        deck = deck.replace(" 0 1 adapt", " 0 1 dpfit shear adapt")
        _, log, _ = run_deck(deck, workdir / f"t{dth}")
        res[dth] = read_thermo(log)[-1]
    below, above = res[-4.0], res[4.0]
    late = above["Time"] >= 0.5 - 1e-9
    acc = np.polyfit(above["Time"][late], above["v_vxm"][late], 1)[0]
    th, ph = math.radians(phi + 4.0), math.radians(phi)
    coulomb = 9.81 * (math.sin(th) - math.tan(ph) * math.cos(th))
    lateb = below["Time"] >= 0.5 - 1e-9
    creep = np.polyfit(below["Time"][lateb], below["v_vxm"][lateb], 1)[0]
    print(f"phi {phi}: below vxm {np.round(below['v_vxm'], 4)}, its acceleration from t = 0.5 s "
          f"{creep:.4f} m/s^2; above a = {acc:.3f} m/s^2, Coulomb {coulomb:.3f}")
    # below: measured a creep of 4.1 mm/s (phi 30) and 7.0 mm/s (phi 40) at the end (3.7 and
    # 7.9 mm/s before the granular return ignored round-off-level stresses; 1.5 and 8 mm/s at
    # the former stress factor 0.5); 5 and 6.7 cm/s before the stress memory. Bound 2 cm/s
    # (4 l/s). It is not at rest: the phi = 30 layer speeds up from 2.1 to 4.1 mm/s over
    # t = 0.5 .. 1 s, +0.57 % of the Coulomb block's acceleration at phi + 4 deg (phi 40: -5.4 %,
    # still slowing down); bound 2 % (the 2 cm/s bound alone would allow 6 %). The creep is
    # marginal, so round-off moves it: the same layer shifted by 12.3 mm along the periodic x
    # ends at 5.4 / 2.9 mm/s, +0.79 / -4.9 %; an end-point comparison (the last thermo row
    # against the third last) failed on that copy and on this run.
    assert abs(below["v_vxm"][-1]) < 0.02
    assert creep < 0.02 * coulomb
    # above: measured 0.788 / 0.891 m/s^2 against 0.790 / 0.893 (the internal friction is no
    # weaker than the wall's); bound 5 %, about nine times the largest deviation measured
    assert abs(acc / coulomb - 1) < 0.05


def test_column_collapse_stops_and_runout_grows_with_aspect(tmp_path):
    runout = {}
    for aspect in (1.0, 2.0):
        deck = scenes.column_collapse(aspect=aspect, t_end=1.0)
        _, log, _ = run_deck(deck, tmp_path / f"a{aspect}")
        th = read_thermo(log)[-1]
        # the deposit comes to rest (unlike a fluid): its front no longer moves and the
        # kinetic energy is below 1 % of its peak
        assert th["KinEng"][-1] < 0.01 * th["KinEng"].max()
        late = th["Time"] > 0.75
        assert np.ptp(th["v_front"][late]) < 0.005
        runout[aspect] = (th["v_front"][-1] - 0.05) / 0.05
    # measured 1.66 (aspect 1) and 3.61 (aspect 2; 1.67 / 3.78 before the delta table was
    # anchored at l^d; 1.60 / 3.53 at the former stress factor 0.5); before the stress memory (and the wall
    # friction on the predictions) 1.8 / 3.7. The laws (Lube et al. 2005, Lajeunesse et al.
    # 2005) give 1.2 a below a ~ 1.7-3 and ~ a^(2/3) above. Asserted: the runout grows with a
    # and stays within a factor 2 of 1.2 a. Not asserted, a known deficiency: from a = 1 to 2
    # it grows by 2.17x, more than the linear law's 2x (bench/column_collapse_runout.md)
    print("runout", runout)
    assert runout[1.0] < runout[2.0]
    for a, r in runout.items():
        assert 0.6 * a < r < 2.4 * a


@pytest.mark.parametrize("W,H,x0", [(0.05, 0.1, 0.0), (0.21, 0.1, 0.0), (0.2, 0.1, 0.0), (0.03, 0.07, 0.0),
                                    (0.05, 0.1, 0.0037), (0.2, 0.1, -0.0111)])
def test_pile_area_of_a_full_lattice_is_exact(W, H, x0):
    # vcsph.analysis.pile_area on particles filling W x H on a square lattice of spacing l =
    # 0.01 from x = x0: the surface construction (top particle + l/2) times the part of each 2l
    # column that the particle cells cover gives W H to round-off, also when the last column is
    # half filled (an odd number of particle columns: it counted a whole column, +20 % at W =
    # 5 l) and when the lattice is not aligned with the columns (cells straddle their edges)
    from vcsph.analysis import pile_area
    l = 0.01
    xs, ys = np.meshgrid(x0 + (np.arange(round(W / l)) + 0.5) * l, (np.arange(round(H / l)) + 0.5) * l)
    n = xs.size
    frame = {"x": xs.ravel(), "y": ys.ravel(), "type": np.ones(n, int), "c_sph[1]": np.full(n, l * l)}
    A, width, ll = pile_area(frame)
    assert ll == pytest.approx(l, rel=1e-12) and width == pytest.approx(W, rel=1e-12)
    assert A == pytest.approx(W * H, rel=1e-12)


@pytest.mark.parametrize("theta", [25.0, 35.0, 50.0])
def test_heap_angles_of_a_lattice_heap(theta):
    # vcsph.analysis.heap_angles on lattice particles filling a symmetric triangular heap with
    # flanks at theta (spacing l = 2 mm, base 0.4 m: 50 surface columns of 2 l per flank). The column
    # tops follow the flank to within one spacing, so the fitted slope over the band (20-70 % of
    # the height, >= 20 columns) is within a degree of theta; a layer 2 l thick gives NaN and says so.
    import warnings

    from vcsph.analysis import heap_angles
    l, half = 0.002, 0.2
    t = math.tan(math.radians(theta))
    xs, ys = np.meshgrid((np.arange(round(2 * half / l)) + 0.5) * l - half, (np.arange(400) + 0.5) * l)
    keep = ys <= t * (half - np.abs(xs))
    n = int(keep.sum())
    frame = {"x": xs[keep], "y": ys[keep], "type": np.ones(n, int), "c_sph[1]": np.full(n, l * l)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        left, right, top = heap_angles(frame)
    assert left == pytest.approx(theta, abs=1.0) and right == pytest.approx(theta, abs=1.0)
    assert top == pytest.approx(t * half, abs=2 * l)
    flat = {"x": xs[:2].ravel(), "y": ys[:2].ravel(), "type": np.ones(xs[:2].size, int),
            "c_sph[1]": np.full(xs[:2].size, l * l)}
    with pytest.warns(UserWarning, match=r"heap_angles: the (left|right) flank has \d+ surface column\(s\)") as rec:
        a = heap_angles(flat)
    assert math.isnan(a[0]) and math.isnan(a[1]) and len(rec) == 2
    for band in ((0.7, 0.2), 0.5, (0.2, float("nan"))):
        with pytest.raises(ValueError, match=r"heap_angles: band must be \(lo, hi\)"):
            heap_angles(frame, band=band)


def test_kept_stress_turns_with_the_material(probe):
    # vcsph_granular.h jaumann_rotate (the objective rate of the kept stress): a deviator
    # under a rigid spin about z and about (1,1,1)/sqrt3 must follow R s0 R^T. The update is
    # explicit (first order in w dt), so over a quarter turn the error is ~ w dt (measured
    # 2.2e-3 at w dt = 1e-3, 2.2e-4 at 1e-4) and J2 drifts by ~ 4 w dt; the trace stays zero
    # to round-off. The scenes turn by w dt <~ 5e-3 per step.
    errs = {}
    for wdt, n in ((1e-3, 1571), (1e-4, 15708)):
        err, dj2, tr = map(float, probe("rotate", wdt, n).split())
        errs[wdt] = err
        assert err < 3.0 * wdt and dj2 < 6.0 * wdt and tr < 1e-12
    assert 8.0 < errs[1e-3] / errs[1e-4] < 12.0  # first-order convergence
    assert list(map(float, probe("rotate", 0.0, 10).split())) == [0.0, 0.0, 0.0]


def test_wall_friction_is_coulomb(probe):
    # vcsph_granular.h coulomb_wall (ALGORITHM.md 6): the wall's normal impulse dt |F_b| / m
    # removes mu times as much tangential speed, never more than there is, keeps the normal
    # velocity and the tangential direction, and leaves v_z = 0 in 2D. Random v, F_b, mu, dt, m
    # of order 1: every check is exact up to a few ulp of values of order 1, hence 1e-14.
    dn, dmag, turn, dz, stopped = map(float, probe("wall", 100000, 3).split())
    assert dn < 1e-14 and dmag < 1e-14 and turn < 1e-14 and dz == 0.0
    # both branches were taken: some particles stick (|v_t| removed), most slide
    assert 0.01 < stopped < 0.5


def test_strain_rate_is_the_symmetric_deviator(probe):
    # vcsph_granular.h deviatoric_strain_rate (ALGORITHM.md 8): dev((L + L^T)/2) of random 3D
    # velocity gradients is traceless, equals the hand-written formula to round-off, and a
    # pure spin gives no strain rate at all (exactly: the symmetric part of W is 0 bit for bit)
    tr, diff, spin = map(float, probe("strain", 10000, 5).split())
    assert tr < 1e-14 and diff < 1e-14 and spin == 0.0


@pytest.mark.parametrize("extra", ["", " pressurememory yes"])
def test_granular_restart_continues_run(tmp_path, extra):
    # the kept stress, beta, the wall force (and with pressurememory the kept pressure) go into
    # the restart file (ALGORITHM.md 8, doc/fix_vcsph.rst): 100 + 100 steps across
    # write_restart / read_restart must equal 200 steps of a slumping heap to round-off
    deck = scenes.sand_pile(phi=30.0, theta0=60.0, dump=200, extra_fix=extra).replace(
        "dump_modify     d sort id", "dump_modify     d sort id format float %.17g")  # every digit
    head, body = deck.split("pair_style", 1)
    body = "pair_style" + body
    variables = "\n".join(l for l in head.splitlines() if l.startswith("variable"))
    groups = "\n".join(l for l in head.splitlines() if l.startswith("group"))
    # every per-atom output at step 100 too: the restarted run's setup must show what the
    # uninterrupted run had there (beta, the yielded flag, the stress)
    cols = "id c_sph[7] c_sph[8] c_sph[9] c_sph[10] c_sph[11] c_sph[12]"
    mid = f"dump m all custom 100 mid.txt {cols}\ndump_modify m sort id\n"
    ref = tmp_path / "ref"
    run_deck(deck.replace("run             ${nsteps}", mid + "run             200"), ref)
    a = tmp_path / "a"
    run_deck(deck.replace("run             ${nsteps}", "run             100\nwrite_restart restart.half"), a)
    rest = "\n".join(l for l in body.splitlines() if not l.startswith(("run", "timestep", "dump")))
    deck2 = (variables + "\nread_restart ../a/restart.half\n" + groups + "\n" + rest
             + "\ndump d all custom 100 dump.b id type x y vx vy c_sph[9] c_sph[12]\ndump_modify d sort id format float %.17g\n"
             + mid + "run 100\n")
    b = tmp_path / "b"
    run_deck(deck2, b)
    fa = read_dump(next(ref.glob("dump.*")))
    fb = read_dump(b / "dump.b")
    assert np.array_equal(fa["id"], fb["id"])
    sa = np.stack([fa["x"], fa["y"], fa["vx"], fa["vy"]], 1)
    sb = np.stack([fb["x"], fb["y"], fb["vx"], fb["vy"]], 1)
    moved = np.abs(sa[:, :2] - np.stack([read_dump(next(ref.glob("dump.*")), 0)[k] for k in "xy"], 1)).max()
    dx, dv = np.abs(sb[:, :2] - sa[:, :2]).max(), np.abs(sb[:, 2:] - sa[:, 2:]).max()
    print(f"heap moved {moved:.3g} m; restart |dx| {dx:.3g} m, |dv| {dv:.3g} m/s")
    assert moved > 0.003  # the heap slumps: more than a spacing in 200 steps
    # exact doubles in the file, only the neighbour order after re-sorting could differ
    # (measured: 0 and 0); a second half that drops the kept stress (stressmemory no) ends
    # 2.4e-3 m away, and with pressurememory a build that read the kept pressure as 0 ended
    # 4.4e-4 m away (both measured), so the bound tells a lost state apart
    assert dx < 1e-8 * 0.003 and dv < 1e-6
    ma, mb = read_dump(ref / "mid.txt", 1), read_dump(b / "mid.txt", 0)
    assert ma["_step"] == mb["_step"] == 100
    assert ma["c_sph[8]"].sum() > 10  # particles yield at step 100: the flag is not trivially 0
    for c in cols.split():
        # the same doubles (read from the file, or recomputed from them at the setup); the
        # build before this test read no yielded flag and showed 0 everywhere at step 100
        assert np.array_equal(ma[c], mb[c]), c


@pytest.mark.parametrize("extra", ["", " pressurememory yes"])
def test_granular_rank_count_independence(tmp_path, extra):
    from test_mpi_restart import final_state

    states, th, logs = {}, {}, {}
    for np_ in (1, 2, 4):
        d = tmp_path / f"np{np_}"
        # cuts across the height (the box spans y = -0.0167 .. 0.09: 2 ranks cut at 0.0367, 4
        # at 0.010, 0.0367, 0.0633), through the 0.05 m column as it slumps; cuts along x
        # (at 0.125 for 2 ranks) left all material on rank 0 (front at 0.075 m by step 200)
        deck = "processors 1 * 1\n" + scenes.column_collapse(aspect=1.0, t_end=10.0, dump=200, extra_fix=extra)
        deck = deck.replace("run             ${nsteps}", "run             200").replace(
            "dump_modify     d sort id", "dump_modify     d sort id format float %.17g")  # every digit
        _, log, _ = run_deck(deck, d, np=np_)
        states[np_], _ = final_state(d)
        th[np_], logs[np_] = read_thermo(log)[-1], log
    # material changes ranks: measured 23 of 144 particles cross the 2-rank cut downward
    import re
    box = re.search(r"Created orthogonal box = \(\S+ (\S+) \S+\) to \(\S+ (\S+) \S+\)", logs[1])
    cut = 0.5 * (float(box.group(1)) + float(box.group(2)))
    assert 0.03 < cut < 0.045, cut  # through the column (0 .. 0.05 m)
    dump = next((tmp_path / "np1").glob("dump.*"))
    a, b = read_dump(dump, 0), read_dump(dump, -1)
    assert np.array_equal(a["id"], b["id"]) and b["_step"] == 200
    fl = a["type"] != 2
    assert ((a["y"][fl] > cut) & (b["y"][fl] < cut)).sum() >= 10
    for np_ in (2, 4):
        # as in test_mpi_restart: round-off only (1e-8 of the spacing)
        assert np.array_equal(th[np_]["f_sph[1]"], th[1]["f_sph[1]"])
        assert np.abs(states[np_][:, :2] - states[1][:, :2]).max() < 1e-8 * 0.05 / 12


def test_instant_snow_expands_and_spreads(tmp_path):
    from vcsph.analysis import pile_area, read_dump

    deck = scenes.instant_snow(l=0.003, dump=800)
    _, log, _ = run_deck(deck, tmp_path)
    th = read_thermo(log)[-1]
    dump = next(tmp_path.glob("dump.*"))
    n = dump.read_text().count("ITEM: TIMESTEP")
    frames = [read_dump(dump, k) for k in range(n)]
    res = []
    for f in frames:
        A, w, l = pile_area(f)
        i = int(np.argmin(np.abs(th["Step"] - f["_step"])))
        x = f["x"][f["type"] == 1]
        core = np.percentile(x, 95) - np.percentile(x, 5)  # extent of the middle 90 % of the grains
        res.append((th["Time"][i], A / th["v_target"][i], w, core))
    print(np.round(res, 3))
    # volume from the pile's surface against the schedule (x3): measured 0.0 % at t = 0 (a
    # lattice block), +1.2 % at t = 0.4 s to +5.5 % at t = 1.2 s and +5.2 % at the end (+6.0 / +5.3 % before the
    # granular return ignored round-off-level stresses; with
    # pile_area's whole-column count, before its fix: +0.8 % at t = 0 and +1.8 / +7.1 %). The surface measure (top particle + l/2 per
    # column of 2l) over-counts a pile only ~8 spacings high by about that much; bound 8 %.
    for t, ratio, w, core in res:
        assert abs(ratio - 1) < 0.08, f"t={t:.2f}: measured/target {ratio:.3f}"
    # the pile spreads while it expands, instead of compressing: the extent of its middle 90 %
    # keeps growing through the ramp (measured 0.147 -> 0.165 -> 0.182 m at t = 0.4 / 0.8 / 1.2 s,
    # x1.23 while the area grows x2.14; it also thickens, 43 -> 70 mm); bound x1.1. The full
    # width (outermost particles) barely moves (0.268 -> 0.269 m: a few grains ran out in the
    # first collapse), so it is asserted only not to shrink.
    mid = [(w, core) for t, r, w, core in res if 0.35 < t < 1.25]
    assert all(b[1] > a[1] for a, b in zip(mid, mid[1:])) and mid[-1][1] > 1.1 * mid[0][1]
    assert all(b[0] >= a[0] for a, b in zip(mid, mid[1:]))
    assert th["f_sph[2]"][1:].max() < 0.01


RESTING = """
variable l equal 0.005
variable a equal ${l}*sqrt(2/sqrt(3))     # hex lattice of area l^2 per particle
units si
dimension 2
boundary p fm p
atom_style atomic
atom_modify map array
region box block 0 $(20*v_a) -0.015 0.15 -0.5 0.5 units box
create_box 3 box
region gr block INF INF 0.0015 0.1 INF INF units box
region fl block INF INF -0.015 0 INF INF units box
lattice hex ${a} origin 0.25 0.25 0.0
create_atoms 1 region gr
lattice sq ${l} origin 0.5 0.5 0.0
create_atoms 2 region fl
mass * $(1000*v_l^2)
group fluid type 1
group wall type 2
displace_atoms fluid move 0 0.0004 0 units box
pair_style vcsph $(1.3*v_l) kernel wendland viscosity none
pair_coeff * *
neighbor ${l} bin
neigh_modify every 1 delay 0 check yes
fix g fluid gravity 9.81 vector 0 -1 0
fix sph fluid vcsph boundary wall GRAN adapt 5e-4 0.25
compute c fluid vcsph/atom
compute ke fluid ke
timestep 2e-4
thermo_style custom step time c_ke f_sph[1] f_sph[2]
thermo 250
run 1000
dump d fluid custom 200 dump.layer id x y vx vy c_c[6] c_c[10] c_c[1] c_c[3] c_c[4] c_c[9] c_c[12]
dump_modify d sort id
run 2000
"""


def layer_stats(path):
    from vcsph.analysis import read_dump

    n = path.read_text().count("ITEM: TIMESTEP")
    frames = [read_dump(path, k) for k in range(n)]
    Lx = 20 * 0.005 * math.sqrt(2 / math.sqrt(3))
    dx = frames[-1]["x"] - frames[0]["x"]
    dx -= Lx * np.round(dx / Lx)
    disp = np.hypot(dx, frames[-1]["y"] - frames[0]["y"]) / 0.005
    vrms = max(math.sqrt(np.mean(f["vx"] ** 2 + f["vy"] ** 2)) for f in frames)
    # (the first frame is written at the second run's setup: it shows the last step's p since
    # 9d8278e; before, p = 0 there lowered every slope below by 1/11)
    # -sigma_yy = p G/varphi^2 - s_yy, time-averaged over the frames, against depth in the
    # bulk (two supports below the surface and above the floor)
    y = np.concatenate([f["y"] for f in frames])
    szz = np.concatenate([f["c_c[6]"] - f["c_c[10]"] for f in frames])
    top = max(f["y"].max() for f in frames) + 0.0025
    m = (y > 0.02) & (y < top - 0.02)
    slope = np.polyfit(top - y[m], szz[m], 1)[0] / (1000 * 9.81)
    # the forces the fix applies, recomputed from each frame's dumped fields (the positions
    # are those at the end of the step, the forces used the ones a step earlier: < 1e-6 m
    # apart at rest), averaged over the particles whose whole support lies in the layer (2h
    # above the floor, 2h below the top) and over the frames
    from vcsph.analysis import pair_forces_2d

    mass = 1000 * 0.005**2
    sh = []
    for f in frames:
        vphi = f["c_c[3]"] * f["c_c[1]"] / mass
        Fp, Fs = pair_forces_2d(f["x"], f["y"], f["c_c[1]"], vphi, f["c_c[4]"], f["c_c[9]"], f["c_c[10]"],
                                f["c_c[12]"], 1.3 * 0.005, period_x=Lx)
        b = (f["y"] > 0.0015 + 2.6 * 0.005) & (f["y"] < f["y"].max() - 2.6 * 0.005)
        sh.append((Fp[b, 1].mean() / (mass * 9.81), Fs[b, 1].mean() / (mass * 9.81)))
    share = tuple(np.mean(sh, axis=0))
    return disp, vrms, slope, share


def test_snow_layer_compacts_with_its_schedule_unless_cohesion_holds_it(tmp_path):
    # examples/snow-compaction: the grains shrink to half their volume over t = 0.1-1.1 s in a
    # box that fixes the layer's width, so its weight compacts it to r(t) H: the mean height
    # must follow r(t) H/2. Measured: -0.05 .. +0.23 % after t = 0.2 s (+0.5 % at the start is
    # the walls' 0.26 mm standoff); 1 % allows the lag of a layer compacted by gravity alone,
    # while a layer that lagged by a millimetre (a tenth of the compaction at the end) fails.
    # The control: a cohesion 2.5 times the weight stress rho g H holds the skeleton (measured
    # 0.94 of the start's mean height at t = 1.1 s, where the schedule says 0.5)
    from vcsph.analysis import close_pairs

    th, last = {}, {}
    for name, kw in (("dry", {}), ("cohesive", dict(cohesion=1000.0, pressurememory=True))):
        # the state where fix halt ended the run (t >= 1.1 s)
        deck = (scenes.snow_compaction(t_end=1.1, thermo=50, **kw)
                + "write_dump all custom final.txt id type x y z c_sph[1] modify sort id\n")
        _, log, out = run_deck(deck, tmp_path / name)
        assert "the volume schedule shrinks granular particles" in out  # said, once
        th[name] = read_thermo(log)[-1]
        last[name] = read_dump(tmp_path / name / "final.txt")
    dry = th["dry"]
    assert dry["Time"][-1] > 1.09 and dry["v_ratio"][-1] < 0.51
    late = dry["Time"] >= 0.2
    dev = dry["c_yb"][late] / dry["v_yb0"][late] - 1
    assert np.abs(dev).max() < 0.01, dev
    # the solver's volume is the schedule's (thermo's 10 digits)
    np.testing.assert_allclose(dry["f_sph[5]"], 0.02 * dry["v_ratio"], rtol=1e-9)
    coh = th["cohesive"]
    assert coh["c_yb"][-1] > 0.9 * coh["c_yb"][0] and coh["v_ratio"][-1] < 0.51
    # the held skeleton does not rearrange: its grains shrank in place, so every nearest
    # neighbour lies beyond the grain's own spacing (measured 1.24 of it at t = 1.1 s), where
    # the compacted dry layer repacks and pairs at its surface (doc/granular_limits.rst)
    assert last["cohesive"]["_step"] == th["cohesive"]["Step"][-1] and close_pairs(last["cohesive"])["min"] > 1.0


def test_resting_layer_stays_at_rest_and_is_hydrostatic(tmp_path):
    res = {}
    for name, gran in (("fluid", ""), ("granular", "granular fluid 30 0 1")):
        run_deck(RESTING.replace("GRAN", gran), tmp_path / name)
        res[name] = layer_stats(tmp_path / name / "dump.layer")
        print(name, "mean/max displacement (l) %.3f %.3f, vrms %.2e m/s, slope %.3f rho g, weight carried "
              "by pressure %.3f, by stress %.3f" % (res[name][0].mean(), res[name][0].max(), res[name][1],
                                                     res[name][2], *res[name][3]))
    disp, vrms, slope, share = res["granular"]
    # at rest over 1 s (t = 0.5 -> 1.5 s): measured mean 0.031 l, max 0.25 l (0.13 / 0.74 l
    # before the stress memory); the same layer as a fluid rearranges (mean
    # 0.30 l, max 1.1 l). The bound 0.1 l on the mean is 1/50 of the 5 l that even a 1 mm/s
    # creep would give in that second. Speed: 3.5e-4 m/s rms (1.0e-2 m/s, a period-2 mode, at
    # the former stress factor 0.5), against 2.4e-2 m/s of PCISPH noise in the fluid layer.
    assert disp.mean() < 0.1 and disp.max() < 1.0
    assert disp.mean() < 0.5 * res["fluid"][0].mean()
    assert vrms < 0.7 * res["fluid"][1]
    # hydrostatic bulk, in terms of the forces the fix applies: the pressure force carries the
    # weight (measured 0.989 of m g over the 11 frames; 0.980, 0.975-0.988 per frame, before
    # the table's anchoring at l^d; the friction force 0.011; the fluid layer 1.004 (1.002), 0.991-1.018 per frame), and pressure and friction
    # force together hold it (1.000 in every frame: the layer is at rest, and the dumped p, s,
    # V, varphi are the ones the step's forces used, at positions a step apart). Bounds: 5 % for the pressure's share (with pressurememory
    # yes it is 0.68, the stress then carrying 0.32), 1 % for the sum (a bulk whose mean
    # acceleration were 1 % of g would leave the 0.1 l displacement bound within 0.1 s, while
    # at rest the frame-to-frame spread of the sum is below 1e-3), 2 % for the fluid (its frames
    # range over -0.9 .. +1.8 %, so their mean stays well inside it).
    assert abs(share[0] - 1) < 0.05
    assert abs(share[0] + share[1] - 1) < 0.01
    assert abs(res["fluid"][3][0] - 1) < 0.02
    # the same with a straight-line fit of the particle values of p G/varphi^2 - s_yy against
    # depth: it over-reads the gradient the forces apply in this disordered packing (fluid
    # layer 1.081 rho g while its pressure force carries 1.004 of the weight; granular 1.181,
    # 1.14-1.22 per frame; pressurememory yes 1.28), so it is compared with the fluid's fit
    # on the same packing: measured 1.09, bound 15 % (before the stress memory the ratio moved
    # by 3.5 % between two trajectories).
    assert abs(slope / res["fluid"][2] - 1) < 0.15


def test_sand_pile_angle_of_repose(tmp_path):
    from vcsph.analysis import heap_angles, read_dump

    # issue 4 item 3: a heap released a little steeper than phi slumps to within a few
    # degrees of phi, and one built below phi keeps its angle to within 2 deg
    ang = {}
    for phi, theta0 in ((30.0, 36.0), (40.0, 46.0), (30.0, 26.0)):
        d = tmp_path / f"phi{phi:.0f}from{theta0:.0f}"
        deck = scenes.sand_pile(phi=phi, theta0=theta0)
        deck += "\nwrite_dump all custom dump.final id type x y z vx vy vz c_sph[1]\n"
        _, log, _ = run_deck(deck, d)
        th = read_thermo(log)[-1]
        left, right, _ = heap_angles(read_dump(d / "dump.final"))
        ang[(phi, theta0)] = (left, right, th["KinEng"][-1] / th["KinEng"].max())
        print(f"phi {phi} from {theta0}: flanks {left:.1f} {right:.1f} deg, KE end/peak {ang[(phi, theta0)][2]:.2g}")
    # measured at t = 1.5 s (bench/sand_pile_angle.py has more): phi 30 from 36: 29.2 / 27.9
    # deg, and 27.0 / 26.2 (mean) at l = 2 / 1.5 mm (bench/sand_pile_resolution.py); phi 40
    # from 46: 41.6 / 39.5; phi 30 from 26: 25.2 / 24.4 (0.4 deg inside the bound; 26.1 / 26.1
    # at the former stress factor 0.5, which held slopes better at every resolution but is
    # beyond the divergence bound of the coupled pressure-stress mode). Before the stress
    # memory and the wall friction on the predictions, heaps ended 10-16 deg below phi and fell
    # further with resolution; with `stressmemory no` alone 5-12 deg below. Bounds: 3 deg from
    # phi for the slumped heaps (each flank), and 2 deg below its start for the one built
    # below phi.
    for (phi, theta0), (left, right, ke) in ang.items():
        for a in (left, right):
            if theta0 > phi:
                assert abs(a - phi) < 3.0
            else:
                assert theta0 - 2.0 < a < theta0 + 1.0
    # the slumped phi = 30 heap has come to rest: kinetic energy below 10 % of its peak
    # (measured 0.48 %, 0.37 % before the return's round-off stress; 5.9 % at the former
    # stress factor 0.5)
    assert ang[(30.0, 36.0)][2] < 0.1


def test_cohesive_cut_fails_near_the_critical_height(tmp_path):
    # Mohr-Coulomb critical height of a vertical cut, H_c = 4 c / gamma tan(45 + phi/2):
    # C = 200 Pa, gamma = 1000 * 9.81, phi = 30 -> H_c = 0.141 m. Columns of 0.25, 0.5, 1 and
    # 2.8 H_c, released; the front's advance after 0.3 s in units of the width a. Measured
    # (default settings): 0.066, 0.13, 1.14 and 3.34 a; cohesionless at 0.25 H_c about 1.1 a.
    # Below H_c the default cut creeps (0.25 H_c: 0.24 a after 1.5 s; the pressure restarts
    # from 0 every step beside a kept stress, bench/cohesive_cut_creep.md); with
    # `pressurememory yes` it stands (next test). At H_c it collapses within 0.3 s: the failure
    # height is H_c within a factor 2, the order of magnitude item 4 asks for.
    Hc = scenes.critical_height(200.0, 30.0)  # 4 C / (rho g) tan(45 + phi/2) = 0.141 m
    a = 0.05
    out = {}
    for name, C, f in (("0.25", 200.0, 0.25), ("0.5", 200.0, 0.5), ("1", 200.0, 1.0), ("2.8", 200.0, 2.8),
                       ("0.25-C0", 0.0, 0.25)):
        deck = scenes.column_collapse(a=a, aspect=f * Hc / a, cohesion=C, rate=0.0, t_end=0.3)
        _, log, _ = run_deck(deck, tmp_path / name)
        th = read_thermo(log)[-1]
        out[name] = (th["v_front"][-1] - a) / a
    print(out)
    assert out["0.25"] < 0.2 and out["0.5"] < 0.3
    assert out["1"] > 0.75 and out["2.8"] > 0.75
    assert out["0.25"] < 0.25 * out["0.25-C0"]


def test_cohesive_cut_stands_with_pressure_memory(tmp_path):
    # issue 4 item 4 with `pressurememory yes` (the velocity-level part of the granular pressure
    # kept beside the kept stress): short cuts stand, tall ones fail. Front advance / a,
    # measured (from x = a, so including the wall standoff of 0.006 / 0.009 a at t = 0):
    # 0.25 H_c 0.010 at 0.5 s and 0.010 at 1.5 s, 0.5 H_c 0.061 and 0.061 (the
    # elastic settling of the first steps, then nothing: rms speed below 0.1 mm/s); 1 H_c
    # 1.13 a after 0.3 s; cohesionless 0.25 H_c collapses. Between them (bench/cohesive_cut_height.md)
    # 0.6 H_c still stands and 0.65 H_c fails: the failure height is near the 2/3 H_c of the
    # Mohr-Coulomb estimate with a tension crack (Terzaghi), and 0.75 H_c, above it, runs out
    # 1.0 a by 0.3 s. Bounds: standing = less than 0.1 a in all and less than 0.01 a (half a
    # millimetre, a sixth of a spacing) between 0.5 and 1.5 s, where the default build's 0.25
    # H_c cut moves 0.13 a; failing = more than 0.75 a.
    Hc = scenes.critical_height(200.0, 30.0)  # 4 C / (rho g) tan(45 + phi/2) = 0.141 m
    a = 0.05
    out = {}
    for name, C, f, t_end in (("0.25", 200.0, 0.25, 1.5), ("0.5", 200.0, 0.5, 1.5), ("0.75", 200.0, 0.75, 0.3),
                              ("1", 200.0, 1.0, 0.3), ("0.25-C0", 0.0, 0.25, 0.3)):
        deck = scenes.column_collapse(a=a, aspect=f * Hc / a, cohesion=C, rate=0.0, t_end=t_end,
                                      extra_fix=" pressurememory yes")
        _, log, _ = run_deck(deck, tmp_path / name)
        th = read_thermo(log)[-1]
        fr = (th["v_front"] - a) / a
        out[name] = (fr[np.argmin(np.abs(th["Time"] - 0.5))], fr[-1])
    print(out)
    for name in ("0.25", "0.5"):
        half, end = out[name]
        assert end < 0.1 and abs(end - half) < 0.01, name
    assert out["0.75"][1] > 0.75 and out["1"][1] > 0.75 and out["0.25-C0"][1] > 0.75


def test_yield_flag_and_beta_are_mirror_symmetric(tmp_path):
    # The granular column of examples/column-collapse (C = 0) and its mirror image in x (same
    # box, x -> xlo + xhi - x after the setup, atom IDs kept): the yielded flag (compute column
    # 8) and beta (column 7) are outputs of the same physics, so they must agree atom by atom.
    # At zero pressure the cone is its apex, and whether p is exactly 0 or 1e-10 Pa is summation
    # order: before the return treated stresses below the round-off stress as zero, this pair
    # flagged 78 atoms each at step 1 but not the same ones, beta off by rate dt = 5e-4 (now 48
    # and 132 atoms at steps 1 and 50, equal, beta equal bit for bit).
    res = {}
    for name, mirror in (("a", False), ("b", True)):
        deck = scenes.column_collapse(t_end=1.0)
        if mirror:
            deck = deck.replace("pair_style      vcsph", "variable        mx atom xlo+xhi-x\n"
                                "set             group all x v_mx\npair_style      vcsph", 1)
        deck = deck.replace("run             ${nsteps}",
                            "run             1\nwrite_dump all custom d1.txt id x y c_sph[4] c_sph[7] c_sph[8] "
                            "modify sort id format float %.17g\nrun             49\n"
                            "write_dump all custom d50.txt id x y c_sph[4] c_sph[7] c_sph[8] "
                            "modify sort id format float %.17g")
        run_deck(deck, tmp_path / name)
        res[name] = [np.loadtxt(tmp_path / name / f, skiprows=9) for f in ("d1.txt", "d50.txt")]
    for k, (A, B) in enumerate(zip(res["a"], res["b"])):
        print(f"frame {k}: yielded {int(A[:, 5].sum())} / {int(B[:, 5].sum())}, "
              f"max |dbeta| {np.abs(A[:, 4] - B[:, 4]).max():.2e}, max |dp| {np.abs(A[:, 3] - B[:, 3]).max():.2e}")
        # the flow itself is mirrored to round-off: measured 1e-12 of the largest p (1 kPa)
        assert np.abs(A[:, 3] - B[:, 3]).max() < 1e-10 * np.abs(A[:, 3]).max()
        assert A[:, 5].sum() > 0
        assert np.array_equal(A[:, 5], B[:, 5])
        assert np.abs(A[:, 4] - B[:, 4]).max() < 1e-12
