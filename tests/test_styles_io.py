"""How the styles meet LAMMPS: atom styles (per-type and per-atom masses, atom_style sph's rho),
the columns of compute vcsph/atom, and the Python `lammps` module with the plugin loader."""
import os
import re
from pathlib import Path

import numpy as np
import pytest

from conftest import run_deck, run_python
from test_errors import BASE
import vcsph
from vcsph import scenes
from vcsph.analysis import read_dump, read_thermo
from vcsph.lattice import lattice_sums

NSTEPS = 60


def hydro_deck(style="atomic", per_atom_mass=False, rho_dump=False):
    """The 2D hydrostatic column (l = 0.01, h = 1.2 l, Wendland), NSTEPS steps, a dump of every
    compute vcsph/atom column at steps 0 and NSTEPS, in the given atom style."""
    deck = scenes.hydrostatic(dim=2, nsteps=NSTEPS, thermo=10)
    deck = deck.replace("atom_style      atomic", f"atom_style      {style}")
    if per_atom_mass:
        deck = deck.replace("mass            * $(v_rho*v_l^2)", "set             group all mass $(v_rho*v_l^2)")
    cols = " ".join(f"c_sph[{k}]" for k in range(1, 7)) + (" c_rho" if rho_dump else "")
    extra = "compute         rho all sph/rho/atom\n" if rho_dump else ""
    lines = [l for l in deck.splitlines() if not l.startswith(("dump ", "dump_modify"))]
    i = next(k for k, l in enumerate(lines) if l.startswith("run "))
    lines[i:i] = [extra + f"dump            d all custom {NSTEPS} dump.io id type mass x y {cols}",
                  "dump_modify     d sort id format float %.17g"]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def atomic_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("atomic")
    _, log, _ = run_deck(hydro_deck(), d)
    return read_thermo(log)[-1], d / "dump.io"


def _same_thermo(a, b, rel):
    for col in a:
        scale = max(np.abs(a[col]).max(), 1e-300)
        assert np.abs(a[col] - b[col]).max() <= rel * scale, col


@pytest.mark.parametrize("style", ["sphere", "sph"])
def test_other_atom_styles_give_the_same_run(tmp_path, atomic_run, style):
    # per-atom masses (sphere: rmass, set to the same value as atomic's per-type mass) and
    # atom_style sph (per-type mass, plus atom->rho) run the same arithmetic: the thermo of
    # NSTEPS steps agrees with atomic's to the printed 10 digits (we measure bitwise equality)
    _, log, _ = run_deck(hydro_deck(style, per_atom_mass=(style == "sphere")), tmp_path)
    _same_thermo(atomic_run[0], read_thermo(log)[-1], 1e-9)


def test_pair_style_without_h_takes_1_2_lattice_spacings(tmp_path, atomic_run):
    # `pair_style vcsph` with no h: h = 1.2 x the lattice spacing (0.01), the deck's own h
    deck = hydro_deck().replace("pair_style      vcsph ${h} ", "pair_style      vcsph ")
    assert "pair_style      vcsph kernel" in deck
    _, log, _ = run_deck(deck, tmp_path)
    # 1.2 * 0.01 and the literal 0.012 may differ in the last bit: 1e-9 of the 10 printed digits
    _same_thermo(atomic_run[0], read_thermo(log)[-1], 1e-9)


def test_wall_wall_pairs_excluded_from_the_neighbour_list(tmp_path, atomic_run):
    # boundary volumes V_b = 1/sum_k W_bk come from the fix's own search over the walls and the
    # SPH sums from the fix's fluid rows, neither from a LAMMPS list, so `neigh_modify exclude
    # group wall wall` (which an earlier version turned into V_b = 1/W(0) and a blow-up at
    # step 1) gives the same run, and no warning (wall-wall pairs are in no row)
    deck = hydro_deck().replace("neigh_modify    every 1 delay 0 check yes",
                                "neigh_modify    every 1 delay 0 check yes exclude group wall wall")
    assert "exclude group wall wall" in deck
    _, log, out = run_deck(deck, tmp_path)
    assert "does not apply to the SPH sums" not in out
    _same_thermo(atomic_run[0], read_thermo(log)[-1], 1e-9)


def test_atom_style_sph_density_is_filled(tmp_path):
    # pair vcsph writes m varphi / V into atom->rho when the atom style has it, so LAMMPS's own
    # compute sph/rho/atom shows our density: equal to compute vcsph/atom column 3 on every
    # fluid atom at step 0 and at the end (same doubles copied; 1e-14 allows the dump's digits)
    run_deck(hydro_deck("sph", rho_dump=True), tmp_path)
    for frame in (0, 1):
        f = read_dump(tmp_path / "dump.io", frame)
        fl = f["type"] == 1
        assert fl.sum() == 800 and np.all(f["c_sph[3]"][fl] > 500.0)
        assert np.allclose(f["c_rho"][fl], f["c_sph[3]"][fl], rtol=1e-14, atol=0)


