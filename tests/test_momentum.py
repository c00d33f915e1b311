"""Momentum conservation of the pressure and viscous forces (ALGORITHM.md 5): linear, and angular for the central forms."""
import numpy as np
import pytest

from conftest import run_deck
from vcsph.analysis import read_thermo


def _disordered(dim, visc, l, shift, vsig, spin_c=None):
    """Deck lines shared by the momentum decks: random displacements (shift l, so the pressure
    acts) and normal velocities (vsig m/s; spin_c: plus a rigid spin of 2 rad/s about
    (spin_c, spin_c)), then pair vcsph with viscosity `visc`."""
    sx = "" if spin_c is None else f"-2.0*(y-{spin_c})"
    sy = "" if spin_c is None else f"+2.0*(x-{spin_c})"
    return f"""displace_atoms all random {shift * l} {shift * l} {shift * l if dim == 3 else 0} 4821 units box
variable vx atom normal(0,{vsig},1234){sx}
variable vy atom normal(0,{vsig},5678){sy}
variable vz atom normal(0,{vsig},9012)
velocity all set v_vx v_vy {"0.0" if dim == 2 else "v_vz"}
pair_style vcsph {1.2 * l} kernel wendland viscosity {visc}
pair_coeff * *
neighbor {0.3 * l} bin
neigh_modify every 1 delay 0 check yes"""


def periodic_deck(dim, visc, n=16, steps=60, fix_extra="", pre="", l=0.01):
    lat = "sq" if dim == 2 else "sc"
    zb = "-0.5 0.5" if dim == 2 else f"0 {n * l}"
    return f"""
units si
dimension {dim}
boundary p p p
atom_style atomic
lattice {lat} {l}
region box block 0 {n * l} 0 {n * l} {zb} units box
create_box 1 box
create_atoms 1 box
mass 1 $({1000 * l**dim})
# disorder: random displacements (pressure is active) and random velocities
{_disordered(dim, visc, l, 0.15, 0.2)}
{pre}
fix sph all vcsph tol 0.01 {fix_extra}
fix v0 all store/state 0 vx vy vz
timestep 2e-4
variable px equal mass(all)*vcm(all,x)
variable py equal mass(all)*vcm(all,y)
variable pz equal mass(all)*vcm(all,z)
variable vabs atom mass*sqrt(vx*vx+vy*vy+vz*vz)
compute pabs all reduce sum v_vabs
variable dvabs atom mass*sqrt((vx-f_v0[1])^2+(vy-f_v0[2])^2+(vz-f_v0[3])^2)
compute dp all reduce sum v_dvabs
thermo_style custom step v_px v_py v_pz c_pabs c_dp f_sph[1] f_sph[3]
thermo_modify format float %.17g
thermo 10
run {steps}
"""


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("visc", ["none", "standard 1e-3", "laplacian 1e-3"])
def test_total_momentum_conserved_to_roundoff(workdir, dim, visc):
    _, log, _ = run_deck(periodic_deck(dim, visc), workdir)
    th = read_thermo(log)[-1]
    p = np.stack([th["v_px"], th["v_py"], th["v_pz"]], axis=1)
    scale = th["c_pabs"].max()
    drift = np.abs(p - p[0]).max() / scale
    # the forces did work: the particles exchanged momentum Sum m|v - v0| of at least 10 % of
    # Sum m|v| (measured: 0.72 in 2D, 0.79 in 3D), eleven orders of magnitude above the drift bound below
    assert th["c_dp"][-1] > 0.1 * scale
    # pairwise antisymmetric forces: only summation round-off remains. Each step sums ~N*30
    # pair terms of relative size 1e-16 against Sum m|v|: 1e-12 is two orders above that.
    assert drift < 1e-12, f"momentum drift {drift:.3g} of Sum m|v|"


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("density", ["weighted", "unweighted"])
def test_momentum_with_random_volumes(workdir, dim, density):
    # issue 3: per-particle volumes with ratios 1 to 2 (atom-style vref), both density forms
    # volumes ramp (atom-style schedule, 50 steps) from the lattice cell 1.5 v0 to random
    # values between v0 and 2 v0 per particle; momentum is checked throughout
    v0 = 1e-2**dim
    pre = ("fix q all property/atom d_q\n"
           "variable qr atom 0.666666666667+0.666666666667*random(0,1,777)\n"
           "set group all d_q v_qr\n"
           "variable s equal (time<0.01)*time/0.01+(time>=0.01)\n"
           "variable ratio atom 1+(d_q-1)*v_s")
    # (a random mixture is frustrated: past ~30 steps PCISPH needs many iterations to
    # rearrange it; momentum conservation holds either way, so the run stops at 40)
    deck = periodic_deck(dim, "standard 1e-3", fix_extra=f"volume all v_ratio density {density} iter 3 20 maxfail 100",
                         pre=pre, l=(1.5 * v0) ** (1.0 / dim), steps=40)
    # the volumes did spread (an ignored schedule would test the uniform case again: audit)
    deck = deck.replace("thermo_style custom step", "compute cv all vcsph/atom\ncompute vmin all reduce min c_cv[1]\n"
                        "compute vmax all reduce max c_cv[1]\nthermo_style custom step c_vmin c_vmax", 1)
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    # random d_q in [2/3, 4/3]: after 40 of the ramp's 50 steps V spreads over 1.1-1.9 v0 (ratio up to 1.73)
    assert th["c_vmax"][-1] / th["c_vmin"][-1] > 1.5
    p = np.stack([th["v_px"], th["v_py"], th["v_pz"]], axis=1)
    drift = np.abs(p - p[0]).max() / th["c_pabs"].max()
    assert th["c_dp"][-1] > 0.1 * th["c_pabs"].max()  # momentum was exchanged (as above)
    # same bound and reason as above: antisymmetric pair terms, only round-off remains
    assert drift < 1e-12, f"momentum drift {drift:.3g} of Sum m|v|"


