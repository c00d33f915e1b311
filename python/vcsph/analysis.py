"""Measurements on VCSPH runs: thermo logs, dump frames, dam-break front, fill volume,
interfaces, piles, plots."""
import csv
import math
import numbers
import os
import re
import warnings
from pathlib import Path

import numpy as np

from .lattice import _as_real
from .scenes import _finite


def _need(cond, what, msg):
    """ValueError naming the helper, instead of a bare numpy error on empty input."""
    if not cond:
        raise ValueError(f"{what}: {msg}")


def _real(what, name, v, positive=False):
    """v as a float, or a ValueError naming the helper and the argument (a string, None or a
    thermo block gave numpy's or Python's own error from deep inside: Python user review)."""
    x = _as_real(v)  # NumPy scalars and 0-d arrays too (claims check)
    _need(x is not None and (not positive or x > 0), what,
          f"{name} must be a finite number{' > 0' if positive else ''}, got {v!r}")
    return x


def _floats(what, names, *arrays):
    """The arrays as 1D float arrays, or a ValueError naming the one that is no array of
    numbers (a thermo block, None or a string)."""
    out = []
    for name, a in zip(names, arrays):
        arr = None
        if not isinstance(a, (dict, str, bytes)) and a is not None:
            try:
                arr = np.asarray(a, dtype=float)
            except (TypeError, ValueError):
                pass
        _need(arr is not None, what, f"{name} must be an array of numbers, got {type(a).__name__}"
              + (" (a thermo block: pass one of its columns, block['Time'])" if isinstance(a, dict) else ""))
        _need(arr.ndim == 1, what, f"{name} must be one-dimensional, got shape {arr.shape}")
        out.append(arr)
    return out


def _arrays(what, frame, need=()):
    """The frame with its columns as numpy arrays (a frame of lists compared `type != 2` as one
    bool and measured one particle; Python API fuzz pass), and a ValueError naming the column
    that a measure needs and the frame lacks."""
    _need(isinstance(frame, dict), what, f"needs a frame (a dict of columns, read_dump), got {type(frame).__name__}")
    missing = [c for c in need if c not in frame]
    _need(not missing, what, f"the frame has no column {', '.join(missing)} (dump it: id type x y z ... "
          "c_ID[1] of compute vcsph/atom is V)")
    return {k: (v if k.startswith("_") else np.asarray(v)) for k, v in frame.items()}


def _planar(what, frame, dim):
    """ValueError where a 2D measure (dim=2, the default) is given a frame whose z varies: a
    dump always has z, so a 3D frame would be measured in its x-y projection."""
    if dim not in (2, 3):
        raise ValueError(f"{what}: dim must be 2 or 3, got {dim!r}")
    if dim == 2 and "z" in frame and len(frame["z"]) and np.ptp(frame["z"]) > 0:
        raise ValueError(f"{what}: the frame's z varies (a 3D frame); " +
                         ("pass dim=3" if what in ("fill_volume", "interface_measures", "close_pairs") else "this measure is 2D only"))
    # a planar frame measured as 3D: its particles' volumes would read as l^3 (review)
    if dim == 3 and ("z" not in frame or (len(frame["z"]) > 1 and np.ptp(frame["z"]) == 0)):
        raise ValueError(f"{what}: dim=3 but the frame is planar (all z equal): pass dim=2")


def _log_text(name, path_or_text):
    """The text of a log given by its path, an open file, bytes, or as the text itself."""
    if hasattr(path_or_text, "read"):  # an open file (Python user review: read as [])
        path_or_text = path_or_text.read()
    if isinstance(path_or_text, (bytes, bytearray)):
        path_or_text = path_or_text.decode(errors="replace")
    if os.path.exists(str(path_or_text)):
        raw = Path(path_or_text).read_bytes()
        # a restart file or a picture passed by mistake (UnicodeDecodeError: Python user review)
        _need(b"\0" not in raw[:65536], name, f"{path_or_text} is not a text log (a restart, a gzipped "
              "dump or another binary file?)")
        return raw.decode(errors="replace")
    text = str(path_or_text)
    # one line that is no file and starts like a path, has no space, or ends in a path's last
    # part (a '/' or a file extension): a mistyped path ('my run/log.dam', 'log.dam ': a
    # review). One line of a log's text ("Loop time of ... atoms", "12 atoms in group wall",
    # also with a CRLF or spaces around it) is none of those
    line = text.strip()
    last = line.split()[-1] if line else ""
    looks_like_path = (line.startswith(("/", "./", "../", "~")) or re.match(r"^[A-Za-z]:[\\/]", line)
                       or not any(c.isspace() for c in line) or "/" in last or "\\" in last
                       or re.search(r"\.[A-Za-z]\w*$", last))
    if line and "\n" not in line and looks_like_path and not line.startswith("Performance:"):
        raise FileNotFoundError(f"{name}: no log file {path_or_text!r} (and not a log's text)")
    return text


class ThermoBlock(dict):
    """One run's thermo output: column name -> np.array. `norm` is True where LAMMPS printed
    the run with thermo normalization on (`thermo_modify norm yes`, or `units lj` without a
    `norm no`): its extensive columns (KinEng, f_ID[5] of fix vcsph, ...) are per atom."""
    norm = False


