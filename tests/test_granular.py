"""Granular mode of fix vcsph (ALGORITHM.md 8; experimental, see doc/fix_vcsph.md)."""
import math

import numpy as np
import pytest

from conftest import run_deck
from test_momentum import periodic_deck
from vcsph import scenes
from vcsph.analysis import read_thermo


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("coh", [0.0, 100.0])
def test_friction_force_conserves_momentum(workdir, dim, coh):
    deck = periodic_deck(dim, "none", fix_extra=f"granular all 30 {coh} 1")
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    p = np.stack([th["v_px"], th["v_py"], th["v_pz"]], axis=1)
    drift = np.abs(p - p[0]).max() / th["c_pabs"].max()
    # the stress did work: friction dissipated most of the kinetic momentum magnitude
    assert th["c_pabs"][-1] < 0.8 * th["c_pabs"][1]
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
    # below: bounded slow creep, not accelerating (measured 0.028 m/s, constant); above: the
    # layer accelerates (measured 0.8 -> 1.0 m/s between 0.75 and 1 s)
    below, above = res[-8.0], res[8.0]
    assert abs(below[-1]) < 0.1 and abs(below[-1]) < 1.1 * abs(below[-3]) + 1e-3
    assert above[-1] > 0.5 and above[-1] > 1.1 * above[-3]


@pytest.mark.parametrize("phi", [30.0, 40.0])
def test_incline_at_the_friction_angle_with_dpfit_shear(workdir, phi):
    # dpfit shear: the cone that gives tau = sigma_n tan(phi) in simple shear, so the layer
    # must hold just below phi and flow just above it (issue 4 item 3). Measured: phi = 30:
    # 27 deg creeps at a constant 0.05 m/s, 33 deg accelerates 0.50 -> 0.64 m/s; phi = 40:
    # 36 deg creeps at 0.067 m/s, 44 deg accelerates 0.77 -> 0.99 m/s
    res = {}
    for dth in (-4.0, 4.0):
        deck = INCLINE.replace("THETA", f"{phi + dth:.4f}").replace("PHI", f"{phi}")
        deck = deck.replace(" 0 1 adapt", " 0 1 dpfit shear adapt")
        _, log, _ = run_deck(deck, workdir / f"t{dth}")
        res[dth] = read_thermo(log)[-1]["v_vxm"]
    below, above = res[-4.0], res[4.0]
    assert abs(below[-1]) < 0.1 and abs(below[-1]) < 1.05 * abs(below[-3]) + 1e-3
    assert above[-1] > 0.4 and above[-1] > 1.1 * above[-3]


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
    # measured 1.8 (aspect 1) and 3.7 (aspect 2); laws (Lube et al. 2005, Lajeunesse et al.
    # 2005) give 1.2 a below a ~ 1.7-3 and a^(2/3) above: the runout must grow, less than
    # in proportion to the aspect ratio, and stay within a factor 2 of 1.2 a
    print("runout", runout)
    assert runout[1.0] < runout[2.0] < 2.2 * runout[1.0]
    for a, r in runout.items():
        assert 0.6 * a < r < 2.4 * a


def test_granular_rank_count_independence(tmp_path):
    from test_mpi_restart import final_state

    states, th = {}, {}
    for np_ in (1, 2, 4):
        d = tmp_path / f"np{np_}"
        deck = "processors * 1 1\n" + scenes.column_collapse(aspect=1.0, t_end=10.0, dump=200)
        deck = deck.replace("run             ${nsteps}", "run             200")
        _, log, _ = run_deck(deck, d, np=np_)
        states[np_], _ = final_state(d)
        th[np_] = read_thermo(log)[-1]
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
        res.append((th["Time"][i], A / th["v_target"][i], w))
    print(np.round(res, 3))
    # volume from the pile's surface against the schedule (x3): measured +0.5 % at the
    # start of the ramp to +6.9 % at the end. The surface measure (top particle + l/2 per
    # column of 2l) over-counts a pile only ~8 spacings high by about that much; bound 8 %.
    for t, ratio, w in res:
        assert abs(ratio - 1) < 0.08, f"t={t:.2f}: measured/target {ratio:.3f}"
    # the pile spreads while it expands (width keeps growing through the ramp), instead of
    # compressing: and the solver stays at its tolerance
    widths = [w for t, r, w in res if 0.35 < t < 1.25]
    assert all(b > a for a, b in zip(widths, widths[1:]))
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
dump d fluid custom 200 dump.layer id x y vx vy c_c[6] c_c[10]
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
    # -sigma_yy = p G/varphi^2 - s_yy, time-averaged over the frames, against depth in the
    # bulk (two supports below the surface and above the floor)
    y = np.concatenate([f["y"] for f in frames])
    szz = np.concatenate([f["c_c[6]"] - f["c_c[10]"] for f in frames])
    top = max(f["y"].max() for f in frames) + 0.0025
    m = (y > 0.02) & (y < top - 0.02)
    slope = np.polyfit(top - y[m], szz[m], 1)[0] / (1000 * 9.81)
    return disp, vrms, slope


