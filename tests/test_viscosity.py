"""Viscosity (ALGORITHM.md 5) against an analytic solution: a decaying shear wave.

u_x = U sin(k y) in a periodic 2D box is divergence-free, so the pressure stays at rest and the
amplitude decays as exp(-nu k^2 t). An SPH viscosity form on a lattice acts with nu times its
lattice factor (vcsph.lattice.shear_viscosity_factor, an independent NumPy sum): the test
checks the measured rate against nu k^2 times that factor for both forms, both kernels, in 2D
and 3D."""
import math

import numpy as np
import pytest

from conftest import PERIODIC_2D, run_deck
from vcsph import scenes
from vcsph.analysis import read_thermo
from vcsph.lattice import shear_viscosity_factor

L, L_SPACING, MU, RHO = 0.1, 0.0025, 0.5, 1000.0

DECK = """
variable l equal {l}
variable L equal {L}
units si
dimension {dim}
boundary p p p
atom_style atomic
atom_modify map array
lattice {lat} ${{l}} origin 0.5 0.5 {oz}
region box block 0 ${{L}} 0 ${{L}} {zb} units box
create_box 1 box
create_atoms 1 box
mass * $({rho}*v_l^{dim})
group fluid type 1
pair_style vcsph {h} kernel {kind} viscosity {form} {mu}
pair_coeff * *
neighbor ${{l}} bin
neigh_modify every 1 delay 0 check yes
fix sph fluid vcsph tol 0.01
variable ux atom 0.01*sin(2*PI*y/${{L}})
velocity fluid set v_ux 0.0 0.0 units box
variable proj atom vx*sin(2*PI*y/${{L}})
compute amp fluid reduce sum v_proj
variable A equal 2*c_amp/count(fluid)
timestep 0.001
thermo_style custom step time ke v_A f_sph[1] f_sph[2]
thermo_modify norm no format float %.10g
thermo 10
run 100
"""


@pytest.mark.parametrize("form", ["standard", "laplacian"])
@pytest.mark.parametrize("dim,kind,hl", [(2, "wendland", 1.3), (2, "wendland", 2.0), (2, "cubic", 1.2),
                                         (3, "wendland", 1.3), (3, "cubic", 1.2)])
def test_shear_wave_decay(tmp_path, form, dim, kind, hl):
    # 3D: 20^3 particles at twice the 2D spacing
    l = L_SPACING if dim == 2 else 2 * L_SPACING
    h = hl * l
    deck = DECK.format(l=l, L=L, rho=RHO, h=h, form=form, mu=MU, kind=kind, dim=dim,
                       lat="sq" if dim == 2 else "sc", oz=0.0 if dim == 2 else 0.5,
                       zb="$(-0.5*v_l) $(0.5*v_l)" if dim == 2 else "0 ${L}")
    _, log, _ = run_deck(deck, tmp_path)
    th = read_thermo(log)[-1]
    t, A = th["Time"], th["v_A"]
    # U = 1 cm/s, nu = 5e-4 m^2/s, k = 2 pi / 0.1 m: nu k^2 = 1.97/s, so A falls by ~15 %
    # over the 0.1 s; the rows shear past each other by at most U t = 0.4 spacings (2D)
    assert A[0] == pytest.approx(0.01, rel=1e-3)
    rate = -np.polyfit(t[1:], np.log(A[1:]), 1)[0]
    k = 2 * math.pi / L
    nominal = MU / RHO * k * k
    factor = shear_viscosity_factor(form, kind, dim, h, l)
    print(f"{dim}D {kind} {form} h/l {hl}: rate {rate:.4f}/s, nu k^2 {nominal:.4f}, lattice factor {factor:.4f}, "
          f"measured/nominal {rate / nominal:.4f}")
    # measured/(nu k^2 factor): standard 0.993-1.002, laplacian 0.980-0.996 (2D and 3D, both
    # kernels). 3 %: the lattice sum is exact for the starting lattice only (over 0.5 s, with
    # rows sheared by 2 spacings, the cubic spline's standard form read 7 % above it); a wrong
    # prefactor, sign or missing V_j is off by far more (the standard form's factor itself is
    # 0.79 to 0.95 here)
    assert rate == pytest.approx(nominal * factor, rel=0.03)
    # the solver keeps the shear flow incompressible at no cost: a tenth of tol (a shear of a
    # lattice compresses nothing; the error is the start's few 1e-4)
    assert th["f_sph[2]"].max() < 1e-3
    assert np.all(th["f_sph[1]"][1:] == 3)


