"""Kernels and the delta(V) table (ALGORITHM.md 1 and 4) against independent NumPy sums."""

import numpy as np
import pytest

from vcsph.lattice import lattice_sums


@pytest.mark.parametrize("kind", ["wendland", "cubic"])
@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_normalisation_and_gradient(probe, kind, dim):
    integral, fd_err, moment, dw_max, eval_err = map(float, probe("kernel", kind, dim, 0.7).split())
    # midpoint quadrature with 2e5 shells: error ~1e-10, so 1e-8 catches a wrong sigma
    assert abs(integral - 1.0) < 1e-8
    # central difference with step 1e-6 h: truncation ~1e-12, round-off ~1e-10 (relative to W(0)/h)
    assert fd_err < 1e-6
    # the gradient's first moment, -(1/d) int r W'(r) dV = int W dV = 1 (integration by parts;
    # the same quadrature, 1e-8): a dW/dr of the wrong scale or sign fails it, as it would
    # fail the pressure force's consistency
    assert abs(moment - 1.0) < 1e-8
    # gradient symmetry: gradW_ij = W'(r) x_ij / r is radial and odd in x_ij (so -gradW_ji; the
    # pressure force's antisymmetry is tests/test_momentum.py), pointing from j to i only if
    # W' <= 0 everywhere (a monotone kernel: no attraction between particles under pressure)
    assert dw_max <= 0.0
    # eval(), which the density and force passes call, is W and dW/dr: the same polynomials,
    # factored differently, so round-off (measured <= 4e-16 of W(0); a few ulps allowed)
    assert eval_err < 1e-14


@pytest.mark.parametrize("kind,dim", [("wendland", 2), ("cubic", 2), ("wendland", 3), ("cubic", 3)])
@pytest.mark.parametrize("hl", [0.9, 1.2, 1.5])
@pytest.mark.parametrize("default_grid", [True, False])
def test_lattice_sums_match_independent(probe, kind, dim, hl, default_grid):
    # the defaults, and even grids (no k = 0 row) of other sizes
    kg = (41 if dim == 2 else 17) if default_grid else (16 if dim == 2 else 8)
    S, sig, lam, dh, nb = map(float, probe("sums", kind, dim, hl, 1.0, kg).split())
    ref = lattice_sums(kind, dim, hl, 1.0, kgrid=kg)
    # same sums in another language and order: agreement to 1e-10 is round-off. The C++ takes
    # lambda_max over the grid's symmetry wedge and half the neighbours, the reference over
    # the whole grid and every neighbour, so this also checks that reduction
    for a, b in [(S, ref["S"]), (sig, ref["sigma_lat"]), (lam, ref["lambda_max"]), (dh, ref["deltahat"])]:
        assert a == pytest.approx(b, rel=1e-10)
    assert int(nb) == ref["neighbors"]


def test_neighbour_counts_and_published_values():
    # ALGORITHM.md 1: cubic spline, self excluded, 3D 26/32/56/80 and 2D 8/12/20/20 at h/l 1.0..1.3
    for hl, n3, n2 in [(1.0, 26, 8), (1.1, 32, 12), (1.2, 56, 20), (1.3, 80, 20)]:
        assert lattice_sums("cubic", 3, hl, 1.0, kgrid=3)["neighbors"] == n3
        assert lattice_sums("cubic", 2, hl, 1.0, kgrid=3)["neighbors"] == n2
    # ALGORITHM.md 3: Wendland C2 in 2D gives sigma_lat = 1.018 at h/l = 1.2
    assert lattice_sums("wendland", 2, 1.2, 1.0)["sigma_lat"] == pytest.approx(1.018, abs=5e-4)
    # ALGORITHM.md 1: cubic lattice sum 1.012 / 1.04 / 1.19 at h/l 0.85 / 0.80 / 0.70 in 3D
    for hl, s in [(0.85, 1.012), (0.80, 1.04), (0.70, 1.19)]:
        # (the spec prints 2-3 digits; 0.006 is half a unit of its last digit at 1.19, and the
        # sum moves by 0.02 or more between the three h/l)
        assert lattice_sums("cubic", 3, hl, 1.0, kgrid=3)["sigma_lat"] == pytest.approx(s, abs=0.006)