def read_thermo(path_or_text):
    """All thermo blocks of a LAMMPS log (a path or the text) as a list of ThermoBlock (dicts
    column -> np.array): the header is the line after LAMMPS's "Per MPI rank memory" line, or a
    line starting with Step (a log or screen text without that line); a run that an ERROR
    stopped keeps its rows. Warns (warnings.warn) when a block was printed normalized."""
    text = _log_text("read_thermo", path_or_text)
    if not text.strip():  # also an open file read to its end, or empty bytes (review)
        raise FileNotFoundError("read_thermo: empty log")
    blocks, cur, cols = [], None, None
    norm, header_next = False, False

    def close():
        if cur:
            arr = np.array(cur, dtype=float)
            b = ThermoBlock({c: arr[:, k] for k, c in enumerate(cols)})
            b.norm = norm_cur
            blocks.append(b)

    norm_cur = False
    for line in text.splitlines():
        parts = line.split()
        # the deck's commands, echoed in the log: the normalization of the runs that follow
        if parts[:2] == ["units", "lj"]:
            norm = True
        elif parts[:1] == ["units"]:
            norm = False
        if parts[:1] == ["thermo_modify"] and "norm" in parts[:-1]:
            norm = parts[parts.index("norm") + 1] == "yes"
        if line.startswith("Per MPI rank memory"):
            header_next = True
            continue
        is_header = parts and (parts[0] == "Step" or header_next)
        header_next = header_next and not parts
        if is_header:
            try:  # a numeric line right after the memory line is no header
                [float(p) for p in parts]
                is_header = False
            except ValueError:
                pass
        if is_header:
            close()  # a run that stopped (an ERROR, no "Loop time") before this one began
            cols, cur, norm_cur = parts, [], norm
            continue
        if cur is not None:
            if line.startswith("Loop time") or not parts:
                close()
                cur = None
                continue
            try:
                row = [float(p) for p in parts]
            except ValueError:
                continue  # a WARNING line inside the block
            if len(row) == len(cols):
                cur.append(row)
    close()
    if not blocks:
        # formats it does not read give no blocks: say so rather than return [] (a review)
        if re.search(r"^ITEM: TIMESTEP", text, re.M):
            raise ValueError("read_thermo: this is a dump file, not a log; use read_dump")
        if re.search(r"^-+ Step +\d+ -+", text, re.M) or re.search(r"^keywords: \[", text, re.M):
            raise ValueError("read_thermo: thermo_style multi and yaml are not read; use thermo_style "
                             "one or custom")
        # a log of no run gives []; without LAMMPS's banner it may be an input deck (review),
        # or a log that a `log` command opened mid-deck: said, not refused
        if not re.search(r"^LAMMPS \(", text, re.M):
            warnings.warn("read_thermo: no thermo block and no LAMMPS banner in this text (an input deck, "
                          "or a log of no run?): returns []", stacklevel=2)
    if any(b.norm for b in blocks):
        warnings.warn("read_thermo: thermo normalization is on for some runs of this log (thermo_modify "
                      "norm yes, or units lj): their extensive columns (KinEng, fix vcsph's f_ID[5], ...) are "
                      "per atom; see ThermoBlock.norm", stacklevel=2)
    return blocks


def loop_time(path_or_text):
    """(wall s, ranks, steps, atoms) of the last run in a LAMMPS log or screen output (a path or
    the text; its "Loop time of ..." line), or None if no run finished."""
    text = _log_text("loop_time", path_or_text)
    m = re.findall(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", text, re.M)
    if not m:
        return None
    w, n, st, na = m[-1]
    return float(w), int(n), int(st), int(na)


def group_count(path_or_text, group):
    """Atoms in `group` from the "N atoms in group G" line of a LAMMPS log or screen output (a
    path or the text)."""
    _need(isinstance(group, str), "group_count", f"group is a group's name, got {group!r}")
    text = _log_text("group_count", path_or_text)
    m = re.search(rf"(\d+) atoms in group {re.escape(group)}\b", text)
    if not m:
        raise ValueError(f"group_count: no 'N atoms in group {group}' line in this output")
    return int(m.group(1))


def reference_front(source="martin-moyce-1952", series="first", data=None):
    """(T, Z) of the dam-break reference data: vcsph/data/dam-break-front.csv, the project's
    shared/data table (Martin & Moyce 1952, Koshizuka & Oka 1996) shipped with the package.
    series: the column size of the source ("2.25in" or "1.125in" for Martin & Moyce, "0.146m"
    for Koshizuka & Oka); "first" (default) takes the source's first series in the table
    (2.25in, 0.146m), None all of its series."""
    data = data or Path(__file__).resolve().parent / "data" / "dam-break-front.csv"
    with open(data) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))][1:]
    pairs = list(dict.fromkeys((r[0], r[1]) for r in rows))
    if series == "first":
        series = next((ser for src, ser in pairs if src == source), "first")
    sel = [r for r in rows if r[0] == source and (series is None or r[1] == series)]
    _need(sel, "reference_front", f"no data for source {source!r}, series {series!r}; the table holds "
          + ", ".join(f"{src} {ser}" for src, ser in pairs))
    return np.array([float(r[2]) for r in sel]), np.array([float(r[3]) for r in sel])


