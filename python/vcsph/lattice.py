"""Independent NumPy versions of the kernels and lattice sums (ALGORITHM.md 1, 4, 6).

They share no code with the C++ styles, so tests can check the plugin against them,
and the scene builders use them to place fluid at the wall's rest standoff.
"""
import math
import numbers

import numpy as np


def _as_real(v):
    """v as a finite float: a Python or NumPy number or a 0-d numeric array (not a bool);
    None for anything else (a string, None, an array, NaN)."""
    if isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "iuf":
        v = v.item()
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def kernel(kind, dim, h):
    """Return (W, dWdr) as NumPy functions of r for support 2h."""
    # a dim of 4 got the 3D constant, h as a string a TypeError from the division (review)
    if dim not in (2, 3):
        raise ValueError(f"kernel: dim must be 2 or 3, got {dim!r}")
    if not (_as_real(h) or 0) > 0:
        raise ValueError(f"kernel: h must be a finite number > 0, got {h!r}")
    h = _as_real(h)
    q_of = lambda r: np.asarray(r, dtype=float) / h
    if kind == "cubic":
        s = 1.0 / (math.pi * h**3) if dim == 3 else 10.0 / (7.0 * math.pi * h**2)

        def W(r):
            q = q_of(r)
            return s * np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3,
                                np.where(q < 2, 0.25 * np.clip(2 - q, 0, None) ** 3, 0.0))

        def dW(r):
            q = q_of(r)
            return s / h * np.where(q < 1, -3 * q + 2.25 * q**2,
                                    np.where(q < 2, -0.75 * np.clip(2 - q, 0, None) ** 2, 0.0))
    elif kind == "wendland":
        s = 21.0 / (16.0 * math.pi * h**3) if dim == 3 else 7.0 / (4.0 * math.pi * h**2)

        def W(r):
            q = q_of(r)
            t = np.clip(1 - 0.5 * q, 0, None)
            return s * t**4 * (2 * q + 1)

        def dW(r):
            q = q_of(r)
            t = np.clip(1 - 0.5 * q, 0, None)
            return -5.0 * s / h * q * t**3
    else:
        raise ValueError(f"unknown kernel {kind!r}; use 'wendland' or 'cubic'")
    return W, dW


def lattice_points(dim, l, reach):
    n = int(math.ceil(reach / l))
    ax = np.arange(-n, n + 1) * l
    grids = np.meshgrid(*([ax] * dim), indexing="ij")
    pts = np.stack([g.ravel() for g in grids], axis=1)
    r = np.linalg.norm(pts, axis=1)
    return pts[(r > 0) & (r < reach)]


def lattice_sums(kind, dim, h, V, kgrid=None, omega=1.0):
    """S, sigma_lat, lambda_max and deltahat at volume V (ALGORITHM.md 4)."""
    W, dW = kernel(kind, dim, h)
    if not (h > 0 and V > 0):
        raise ValueError(f"lattice_sums: h and V must be > 0, got h={h}, V={V}")
    l = V ** (1.0 / dim)
    if h / l > 8:    # (4h/l)^d lattice points: beyond any usable resolution (fix vcsph stops at 4)
        raise ValueError(f"lattice_sums: h/l = {h / l:.4g} > 8")
    pts = lattice_points(dim, l, 2 * h)
    r = np.linalg.norm(pts, axis=1)
    g = (-dW(r) / r)[:, None] * pts          # gradW_0j = dW/dr (x_0 - x_j)/r
    S = float(np.sum(dW(r) ** 2))
    sigma = float(V * (W(0.0) + np.sum(W(r))))
    kgrid = kgrid or (41 if dim == 2 else 17)
    ks = np.linspace(-math.pi / l, math.pi / l, kgrid)
    K = np.stack([k.ravel() for k in np.meshgrid(*([ks] * dim), indexing="ij")], axis=1)
    gk = np.sin(K @ pts.T) @ g                # (nk, dim)
    lam = float(np.max(np.sum(gk**2, axis=1)))
    dhat = min(1.0 / (2 * V * V * S), omega / (V * V * lam))
    return dict(S=S, sigma_lat=sigma, lambda_max=lam, deltahat=dhat, neighbors=len(pts))


