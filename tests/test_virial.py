"""Virial of the SPH forces: thermo press, compute pressure and compute stress/atom see the
pressure force of fix vcsph (and its granular friction) and the viscosity of pair vcsph."""
import numpy as np
import pytest

from conftest import PERIODIC_2D, run_deck
from vcsph.analysis import read_dump, read_thermo

STEPS = 20


def blob_deck(dim, visc, fix_extra="", modify="fix_modify sph virial yes"):
    """A free, slightly compressed block of fluid (spacing 1.01 l on a lattice l) with random
    displacements and velocities, no walls, no gravity, inside a box with fixed faces: no
    periodic images, so the pair sum of x_ij (x) F_ij equals the sum over atoms of x_i (x) f_i."""
    lat = "sq" if dim == 2 else "sc"
    zb = "-0.5 0.5" if dim == 2 else "-0.3 0.46"
    zr = "-0.5 0.5" if dim == 2 else "0 0.08"
    n = 16 if dim == 2 else 8
    m = 1000 * 0.01**dim
    vz = "0" if dim == 2 else "v_vz"
    zd = "0" if dim == 2 else "0.001"
    xyz = "x y" if dim == 2 else "x y z"
    fxyz = "fx fy" if dim == 2 else "fx fy fz"
    return f"""
units si
dimension {dim}
boundary f f {"p" if dim == 2 else "f"}
atom_style atomic
lattice {lat} 0.01
region box block -0.3 0.46 -0.3 0.46 {zb} units box
create_box 1 box
region blob block 0 {n * 0.01} 0 {n * 0.01} {zr} units box
create_atoms 1 region blob
mass 1 {m}
displace_atoms all random 0.001 0.001 {zd} 4821 units box
variable vx atom normal(0,0.05,1234)
variable vy atom normal(0,0.05,5678)
variable vz atom normal(0,0.05,9012)
velocity all set v_vx v_vy {vz}
pair_style vcsph 0.012 kernel wendland viscosity {visc}
pair_coeff * *
neighbor 0.003 bin
neigh_modify every 1 delay 0 check yes
fix sph all vcsph tol 0.01 spacing 0.0101 {fix_extra}
{modify}
timestep 2e-4
compute pv all pressure NULL virial
compute pf all pressure NULL fix
compute pp all pressure NULL pair
compute sa all stress/atom NULL virial
compute ss all reduce sum c_sa[1] c_sa[2] c_sa[3] c_sa[4] c_sa[5] c_sa[6]
thermo_style custom step vol c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6] c_pf[1] c_pp[1] &
  c_pp[2] c_pp[3] c_pp[4] c_pp[5] c_pp[6] c_ss[1] c_ss[2] c_ss[3] c_ss[4] c_ss[5] c_ss[6] f_sph[1]
thermo_modify format float %.17g
thermo 5
dump d all custom 1 d.txt id {xyz} {fxyz}
dump_modify d sort id format float %.17g
run {STEPS}
"""


def outer(a, b, dim):
    """Sum over atoms of x_i (x) f_i in LAMMPS's virial order xx yy zz xy xz yz; x from frame a
    (x^n, where the step's forces act), f from frame b (after the step)."""
    x = [a["x"], a["y"], a.get("z", 0 * a["x"])]
    f = [b["fx"], b["fy"], b.get("fz", 0 * b["fx"])]
    # the symmetric part: the Laplacian viscosity is not central, and the virial is the symmetric
    # part of sum x_ij (x) F_ij (for central forces the sum is symmetric, so nothing changes)
    return np.array([0.5 * ((x[r] * f[c]).sum() + (x[c] * f[r]).sum())
                     for r, c in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))])