def front_ZT(thermo, a, g=9.81):
    """Dimensionless (T, Z) from a dam-break thermo block (columns Time, v_front)."""
    _need(isinstance(thermo, dict), "front_ZT", "pass one thermo block, e.g. read_thermo(log)[-1], "
          f"not a {type(thermo).__name__}")
    missing = [c for c in ("Time", "v_front") if c not in thermo]
    _need(not missing, "front_ZT", f"the thermo block has no column {', '.join(missing)} "
          "(a dam-break deck prints time and v_front)")
    _need(isinstance(a, numbers.Real) and a > 0 and isinstance(g, numbers.Real) and g > 0, "front_ZT",
          f"a (the column's width) and g must be numbers > 0, got a={a!r}, g={g!r}")
    return np.asarray(thermo["Time"], float) * math.sqrt(2 * g / a), np.asarray(thermo["v_front"], float) / a


def _largest_cluster(x, y, r):
    """Boolean mask of the largest set of 2D points linked by pairs closer than r (cells of
    edge r, union-find)."""
    n = len(x)
    parent = np.arange(n)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    cells = {}
    for k, key in enumerate(zip(np.floor(x / r).astype(int), np.floor(y / r).astype(int))):
        cells.setdefault(key, []).append(k)
    for (cx, cy), members in cells.items():
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                other = cells.get((cx + ox, cy + oy))
                if other is None or (ox, oy) < (0, 0):  # each pair of cells once
                    continue
                a, b = np.array(members), np.array(other)
                close = np.hypot(x[a][:, None] - x[b][None, :], y[a][:, None] - y[b][None, :]) < r
                for i, j in zip(*np.nonzero(close)):
                    ri, rj = root(a[i]), root(b[j])
                    if ri != rj:
                        parent[ri] = rj
    roots = np.array([root(i) for i in range(n)])
    return roots == np.bincount(roots).argmax()


def front_isoline(x, y, V, h, kind="wendland", floor=0.0, level=0.5, step=None):
    """Surge front of a 2D frame as the furthest x at which the fluid's kernel sum
    c(x, y) = sum_j V_j W(x - x_j) (ALGORITHM.md 1, the sum behind varphi) reaches `level`
    at some height y >= floor: the usual SPH free-surface iso-line, c = 1/2 half way across a
    resolved surface. The floor mirrors each particle (x_j, 2 floor - y_j), so c is about 1 at a
    free-slip floor under resting fluid. A measure of the front that does not depend on one
    particle's position, against max x + l/2: for a film thinner than h they differ.
    Spray does not count: only the largest body of particles linked by pairs closer than 2h
    enters c (a film on the floor belongs to it, a droplet of any size apart from it does
    not), and the front is the furthest sample of the region c >= level connected to that
    body's furthest particle whose own kernel sum reaches `level`.
    x, y, V: the fluid particles (arrays); step: the sampling distance (default h/20)."""
    from .lattice import kernel

    x, y, V = _floats("front_isoline", ("x", "y", "V"), x, y, V)
    _need(x.size > 0 and x.shape == y.shape == V.shape, "front_isoline",
          "x, y and V must be non-empty arrays of one length")
    h, floor = _real("front_isoline", "h", h, positive=True), _real("front_isoline", "floor", floor)
    _need(_real("front_isoline", "level", level) > 0 and level < 1, "front_isoline", "level must be in (0, 1)")
    _need(kind in ("wendland", "cubic"), "front_isoline", f"kind must be 'wendland' or 'cubic', got {kind!r}")
    W, _ = kernel(kind, 2, h)
    _need(step is None or (isinstance(step, (int, float)) and math.isfinite(step) and step > 0),
          "front_isoline", f"step must be a finite distance > 0 (or None: h/20), got {step!r}")
    step = step if step is not None else h / 20

    def csum(px, py, xs, ys, Vs):  # c at the points (px, py), floor images included
        dx = px[:, None] - xs
        return (Vs * (W(np.hypot(dx, py[:, None] - ys))
                      + W(np.hypot(dx, py[:, None] + ys - 2 * floor)))).sum(axis=1)

    # the body the front belongs to: the largest set of particles linked by pairs closer than
    # 2h (the kernel's support); spray and droplets of any size outside it do not count
    body = _largest_cluster(x, y, 2 * h)
    x, y, V = x[body], y[body], V[body]
    anchor = None
    for i in np.argsort(-x, kind="stable"):  # the furthest particle of it that reaches level
        if csum(x[i:i + 1], y[i:i + 1], x, y, V)[0] >= level:
            anchor = x[i]
            break
    _need(anchor is not None, "front_isoline", f"the kernel sum nowhere reaches {level} "
          "(is V the particles' volume, an area: the measure is 2D only, and h the pair style's?)")
    near = x > anchor - 6 * h  # the particles that reach the samples (x >= anchor - 4h)
    order = np.argsort(y[near], kind="stable")
    xs, ys, Vs = x[near][order], y[near][order], V[near][order]
    # the region c >= level ends within the support of the particles, all at x <= x.max()
    gx = np.arange(anchor - 4 * h, x.max() + 2 * h, step)
    gy = np.arange(floor, ys.max() + 2 * h, step)

    def row(yy):  # c along the row: the particles within 2h of it, and those whose image is
        a, b = np.searchsorted(ys, [yy - 2 * h, yy + 2 * h])
        c = np.searchsorted(ys, 2 * floor - yy + 2 * h)  # images within 2h: ys < 2 floor - yy + 2h
        dx = gx[:, None] - xs[a:b]
        out = (Vs[a:b] * W(np.hypot(dx, yy - ys[a:b]))).sum(axis=1)
        dx = gx[:, None] - xs[:c]
        return out + (Vs[:c] * W(np.hypot(dx, yy + ys[:c] - 2 * floor))).sum(axis=1)

    inside = np.array([row(yy) >= level for yy in gy])
    # the region connected to the samples at or behind the anchor (4-neighbour flood fill)
    reach = inside & (gx <= anchor)[None, :]
    while True:
        grow = reach.copy()
        grow[1:] |= reach[:-1]
        grow[:-1] |= reach[1:]
        grow[:, 1:] |= reach[:, :-1]
        grow[:, :-1] |= reach[:, 1:]
        grow &= inside
        if (grow == reach).all():
            break
        reach = grow
    cols = np.flatnonzero(reach.any(axis=0))
    best = float(gx[cols[-1]]) if cols.size else None
    _need(best is not None, "front_isoline", f"the kernel sum nowhere reaches {level} "
          "(is V the particles' volume, an area: the measure is 2D only, and h the pair style's?)")
    return float(best)