def test_compute_columns_at_setup(atomic_run):
    # step 0 (setup, before the first step) of the hydrostatic column, particles on a square
    # lattice of spacing l = 0.01: column 1 is V = l^2, column 2 m/V, column 3 m varphi/V, and
    # column 5 varphi/sigma(V) - 1 (no floor at setup), sigma the delta table's sigma_lat:
    # (col3/col2)/(1 + col5) is one value for every particle, the independent NumPy lattice
    # sum to round-off (the table is anchored at V = l^2, which is a node; a grid fixed in the
    # units put it between nodes, 9.1e-6 off); a bulk particle (full support inside the
    # column) has varphi equal to that lattice sum (to round-off), so its e is 0.
    l, h, rho0 = 0.01, 0.012, 1000.0
    sigma = lattice_sums("wendland", 2, h, l * l)["sigma_lat"]
    f = read_dump(atomic_run[1], 0)
    fl = f["type"] == 1
    V, rest, rho, e = (f[f"c_sph[{k}]"][fl] for k in (1, 2, 3, 5))
    assert np.allclose(V, l * l, rtol=1e-12)
    assert np.allclose(rest, f["mass"][fl] / V, rtol=1e-12) and np.allclose(rest, rho0, rtol=1e-12)
    table_sigma = rho / rest / (1.0 + e)
    assert np.ptp(table_sigma) < 1e-12 * sigma
    assert table_sigma[0] == pytest.approx(sigma, rel=1e-12)
    x, y = f["x"][fl], f["y"][fl]
    bulk = ((x - x.min() > 2 * h) & (x.max() - x > 2 * h) & (y - y.min() > 2 * h)
            & (y.max() - y > 2 * h))
    assert bulk.sum() >= 300
    assert np.allclose(rho[bulk], rho0 * sigma, rtol=1e-12)
    # in the bulk the lattice is the table's own: e = 0 to round-off, read off column e itself
    # (sigma / table_sigma - 1 holds by construction once table_sigma is derived from e: audit)
    assert np.abs(e[bulk]).max() < 1e-12
    # at the free surface the support is cut: a deficit (negative e), the reason for the floor
    top = y > y.max() - 0.5 * l
    assert np.all(e[top] < -0.1)


PYSCRIPT = r"""
import sys
import lammps  # no mpi4py first: the entry point loads the wheel's libmpi (vcsph._plugin)
import vcsph
L = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
assert L.has_style("fix", "vcsph") and L.has_style("pair", "vcsph"), L.available_plugins()
vcsph.load(L)  # already loaded by the entry point: a no-op, no "must unload" error
L.file(sys.argv[1])
print("FIXVEC", *[L.extract_fix("sph", 0, 1, k) for k in range(7)])
print("KE", L.get_thermo("ke"))
"""


def test_import_lammps_keeps_mpi_symbols_local(tmp_path):
    # the entry point loads the wheel's libmpi.so.12 for lammps.lammps() (vcsph._plugin), but
    # locally: with RTLD_GLOBAL, `import lammps` put MPICH's MPI_Init into the process's global
    # namespace, so an extension built against another MPI (an Open MPI mpi4py) called MPICH
    # (a review measured MPI_Get_library_version switching from Open MPI to MPICH)
    code = ("import ctypes, lammps\n"
            "print('GLOBAL', hasattr(ctypes.CDLL(None), 'MPI_Init'))\n"
            "L = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none', '-nocite'])\n"
            "print('STYLE', L.has_style('fix', 'vcsph'))\n")
    p = run_python(["-c", code], tmp_path, drop=("PYTHONPATH", "LAMMPS_PLUGIN_PATH", "LD_LIBRARY_PATH"))
    assert p.returncode == 0, p.stdout[-3000:]
    assert "GLOBAL False" in p.stdout and "STYLE True" in p.stdout, p.stdout[-3000:]


def test_a_source_tree_on_pythonpath_is_named(tmp_path, monkeypatch):
    # the repository's python/ on PYTHONPATH hides the installed package, which alone holds the
    # .so: `lmp` then said only "Unrecognized pair style" (Python fuzz pass). The loader must
    # still not raise (even under -W error), and say once why the styles are missing; the
    # installed package (control) says nothing
    code = ("import lammps, vcsph._plugin as p\n"
            "p.plugin_dir()\n"  # a second call: still one line
            "L = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none', '-nocite'])\n"
            "print('STYLE', L.has_style('fix', 'vcsph'))\n")
    src = str(Path(vcsph.__file__).resolve().parents[1])
    assert (Path(src) / "vcsph" / "scenes.py").exists()
    if (Path(src) / "vcsph" / "vcsphplugin.so").exists():  # a developer's in-tree build (gitignored)
        pytest.skip("python/vcsph holds a vcsphplugin.so: the source tree does not hide the plugin here")
    monkeypatch.setenv("PYTHONPATH", src)
    p = run_python(["-W", "error", "-c", code], tmp_path, drop=("LAMMPS_PLUGIN_PATH",))
    assert p.returncode == 0 and "STYLE False" in p.stdout, p.stdout[-3000:]
    assert p.stdout.count(f"vcsph: no vcsphplugin.so in {src}/vcsph, so the vcsph styles are not loaded; "
                          "a source tree's python/ on PYTHONPATH hides the installed package") == 1, p.stdout
    p = run_python(["-c", code], tmp_path)
    assert p.returncode == 0 and "STYLE True" in p.stdout and "vcsph:" not in p.stdout, p.stdout[-3000:]