@pytest.mark.parametrize("dim,visc,extra", [
    (2, "standard 1e-2", ""),
    (2, "laplacian 1e-2", "density unweighted"),
    (3, "standard 1e-2", ""),
    (3, "laplacian 1e-2", ""),
    (2, "standard 1e-2", "granular all 30 50 1"),
])
def test_virial_is_the_pair_sum_of_the_applied_forces(workdir, dim, visc, extra):
    _, log, _ = run_deck(blob_deck(dim, visc, extra), workdir)
    th = read_thermo(log)[-1]
    steps = list(th["Step"])
    for n in (5, 10, 15, 20):
        a, b = read_dump(workdir / "d.txt", n - 1), read_dump(workdir / "d.txt", n)
        assert b["_step"] == n
        k = steps.index(n)
        vol = th["Volume"][k]
        W = np.array([th[f"c_pv[{c}]"][k] for c in range(1, 7)]) * vol
        ref = outer(a, b, dim)
        if "laplacian" in visc:
            # the Laplacian viscosity tallies W + W^T of its pairs, the Newtonian 2 mu D (see the
            # shear test below), not their symmetric part, which outer() holds: its pair virial
            # is twice that part, so the sum of the applied forces gets the other half on top
            ref = ref + 0.5 * np.array([th[f"c_pp[{c}]"][k] for c in range(1, 7)]) * vol
        scale = np.abs(ref[:dim]).max()
        # the forces did work: a pressure of the 1 % compression (fix part) and viscosity
        assert th["c_pf[1]"][k] != 0.0 and th["c_pp[1]"][k] != 0.0
        # no walls and no images: sum over pairs x_ij (x) F_ij = sum_i x_i (x) f_i exactly, f the
        # total force (pair viscosity + pressure + friction) that the step applied at x^n. Both
        # are sums of ~N*30 terms in a different order: 1e-11 of the diagonal is 1e3 x round-off
        assert np.abs(W - ref).max() < 1e-11 * scale, (n, W, ref)
        # compute stress/atom holds the same virial, per atom (its sum is minus the global one)
        S = -np.array([th[f"c_ss[{c}]"][k] for c in range(1, 7)])
        assert np.abs(S - W).max() < 1e-11 * scale, (n, S, W)


def test_without_fix_modify_virial_yes_the_sph_forces_have_no_virial(workdir):
    # default no (LAMMPS asks for the virial on every step under fix halt 1): neither the
    # pressure force (fix) nor the viscosity (pair) is tallied, so press is kinetic only
    _, log, _ = run_deck(blob_deck(2, "standard 1e-2", modify=""), workdir)
    th = read_thermo(log)[-1]
    assert np.all(th["c_pf[1]"] == 0.0) and np.all(th["c_pp[1]"] == 0.0)
    assert np.all(th["c_ss[1]"] == 0.0)
    _, log, _ = run_deck(blob_deck(2, "standard 1e-2", modify="fix_modify sph virial no"), workdir)
    th = read_thermo(log)[-1]
    assert np.all(th["c_pf[1]"] == 0.0) and np.all(th["c_pp[1]"] == 0.0)