def _front_input(what, T, Z, Tref, Zref):
    """T, Z as float arrays, checked: one length, finite, T increasing; references paired."""
    T, Z, Tref, Zref = _floats(what, ("T", "Z", "Tref", "Zref"), T, Z, Tref, Zref)
    _need(T.size > 0 and T.shape == Z.shape, what, "T and Z must be non-empty arrays of one length")
    _need(np.isfinite(T).all() and np.isfinite(Z).all(), what, "T and Z must be finite (a NaN in a thermo column?)")
    _need(T.size == 1 or (np.diff(T) > 0).all(), what, "T must increase (one thermo block, in its order)")
    _need(len(Tref) == len(Zref), what, "Tref and Zref must be of one length")
    return T, Z, Tref, Zref


def _window(what, window):
    """window as (T_min, T_max) floats: any sequence of two numbers (a NumPy array too)."""
    w = None
    if not isinstance(window, (str, bytes, dict)) and np.ndim(window) == 1 and len(window) == 2:
        w = tuple(_as_real(x) for x in window)
    _need(w is not None and None not in w and w[0] < w[1], what,
          f"window must be (T_min, T_max) with T_min < T_max, got {window!r}")
    return w


def front_errors(T, Z, Tref, Zref, window=(1.0, 3.0)):
    """Relative error of the simulated front at each reference point inside window and the
    run: [(t, z, z_sim, z_sim / z - 1)]."""
    T, Z, Tref, Zref = _front_input("front_errors", T, Z, Tref, Zref)
    window = _window("front_errors", window)
    out = []
    for t, z in zip(Tref, Zref):
        if window[0] <= t <= window[1] and T[0] <= t <= T[-1]:
            zs = float(np.interp(t, T, Z))
            out.append((t, z, zs, zs / z - 1.0))
    return out


def front_lags(T, Z, Tref, Zref, window=(0.8, 2.6)):
    """Time lag of an experiment behind a simulated front: for each reference point (t, z)
    with t in window, t minus the simulated T at which Z first reaches z (interpolated).
    A front that moves at the experiment's speed but started earlier gives equal lags; a
    wrong speed makes them drift. Returns [(t, z, lag)] for the points the run reached."""
    T, Z, Tref, Zref = _front_input("front_lags", T, Z, Tref, Zref)
    window = _window("front_lags", window)
    Zrun = np.maximum.accumulate(Z)  # first arrival: Z made monotone
    out = []
    for t, z in zip(Tref, Zref):
        if window[0] <= t <= window[1] and Zrun[0] <= z <= Zrun[-1]:
            k = int(np.argmax(Zrun >= z))  # the first sample at or past z (np.interp takes
            if k == 0 or Zrun[k] == z:     # the last of equal values)
                ts = T[k]
            else:
                ts = T[k - 1] + (z - Zrun[k - 1]) / (Zrun[k] - Zrun[k - 1]) * (T[k] - T[k - 1])
            out.append((t, z, t - float(ts)))
    return out