def test_python_module_loads_plugin_and_matches_lmp(tmp_path, atomic_run):
    # `import lammps` in a plain Python (no LAMMPS_PLUGIN_PATH, no LD_LIBRARY_PATH, no mpi4py,
    # no plugin load in the deck) finds the styles through the entry point, and the deck run through the library interface
    # ends with the lmp wrapper's last thermo row (f_sph[1..5], ke; to the log's 10 digits)
    (tmp_path / "in.deck").write_text(hydro_deck())
    (tmp_path / "run.py").write_text(PYSCRIPT)
    p = run_python(["run.py", "in.deck"], tmp_path, drop=("PYTHONPATH", "LAMMPS_PLUGIN_PATH", "LD_LIBRARY_PATH"), timeout=300)
    assert p.returncode == 0, p.stdout[-3000:]
    out = dict((l.split()[0], [float(v) for v in l.split()[1:]]) for l in p.stdout.splitlines()
               if l.startswith(("FIXVEC", "KE")))
    th = atomic_run[0]
    for k in range(5):
        ref = th[f"f_sph[{k + 1}]"][-1]
        assert out["FIXVEC"][k] == pytest.approx(ref, rel=1e-9, abs=1e-300), k
    assert out["KE"][0] == pytest.approx(th["KinEng"][-1], rel=1e-9)


RELOAD = r"""
from mpi4py import MPI
import lammps
import vcsph
L = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
L.command("plugin unload pair vcsph")
assert not L.has_style("pair", "vcsph")
vcsph.load(L)
print("STYLES", sorted(map(tuple, L.available_plugins())))
"""


def test_load_restores_a_style_unloaded_by_hand(tmp_path):
    # after `plugin unload pair vcsph` the fix and compute stay loaded; vcsph.load() looked
    # for the fix only and did nothing, so a deck's pair_style vcsph failed. Each of the three
    # styles must be back, once (LAMMPS keeps the loaded ones on a second plugin load)
    (tmp_path / "run.py").write_text(RELOAD)
    p = run_python(["run.py"], tmp_path)
    assert p.returncode == 0, p.stdout[-3000:]
    line = [l for l in p.stdout.splitlines() if l.startswith("STYLES")][0]
    assert line == "STYLES " + str(sorted(vcsph.STYLES)), line


def test_loader_never_raises(monkeypatch):
    # LAMMPS's entry-point loader calls plugin_dir() inside `import lammps`: whatever goes
    # wrong, it must return "" (no plugin) instead of raising
    from vcsph import _plugin  # conftest puts ROOT/python first on sys.path

    assert _plugin.plugin_dir() in ("", os.path.dirname(_plugin.__file__))
    monkeypatch.setenv("VCSPH_NO_AUTOLOAD", "1")
    assert _plugin.plugin_dir() == ""
    monkeypatch.delenv("VCSPH_NO_AUTOLOAD")

    def broken(*_):
        raise OSError("unreadable")

    monkeypatch.setattr(os.path, "exists", broken)
    assert _plugin.plugin_dir() == ""
    assert _plugin.plugin_path() is None


def test_volumes_survive_write_data_through_property_atom_and_vref(tmp_path):
    # the recipe of doc/fix_vcsph.rst "Data files": the volumes after a schedule (half the
    # column at V = 1.01 l^2) copied into a fix property/atom vector before write_data, read
    # back with read_data ... fix, and given to a new fix vcsph by `vref`: every fluid atom's V
    # equals the written one bit for bit (write_data prints the shortest round-trip form; the
    # dumps print %.17g), and the read-back
    # volumes differ from the l^d a fix without vref would give (so the recipe is what works)
    deck = scenes.hydrostatic(dim=2, nsteps=20)
    deck = deck.replace("fix             sph fluid vcsph boundary wall tol 0.01",
                        "variable        vr atom 1.0+0.01*(x>0.1)\n"
                        "fix             sph fluid vcsph boundary wall tol 0.01 volume fluid v_vr")
    deck += ("fix             vols all property/atom d_vol\n"
             "variable        V atom c_sph[1]\n"
             "set             group fluid d_vol v_V\n"
             "write_dump      fluid custom dump.before id c_sph[1] modify sort id format float %.17g\n"
             "write_data      data.vcsph\n")
    run_deck(deck, tmp_path, name="in.write")
    head = deck[:deck.index("lattice ")]
    setup = deck[deck.index("pair_style "):deck.index("fix             sph ")]
    for vref, name in (("vref v_vv", "after"), ("", "plain")):
        read = (head + "fix             vols all property/atom d_vol\n"
                "read_data       data.vcsph fix vols NULL vols\n"
                "group           fluid type 1 3\ngroup           wall type 2\n" + setup +
                "variable        vv atom d_vol\n"
                f"fix             sph fluid vcsph boundary wall tol 0.01 spacing 0.01 {vref}\n"
                "compute         sph fluid vcsph/atom\ntimestep        0.001\nrun             0\n"
                f"write_dump      fluid custom dump.{name} id c_sph[1] modify sort id format float %.17g\n")
        run_deck(read, tmp_path, name=f"in.read-{name}")
    before = read_dump(tmp_path / "dump.before", 0)
    after, plain = read_dump(tmp_path / "dump.after", 0), read_dump(tmp_path / "dump.plain", 0)
    assert len(before["id"]) == 800 and np.array_equal(before["id"], after["id"])
    assert np.array_equal(after["c_sph[1]"], before["c_sph[1]"])
    assert np.sum(np.abs(before["c_sph[1]"] / 1e-4 - 1.01) < 1e-9) == 400
    assert np.allclose(plain["c_sph[1]"], 1e-4, rtol=1e-12) and not np.allclose(plain["c_sph[1]"], before["c_sph[1]"])