def wall_standoff(kind, dim, h, l, layers, lw=None):
    """Extra gap between a flat wall of `layers` rows with V_b = 1/sum_k W_bk and a fluid
    half-space, at which the first fluid row is at rest (varphi = sigma_lat). ALGORITHM.md 6:
    builders place the fluid there. The gap is beyond (l + lw)/2 from the wall's face row,
    one spacing when the walls have the fluid's spacing l (lw <= l, default l)."""
    W, _ = kernel(kind, dim, h)
    lw = l if lw is None else lw
    # layers = 0 returned 0.0, the standoff of no wall (review); the CLI refuses it too
    if not (isinstance(layers, numbers.Integral) and not isinstance(layers, bool) and layers >= 1):
        raise ValueError(f"wall_standoff: layers (the wall's rows) must be an integer >= 1, got {layers!r}")
    if not all((_as_real(v) or 0) > 0 for v in (l, lw)):
        raise ValueError(f"wall_standoff: l and lw must be finite numbers > 0, got l={l!r}, lw={lw!r}")
    l, lw = _as_real(l), _as_real(lw)
    # walls coarser than the fluid leave the first row under-dense at gap 0, and how much then
    # depends on where each fluid atom sits over the wall lattice (a review's floor at 1.5 l:
    # 3.8 % under on average, the aligned sum here said 5.1 %), which one row sum cannot give
    if not lw <= l * (1 + 1e-12):
        raise ValueError(f"wall_standoff: walls coarser than the fluid (lw = {lw / l:.4g} l) are not "
                         "supported: give them at most the fluid's spacing")
    V = l**dim
    n = int(math.ceil(2 * h / l)) + 1
    nw = int(math.ceil(2 * h / lw)) + 1

    # in-plane offsets of one row (a line in 2D, a plane in 3D) of spacing a
    def plane_of(a, m):
        lat = np.arange(-m, m + 1) * a
        return (np.stack(np.meshgrid(lat, lat, indexing="ij"), -1).reshape(-1, 2) if dim == 3
                else lat[:, None])

    plane, wplane = plane_of(l, n), plane_of(lw, nw)

    def row_sum(dy, pl=plane):
        rr = np.sqrt(np.sum(pl**2, axis=1) + dy * dy)
        return float(np.sum(W(rr)))

    # wall rows at y = -(k + 1/2) lw; V_b of each row from the wall alone
    wy = [-(k + 0.5) * lw for k in range(layers)]
    Vb = [1.0 / sum(row_sum(a - b, wplane) for b in wy) for a in wy]
    sig = lattice_sums(kind, dim, h, V)["sigma_lat"]

    def err(gap):
        fy = [0.5 * l + gap + k * l for k in range(n + 2)]
        phi = sum(V * row_sum(fy[0] - b) for b in fy)
        phi += sum(Vb[k] * row_sum(fy[0] - wy[k], wplane) for k in range(layers))
        return phi / sig - 1.0

    lo, hi = 0.0, 0.5 * l
    if err(lo) <= 0:
        return 0.0
    # the gap grows with h/l (0.53 l at h/l = 3 in 2D): widen the bracket until it holds the root
    while err(hi) > 0:
        if hi > 4.0 * l:
            raise ValueError(f"wall_standoff: no standoff below 4 l for h/l = {h / l:.3g}")
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if err(mid) > 0 else (lo, mid)
    return hi