def test_capped_factor_takes_over_where_bare_pcisph_diverges():
    # ALGORITHM.md 4: the bare factor over-corrects once lambda_max/S > 4, beyond h/l ~ 1.55
    # (2D) and ~ 1.21 (3D), cubic spline. Find the crossing on a 0.01 grid.
    def crossing(dim, lo, hi):
        for hl in np.arange(lo, hi, 0.01):
            s = lattice_sums("cubic", dim, hl, 1.0)
            if s["lambda_max"] / s["S"] > 4.0:
                return hl
        return None

    # the spec gives the crossings as "~1.55" and "~1.21": 0.05 is that "~" (the grid is 0.01)
    assert crossing(2, 1.3, 1.8) == pytest.approx(1.55, abs=0.05)
    assert crossing(3, 1.0, 1.5) == pytest.approx(1.21, abs=0.05)
    # and beyond it the table's deltahat is the capped one, below 1/(2 V^2 S)
    s = lattice_sums("cubic", 3, 1.3, 1.0)
    assert s["deltahat"] < 0.99 / (2 * s["S"])


def _table(probe, kind, dim, h, vmin, vmax, samples, kg):
    rows = [l.split() for l in probe("table", kind, dim, h, vmin, vmax, samples, kg).splitlines()]
    nodes = np.array([[float(x) for x in r[1:]] for r in rows if r[0] == "N"])
    mids = np.array([[float(x) for x in r[1:]] for r in rows if r[0] == "M"])
    return nodes, mids


# ALGORITHM.md 4 quotes 0.17 % (3D, 8 samples per doubling) and 0.35 % (2D); those are the cubic
# spline's figures (we measure 0.18 % and 0.36 % over this range: bounds +10 %). At the default
# sampling, 16 per doubling, the worst of deltahat, sigma_lat and S at the midpoints measures
# 1.35e-3 / 1.76e-3 (Wendland / cubic, 2D) and 4.6e-4 / 4.4e-4 (3D): bounds 1.3 times that. The
# sums have kinks where neighbours enter the support, so the error does not fall as 1/samples^2,
# but 8 samples measure 2-5 times more (3.6e-3 to 4.8e-3 in 2D, 1.6e-3 to 2.4e-3 in 3D), which
# these bounds reject.
@pytest.mark.parametrize("kind,dim,samples,bound", [
    ("wendland", 2, 16, 0.0018), ("cubic", 2, 16, 0.0023),
    ("wendland", 3, 16, 0.0006), ("cubic", 3, 16, 0.0006),
    ("cubic", 3, 8, 0.0019), ("cubic", 2, 8, 0.0038)])
def test_table_nodes_and_interpolation_error(probe, kind, dim, samples, bound):
    # h fixed, V over a factor 4 (h/l from ~0.95 to ~1.5): the range a volume schedule spans
    h, kg = 1.2, (41 if dim == 2 else 17)
    nodes, mids = _table(probe, kind, dim, h, 0.5, 2.0, samples, kg)
    # a factor 4 in V is two doublings: 2 samples + 1 nodes, a midpoint between each two
    assert len(nodes) >= 2 * samples + 1 and len(mids) == len(nodes) - 1, (len(nodes), len(mids))
    for V, dh, sig, S in nodes:  # nodes reproduce the lattice sums (log/exp round trip only)
        ref = lattice_sums(kind, dim, h, V, kgrid=kg)
        assert dh == pytest.approx(ref["deltahat"], rel=1e-12)
        assert sig == pytest.approx(ref["sigma_lat"], rel=1e-12)
        assert S == pytest.approx(ref["S"], rel=1e-12)
    # midpoints (worst place for linear interpolation in log-log)
    worst = 0.0
    for V, dh, sig, S in mids:
        ref = lattice_sums(kind, dim, h, V, kgrid=kg)
        errs = [abs(dh / ref["deltahat"] - 1)]
        if samples == 16:  # the spec's 8-per-doubling figures are for deltahat alone
            errs += [abs(sig / ref["sigma_lat"] - 1), abs(S / ref["S"] - 1)]
        worst = max([worst] + errs)
    assert worst < bound