def test_vref_applies_to_a_restart_written_before_the_first_run(tmp_path):
    # a restart file written before any run holds the placeholder V = l^d (vref is applied at
    # the first setup): read back by a deck with the same vref, every fluid atom must get
    # vref = 2e-4 = 2 l^2 as in the uninterrupted deck (it kept 1e-4: the file's volumes were
    # taken as final). One written after a run keeps the file's V_ref: a vref of 3e-4 in the
    # reading deck is then not applied (doc/fix_vcsph.rst, order of precedence)
    deck = scenes.hydrostatic(dim=2, nsteps=0)
    deck = deck.replace("fix             sph fluid vcsph boundary wall tol 0.01",
                        "variable        vr equal 2e-4\n"
                        "fix             sph fluid vcsph boundary wall tol 0.01 vref v_vr")
    pre, post = deck.split("run ", 1)
    first = pre + "write_restart before.restart\nrun 0\nwrite_restart after.restart\n"
    run_deck(first, tmp_path, name="in.first")
    setup = deck[deck.index("pair_style "):deck.index("fix             sph ")]
    for name, vr in (("before", "2e-4"), ("after", "3e-4")):
        variables = "".join(line + "\n" for line in pre.splitlines() if line.startswith("variable ")
                            and " vr " not in line)
        read = (variables + f"read_restart {name}.restart\n" + setup + f"variable vr equal {vr}\n"
                "fix             sph fluid vcsph boundary wall tol 0.01 vref v_vr\n"
                "compute         sph fluid vcsph/atom\ncompute vmin fluid reduce min c_sph[1]\n"
                "compute vmax fluid reduce max c_sph[1]\nthermo_style custom step c_vmin c_vmax\n"
                "timestep        0.001\nrun             0\n")
        _, log, _ = run_deck(read, tmp_path, name=f"in.read-{name}")
        th = read_thermo(log)[-1]
        assert th["c_vmin"][-1] == pytest.approx(2e-4, rel=1e-12), name
        assert th["c_vmax"][-1] == pytest.approx(2e-4, rel=1e-12), name


def _last_row(tmp_path, name, deck):
    rc, log, out = run_deck(deck, tmp_path / name, check=False)
    assert rc == 0, out[-2000:]
    return read_thermo(log)[-1], out


def test_a_repeated_pair_style_starts_from_the_defaults_and_fix_adapt_drives_mu(tmp_path):
    # LAMMPS gives a repeated `pair_style vcsph` to the same instance: a second command without
    # keywords kept the first one's cubic kernel and laplacian mu = 10. And fix adapt of mu
    # from `viscosity standard 0` changed nothing (mu = 0 dropped the form). Each must be the
    # run its plain deck gives, bit for bit (the same arithmetic)
    base = scenes.hydrostatic(dim=2, nsteps=20).replace("thermo_style    custom step",
                                                        "thermo_modify   format float %.17g\nthermo_style    custom step")
    line = [l for l in base.splitlines() if l.startswith("pair_style")][0]
    h = line.split()[2]
    plain = base.replace(line, f"pair_style      vcsph {h}")
    again = base.replace(line, f"pair_style      vcsph {h} kernel cubic viscosity laplacian 10\npair_style      vcsph {h}")
    visc = base.replace(line, f"pair_style      vcsph {h} viscosity standard 1.0")
    adapt = base.replace(line, f"pair_style      vcsph {h} viscosity standard 0\nvariable mu equal 1.0\n"
                         "fix             ad all adapt 1 pair vcsph mu * * v_mu")
    # under pair hybrid, fix adapt calls the hybrid's reinit, not the sub-style's: the form
    # must still switch on with mu
    hyb = lambda d: d.replace("pair_style      vcsph", "pair_style      hybrid/overlay vcsph").replace(
        "pair_coeff      * *", "pair_coeff      * * vcsph\npair_coeff      * * zero").replace(
        "pair vcsph mu", "pair vcsph mu").replace(" viscosity standard 0\n", " viscosity standard 0 zero 0.01\n").replace(
        " viscosity standard 1.0\n", " viscosity standard 1.0 zero 0.01\n")
    rows = {n: _last_row(tmp_path, n, d)[0] for n, d in
            (("plain", plain), ("again", again), ("visc", visc), ("adapt", adapt),
             ("hyb_visc", hyb(visc)), ("hyb_adapt", hyb(adapt)))}
    cols = [c for c in rows["plain"] if c not in ("CPU",)]
    for a, b in (("again", "plain"), ("adapt", "visc"), ("hyb_adapt", "hyb_visc"), ("hyb_visc", "visc")):
        for c in cols:
            np.testing.assert_array_equal(rows[a][c], rows[b][c], err_msg=f"{a} vs {b}: {c}")
    assert not np.array_equal(rows["visc"]["KinEng"], rows["plain"]["KinEng"])   # mu = 1 acts


@pytest.mark.parametrize("lat,dim,site", [
    ("hex 0.01", 2, 0.5 * 3 ** 0.5 * 1e-4),        # 2 sites in a x sqrt(3) a
    ("sq2 0.01", 2, 0.5e-4),                        # 2 sites in a^2
    ("fcc 0.02 orient x 1 1 0 orient y -1 1 0 orient z 0 0 1", 3, 0.02 ** 3 / 4)])