def shear_viscosity_factor(form, kind, dim, h, l):
    """Effective over nominal shear viscosity of the SPH viscosity forms of ALGORITHM.md 5 on
    a lattice of spacing l (support 2h): the ratio of the lattice sum to its continuum value
    for a shear flow u_x(y), from a Taylor expansion of u about the particle (the first-order
    term cancels by symmetry). 1 in the continuum limit; tests/test_viscosity.py checks the
    decay of a shear wave against nu k^2 times this factor.
      standard:  (d + 2) sum_j V dx^2 dy^2 (-dW/dr) / (r (r^2 + 0.01 h^2))
      laplacian: 1/2 sum_j V dy^2 lapW(r) / varphi^2,  lapW = 45/(pi R^6) (R - r) in 3D,
                 40/(pi R^5) (R - r) in 2D, R = 2h; varphi = V sum_j W (self included)"""
    W, dW = kernel(kind, dim, h)
    V = l**dim
    pts = lattice_points(dim, l, 2 * h)
    r = np.linalg.norm(pts, axis=1)
    dx, dy = pts[:, 0], pts[:, 1]
    if form == "standard":
        return float((dim + 2) * np.sum(V * dx**2 * dy**2 * (-dW(r)) / (r * (r**2 + 0.01 * h * h))))
    if form == "laplacian":
        R = 2 * h
        c = 45.0 / (math.pi * R**6) if dim == 3 else 40.0 / (math.pi * R**5)
        varphi = V * (W(0.0) + np.sum(W(r)))
        return float(0.5 * np.sum(V * dy**2 * c * (R - r)) / varphi**2)
    raise ValueError(form)


def main(argv=None):
    """`python -m vcsph.lattice standoff KERNEL DIM H L [LAYERS] [--wall-spacing LW]`: the rest standoff of
    wall_standoff for a deck written by hand, as a LAMMPS variable line (fix vcsph's start
    warning and doc/fix_vcsph.rst "Setting up a scene" point here)."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m vcsph.lattice",
                                 description="Lattice facts for decks written by hand.")
    sub = ap.add_subparsers(dest="what", required=True)
    st = sub.add_parser("standoff", help="gap beyond (l + LW)/2, one spacing for LW = l, between a flat wall of boundary "
                                         "particles and the fluid's first row at rest (ALGORITHM.md 6)")
    st.add_argument("kernel", choices=("wendland", "cubic"))
    st.add_argument("dim", type=int, choices=(2, 3))
    st.add_argument("h", type=float, help="smoothing length (support 2h)")
    st.add_argument("l", type=float, help="spacing of the fluid (and of the walls)")
    st.add_argument("layers", type=int, nargs="?", help="wall rows (default ceil(2h/LW))")
    st.add_argument("--wall-spacing", type=float, metavar="LW", dest="lw",
                    help="spacing of the wall particles when it is not l")
    a = ap.parse_args(argv)
    lw = a.l if a.lw is None else a.lw
    if not all(x > 0 and math.isfinite(x) for x in (a.h, a.l, lw)):
        ap.error("h, l and LW must be positive and finite")
    if not 0.7 <= a.h / a.l <= 4.0:  # fix vcsph's band (ALGORITHM.md 1); below 0.5 the sums vanish
        ap.error(f"h/l = {a.h / a.l:.4g} is outside fix vcsph's [0.7, 4]")
    # walls finer than h/16 cost (32 h/LW)^(d-1) terms per row and are not boundary particles
    # any more but a surface
    if lw > a.l:
        ap.error(f"LW = {lw:.4g} is coarser than the fluid's l = {a.l:.4g}: give walls at most the "
                 "fluid's spacing (the standoff of coarser walls depends on where each atom sits "
                 "over the wall lattice)")
    if a.h / lw > 16.0:
        ap.error(f"h/LW = {a.h / lw:.4g} is above 16")
    layers = a.layers if a.layers is not None else int(math.ceil(2 * a.h / lw - 1e-9))
    if layers < 1:
        ap.error("layers must be >= 1")
    try:
        gap = wall_standoff(a.kernel, a.dim, a.h, a.l, layers, lw)
    except ValueError as e:
        raise SystemExit(f"python -m vcsph.lattice: {e}")
    walls = f"{layers} wall layer{'s' if layers > 1 else ''}"
    if lw != a.l:
        walls += f" of spacing {lw / a.l:.4g} l (the first fluid row (l + LW)/2 + gap from their face row)"
    print(f"variable gap equal {gap:.9g}    # {gap / a.l:.4f} l: {a.kernel} {a.dim}D, "
          f"h = {a.h / a.l:.4g} l, {walls}; inset the fluid by it from each wall")


if __name__ == "__main__":
    main()