@pytest.mark.parametrize("kind,dim,h,va,L", [
    ("wendland", 2, 0.006, 2.5e-5, 100.0), ("wendland", 2, 0.006, 2.5e-5, 3.0),
    ("cubic", 3, 0.012, 1e-6, 0.01), ("wendland", 3, 0.012, 1e-6, 7.3)])
def test_table_anchored_at_the_scene_volume_is_unit_free(probe, kind, dim, h, va, L):
    # DeltaTable's nodes lie on ln(V / V_a) = k ln2/16, V_a the fix's l^d (ALGORITHM.md 4):
    # V_a is looked up as its exact lattice sums (log/exp round trip, a few ulp); a table built
    # over a wider range (extension, vrange) interpolates every V bit for bit as the narrow one;
    # and the same scene in other length units (h, V, V_a scaled by L, L^d) gives the same
    # sigma_lat and deltahat / L^2 (deltahat ~ 1/(V^2 S) ~ length^2) to round-off (measured
    # 3e-15 to 6e-15). A grid anchored at V = 1 in each unit system differs by up to its
    # interpolation error (measured 4e-4 to 1.2e-3): the check can tell the two apart.
    e_dh, e_sl, wide, scaled, unit1 = map(float, probe("anchor", kind, dim, h, va, L).split())
    assert e_dh < 1e-14 and e_sl < 1e-14
    assert wide == 0.0
    assert scaled < 1e-13
    assert unit1 > 1e-4


@pytest.mark.parametrize("kind,dim,h,va,nparts", [("wendland", 2, 0.006, 2.5e-5, 2), ("cubic", 2, 0.006, 2.5e-5, 7),
                                                  ("wendland", 3, 0.012, 1e-6, 3), ("wendland", 2, 0.006, 2.5e-5, 80)])
def test_table_shared_between_ranks_is_the_single_build(probe, kind, dim, h, va, nparts):
    # fix vcsph builds the delta table in shares, sample i on rank i % nprocs, the others 0, and
    # sums the shares over the ranks (ensure_table): x + 0 = x, so every rank gets the one-rank
    # table bit for bit, which the rank-count independence of the runs needs. 57 samples over
    # V_a [0.3, 3]: each of 7 shares holds 8 or 9; 80 shares leave 23 ranks without a sample.
    # Each share is built into one object after a wider table (as an extension rebuilds in
    # place), so a share that kept the wider table's values where it builds none fails
    diff, n = probe("parts", kind, dim, h, va, nparts).split()
    assert int(n) == 57 and float(diff) == 0.0


@pytest.mark.parametrize("dim,n,seed,far", [(2, 3000, 1, 0), (3, 4000, 2, 0), (3, 3000, 3, 1e6),
                                            (2, 2000, 4, 1e9), (3, 50, 5, 0), (3, 3000, 6, 1e300)])
def test_fluid_rows_hold_exactly_the_pairs_within_the_cutoff(probe, dim, n, seed, far):
    # vcsph_fluid_rows.h (the neighbour rows every SPH sum reads) against all pairs by brute
    # force on random atoms: fluid rows over fluid and boundary atoms, r <= cut kept (a pair at
    # exactly the cutoff and a duplicate position are planted), other atoms never listed. Exact
    # integer counts: no tolerance. far > 0 puts one atom 1e6, 1e9 or 1e300 cutoffs away, which
    # makes the builder coarsen its bins; the rows must stay the same set. Owned fluid pairs must
    # be in both rows (density_half adds each such pair once, from the lower index's row), and
    # ilist must be ascending, and each half row (density_half's first prediction) must be its
    # row without the owned fluid j < i, in the row's order (so the sums keep their bits).
    # The same object is then rebuilt with no fluid or boundary atom (an MPI rank the fluid has
    # left: an earlier version kept the last bounding box and threw std::length_error), with
    # no atoms, and with the first set again: empty rows, then the same pair count.
    pairs, missing, extra, asym, unsorted, reuse, halfbad = map(int, probe("rows", dim, n, seed, far).split())
    assert pairs > 10 * n // 2 if n > 100 else pairs > 0
    assert (missing, extra, asym, unsorted, reuse, halfbad) == (0, 0, 0, 0, 0, 0)