@pytest.mark.parametrize("form", ["standard", "laplacian"])
def test_lattice_factor_tends_to_the_continuum(form):
    # the factor the shear-wave test divides by must itself go to the continuum's 1 as the
    # support holds more rows (a derivation error shared by its NumPy and the C++ would not):
    # at h/l = 4 measured laplacian 0.996 / 1.000 (2D / 3D), standard 0.982 / 0.988, whose
    # 0.01 h^2 in the denominator lowers the continuum value itself by about 1-2 %
    tol = 0.006 if form == "laplacian" else 0.025
    for kind in ("wendland", "cubic"):
        for dim in (2, 3):
            assert shear_viscosity_factor(form, kind, dim, 4.0, 1.0) == pytest.approx(1.0, abs=tol), (kind, dim)
            # and it converges: closer to 1 at h/l = 4 than at 1.2 for the standard form
            if form == "standard":
                assert abs(shear_viscosity_factor(form, kind, dim, 4.0, 1.0) - 1) < \
                    abs(shear_viscosity_factor(form, kind, dim, 1.2, 1.0) - 1) / 5


LEES_EDWARDS = "\n" + PERIODIC_2D + """pair_style vcsph 0.012 kernel wendland viscosity standard 10
pair_coeff * *
neighbor 0.01 bin
region top block INF INF 0.15 0.2 INF INF units box
region bot block INF INF 0 0.05 INF INF units box
group top region top
group bot region bot
compute vxtop top reduce ave vx
compute vxbot bot reduce ave vx
fix sph all vcsph surface bilateral
timestep 1e-4
change_box all triclinic
fix df all deform 1 xy erate 1.0 remap v
thermo_style custom step ke c_vxtop c_vxbot
thermo_modify format float %.15g
thermo 100
run 500
"""


def test_lees_edwards_shear_reaches_the_fluid(tmp_path):
    # fix deform xy erate 1 remap v on a periodic box at rest: the images across y carry
    # the box's velocity -+ 0.2 m/s, so the viscous force (mu = 10 Pa s, nu = 0.01 m^2/s,
    # diffusion length sqrt(nu t) = 2.2 cm at t = 0.05 s) sets the bands next to y = 0 and
    # y = 0.2 moving, antisymmetrically. fix vcsph's own ghost velocities ignored that image
    # velocity (top band 0.0014 m/s at t = 0.1 s against 0.066 with comm_modify vel yes):
    # both ways must now give the same run (the same ghost velocities: to round-off), with the
    # top band clearly sheared (measured 0.055 m/s at t = 0.05 s; 0.02 is far above the 1e-6
    # the missing offset gave)
    runs = {}
    for cv in ("no", "yes"):
        deck = ("comm_modify vel yes\n" if cv == "yes" else "") + LEES_EDWARDS
        _, log, _ = run_deck(deck, tmp_path / cv)
        runs[cv] = read_thermo(log)[-1]
    for col in ("KinEng", "c_vxtop", "c_vxbot"):
        np.testing.assert_allclose(runs["no"][col], runs["yes"][col], rtol=1e-10, atol=1e-15)
    top, bot = runs["no"]["c_vxtop"][-1], runs["no"]["c_vxbot"][-1]
    assert top > 0.02 and bot == pytest.approx(-top, rel=1e-6), (top, bot)