def free_blob_deck(dim, visc, n=14, steps=60, l=0.01):
    # a free blob (no walls, no periodic images in its plane) of disordered particles, spun
    # about the z axis and given random velocities; the box leaves 8 spacings around it
    lat = "sq" if dim == 2 else "sc"
    zb = "-0.5 0.5" if dim == 2 else f"{-8 * l} {(n + 8) * l}"
    zr = "INF INF" if dim == 2 else f"0 {n * l}"
    bz = "p" if dim == 2 else "f"
    c = 0.5 * n * l
    return f"""
units si
dimension {dim}
boundary f f {bz}
atom_style atomic
lattice {lat} {l}
region box block {-8 * l} {(n + 8) * l} {-8 * l} {(n + 8) * l} {zb} units box
create_box 1 box
region blob block 0 {n * l} 0 {n * l} {zr} units box
create_atoms 1 region blob
mass 1 $({1000 * l**dim})
{_disordered(dim, visc, l, 0.05, 0.1, spin_c=c)}
fix sph all vcsph tol 0.01
fix v0 all store/state 0 vx vy vz
timestep 2e-4
# angular momentum about the blob's centre c (a fixed point), L = Sum m (x - c) (x) v, and
# its scale Sum m |x - c| |v|
variable rx atom x-{c}
variable ry atom y-{c}
variable rz atom {"0.0" if dim == 2 else f"z-{c}"}
variable lx atom mass*(v_ry*vz-v_rz*vy)
variable ly atom mass*(v_rz*vx-v_rx*vz)
variable lz atom mass*(v_rx*vy-v_ry*vx)
variable r atom sqrt(v_rx*v_rx+v_ry*v_ry+v_rz*v_rz)
variable labs atom mass*v_r*sqrt(vx*vx+vy*vy+vz*vz)
variable dl atom mass*v_r*sqrt((vx-f_v0[1])^2+(vy-f_v0[2])^2+(vz-f_v0[3])^2)
compute L all reduce sum v_lx v_ly v_lz v_labs v_dl
thermo_style custom step c_L[1] c_L[2] c_L[3] c_L[4] c_L[5] f_sph[1] f_sph[3]
thermo_modify format float %.17g
thermo 10
run {steps}
"""


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("visc", ["none", "standard 1e-3"])
def test_angular_momentum_conserved_to_roundoff(workdir, dim, visc):
    # ALGORITHM.md 5: the pressure force and the standard viscosity act along x_ij at x^n
    # (central), and the symplectic Euler update x^(n+1) = x^n + dt v^(n+1) adds x^n x F dt
    # and then v x v = 0 to each m x x v, so Sum m x x v changes only by round-off. (The
    # Laplacian viscosity, along v_j - v_i, is not central: at mu = 0.1 it changes L_z by 4e-4
    # of the scale in these 60 steps, so the bound below tells the two apart.)
    _, log, _ = run_deck(free_blob_deck(dim, visc), workdir)
    th = read_thermo(log)[-1]
    L = np.stack([th["c_L[1]"], th["c_L[2]"], th["c_L[3]"]], axis=1)
    scale = th["c_L[4]"][0]
    drift = np.abs(L - L[0]).max() / scale
    # the spin carries L: |L_z| is a large part of the scale (0.72 in 2D, 0.52 in 3D measured),
    # not a sum that cancels; and the forces did work: Sum m |x - c| |v - v0| reached 3.7 (2D)
    # and 2.2 (3D) times the scale (the displaced start's pressure throws the blob apart)
    assert abs(L[0, 2]) > 0.3 * scale
    assert th["c_L[5]"][-1] > 1.0 * scale
    # ~N*30 pair terms per step of relative size 1e-16 against the scale, 60 steps: 1e-12 is
    # two orders above that (as for the linear momentum above; measured: below 1e-15)
    assert drift < 1e-12, f"angular momentum drift {drift:.3g} of Sum m|x||v|"
