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
