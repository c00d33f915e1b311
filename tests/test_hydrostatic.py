"""Hydrostatic column (ALGORITHM.md 7, 10): p = rho g (H - y) after settling, in 2D and 3D."""
import numpy as np
import pytest

from conftest import run_deck, with_pressure_average
from vcsph import scenes
from vcsph.analysis import read_dump, read_thermo
from vcsph.lattice import kernel, lattice_points, lattice_sums

CASES = {
    # 2D: 20 x 40 particles, 1 s (about 4 sloshing periods 2W/sqrt(gH))
    2: dict(dim=2, l=0.01, W=0.2, H=0.4, dt=1e-3, nsteps=1000),
    # 3D: 10 x 10 x 15 particles, 0.6 s
    3: dict(dim=3, l=0.02, W=0.2, H=0.3, D=0.2, dt=1e-3, nsteps=600),
}


def lattice_slope_factor(kind, dim, hl=1.2):
    """Pressure slope that balances gravity on a lattice: sigma_lat^2 / G, with
    G = -sum_j V y_j dW/dy (the SPH gradient of a linear field). Cubic 2D: 1.009 (the
    reference's 1.1 %), Wendland 2D: 1.075 -- a lattice bias of the pressure, not of the flow."""
    W, dW = kernel(kind, dim, hl)
    pts = lattice_points(dim, 1.0, 2 * hl)
    r = np.linalg.norm(pts, axis=1)
    G = np.sum(pts[:, 1] ** 2 * dW(r) * -1.0 / r)
    return lattice_sums(kind, dim, hl, 1.0, kgrid=5)["sigma_lat"] ** 2 / G


@pytest.mark.parametrize("dim,kind", [(2, "cubic"), (2, "wendland"), (3, "wendland"), (3, "cubic")])
def test_hydrostatic_column(workdir, dim, kind):
    c = CASES[dim]
    deck = with_pressure_average(scenes.hydrostatic(**c, kernel=kind, dump=c["nsteps"], thermo=50), c["nsteps"])
    _, log, _ = run_deck(deck, workdir)
    th = read_thermo(log)[-1]
    fr = read_dump(next(workdir.glob("dump.*")))
    av = read_dump(workdir / "pav.txt")
    assert np.array_equal(av["id"], fr["id"][fr["type"] == 1])
    fl = fr["type"] == 1
    up = "y" if dim == 2 else "z"
    l, rho, g = c["l"], 1000.0, 9.81
    pos, p, q = fr[up][fl], av["f_pav[1]"], av["f_pav[2]"]
    top = pos.max()
    # bulk: 3 spacings from every wall and from the free surface (the kernel's reach is 2.4 l)
    bulk = (pos > 3 * l) & (pos < top - 3 * l) & (fr["x"][fl] > 3 * l) & (fr["x"][fl] < c["W"] - 3 * l)
    if dim == 3:
        bulk &= (fr["y"][fl] > 3 * l) & (fr["y"][fl] < c["D"] - 3 * l)
    assert bulk.sum() > 30
    b, a = np.polyfit(pos[bulk], p[bulk], 1)
    bq = np.polyfit(pos[bulk], q[bulk], 1)[0]
    # time-averaged pressure (last 400 steps). Raw p: slope rho g times the lattice factor
    # (1.009 cubic 2D, 1.075 Wendland 2D, 1.051 Wendland 3D); p G / varphi^2 (column 6, the
    # pressure the force applies): rho g. Measured 2D (cubic / Wendland): raw -1.5 % / -1.1 %,
    # column 6 -0.9 % / -1.7 %; the reference implementation reached 1.1 % (ALGORITHM.md 10):
    # 3 % in 2D. The 3D column is 10 x 10 x 15 particles, a third of them within 3 l of a
    # wall: measured +1.8 % / +1.5 % (Wendland), +3.1 % / +3.9 % (cubic), 6 % allowed; before
    # the delta table was anchored at l^d (a change of its interpolation by ~1e-5 in sigma_lat)
    # the same runs read -4.1 / -4.4 % and +4.6 / +5.5 %: at this coarse resolution the settled
    # 3D state moves by several %, which bounds what a 3D test this size can resolve (the 2D
    # columns stay within 1.7 %).
    tol = 0.03 if dim == 2 else 0.06
    print(f"{dim}D {kind}: raw slope {-b / (rho * g * lattice_slope_factor(kind, dim)) - 1:+.2%}, "
          f"column 6 {-bq / (rho * g) - 1:+.2%}, KE end/peak {th['KinEng'][-1] / th['KinEng'].max():.2f}")
    assert -b == pytest.approx(rho * g * lattice_slope_factor(kind, dim), rel=tol)
    assert -bq == pytest.approx(rho * g, rel=tol)
    # the two slopes of one state differ by the lattice factor: the settling's bias cancels in
    # the ratio, which tells raw p from column 6 where tol above does not (cubic 2D 1.009, 3D
    # 1.020 and 1.051 lie within tol of 1; test audit). Measured 0.3-0.6 % off; 1.5 % allowed
    assert b / bq == pytest.approx(lattice_slope_factor(kind, dim), rel=0.015)
    # zero of the fitted pressure: the fill height from the volume, within one spacing
    # (free-surface rows carry no pressure: the fitted zero sits up to ~1.4 rows low)
    width = c["W"] * (c.get("D", 1.0) if dim == 3 else 1.0)
    H_vol = th["f_sph[5]"][-1] / width
    assert -a / b == pytest.approx(H_vol, abs=1.5 * l)
    # density error below the tolerance on average over the last half of the run
    half = th["Step"] >= c["nsteps"] / 2
    assert th["f_sph[2]"][half].mean() < 0.01
    # PCISPH converges in few iterations (reference: 3.0 per step)
    assert th["f_sph[6]"][-1] < 4.0
    # velocities decay: the settling energy is damped (measured e-folding time ~0.8 s in 2D,
    # so after 1 s (2D) / 0.6 s (3D) KE is ~30 % / ~60 % of its peak; bounds leave 10 % margin)
    assert th["KinEng"][-1] < (0.35 if dim == 2 else 0.65) * th["KinEng"].max()
    v = np.sqrt(fr["vx"][fl] ** 2 + fr["vy"][fl] ** 2 + fr["vz"][fl] ** 2)
    # residual jitter of a 3-iteration PCISPH: rms speed ~2.5 % of sqrt(g H) measured in 2D.
    # The 3D column is still in its slow settling mode at 0.6 s (rms ~7 %): checked by KE only.
    if dim == 2:
        assert np.sqrt(np.mean(v**2)) < 0.04 * np.sqrt(g * c["H"])