def oscillation_fit(t, y, omega_guess, span=0.25):
    """Least-squares fit of y(t) = c + exp(-gamma s) (a cos(omega s) + b sin(omega s)),
    s = t - t[0], for omega within omega_guess * (1 -+ span) and gamma in [0, omega_guess/2]:
    a grid, then four grids around the best (omega 10 times finer each, gamma 5 times; omega
    to ~1e-6 of the guess). Returns (omega, gamma, amplitude sqrt(a^2 + b^2), rms of the
    residual). ValueError if the best omega or gamma lies on the edge of its range (the
    signal's frequency is outside the span, or it decays faster than omega_guess/2)."""
    t, y = _floats("oscillation_fit", ("t", "y"), t, y)
    omega_guess = _real("oscillation_fit", "omega_guess", omega_guess, positive=True)
    span = _real("oscillation_fit", "span", span)
    _need(t.size == y.size and t.size >= 8, "oscillation_fit", "needs t and y of equal length >= 8")
    _need(np.isfinite(t).all() and np.isfinite(y).all(), "oscillation_fit", "t and y must be finite (no NaN)")
    _need(omega_guess > 0 and 0 < span < 1, "oscillation_fit", "needs omega_guess > 0 and 0 < span < 1")
    # (Python API fuzz pass: a constant signal, reversed time and a guess above the sampling's
    # limit each came back as a fitted frequency)
    _need(bool(np.all(np.diff(t) > 0)), "oscillation_fit", "t must increase")
    _need(np.ptp(y) > 1e-12 * max(1.0, float(np.abs(y).max())), "oscillation_fit", "y does not vary: no oscillation to fit")
    nyquist = math.pi / float(np.diff(t).max())
    _need(omega_guess * (1 + span) < nyquist, "oscillation_fit",
          f"omega_guess (1 + span) = {omega_guess * (1 + span):.6g} is above the sampling's limit pi/max(dt) = "
          f"{nyquist:.6g}: sample more densely")
    s = t - t[0]

    def resid(w, g):
        e = np.exp(-g * s)
        M = np.stack([np.ones_like(s), e * np.cos(w * s), e * np.sin(w * s)], 1)
        c = np.linalg.lstsq(M, y, rcond=None)[0]
        return float(np.sum((M @ c - y) ** 2)), c

    ws = np.linspace(1 - span, 1 + span, 201) * omega_guess
    gs = np.linspace(0.0, 0.5 * omega_guess, 26)
    r, w, g = min((resid(w, g)[0], w, g) for w in ws for g in gs)
    _need(g < gs[-1], "oscillation_fit", f"the decay rate reaches the range's end {gs[-1]:.6g}: not an oscillation")
    _need(ws[0] < w < ws[-1], "oscillation_fit",
          f"the best omega {w:.6g} is at the edge of omega_guess (1 -+ {span}); give a better guess or a wider span")
    for _ in range(4):
        dw, dg = ws[1] - ws[0], gs[1] - gs[0]
        ws = np.linspace(w - 2 * dw, w + 2 * dw, 41)
        gs = np.linspace(max(0.0, g - 2 * dg), g + 2 * dg, 21)
        r, w, g = min((resid(w, g)[0], w, g) for w in ws for g in gs)
    r, c = resid(w, g)
    return float(w), float(g), float(np.hypot(c[1], c[2])), math.sqrt(r / y.size)


def pair_forces_2d(x, y, V, vphi, p, sxx, syy, sxy, h, kind="wendland", period_x=None):
    """Pressure and friction forces (ALGORITHM.md 5 and 8, paper Eq. 10 and 11) on each of a 2D
    set of particles from its neighbours in the same set, recomputed with the independent
    kernels of vcsph.lattice from dumped values (V, varphi = rho V / m, p, deviatoric stress):
    F_i = sum_j V_i V_j (sigma_i/varphi_i^2 + sigma_j/varphi_j^2) . gradW_ij, sigma = -p I + s.
    Boundary particles are left out, so only particles 2h away from walls get their whole
    force. period_x: the box length if x is periodic. Returns (F_p, F_s), arrays (n, 2)."""
    from .lattice import kernel

    h = _real("pair_forces_2d", "h", h, positive=True)
    _need(kind in ("wendland", "cubic"), "pair_forces_2d", f"kind must be 'wendland' or 'cubic', got {kind!r}")
    _, dW = kernel(kind, 2, h)
    names = ("x", "y", "V", "vphi", "p", "sxx", "syy", "sxy")
    x, y, V, vphi, p, sxx, syy, sxy = _floats("pair_forces_2d", names, x, y, V, vphi, p, sxx, syy, sxy)
    _need(len({len(a) for a in (x, y, V, vphi, p, sxx, syy, sxy)}) == 1, "pair_forces_2d",
          "x, y, V, vphi, p, sxx, syy and sxy must be arrays of one length (one entry per particle)")
    Fp, Fs = np.zeros((len(x), 2)), np.zeros((len(x), 2))
    for i in range(len(x)):
        dx, dy = x[i] - x, y[i] - y
        if period_x:
            dx -= period_x * np.round(dx / period_x)
        r = np.hypot(dx, dy)
        nb = (r > 0) & (r < 2 * h)
        g = dW(r[nb]) / r[nb]
        gx, gy = g * dx[nb], g * dy[nb]
        vv = V[i] * V[nb]
        a_i, a_j = 1.0 / vphi[i] ** 2, 1.0 / vphi[nb] ** 2
        bp = vv * (p[i] * a_i + p[nb] * a_j)
        bxx, byy, bxy = (vv * (c[i] * a_i + c[nb] * a_j) for c in (sxx, syy, sxy))
        Fp[i] = -(bp * gx).sum(), -(bp * gy).sum()
        Fs[i] = (bxx * gx + bxy * gy).sum(), (bxy * gx + byy * gy).sum()
    return Fp, Fs