def test_a_later_run_setup_tallies_the_kept_pressure(workdir):
    # thermo press continues across runs: a later run's setup (run 0, a second run) solves no
    # pressure, but tallies the pressure force of the last step's p, which the atoms keep, at
    # the positions of the setup. Before it the setup's fix virial was 0 (a hydrostatic column:
    # press 664.5 at the end of one run, 1.49 at the next run's first line; now 664.496). The
    # fix's first setup has p = 0 and so no fix virial
    deck = blob_deck(2, "standard 1e-2").replace(
        f"run {STEPS}", "compute sf all stress/atom NULL fix\ncompute sfs all reduce sum c_sf[1] c_sf[2] c_sf[4]\n"
        "compute c all vcsph/atom\n"
        "thermo_style custom step vol c_pf[1] c_pf[2] c_pf[4] c_sfs[1] c_sfs[2] c_sfs[3]\n"
        "thermo_modify format float %.17g\nrun 5\nundump d\n"
        "dump e all custom 1 e.txt id x y c_c[1] c_c[3] c_c[4] mass\ndump_modify e sort id format float %.17g\n"
        "run 0\nundump e\nrun 5")
    _, log, _ = run_deck(deck, workdir)
    first, zero, second = read_thermo(log)
    assert first["c_pf[1]"][0] == 0.0 and first["c_sfs[1]"][0] == 0.0
    # the setup of run 0 against the pressure force recomputed from its dump with the
    # independent kernels of vcsph.lattice: W = sum_i x_i (x) F_i (no walls, no images)
    from vcsph.analysis import pair_forces_2d
    fr = read_dump(workdir / "e.txt", 0)
    assert fr["_step"] == 5
    vphi = fr["c_c[3]"] * fr["c_c[1]"] / fr["mass"]
    nil = np.zeros(len(fr["x"]))
    Fp, _ = pair_forces_2d(fr["x"], fr["y"], fr["c_c[1]"], vphi, fr["c_c[4]"], nil, nil, nil, 0.012)
    x, y = fr["x"], fr["y"]
    W = np.array([(x * Fp[:, 0]).sum(), (y * Fp[:, 1]).sum(), 0.5 * ((x * Fp[:, 1]).sum() + (y * Fp[:, 0]).sum())])
    vol = zero["Volume"][0]
    got = np.array([zero["c_pf[1]"][0], zero["c_pf[2]"][0], zero["c_pf[4]"][0]]) * vol
    # the same pair sums in another order and with kernels written apart: 1e-9 of the diagonal
    # (measured: 1e-11)
    assert np.abs(got - W).max() < 1e-9 * np.abs(W[:2]).max(), (got, W)
    # compute stress/atom holds it per atom (its sum is minus the global one)
    S = -np.array([zero["c_sfs[1]"][0], zero["c_sfs[2]"][0], zero["c_sfs[3]"][0]])
    assert np.abs(S - got).max() < 1e-11 * np.abs(W[:2]).max()
    # and it continues the last line of the run before (the same p, the atoms one step on:
    # 1.0 % apart in this compressed blob, whose pressure falls by half in 5 steps), and the
    # next run's first line repeats it
    assert abs(got[0] / vol / first["c_pf[1]"][-1] - 1) < 0.03
    assert second["c_pf[1]"][0] == zero["c_pf[1]"][0]
    # 1 and 2 ranks: each rank tallies its own atoms' rows (no ghost values needed). The
    # deck's normal() velocities depend on the rank count (per-rank generators), so this pair
    # of runs starts from velocities that are a function of position; the same sums split
    # between ranks: 1e-10 of the diagonal (thermo prints 17 digits)
    det = deck.replace("dump e all", "#dump e all").replace("dump_modify e", "#dump_modify e").replace("undump e", "#undump e")
    for k, comp in enumerate("xyz"):
        det = det.replace(f"normal(0,0.05,{(1234, 5678, 9012)[k]})", f"0.05*sin({300 + 70 * k}*x+{410 - 90 * k}*y)")
    assert "normal(" not in det
    zeros = {}
    for np_ in (1, 2):
        _, lg, _ = run_deck(det, workdir / f"np{np_}", np=np_)
        zeros[np_] = read_thermo(lg)[1]
    assert zeros[1]["c_pf[1]"][0] != 0.0
    for c in ("c_pf[1]", "c_pf[2]", "c_pf[4]", "c_sfs[1]"):
        assert zeros[2][c][0] == pytest.approx(zeros[1][c][0], rel=1e-10, abs=1e-10 * abs(zeros[1]["c_pf[1]"][0])), c


def hydrostatic_virial(workdir, np_=1, nsteps=1000):
    from vcsph import scenes
    deck = scenes.hydrostatic(dim=2, nsteps=nsteps, thermo=nsteps)
    add = f"""
fix_modify sph virial yes
compute pv all pressure NULL virial
variable wxx equal c_pv[1]*vol
variable wyy equal c_pv[2]*vol
variable wxy equal c_pv[4]*vol
variable pv atom c_sph[4]*c_sph[1]
compute pint fluid reduce sum v_pv
fix av all ave/time 1 {min(500, nsteps)} ${{nsteps}} v_wxx v_wyy v_wxy c_pint
thermo_style custom step v_wxx v_wyy v_wxy c_pint f_av[1] f_av[2] f_av[3] f_av[4]
thermo_modify format float %.17g
"""
    deck = deck.replace("run             ${nsteps}", add + "run             ${nsteps}")
    _, log, _ = run_deck(deck, workdir, np=np_)
    return read_thermo(log)[-1]