def test_default_volume_is_the_volume_per_lattice_site(tmp_path, lat, dim, site):
    # V_ref = xlattice^d was right for sq and sc only (hex 15 % too large, sq2 2x, fcc 4x; a
    # rotated fcc has xlattice = sqrt(2) a): the fix takes the unit cell's volume over its
    # basis atoms, and the particles then start at rest density (as on sq and sc lattices, mean
    # error below 0.5 %, and no start warning), with the default h = 1.2 l of the same l
    zb = "-0.5 0.5" if dim == 2 else "0 3"
    d = (f"units si\ndimension {dim}\nboundary p p p\natom_style atomic\nlattice {lat}\n"
         f"region box block 0 4 0 4 {zb}\ncreate_box 1 box\ncreate_atoms 1 box\n"   # lattice units: periodic fit
         "mass * 0.1\ngroup fluid type 1\npair_style vcsph\npair_coeff * *\nfix sph fluid vcsph\n"
         "compute c fluid vcsph/atom\ncompute vmin fluid reduce min c_c[1]\ncompute vmax fluid reduce max c_c[1]\n"
         "thermo_style custom step f_sph[2] c_vmin c_vmax\nthermo_modify format float %.17g\ntimestep 1e-5\nrun 0\n")
    th, out = _last_row(tmp_path, "lat", d)
    assert th["c_vmin"][0] == pytest.approx(site, rel=1e-12) and th["c_vmax"][0] == pytest.approx(site, rel=1e-12)
    assert th["f_sph[2]"][0] < 5e-3 and "WARNING" not in out, out[-2000:]
    # the default h is 1.2 l of that l: a short run with random velocities is the run with
    # h = 1.2 l given as a number (to 1e-9: the two l differ by the round-off of the cell
    # volume, 1e-13 in the run; an h from xlattice, 7 % off or more, moves them at first order)
    moving = d.replace("run 0\n", "velocity fluid create 1e-3 5 dist gaussian\nrun 10\n").replace(
        "thermo_style custom step", "thermo_style custom step ke f_sph[3]")
    auto = _last_row(tmp_path, "auto", moving)[0]
    given = _last_row(tmp_path, "given", moving.replace("pair_style vcsph\n",
                                                          f"pair_style vcsph {1.2 * site ** (1.0 / dim)!r}\n"))[0]
    for c in ("KinEng", "f_sph[3]"):
        np.testing.assert_allclose(auto[c], given[c], rtol=1e-9, atol=1e-18)


RERUN = """units si
dimension 2
boundary f f p
atom_style atomic
atom_modify map array
lattice sq 0.01 origin 0.5 0.5 0.0
region box block -0.05 0.25 -0.05 0.25 -0.5 0.5 units box
create_box 2 box
region fl block 0 0.1 0 0.1 INF INF units box
region wall block -0.03 0.23 -0.03 0.2 INF INF units box
region inner block 0 0.2 0 0.25 INF INF units box side out
region wl intersect 2 wall inner
create_atoms 1 region fl
create_atoms 2 region wl
mass * 0.1
group fluid type 1
group wall type 2
displace_atoms fluid move 0.00077 0.00077 0 units box
pair_style vcsph 0.012
pair_coeff * *
fix g fluid gravity 9.81 vector 0 -1 0
fix sph fluid vcsph boundary wall adapt 0.01 0.25
fix_modify sph virial yes
compute pf all pressure NULL fix
compute sph fluid vcsph/atom
compute pm fluid reduce max c_sph[4]
variable dtnow equal dt
thermo_style custom step v_dtnow f_sph[1] f_sph[2] f_sph[3] c_pm c_pf
thermo_modify format float %.17g
thermo 1
timestep 1e-4
dump d fluid custom 1 dump.run id c_sph[3]
dump_modify d sort id format float %.17g
dump x fluid custom 4 dump.x id x y vx vy
dump_modify x sort id format float %.17g
run 12
undump d
undump x
print "DT $(dt:%.17g)"
dump r fluid custom 4 dump.rerun id c_sph[3] c_sph[4]
dump_modify r sort id format float %.17g
rerun dump.x dump x y vx vy
"""


def test_rerun_reads_each_snapshot_as_the_start_of_a_run(tmp_path):
    # rerun calls each snapshot's setup and end_of_step but no time step: adapt chose a new dt
    # per snapshot (the time column with it), and p, e and f_ID[2-3] were the last step's at
    # every snapshot (fuzz pass). Now: dt stays, p = 0, and the density and its error are those
    # of the snapshot's positions
    _, log, out = run_deck(RERUN, tmp_path)
    assert out.count("rerun computes V and the density at each snapshot") == 1, out[-2000:]
    run, rerun = read_thermo(log)[-2:]
    dt_end = float(re.search(r"^DT (\S+)", out, re.M).group(1))
    assert len(np.unique(run["v_dtnow"])) > 5  # the run's dt changes, so a rerun's could
    assert list(rerun["Step"]) == [0, 4, 8, 12] and np.all(rerun["v_dtnow"] == dt_end)
    assert np.all(rerun["f_sph[1]"] == 0) and np.all(rerun["c_pm"] == 0) and np.all(run["c_pm"][1:] > 0)
    # p = 0, so no pressure virial either (a later run's setup tallies the kept p; a rerun's
    # setup did so too, before its end_of_step zeroed p)
    assert np.all(rerun["c_pf"] == 0) and np.all(run["c_pf"][1:] != 0)
    # snapshot 0 is the run's initial state: the same errors as the run's setup row, to the bit
    assert rerun["f_sph[2]"][0] == run["f_sph[2]"][0] and rerun["f_sph[3]"][0] == run["f_sph[3]"][0]
    # the density at snapshot N is the one the run's step N+1 computed at the same x^N, bit for bit
    for k, step in enumerate((4, 8)):
        a = read_dump(tmp_path / "dump.run", step + 1)
        b = read_dump(tmp_path / "dump.rerun", k + 1)
        assert np.array_equal(a["id"], b["id"]) and np.array_equal(a["c_sph[3]"], b["c_sph[3]"]), step
        assert np.all(b["c_sph[4]"] == 0)