def read_dump(path, frame=-1):
    """One frame (default the last) of a LAMMPS custom text dump as dict column -> array, with
    its step as "_step" (and "_time" where `dump_modify time yes` wrote it). A gzipped dump
    (`dump ... file.gz`) is read too."""
    if not isinstance(frame, numbers.Integral) or isinstance(frame, bool):
        raise TypeError(f"read_dump: frame is an integer index (-1: the last), got {frame!r}")
    # a path only (the dump's text or None gave OSError 'File name too long' or a pathlib
    # TypeError: Python user review)
    _need(isinstance(path, (str, os.PathLike)) and not (isinstance(path, str) and "\n" in path), "read_dump",
          f"takes the dump file's path, got {type(path).__name__}"
          + (" (the dump's text? write it to a file)" if isinstance(path, str) else ""))
    raw = Path(path).read_bytes()
    if raw[:2] == b"\x1f\x8b":
        # member by member, keeping what a dump still being written (or cut by a crash) holds,
        # as a plain dump does: gzip.decompress raised EOFError there (diff review)
        import zlib
        out, rest = [], raw
        while rest[:2] == b"\x1f\x8b":
            d = zlib.decompressobj(wbits=31)
            try:
                out.append(d.decompress(rest))
            except zlib.error as e:
                raise ValueError(f"read_dump: {path} is not a readable gzip file ({e})") from None
            rest = d.unused_data
        raw = b"".join(out)
    lines = raw.decode(errors="replace").splitlines()
    starts = [i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    if not starts:
        raise ValueError(f"read_dump: {path} holds no dump frame (no 'ITEM: TIMESTEP')")
    try:
        s = starts[frame]
    except IndexError:
        raise ValueError(f"read_dump: {path} has {len(starts)} frames, no frame {frame}") from None
    if len(lines) < s + 9 or not lines[s + 8].startswith("ITEM: ATOMS"):
        raise ValueError(f"read_dump: frame {frame} of {path} is not a custom dump frame (header cut short?)")
    n = int(lines[s + 3])
    cols = lines[s + 8].split()[2:]
    rows = [l.split() for l in lines[s + 9:s + 9 + n]]
    if len(rows) < n or any(len(r) != len(cols) for r in rows):
        raise ValueError(f"read_dump: frame {frame} of {path} is cut short or malformed "
                         f"({len(rows)} of {n} atom lines, {len(cols)} columns)")
    arr = np.array([[float(x) for x in r] for r in rows]).reshape(n, len(cols))
    out = {c: arr[:, k] for k, c in enumerate(cols)}
    out["_step"] = int(lines[s + 1])
    # dump_modify time yes / units yes put their items before the frame's TIMESTEP
    for k in range(s - 1, max(s - 5, -1), -1):
        if lines[k] == "ITEM: TIME" and k + 1 < s:
            out["_time"] = float(lines[k + 1])
    return out


def plot_particles(frame, path, color="c_sph[4]", title=""):
    """PNG picture of a 2D frame (x, y), coloured by `color` (boundaries grey); a 3D frame is
    refused (it would be drawn as its x-y projection)."""
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    frame = _arrays("plot_particles", frame, ("type", "x", "y", color))
    _planar("plot_particles", frame, 2)
    fig = Figure(figsize=(8, 4))
    ax = fig.subplots()
    wall = frame["type"] == 2
    ax.scatter(frame["x"][wall], frame["y"][wall], s=2, c="0.6")
    sc = ax.scatter(frame["x"][~wall], frame["y"][~wall], s=3, c=frame[color][~wall], cmap="viridis")
    fig.colorbar(sc, ax=ax, label=color)
    ax.set_aspect("equal")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def fill_volume(frame, x0, x1, dim=2, y0=None, y1=None):
    """(volume, fill height, l): the fluid volume in a bucket measured from the free surface,
    the mean over columns of width 2l (2l x 2l in 3D) of the highest particle, plus l/2, times
    the bucket's area (l = V^(1/d) of the particles). x0, x1 (and y0, y1 in 3D) are the inner
    faces of the bucket."""
    frame = _arrays("fill_volume", frame, ("type", "x", "y", "c_sph[1]"))
    _planar("fill_volume", frame, dim)
    x0, x1 = _real("fill_volume", "x0", x0), _real("fill_volume", "x1", x1)
    _need(x0 < x1, "fill_volume", f"the bucket's inner faces need x0 < x1, got {x0} and {x1}")
    if dim == 3 and y0 is not None and y1 is not None:
        y0, y1 = _real("fill_volume", "y0", y0), _real("fill_volume", "y1", y1)
        _need(y0 < y1, "fill_volume", f"the bucket's inner faces need y0 < y1, got {y0} and {y1}")
    up = "y" if dim == 2 else "z"
    fl = frame["type"] != 2
    x, z = frame["x"][fl], frame[up][fl]
    V = frame["c_sph[1]"][fl]
    inside = (x > x0) & (x < x1)
    if dim == 3:
        y = frame["y"][fl]
        _need(y0 is not None and y1 is not None, "fill_volume", "a 3D bucket needs y0 and y1")
        inside &= (y > y0) & (y < y1)
    _need(inside.any(), "fill_volume", f"no fluid particle inside the bucket {x0} < x < {x1}")
    l = float(np.median(V[inside])) ** (1.0 / dim)
    tops = []
    nb = max(1, int((x1 - x0) / (2 * l)))
    edges = np.linspace(x0, x1, nb + 1)
    if dim == 3:  # columns across y too: the top of a whole slab is its highest of ~2 N_y
        ny = max(1, int((y1 - y0) / (2 * l)))
        yedges = np.linspace(y0, y1, ny + 1)
    for a, b in zip(edges, edges[1:]):
        sel = inside & (x >= a) & (x < b)
        for c, d in (zip(yedges, yedges[1:]) if dim == 3 else [(None, None)]):
            cell = sel & (y >= c) & (y < d) if dim == 3 else sel
            if cell.any():
                tops.append(z[cell].max())
    H = float(np.mean(tops)) + 0.5 * l
    area = (x1 - x0) * ((y1 - y0) if dim == 3 else 1.0)
    return H * area, H, l


def plot_volume(t, target, measured, path, title="bucket: scheduled and measured volume", dim=2):
    """PNG of the scheduled (line) and measured (points) fluid volume against time (m^dim)."""
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    t, target, measured = _floats("plot_volume", ("t", "target", "measured"), t, target, measured)
    _need(t.size > 0 and t.size == target.size == measured.size, "plot_volume",
          f"t, target and measured must be non-empty and of one length, got {t.size}, {target.size}, {measured.size}")
    _need(isinstance(path, (str, os.PathLike)) or hasattr(path, "write"), "plot_volume",
          f"path is the PNG's file name (or an open binary file), got {path!r}")
    fig = Figure(figsize=(6, 3.5))
    ax = fig.subplots()
    ax.plot(t, target, "-", label="schedule  r(t) N V_ref")
    ax.plot(t, measured, "o", ms=3, label="measured (fill height x width)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"fluid volume (m^{dim})")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def plot_frames(frames, path, color="c_sph[1]", titles=()):
    """Several 2D frames side by side (fluid coloured by `color`, boundaries grey)."""
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    _need(not isinstance(frames, dict), "plot_frames", "takes a list of frames; for one frame pass [frame] "
          "(or use plot_particles)")
    frames = list(frames)  # a generator too (it had no len(): review)
    if not len(frames):
        raise ValueError("plot_frames: no frames to plot")

    fig = Figure(figsize=(4.2 * len(frames), 3.4))
    axes = fig.subplots(1, len(frames), squeeze=False)
    for ax, fr, t in zip(axes[0], frames, list(titles) + [""] * len(frames)):
        fr = _arrays("plot_frames", fr, ("type", "x", "y", color))
        _planar("plot_frames", fr, 2)
        wall = fr["type"] == 2
        ax.scatter(fr["x"][wall], fr["y"][wall], s=1, c="0.6")
        ax.scatter(fr["x"][~wall], fr["y"][~wall], s=2, c=fr[color][~wall], cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(t, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _distance_rows(a, b, rows):
    """(k, distances from rows k .. k+rows-1 of a to every row of b), chunk after chunk."""
    for k in range(0, len(a), rows):
        yield k, np.linalg.norm(a[k:k + rows, None, :] - b[None, :, :], axis=2)


def _distances(a, b):
    """Distance matrix between the rows of a and b (brute force in chunks: small scenes)."""
    return np.concatenate([d for _, d in _distance_rows(a, b, 256)], axis=0)


def _nearest(a, b, skip_self=False):
    """For each row of a, the distance to the nearest row of b (skip_self: a is b, the row
    itself left out); in chunks, never the whole matrix (a 3D frame of 64k particles)."""
    out = np.empty(len(a))
    for k, d in _distance_rows(a, b, 64):  # 64 x 32k x 3 doubles: 50 MB at a time
        if skip_self:
            d[np.arange(len(d)), np.arange(k, k + len(d))] = np.inf
        out[k:k + len(d)] = d.min(axis=1)
    return out


def interface_measures(frame, small_type=3, large_type=1, dim=2, reach=2.0):
    """Interface between particles of two volumes. The default types are Rayleigh-Taylor's
    (small type 3 above large type 1); for the two-layer column, whose upper type 3 is the
    large one, pass small_type=1, large_type=3.

    Returns a dict with
      min_cross: closest small-large pair distance over the small spacing l_s;
      crowding: l_s over the median nearest-small-neighbour distance of the small particles
        that have a large particle within reach*l_s (the interface particles): 1 means they
        keep their spacing, > 1 that they crowd together (paper Fig. 4b);
      crowding_bulk: the same for small particles far from every large one (reference; NaN
        when every small particle is near a large one, e.g. once the layers have mixed);
      n_interface: how many small particles are at the interface;
      l_small: the small spacing l_s = V_s^(1/d) the distances are divided by."""
    frame = _arrays("interface_measures", frame, ("type", "x", "y", "c_sph[1]"))
    _planar("interface_measures", frame, dim)
    _need(all(_as_real(k) is not None and float(k).is_integer() for k in (small_type, large_type)),
          "interface_measures", f"small_type and large_type are atom types (int), got {small_type!r} and {large_type!r}")
    reach = _real("interface_measures", "reach", reach, positive=True)
    cols = ["x", "y"] if dim == 2 else ["x", "y", "z"]
    P = np.stack([frame[c] for c in cols], axis=1)
    t = frame["type"]
    S, L = P[t == small_type], P[t == large_type]
    _need(len(S) > 1 and len(L) > 0, "interface_measures",
          f"needs two or more particles of type {small_type} and one of type {large_type} "
          f"(this frame has {len(S)} and {len(L)})")
    Vs = frame["c_sph[1]"][t == small_type]
    _need(np.all(Vs > 0), "interface_measures",
          f"particles of type {small_type} have no volume (V = 0: boundary particles?)")
    ls = float(np.median(Vs)) ** (1.0 / dim)
    dSL = _nearest(S, L)  # each small particle's nearest large one
    nn = _nearest(S, S, skip_self=True)
    at_if = dSL < reach * ls
    bulk = dSL > 3 * reach * ls
    return dict(min_cross=float(dSL.min() / ls),
                crowding=float(ls / np.median(nn[at_if])) if at_if.any() else float("nan"),
                crowding_bulk=float(ls / np.median(nn[bulk])) if bulk.any() else float("nan"),
                n_interface=int(at_if.sum()), l_small=ls)


def close_pairs(frame, below=0.5, dim=2, top=1.0):
    """Paired particles of a frame (the free-surface pairing of doc/fix_vcsph.rst and
    doc/granular_limits.rst): the fluid particles (type != 2) whose nearest fluid neighbour
    lies closer than `below` times their own spacing V^(1/d). Returns a dict with
      n: how many such particles; n_top: how many of them lie within `top` spacings of the
        highest particle (y in 2D, z in 3D); of: the fluid particles counted;
      min: the closest pair's distance over the spacing (nearest distance of the frame);
      median: the median nearest-neighbour distance over the spacing (about 1 on a lattice)."""
    frame = _arrays("close_pairs", frame, ("type", "x", "y", "c_sph[1]"))
    _planar("close_pairs", frame, dim)
    below = _real("close_pairs", "below", below, positive=True)
    top = _real("close_pairs", "top", top, positive=True)
    fl = frame["type"] != 2
    _need(fl.sum() > 1, "close_pairs", f"needs two or more fluid particles (type != 2), got {int(fl.sum())}")
    V = frame["c_sph[1]"][fl]
    _need(np.all(V > 0), "close_pairs", "fluid particles without a volume (V = 0: boundary particles of another type?)")
    P = np.stack([frame[c][fl] for c in (("x", "y") if dim == 2 else ("x", "y", "z"))], axis=1)
    l = V ** (1.0 / dim)
    ratio = _nearest(P, P, skip_self=True) / l
    close = ratio < below
    up = P[:, -1]
    return dict(n=int(close.sum()), n_top=int((close & (up > up.max() - top * l)).sum()), of=int(fl.sum()),
                min=float(ratio.min()), median=float(np.median(ratio)))


def surface_columns(frame, dim=2):
    """A 2D pile's surface: for each column of width 2l that holds particles (l = V^(1/d),
    boundary particles left out), its centre x and its highest particle + l/2. Returns
    (x centres, surface heights, l, particle x). 2D frames only (y is the height)."""
    _need(dim == 2, "surface_columns", f"measures a 2D pile (y up); got dim={dim!r}")
    frame = _arrays("surface_columns", frame, ("type", "x", "y", "c_sph[1]"))
    _planar("surface_columns", frame, dim)
    fl = frame["type"] != 2
    x, y = frame["x"][fl], frame["y"][fl]
    _need(fl.any(), "surface_columns", "the frame holds no particle that is not a boundary (type 2)")
    l = float(np.median(frame["c_sph[1]"][fl])) ** (1.0 / dim)
    w = 2 * l
    cols = np.floor(x / w).astype(int)
    ids = np.unique(cols)
    tops = np.array([y[cols == c].max() + 0.5 * l for c in ids])
    return (ids + 0.5) * w, tops, l, x


def pile_area(frame, dim=2):
    """Area (2D) of a pile on the floor y = 0 from its surface: over columns of width 2l that
    hold particles, (highest particle + l/2) times the part of the column that the particles'
    cells [x - l/2, x + l/2] cover (l = V^(1/d)), so that a pile's last, half filled column
    counts half. Returns (area, full width, l)."""
    _, tops, l, x = surface_columns(frame, dim)
    w = 2 * l
    cols = np.floor(x / w).astype(int)
    xs = np.sort(x)
    area = 0.0
    for c, top in zip(np.unique(cols), tops):
        lo, hi = c * w, (c + 1) * w
        near = xs[(xs > lo - 0.5 * l) & (xs < hi + 0.5 * l)]
        covered, end = 0.0, lo
        for xc in near:  # union of the sorted cells, clipped to the column
            a, b = max(xc - 0.5 * l, end), min(xc + 0.5 * l, hi)
            if b > a:
                covered += b - a
                end = b
        area += top * covered
    width = (x.max() - x.min()) + l
    return float(area), width, l


def heap_angles(frame, dim=2, band=(0.2, 0.7)):
    """Slopes (degrees) of a 2D heap's two flanks: the surface (highest particle + l/2 in
    columns of width 2l) is fitted by a line on each side of the summit between band[0] and
    band[1] of the heap height, so that the rounded summit and the toe do not count. A flank
    with fewer than 3 columns in that band (a layer spread flat, a heap a few columns wide) has
    no slope to fit: its angle is NaN, with a warning that says which flank and why. Returns
    (left, right, height)."""
    _need(isinstance(band, (tuple, list)) and len(band) == 2 and all(_finite(b) for b in band)
          and 0 <= band[0] < band[1] <= 1, "heap_angles", f"band must be (lo, hi) with 0 <= lo < hi <= 1, got {band!r}")
    xs, ys, l, _ = surface_columns(frame, dim)
    top = ys.max()
    xc = np.mean(xs[ys >= top - l])
    out = []
    for name, side in (("left", xs < xc), ("right", xs > xc)):
        m = side & (ys >= band[0] * top) & (ys <= band[1] * top)
        if m.sum() < 3:
            # NaN, not an error: sweeps (bench/sand_pile_*.py) tabulate a pile that spread flat
            warnings.warn(f"heap_angles: the {name} flank has {int(m.sum())} surface column(s) of width "
                          f"2l = {2 * l:.3g} between {band[0]:g} and {band[1]:g} of the height "
                          f"{top:.3g} (3 are needed for a slope); its angle is NaN", stacklevel=2)
            out.append(float("nan"))
            continue
        k = np.polyfit(xs[m], ys[m], 1)[0]
        out.append(math.degrees(math.atan(abs(k))))
    return out[0], out[1], top