def test_hydrostatic_virial_is_the_integrated_pressure(workdir):
    th = hydrostatic_virial(workdir)
    wxx, wyy, wxy, pint = (th[f"f_av[{c}]"][-1] for c in range(1, 5))
    # a fluid at rest: the virial of its internal and wall forces is the integral of its
    # isotropic stress, sum_i p_i V_i, in each diagonal component (the pair sum x_ij gradW_ij
    # V_j is -I inside the fluid; it falls short within 2h of the free surface, where p is
    # small, and of the walls). Measured (500-step averages): W_xx/sum pV = 0.940 and W_yy/sum
    # pV = 0.932 (168.8, 167.1 against 179.4 N m), the same to 0.001 over the windows ending at
    # 1000, 1500 and 2000 steps. The wall pairs carry 0.11 of it: counted half, W_xx/sum pV
    # drops to 0.89 (measured); without the fluid pairs' halves from both rows it would be ~0.5.
    # So each ratio must lie within 0.02 of 0.94 (0.01 above the measured spread, 0.03 from
    # the half-counted walls' 0.89)
    assert abs(wxx / pint - 0.94) < 0.02 and abs(wyy / pint - 0.94) < 0.02, (wxx, wyy, pint)
    # isotropic: the column at rest has no shear stress (measured |W_xy| = 3e-4 of W_xx)
    assert abs(wxy) < 0.01 * wxx
    # the two diagonal ratios above differ by 0.008 (measured): 3 % is their band's width
    assert abs(wxx / wyy - 1) < 0.03


def test_virial_independent_of_the_rank_count(tmp_path):
    th1 = hydrostatic_virial(tmp_path / "np1", 1, nsteps=100)
    th2 = hydrostatic_virial(tmp_path / "np2", 2, nsteps=100)
    for c in ("v_wxx", "v_wyy", "v_wxy"):
        a, b = th1[c][-1], th2[c][-1]
        # the row sums are split differently between the ranks (owned and ghost rows): round-off
        # only, amplified over 100 steps (measured 4e-14 of W_xx on a 1 x 2 grid); 1e-11 is far
        # below a missing ghost half (half of the pairs across the cut, ~5 % of W)
        assert abs(a - b) < 1e-11 * abs(th1["v_wxx"][-1]), (c, a, b)


def floor_deck(extra):
    """2D fluid on a floor between walls, per-atom V_ref within +-10 % of l^2 (so the SP08
    form differs from the weighted one), disordered, gravity, no viscosity: the fix's virial
    alone, with wall pairs."""
    return f"""
units si
dimension 2
boundary f f p
atom_style atomic
atom_modify map array
lattice sq 0.01 origin 0.5 0.5 0.0
region box block -0.05 0.17 -0.05 0.2 -0.005 0.005 units box
create_box 2 box
region fluid block 0.0 0.12 0.0 0.10 INF INF units box
region inner block 0 0.12 0 0.2 INF INF units box side out
region outer block -0.03 0.15 -0.03 0.15 INF INF units box
region wall intersect 2 outer inner
create_atoms 1 region fluid
create_atoms 2 region wall
mass * 0.1
group fluid type 1
group wall type 2
displace_atoms fluid move 0.000775514 0.000775514 0 units box
displace_atoms fluid random 0.0008 0.0008 0 4821 units box
variable vx atom normal(0,0.05,1234)
variable vy atom normal(0,0.05,5678)
velocity fluid set v_vx v_vy 0
variable vr atom 1e-4*(0.9+0.2*random(0,1,99))
pair_style vcsph 0.012 kernel wendland viscosity standard 0
pair_coeff * *
neighbor 0.01 bin
neigh_modify every 1 delay 0 check yes
fix grav fluid gravity 9.81 vector 0 -1 0
fix sph fluid vcsph boundary wall tol 0.001 vref v_vr {extra}
fix_modify sph virial yes
compute sph all vcsph/atom
compute pf all pressure NULL fix
timestep 2e-4
thermo_style custom step vol c_pf[1] c_pf[2] c_pf[3] c_pf[4] c_pf[5] c_pf[6]
thermo_modify format float %.17g
thermo 1
dump d all custom 1 d.txt id type x y mass c_sph[1] c_sph[3] c_sph[4] c_sph[9] c_sph[10] c_sph[12]
dump_modify d sort id format float %.17g
run 6
"""