def test_lees_edwards_steady_couette_flow_stays_put(tmp_path):
    # started on the linear profile vx = erate (y - 0.1) that the sheared images continue
    # (erate 1/s, box 0.2 m: the images move at -+0.2 m/s), the flow is steady: viscosity has
    # nothing to smooth and the solver nothing to correct. That needs the box rate on the
    # ghosts' v (viscosity) and on their v* (the predictions x* across the boundary): with
    # the v* offset left out the kinetic energy drifted by 3e-8 relative in 500 steps, with it
    # by 7e-14 (round-off); 1e-10 lies between
    deck = LEES_EDWARDS.replace("fix df all deform",
                                "velocity all ramp vx -0.1 0.1 y 0 0.2 sum yes units box\nfix df all deform")
    deck = deck.replace("thermo_style custom step ke", "compute dtop top displace/atom\n"
                        "compute dxtop top reduce ave c_dtop[1]\nthermo_style custom step time f_sph[2] ke c_dxtop")
    _, log, _ = run_deck(deck, tmp_path)
    th = read_thermo(log)[-1]
    # and the fluid does move (a frozen integrator would keep the velocities too): the top band
    # travels 0.075 m/s t, 3.75 mm by t = 0.05 s, to round-off
    assert th["Time"][-1] == pytest.approx(0.05, rel=1e-12)
    np.testing.assert_allclose(th["c_dxtop"], 0.075 * th["Time"], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(th["KinEng"], 0.0665, rtol=1e-10)   # sum of m vx^2 / 2 of the ramp
    np.testing.assert_allclose(th["c_vxtop"], 0.075, rtol=1e-10)   # band 0.15-0.2 m: mean y 0.175
    np.testing.assert_allclose(th["c_vxbot"], -0.075, rtol=1e-10)
    # no compression anywhere: the lattice only shears. The error is the lattice sum's round-off
    # (the table's sum at the node V = l^2 and the particles' sums add in other orders)
    assert th["f_sph[2]"].max() < 1e-14


# ---------------------------------------------------------------------- walls (wall noslip)

CH_L, CH_N, CH_NU = 1.0e-3, 20, 1.0e-3   # vcsph.scenes.channel's spacing, rows across, mu/rho


def channel_deck(form, wall, g=0.1, top_u=0.0, nsteps=6000, procs=""):
    """vcsph.scenes.channel (2D channel periodic in x, 20 rows across, h = 1.2 l, mu = 1 Pa s,
    dt 5e-5 s) run for nsteps, dumped at the end; procs: a processors command. Returns the
    deck and the no-slip planes y0, y1 (half way between each wall's face row and the fluid's)."""
    deck = scenes.channel(form=form, wall=wall, g=g, top_u=top_u, t_end=nsteps * 5.0e-5, dump=nsteps,
                          thermo=500)
    if procs:
        deck = deck.replace("atom_modify     map array\n", f"atom_modify     map array\n{procs}\n")
    return (deck, *scenes.channel_planes())


def _rows(workdir):
    from vcsph.analysis import read_dump
    fr = read_dump(workdir / "dump.channel.lammpstrj")
    rows = np.round((fr["y"] - fr["y"].min()) / CH_L).astype(int)
    assert sorted(set(rows)) == list(range(CH_N))  # the rows stayed rows
    yr = np.array([fr["y"][rows == r].mean() for r in range(CH_N)])
    ur = np.array([fr["vx"][rows == r].mean() for r in range(CH_N)])
    return yr, ur


def test_poiseuille_flow_between_noslip_walls(tmp_path):
    # Poiseuille: u = g/(2 nu) (y - y0)(y1 - y), u_max = 5.04 mm/s (Re 0.1); the slowest mode
    # decays with H^2/(pi^2 nu) = 0.04 s, so at t = 0.3 s the profile is steady to 1e-3.
    # laplacian + wall noslip (boundary atoms at v_b = 2 v_w - v~_b, Adami 2012): measured rms
    # 1.0 % of u_max and mean +1.4 % (+0.2 % at 0.6 s; the rows' registry shifts as they slide);
    # asserted within 3 %. With v_b = v_w instead it ran 18 % fast (a slip length 0.6 l), so
    # 3 % tells the wall velocity apart
    g = 0.1
    deck, y0, y1 = channel_deck("laplacian", "noslip", g=g)
    run_deck(deck, tmp_path / "lap")
    y, u = _rows(tmp_path / "lap")
    ua = g / (2 * CH_NU) * (y - y0) * (y1 - y)
    assert np.sqrt(np.mean((u - ua) ** 2)) < 0.03 * ua.max(), (u / ua)
    assert abs(u.mean() / ua.mean() - 1) < 0.03
    # the standard form's shear viscosity on the aligned sq lattice at h = 1.2 l is 0.750 mu
    # (vcsph.lattice.shear_viscosity_factor), and it changes as the rows slide out of registry:
    # measured +26 % at t = 0.3 s, +16 % at 0.6 s, falling; asserted: a Poiseuille shape
    # (centre over mean 1.5 for a parabola, plug flow 1) and 30 %
    deck, y0, y1 = channel_deck("standard", "noslip", g=g)
    run_deck(deck, tmp_path / "std")
    y, u = _rows(tmp_path / "std")
    ua = g / (2 * CH_NU) * (y - y0) * (y1 - y)
    assert abs(u.max() / u.mean() - 1.5) < 0.05 and abs(u.mean() / ua.mean() - 1) < 0.30
    # the default, wall slip: no wall friction, so the fluid accelerates freely as a plug,
    # u = g t everywhere (to the rows' 1e-6; the bulk viscosity acts on no shear)
    deck, _, _ = channel_deck("laplacian", "slip", g=g, nsteps=2000)
    run_deck(deck, tmp_path / "slip")
    y, u = _rows(tmp_path / "slip")
    assert np.allclose(u, g * 2000 * 5e-5, rtol=1e-6)


def test_poiseuille_flow_between_noslip_walls_in_3d(tmp_path):
    # the same channel in 3D, 4 x 4 columns (periodic x and z): the Laplacian form's shear
    # viscosity on the sc lattice at h = 1.2 l is 0.934 mu (vcsph.lattice.shear_viscosity_factor;
    # 2D: 1.020), so the flow runs 1/0.934 faster than the analytic profile: measured +6.3 %
    # against it, and rms 0.63 % of u_max / mean -0.8 % against it divided by the factor;
    # asserted 3 % against the latter (the factor is the aligned rows', which slide)
    from vcsph.lattice import shear_viscosity_factor
    g = 0.1
    deck = scenes.channel(dim=3, nx=4, nz=4, g=g, dump=6000, thermo=500)
    run_deck(deck, tmp_path)
    y, u = _rows(tmp_path)
    y0, y1 = scenes.channel_planes(dim=3)
    lat = shear_viscosity_factor("laplacian", "wendland", 3, 1.2 * CH_L, CH_L)
    ua = g / (2 * CH_NU * lat) * (y - y0) * (y1 - y)
    assert np.sqrt(np.mean((u - ua) ** 2)) < 0.03 * ua.max(), (u / ua)
    assert abs(u.mean() / ua.mean() - 1) < 0.03


@pytest.mark.parametrize("form", ["laplacian", "standard"])
def test_couette_flow_under_a_moving_noslip_wall(tmp_path, form):
    # the top wall moves at U = 5 mm/s (another fix moves it): steady Couette u = U (y - y0) /
    # (y1 - y0); v_w = U enters v_b = 2 v_w - v~_b. Measured at t = 0.3 s: rms 0.15 % of U
    # (laplacian) and 0.04 % (standard: exact for a linear field); asserted 1 %, where the
    # slip length 0.6 l of v_b = v_w would cost about 6 % of the slope
    deck, y0, y1 = channel_deck(form, "noslip", g=0.0, top_u=0.005)
    run_deck(deck, tmp_path)
    y, u = _rows(tmp_path)
    ua = 0.005 * (y - y0) / (y1 - y0)
    assert np.sqrt(np.mean((u - ua) ** 2)) < 0.01 * 0.005, (u / ua)


@pytest.mark.parametrize("newton,hybrid", [("on", False), ("off", False), ("off", True)])
def test_noslip_walls_agree_across_rank_counts(tmp_path, newton, hybrid):
    # the Shepard sums of the boundary atoms come from fluid rows on other ranks (reverse
    # comm) and v_b goes to the ghosts (forward comm): 1 rank and 2 ranks side by side along
    # the walls (each wall spans both) must give the same run, to round-off (sums in another
    # order); also with newton off, where LAMMPS sizes reverse buffers by the pair's
    # comm_reverse_off only (under pair_style hybrid/overlay, the hybrid's, taken from its
    # sub-styles' settings)
    runs = {}
    for np_, procs in ((1, f"newton {newton}"), (2, f"newton {newton}\nprocessors 2 1 1")):
        deck, _, _ = channel_deck("laplacian", "noslip", nsteps=1000, procs=procs)
        if hybrid:
            deck = deck.replace("pair_style      vcsph", "pair_style      hybrid/overlay vcsph").replace(
                "pair_coeff      * *", "pair_coeff      * * vcsph")
            assert "hybrid/overlay vcsph" in deck and "pair_coeff      * * vcsph" in deck
        _, log, _ = run_deck(deck, tmp_path / str(np_), np=np_)
        runs[np_] = read_thermo(log)[-1]
    assert runs[1]["c_umean"][-1] > 1e-3
    np.testing.assert_allclose(runs[2]["c_umean"], runs[1]["c_umean"], rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(runs[2]["c_kefluid"], runs[1]["c_kefluid"], rtol=1e-10, atol=1e-15)


def test_restart_keeps_the_wall_condition(tmp_path):
    # pair vcsph writes wall noslip into restart files (bit 8 of the viscosity form, so files
    # without it read as slip): a run read back continues as if uninterrupted; given wall slip
    # after read_restart instead, it would not (the check can fail: measured 70 % apart)
    deck, _, _ = channel_deck("laplacian", "noslip", nsteps=1000)
    _, log, _ = run_deck(deck, tmp_path / "whole")
    whole = read_thermo(log)[-1]
    first, _, _ = channel_deck("laplacian", "noslip", nsteps=500)
    run_deck(first + "write_restart ch.rst\n", tmp_path / "split")
    # after read_restart: the deck's commands from neighbor on, less the dump
    lines = first.splitlines()
    tail = [ln for ln in lines[lines.index(next(x for x in lines if x.startswith("neighbor"))):]
            if not ln.startswith(("dump", "velocity"))]
    rest = "read_restart ch.rst\n{pair}" + "\n".join(tail).replace("${nsteps}", "500").replace("${l}", "0.001") + "\n"
    out = {}
    for name, pair in (("same", ""), ("slip", "pair_style vcsph 0.0012 kernel wendland viscosity laplacian 1 wall slip\n"
                                              "pair_coeff * *\n")):
        _, log, _ = run_deck(rest.format(pair=pair), tmp_path / "split", name=f"in.{name}")
        out[name] = read_thermo(log)[-1]
    assert out["same"]["Step"][-1] == whole["Step"][-1] == 1000
    # a split run is the same run (thermo's 10 digits): 1e-10; the other wall law moves it 5 %
    assert out["same"]["c_umean"][-1] == pytest.approx(whole["c_umean"][-1], rel=1e-10)
    assert abs(out["slip"]["c_umean"][-1] / whole["c_umean"][-1] - 1) > 0.05


@pytest.mark.parametrize("visc,warns", [("viscosity none", True), ("", True), ("viscosity laplacian 1", False)])
def test_noslip_without_viscosity_warns(tmp_path, visc, warns):
    # wall noslip is a viscous boundary condition: without a viscosity it changes nothing, and
    # the pair style says so
    _, _, out = run_deck(PERIODIC_2D + f"pair_style vcsph 0.012 {visc} wall noslip\n", tmp_path)
    assert ("wall noslip acts through the viscosity, which is off" in out) == warns


def test_noslip_takes_frozen_walls_at_rest(tmp_path):
    # v_w is the velocity of walls another fix moves; a frozen wall that a velocity command
    # gave 1 cm/s is still at rest (review: it dragged the fluid along): the same run to the bit
    deck, _, _ = channel_deck("laplacian", "noslip", nsteps=500)
    runs = []
    for k, extra in enumerate(("", "velocity wall set 0.01 0 0 units box\n")):
        _, log, _ = run_deck(deck.replace("timestep", extra + "timestep", 1), tmp_path / str(k))
        runs.append(read_thermo(log)[-1]["c_umean"])
    assert runs[0][-1] > 1e-3 and np.array_equal(runs[0], runs[1])


@pytest.mark.parametrize("case,expect", [
    # the channel itself: walls, no warning (it once warned of a missing boundary group there)
    ("channel", None),
    # no boundary group: no walls to hold the fluid, a warning
    ("boundary", "fix vcsph has no boundary group, so there are no walls"),
    # Lees-Edwards remap v: the wall velocities across the sheared boundary would be wrong
    ("deform", "wall noslip does not support fix deform remap v"),
    # remap x (fix deform's default) carries the walls with the box at a velocity that wall
    # noslip does not see (review): a warning that names the fix and the walls it holds
    ("deform x", "fix def (deform) holds 60 boundary atoms; if it remaps them with the box"),
    # the same fix deform on the fluid only leaves the walls at rest: no warning
    ("deform fluid", None),
])
def test_noslip_refuses_what_it_cannot_hold(tmp_path, case, expect):
    if case == "boundary":
        deck = (PERIODIC_2D + "group fluid type 1\npair_style vcsph 0.012 viscosity laplacian 1 wall noslip\n"
                "pair_coeff * *\nfix sph fluid vcsph\nrun 0\n")
    else:
        deck, _, _ = channel_deck("laplacian", "noslip", nsteps=10)
        if case == "deform":
            deck = deck.replace("boundary        p f p", "boundary        p p p").replace(
                "timestep", "change_box all triclinic\nfix def all deform 1 xy erate 0.1 remap v\ntimestep", 1)
        elif case.startswith("deform "):
            grp = {"deform x": "all", "deform fluid": "fluid"}[case]
            deck = deck.replace("timestep", f"fix def {grp} deform 1 x scale 1.0001\ntimestep", 1)
    rc, _, out = run_deck(deck, tmp_path, check=False)
    if expect is None:
        assert rc == 0 and "WARNING" not in out, out[-2000:]
        return
    assert expect in out, out[-2000:]
    assert (rc == 0) == (case in ("boundary", "deform x"))