VB = BASE.format(style="atomic") + """region top block INF INF 0.07 INF INF INF units box
region bot block INF INF INF 0 INF INF units box
group top region top
group bot region bot
group wtop intersect top wall
group wbot intersect bot wall
pair_style vcsph 0.012
pair_coeff * *
fix sph fluid vcsph boundary wall
compute c all vcsph/atom
timestep 1e-4
"""
DUMP = "dump d wall custom 1 dump.vb id c_c[1]\ndump_modify d sort id format float %.17g\nrun 0\n"


@pytest.mark.parametrize("change", [
    "displace_atoms wtop move 0 0.003 0 units box\n",     # part of the wall slides by 0.3 l
    # 9 atoms up and 9 down: the sum of the positions stays, the walls do not
    "displace_atoms wtop move 0 0.003 0 units box\ndisplace_atoms wbot move 0 -0.003 0 units box\n",
    "pair_style vcsph 0.014\npair_coeff * *\n",            # another h
    "pair_style vcsph 0.012 kernel cubic\npair_coeff * *\n",  # another kernel
    "change_box all x final -0.05 0.16 units box\n",     # another period for a periodic floor
    # the periodic floor made non-periodic (its edge atoms lose their images) and a tilt of a box
    # periodic in y (the images across y shift by it): the signature held neither (user review)
    "change_box all boundary f f p\n",
    "change_box all xy final 0.005 units box\n",
])
def test_boundary_volumes_are_taken_again_when_the_walls_change_between_runs(tmp_path, change):
    # a later run keeps the V_b of the last one only while h, the kernel, the walls and the box
    # are the same (so that split and restarted runs with moving walls continue exactly); after
    # any of these changes its V_b must be those a fix defined on the changed scene computes
    deck = VB
    if "change_box" in change:  # a floor across the periodic x: its edge atoms see their images
        deck = VB.replace("boundary f f p", "boundary p f p").replace(
            "region wl block -0.03 0 -0.03 0.1", "region wl block INF INF -0.03 0")
    if "xy final" in change:  # periodic in y too, with a ceiling: walls face their images across y
        deck = deck.replace("boundary p f p", "boundary p p p").replace(
            "region box block -0.05 0.15 -0.05 0.15 -0.5 0.5", "region box prism -0.05 0.15 -0.05 0.15 -0.5 0.5 0 0 0")
        deck = deck.replace("region wl block INF INF -0.03 0", "region wl block INF INF INF 0")
        deck = deck.replace("create_atoms 2 region wl\n", "create_atoms 2 region wl\n"
                            "region wc block INF INF 0.12 0.15 INF INF units box\ncreate_atoms 2 region wc\n")
    before = DUMP.replace("dump d ", "dump d0 ").replace("d sort", "d0 sort").replace("dump.vb", "dump.before")
    run_deck(deck + before + "undump d0\n" + change + DUMP, tmp_path / "kept")
    run_deck(deck + change + DUMP, tmp_path / "fresh")
    a, b = (read_dump(tmp_path / n / "dump.vb", -1) for n in ("kept", "fresh"))
    ref = read_dump(tmp_path / "kept" / "dump.before", 0)
    assert np.array_equal(a["id"], b["id"]) and np.array_equal(a["id"], ref["id"])
    # the same sums, in another order after the first run's atom sort: round-off only (kept
    # V_b would be off by > 1e-3, the last assertion)
    assert np.allclose(a["c_c[1]"], b["c_c[1]"], rtol=1e-12, atol=0)
    assert np.abs(b["c_c[1]"] / ref["c_c[1]"] - 1).max() > 1e-3  # the change does change V_b


def test_a_restart_written_after_the_walls_changed_gives_their_new_volumes(tmp_path):
    # a run, then delete_atoms of part of a wall, then write_restart: the file said the V_b
    # of the whole wall were those of the walls in it, so a deck reading it kept them (3 %
    # low, diff review); it must compute them as a fix on the changed walls does
    change = "delete_atoms group wtop compress no\n"  # IDs kept: a run sorts atoms, compress renumbers in that order
    run_deck(VB + "run 0\n" + change + "write_restart r.bin\n", tmp_path / "write")
    run_deck("read_restart ../write/r.bin\npair_style vcsph 0.012\npair_coeff * *\n"
             "fix sph fluid vcsph boundary wall\ncompute c all vcsph/atom\n" + DUMP, tmp_path / "read")
    run_deck(VB + change + DUMP, tmp_path / "fresh")
    a, b = (read_dump(tmp_path / n / "dump.vb", -1) for n in ("read", "fresh"))
    assert np.array_equal(a["id"], b["id"])
    assert np.allclose(a["c_c[1]"], b["c_c[1]"], rtol=1e-12, atol=0)