def pair_sum_virial(a, b, weighted, granular, h=0.012):
    """Sum over pairs x_ij (x) F_ij (xx yy xy) of the 2D pressure force (ALGORITHM.md 5 and 6:
    fluid pairs V_i V_j (q_i + q_j) or, SP08, q_i + q_j; walls V_i V_b p_i/varphi_i^2) and the
    friction force (paper Eq. 11), with the independent kernel of vcsph.lattice: positions
    from frame a (x^n), V, rho, p, s from frame b (the step's values)."""
    from vcsph.lattice import kernel
    _, dW = kernel("wendland", 2, h)
    x, y = a["x"], a["y"]
    fl = b["type"] == 1
    V, p = b["c_sph[1]"], b["c_sph[4]"]
    phi = np.where(fl, b["c_sph[3]"] * V / b["mass"], 1.0)
    q = p / phi**2 if weighted else V * V * p / phi**2
    sxx, syy, sxy = b["c_sph[9]"], b["c_sph[10]"], b["c_sph[12]"]
    W = np.zeros(3)
    for i in np.nonzero(fl)[0]:
        dx, dy = x[i] - x, y[i] - y
        r = np.hypot(dx, dy)
        nb = (r > 0) & (r < 2 * h)
        f = nb & fl & (np.arange(len(x)) > i)  # each fluid pair once
        w = nb & ~fl
        for sel, wall in ((f, False), (w, True)):
            g = dW(r[sel]) / r[sel]
            gx, gy = g * dx[sel], g * dy[sel]
            if wall:
                bb = V[i] * V[sel] * p[i] / phi[i] ** 2
            else:
                bb = V[i] * V[sel] * (q[i] + q[sel]) if weighted else q[i] + q[sel]
            Fx, Fy = -bb * gx, -bb * gy
            if granular and not wall:
                a_i, a_j = 1 / phi[i] ** 2, 1 / phi[sel] ** 2
                vv = V[i] * V[sel]
                bxx = vv * (sxx[i] * a_i + sxx[sel] * a_j)
                byy = vv * (syy[i] * a_i + syy[sel] * a_j)
                bxy = vv * (sxy[i] * a_i + sxy[sel] * a_j)
                Fx, Fy = Fx + bxx * gx + bxy * gy, Fy + bxy * gx + byy * gy
            # xy: the symmetric part (the friction force is not central)
            W += [(dx[sel] * Fx).sum(), (dy[sel] * Fy).sum(), 0.5 * (dx[sel] * Fy + dy[sel] * Fx).sum()]
    return W


@pytest.mark.parametrize("extra", ["", "density unweighted", "granular fluid 30 50 1"])
def test_virial_with_walls_matches_an_independent_pair_sum(workdir, extra):
    _, log, _ = run_deck(floor_deck(extra), workdir)
    th = read_thermo(log)[-1]
    for n in (2, 6):
        a, b = read_dump(workdir / "d.txt", n - 1), read_dump(workdir / "d.txt", n)
        ref = pair_sum_virial(a, b, "unweighted" not in extra, "granular" in extra)
        k = list(th["Step"]).index(n)
        W = np.array([th[f"c_pf[{c}]"][k] for c in (1, 2, 4)]) * th["Volume"][k]
        # the row sums of the x^n pass against the pair sum: the same terms in another order
        # from dumped values of 17 digits (measured: within 1.2e-15 of the diagonal). 1e-11 is
        # far below a wrong form: the other density form's sum differs by 1 %, the sum without
        # the friction by 20 % (measured at step 6), the walls carry ~10 % of W
        assert np.abs(W - ref).max() < 1e-11 * np.abs(ref[:2]).max(), (n, W, ref)
        assert abs(ref[2]) > 1e-6 * np.abs(ref[:2]).max()  # the disorder gives a shear part