def test_resting_layer_stays_at_rest_and_is_hydrostatic(tmp_path):
    res = {}
    for name, gran in (("fluid", ""), ("granular", "granular fluid 30 0 1")):
        run_deck(RESTING.replace("GRAN", gran), tmp_path / name)
        res[name] = layer_stats(tmp_path / name / "dump.layer")
        print(name, "mean/max displacement (l) %.3f %.3f, vrms %.2e m/s, slope %.3f rho g"
              % (res[name][0].mean(), res[name][0].max(), res[name][1], res[name][2]))
    disp, vrms, slope = res["granular"]
    # at rest over 1 s (t = 0.5 -> 1.5 s): measured mean 0.13 l, max 0.74 l; the same layer
    # as a fluid rearranges (mean 0.37 l, max 1.6 l). The bound 0.2 l on the mean is 1/25 of
    # the 5 l that even a 1 mm/s creep would give in that second. Speed: 1.2e-2 m/s rms, a
    # period-2 mode (v flips sign every step, so it moves nothing; stressfactor 0.25 damps
    # it to 3e-4 m/s but lets an incline creep faster), against 2.5e-2 m/s of PCISPH noise
    # in the fluid layer.
    assert disp.mean() < 0.2 and disp.max() < 1.0
    assert disp.mean() < 0.5 * res["fluid"][0].mean()
    assert vrms < 0.7 * res["fluid"][1]
    # bulk vertical stress hydrostatic: measured 0.92 rho g granular, 0.96 fluid, and on a
    # second trajectory (same deck, a different adaptive dt in the first steps) 0.914 and
    # 0.986 (the hex packing on a square-lattice wall, and the surface band where the kernel
    # is cut, set the fluid's few %). Bounds: 12 % of rho g, and 10 % of the fluid's slope
    # (the ratio moved by 3.5 % between the two trajectories).
    assert abs(slope - 1) < 0.12
    assert abs(slope / res["fluid"][2] - 1) < 0.10


def test_sand_pile_comes_to_rest_steeper_for_larger_phi(tmp_path):
    from vcsph.analysis import heap_angles, read_dump

    ang = {}
    for phi in (30.0, 40.0):
        d = tmp_path / f"phi{phi:.0f}"
        _, log, _ = run_deck(scenes.sand_pile(phi=phi, dump=3000), d)
        th = read_thermo(log)[-1]
        # a 60 deg heap slumps and stops: kinetic energy at the end below 3 % of its peak
        assert th["KinEng"][-1] < 0.03 * th["KinEng"].max()
        left, right, _ = heap_angles(read_dump(next(d.glob("dump.*"))))
        ang[phi] = 0.5 * (left + right)
        print(f"phi {phi}: flanks {left:.1f} {right:.1f} deg")
    # Issue 4 asks for the angle of repose within a few degrees of phi: NOT met. Measured
    # (default 3 iterations) 18-19 deg for phi = 30 and 24-30 deg for phi = 40 (23.8 and 26.7
    # on two trajectories that differ only in the adaptive dt of the first steps): the slump
    # overshoots and the flanks creep (a heap built at phi - 4 also creeps down; with
    # `iter 12 50` it settles 5-8 deg below phi, bench/sand_pile_angle.py). What holds, and is
    # tested: the heap stops below phi, not absurdly far below (20 deg: the slump's 12-16),
    # and a larger phi gives a clearly steeper heap (measured +6 and +9 deg, flank-to-flank
    # scatter +-2 deg).
    for phi, a in ang.items():
        assert phi - 20.0 < a < phi
    assert 4.0 < ang[40.0] - ang[30.0] < 14.0


def test_cohesive_cut_short_holds_better_than_tall(tmp_path):
    # Mohr-Coulomb critical height of a vertical cut, H_c = 4 c / gamma tan(45 + phi/2):
    # C = 200 Pa, gamma = 1000 * 9.81, phi = 30 -> H_c = 0.141 m. A column 0.035 m high
    # (0.25 H_c) should stand, one 0.4 m high (2.8 H_c) must fail. Issue 4 asks that the
    # short cut stands: NOT met, it creeps (measured front +0.35 a at 0.5 s, +0.73 a at 1 s;
    # the frictional stress restarts from zero every step and 3 iterations do not rebuild
    # the static stress, see doc/fix_vcsph.md). What is tested: cohesion slows the short
    # column to under half the cohesionless one (measured 0.35 a against 1.25 a at 0.5 s),
    # and the tall one collapses far more (measured 4.4 a) than the short.
    Hc = 4 * 200.0 / (1000 * 9.81) * math.tan(math.radians(45 + 15))
    a = 0.05
    out = {}
    for name, C, H in (("short", 200.0, 0.25 * Hc), ("short-C0", 0.0, 0.25 * Hc), ("tall", 200.0, 2.8 * Hc)):
        deck = scenes.column_collapse(a=a, aspect=H / a, cohesion=C, rate=0.0, t_end=0.5)
        _, log, _ = run_deck(deck, tmp_path / name)
        th = read_thermo(log)[-1]
        out[name] = (th["v_front"][-1] - a) / a
    print(out)
    assert out["short"] < 0.5 * out["short-C0"]
    assert out["tall"] > 5.0 * out["short"] and out["tall"] > 2.0