def test_rerun_of_moving_walls_gives_each_snapshot_its_own_boundary_volumes(tmp_path):
    # rerun sets up every snapshot; with the signature taken only at a run's end, the snapshot
    # whose walls matched the end kept the previous snapshot's V_b (step 12 repeated step 8's,
    # diff review). Each snapshot's V_b must be those a fix computes on its positions
    move = ("velocity wtop set 0 2 0 units box\nfix mv wtop nve\nfix sf wtop setforce 0 0 0\n"
            "compute vbsum wall reduce sum c_c[1]\nthermo_style custom step c_vbsum\n"
            "thermo_modify format float %.17g\nthermo 4\n")
    run_deck(VB + move + "dump x all custom 4 dump.x id type x y z\ndump_modify x sort id format float %.17g\n"
             "run 12\nundump x\nrerun dump.x dump x y\n", tmp_path / "rerun")
    rerun = read_thermo((tmp_path / "rerun" / "log.lammps").read_text())[-1]
    assert list(rerun["Step"]) == [0, 4, 8, 12]
    assert len(np.unique(rerun["c_vbsum"])) == 4  # the walls moved between every two snapshots
    for k, step in enumerate((8, 12)):
        d = tmp_path / f"fresh{step}"
        run_deck(VB + f"read_dump ../rerun/dump.x {step} x y\n"
                 "compute vbsum wall reduce sum c_c[1]\nthermo_style custom step c_vbsum\n"
                 "thermo_modify format float %.17g\nrun 0\n", d)
        fresh = read_thermo((d / "log.lammps").read_text())[-1]["c_vbsum"][0]
        assert rerun["c_vbsum"][2 + k] == pytest.approx(fresh, rel=1e-12), step



GHOST_DECK = """units si
dimension 2
boundary p p p
atom_style atomic
lattice sq 0.01 origin 0.5 0.5 0.0
region box block 0 10 0 10 -0.5 0.5
create_box 1 box
create_atoms 1 box
mass * 0.1
group fluid type 1
variable vx atom 0.2*(random(0,1,123)-0.5)
variable vy atom 0.2*(random(0,1,321)-0.5)
velocity fluid set v_vx v_vy 0
pair_style vcsph 0.012
pair_coeff * *
neighbor 0.01 bin
neigh_modify every 1 delay 0 check yes
fix sph fluid vcsph tol 0.01
timestep 0.0005
compute c fluid coord/atom cutoff 0.01414
compute cs fluid reduce sum c_c
variable cs equal c_cs
thermo_style custom step c_cs
"""


@pytest.mark.parametrize("np_", [1, 2])
@pytest.mark.parametrize("how", ["thermo", "fix print"])
def test_output_after_a_step_sees_the_ghosts_at_the_new_positions(tmp_path, np_, how):
    # fix vcsph moves the atoms in final_integrate, after the step's forward comm: a compute
    # that pairs atoms by position in the output of that step (coord/atom: neighbours within
    # 0.01414, just under the diagonal sqrt(2) l of a lattice shaken by random velocities;
    # fully periodic, so the ghosts are periodic images or the other rank's atoms) must see
    # the ghosts at the new positions too. The reference is `run 5` + `run 0`, whose setup
    # refreshes the ghosts at the same positions (a fixed dt: the same trajectory). Counts of
    # the same doubles agree exactly; the build before this test counted 600 against 602 at
    # step 5 on 1 rank, 612 against 608 on 2 (the random velocities differ with the rank
    # count). "fix print": the only observer at step 5 is an end_of_step fix (thermo at 0
    # and 10 only; fix print also prints at the setup)
    obs = "thermo 5\n" if how == "thermo" else (
        "thermo 100\nfix p all print 5 \"$(step) ${cs}\" file p.txt screen no\n")
    d = tmp_path / f"a{np_}"
    _, log, _ = run_deck(GHOST_DECK + obs + "run 10\n", d, np=np_)
    if how == "thermo":
        t = read_thermo(log)[0]
        seen = float(t["c_cs"][t["Step"] == 5][0])
    else:
        rows = [l.split() for l in (d / "p.txt").read_text().splitlines()[1:]]
        seen = next(float(c) for st, c in rows if st == "5")
    ref = tmp_path / f"r{np_}"
    _, log2, _ = run_deck(GHOST_DECK + "thermo 100\nrun 5\nrun 0\n", ref, np=np_)
    t = read_thermo(log2)[-1]
    assert t["Step"][0] == 5
    want = float(t["c_cs"][0])
    print(f"{how}, {np_} ranks: {seen} at step 5, {want} after run 0")
    assert seen == want


def test_commands_that_initialise_outside_a_run_leave_the_fix_alone(tmp_path):
    # write_data (like write_restart, balance, ...) calls LAMMPS's init outside a run: a deck that
    # wrote its walls before creating the fluid stopped with "fluid group fluid has no atoms"
    # (code review). The run after it must be the one of a deck without the write_data
    head = BASE.format(style="atomic").replace("create_atoms 1 region fl\n", "")
    tail = ("create_atoms 1 region fl\ngroup fluid type 1\ntimestep 1e-4\n"
            "thermo_style custom step ke f_sph[2] f_sph[3]\nthermo_modify format float %.17g\nrun 5\n")
    fix = "pair_style vcsph 0.012\npair_coeff * *\nfix sph fluid vcsph boundary wall\n"
    _, log_w, _ = run_deck(head + fix + "write_data walls.data\nwrite_restart walls.rst\n" + tail, tmp_path / "w")
    _, log_p, _ = run_deck(head + fix + tail, tmp_path / "p")
    a, b = read_thermo(log_w)[-1], read_thermo(log_p)[-1]
    assert (tmp_path / "w" / "walls.data").exists() and (tmp_path / "w" / "walls.rst").exists()
    for c in ("KinEng", "f_sph[2]", "f_sph[3]"):
        assert np.array_equal(a[c], b[c]), c
    assert b["f_sph[2]"][-1] > 0  # the fluid is there and compressed