def test_fix_modify_virial_then_run_pre_no_is_an_error(workdir):
    # compute pressure lists the fixes with a virial at init, which pre no skips: the switch
    # left the last step's fix virial in thermo for the whole run (yes -> no: 170.6 at steps 5
    # to 10 here, measured) or would count the pair's viscosity without the pressure force
    for first, then in (("yes", "no"), ("no", "yes")):
        deck = blob_deck(2, "standard 1e-2", modify=f"fix_modify sph virial {first}").replace(
            f"run {STEPS}", f"run 5\nfix_modify sph virial {then}\nrun 5 pre no")
        rc, log, out = run_deck(deck, workdir / first, check=False)
        assert rc != 0 and "fix_modify virial changed since the last init" in out, out[-2000:]
    # with pre yes (the default) the switch takes effect: the second run's fix virial is 0
    deck = blob_deck(2, "standard 1e-2").replace(f"run {STEPS}", "run 5\nfix_modify sph virial no\nrun 5")
    _, log, _ = run_deck(deck, workdir / "pre-yes")
    first, second = read_thermo(log)
    assert first["c_pf[1]"][-1] != 0.0 and np.all(second["c_pf[1]"] == 0.0)
    assert np.all(second["c_pp[1]"] == 0.0)


SHEAR = PERIODIC_2D + """group fluid type 1
pair_style vcsph 0.012 viscosity {visc} 0.01
pair_coeff * *
variable k equal 2*PI/0.2
variable vx atom {vx}
variable vy atom {vy}
variable w atom cos(v_k*{coord})
velocity all set v_vx v_vy 0 units box
fix sph all vcsph surface bilateral
fix_modify sph virial yes
compute sa all stress/atom NULL pair
variable sxyw atom c_sa[4]*v_w
compute sw all reduce sum v_sxyw
timestep 0.001
thermo_style custom step c_sw
thermo_modify format float %.17g
run 0
"""


@pytest.mark.parametrize("visc", ["standard", "laplacian"])
def test_viscous_shear_stress_is_the_newtonian_one_in_both_orientations(workdir, visc):
    # a periodic lattice with the shear wave vx = U sin(ky) or, turned by 90 degrees, vy = U sin(kx):
    # its pair shear stress projected on cos(k .), sum_i sigma_xy,i cos(k y_i), is the Newtonian
    # mu U k A / 2 (A the box's area) times the form's lattice factor (vcsph.lattice, an
    # independent sum: 0.750 standard, 1.020 laplacian at h = 1.2 l). The Laplacian force is along
    # v_j - v_i, not central: tallied as x_ij (x) F_ij with xy = dx fy it gave 0 for vx(y) and the
    # whole stress for vy(x) (user review); its symmetric part gave half of it in both (diff
    # review). Measured now: 0.983 (standard) and 0.962 (laplacian) of nominal x factor; the
    # bound 5 % is the truncation of the projection on a 20-site period plus the factor's Taylor
    # expansion. The turned lattice holds the same terms, so the two orientations agree to
    # round-off (1e-12)
    from vcsph.lattice import shear_viscosity_factor
    nominal = 0.01 * 0.05 * (2 * np.pi / 0.2) * 0.04 / 2
    factor = shear_viscosity_factor(visc, "wendland", 2, 0.012, 0.01)
    s = []
    for vx, vy, coord in (("0.05*sin(v_k*y)", "0.0", "y"), ("0.0", "0.05*sin(v_k*x)", "x")):
        _, log, _ = run_deck(SHEAR.format(visc=visc, vx=vx, vy=vy, coord=coord), workdir / f"{visc}{coord}")
        s.append(read_thermo(log)[-1]["c_sw"][0])
    assert abs(s[0] - s[1]) <= 1e-12 * abs(s[0]), s
    assert abs(s[0] / (nominal * factor) - 1) < 0.05, (s[0], nominal * factor)