def test_a_restart_written_outside_a_run_carries_the_volumes_of_atoms_that_joined_the_fluid(tmp_path):
    # fluid atoms created after the fix and added to its group, then write_restart before any
    # run: the file held V_ref = 0 for them once init stopped giving volumes outside a run, and a
    # deck reading it (no lattice: read_restart restores none) stopped with "fluid particles
    # without a volume" (diff review). It must hold l^d = 1e-4 for each of the 100 atoms
    head = BASE.format(style="atomic").replace("create_atoms 1 region fl\n", "")
    run_deck(head + "pair_style vcsph 0.012\npair_coeff * *\nfix sph fluid vcsph boundary wall\n"
             "create_atoms 1 region fl\ngroup fluid type 1\nwrite_restart r.rst\n", tmp_path / "w")
    _, log, _ = run_deck("read_restart ../w/r.rst\nfix sph fluid vcsph boundary wall\ntimestep 1e-4\n"
                         "thermo_style custom step f_sph[5]\nthermo_modify format float %.17g\nrun 2\n",
                         tmp_path / "r")
    assert read_thermo(log)[-1]["f_sph[5]"][-1] == pytest.approx(100 * 1e-4, rel=1e-12)


def test_read_dump_reads_gzipped_dumps_and_dump_time(tmp_path):
    # LAMMPS writes a .gz dump compressed and puts ITEM: UNITS / ITEM: TIME before each frame's
    # TIMESTEP with dump_modify units/time yes; read_dump failed on the first (a decode error)
    # and must give the same frame for all three, with the time as LAMMPS printed it (step dt)
    deck = ("units si\natom_style atomic\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
            "create_atoms 1 random 300 4321 NULL\nmass 1 1\npair_style zero 0.1\npair_coeff * *\n"
            "velocity all create 1e20 99\ntimestep 0.01\n"
            "dump d all custom 2 dump.txt id type x y z vx\ndump g all custom 2 dump.txt.gz id type x y z vx\n"
            "dump t all custom 2 dump.time id type x y z vx\ndump_modify t time yes units yes\nrun 4\n")
    run_deck(deck, tmp_path)
    for k in (0, 1, -1):
        plain = read_dump(tmp_path / "dump.txt", k)
        assert plain["_step"] == (0, 2, 4)[k] and len(plain["x"]) == 300 and np.ptp(plain["vx"]) > 0
        for other in ("dump.txt.gz", "dump.time"):
            f = read_dump(tmp_path / other, k)
            assert f["_step"] == plain["_step"] and all(np.array_equal(f[c], plain[c]) for c in ("id", "x", "vx"))
        assert read_dump(tmp_path / "dump.time", k)["_time"] == pytest.approx(0.01 * plain["_step"], rel=1e-15)
        assert "_time" not in plain
    # a .gz dump cut short (a run still writing, or a crash): its whole frames read as a plain
    # dump's do, the cut one is a ValueError (it raised EOFError from gzip); a damaged stream too
    gz = (tmp_path / "dump.txt.gz").read_bytes()
    (tmp_path / "cut.gz").write_bytes(gz[:-40])  # the trailer and the last atom lines
    first = read_dump(tmp_path / "cut.gz", 0)
    assert first["_step"] == 0 and np.array_equal(first["x"], read_dump(tmp_path / "dump.txt", 0)["x"])
    with pytest.raises(ValueError, match="cut short|no frame|not a custom dump frame"):
        read_dump(tmp_path / "cut.gz", 2)
    (tmp_path / "bad.gz").write_bytes(gz[:10] + b"\xff" * 40)
    with pytest.raises(ValueError, match="is not a readable gzip file"):
        read_dump(tmp_path / "bad.gz")


def test_effective_pressure_column_follows_atoms_deleted_between_runs(tmp_path):
    # column 6 of compute vcsph/atom, p G / varphi^2, reads G, scratch of the last force
    # computation kept by local index: after delete_atoms between runs (which moves the last
    # atoms into the freed slots) each moved atom showed another atom's G (a review: 144 of 828
    # atoms). Surviving atoms must keep their value bit for bit; every column 1-5 too. A second
    # compute reads after the deletion: LAMMPS serves a compute already invoked at this step
    # from its cache, indexed as before the deletion, whatever the style
    deck = scenes.hydrostatic(dim=2, l=0.01, W=0.1, H=0.1, nsteps=40, thermo=20).replace(
        "\nrun ", "\ncompute c fluid vcsph/atom\ncompute d fluid vcsph/atom\nrun ", 1) + (
        "write_dump fluid custom before.dump id c_c[1] c_c[2] c_c[3] c_c[4] c_c[5] c_c[6] modify format float %.17g\n"
        "region del block INF 0.03 INF INF INF INF units box\ndelete_atoms region del compress no\n"
        "write_dump fluid custom after.dump id c_d[1] c_d[2] c_d[3] c_d[4] c_d[5] c_d[6] modify format float %.17g\n")
    run_deck(deck, tmp_path)
    before, after = read_dump(tmp_path / "before.dump"), read_dump(tmp_path / "after.dump")
    assert len(after["id"]) < len(before["id"]) and np.ptp(before["c_c[6]"]) > 0
    row = {int(i): k for k, i in enumerate(before["id"])}
    idx = np.array([row[int(i)] for i in after["id"]])
    for c in range(1, 7):
        assert np.array_equal(after[f"c_d[{c}]"], before[f"c_c[{c}]"][idx]), f"column {c}"
