"""Deck builders for the VCSPH scenes.

Each builder returns the text of a LAMMPS input deck. The decks in examples/
are written by these builders (`python -m vcsph.scenes ROOT` writes ROOT/examples/...;
`make examples` gives ROOT = the clone) and a test
checks that they agree, so the Python and the deck views of a scene never drift.

Geometry: fluid and walls share one lattice of spacing l (origin at l/2), so the
fluid sits at the wall's rest standoff (ALGORITHM.md 6); walls are
ceil(2h/l) layers thick, at least the kernel support. Gravity points along -y
in 2D and -z in 3D; x = 0 is the inner face of the back wall.
"""
import functools
import inspect
import math
import numbers
import re
import warnings
from pathlib import Path

import numpy as np

from .lattice import wall_standoff

RHO_WATER = 1000.0
HL_MIN, HL_MAX = 0.7, 4.0    # fix vcsph's h/l band (ALGORITHM.md 1): it stops outside it
G = 9.81
WATER_MU = 1.0e-3


def _fmt(x):
    return repr(float(x)) if not isinstance(x, str) else x


def _finite(v):
    """A real number (not a bool) that is finite."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


# arguments for which None is a choice, not a missing value
_NONE_MEANS = {"adapt": "a fixed time step dt"}


def _none_checked(builder):
    """ValueError naming the argument where None is passed for one whose default is not None
    (it reached arithmetic deep inside as a TypeError; Python API fuzz pass: 71 cases)."""
    sig = inspect.signature(builder)

    @functools.wraps(builder)
    def checked(*args, **kwargs):
        try:
            bound = sig.bind(*args, **kwargs)
        except TypeError as e:  # inspect's message names neither the builder nor the call (review)
            raise TypeError(f"{builder.__name__}(): {e}") from None
        for key, value in bound.arguments.items():
            par = sig.parameters[key]
            if (value is None and par.kind not in (par.VAR_KEYWORD, par.VAR_POSITIONAL) and par.default is not None
                    and key not in _NONE_MEANS):
                default = "" if par.default is par.empty else f" (default {par.default!r})"
                raise ValueError(f"{builder.__name__}: {key} must not be None{default}")
        return builder(*args, **kwargs)

    return checked


def _positive(name, **values):
    """ValueError naming the argument unless each value is a finite number > 0 (None: its
    default, skipped); the builders divide by and take logs of them before LAMMPS sees them."""
    for key, v in values.items():
        if v is None:
            continue
        if not (_finite(v) and v > 0):
            raise ValueError(f"{name}: {key} must be a finite number > 0, got {v!r}")


def _choice(name, key, value, allowed):
    if value not in allowed:
        raise ValueError(f"{name}: {key} must be one of {', '.join(map(repr, allowed))}, got {value!r}")


def _common(name, dim, adapt=None, **values):
    """Checks shared by the builders: dim, the positive sizes and times, adapt's pair, no
    depth D in 2D."""
    if isinstance(dim, bool) or not isinstance(dim, numbers.Integral):
        raise ValueError(f"{name}: dim must be the integer 2 or 3, got {dim!r}")
    _choice(name, "dim", dim, (2, 3))
    if dim == 2 and values.get("D") is not None:
        raise ValueError(f"{name}: D is the depth of a 3D scene; a 2D scene has none (got D={values['D']!r})")
    _positive(name, **values)
    if adapt:
        if not (isinstance(adapt, (tuple, list)) and len(adapt) == 2):
            raise ValueError(f"{name}: adapt is (dtmax, cfl) or None, got {adapt!r}")
        _positive(name, adapt_dtmax=adapt[0], adapt_cfl=adapt[1])
        if adapt[1] > 1:
            raise ValueError(f"{name}: adapt's cfl must be in (0, 1] (fix vcsph refuses more), got {adapt[1]!r}")
        # dt seeds the first step and sizes the step budget (t_end/dt, the halt ends on time):
        # above adapt's dtmax the steps run out before t_end
        if values.get("dt") is not None and values["dt"] > adapt[0]:
            raise ValueError(f"{name}: dt = {values['dt']!r} exceeds adapt's dtmax {adapt[0]!r}: the "
                             "step budget t_end/dt would end the run before t_end; give dt <= dtmax")


def _is_whole(n):
    """n is a whole number to 1e-6 relative (sizes in spacings: x / l)."""
    return abs(n - round(n)) <= 1e-6 * max(n, 1.0)


def _whole(name, l, note="", **sizes):
    """ValueError unless each size is a whole number of spacings l: the blocks are filled with
    lattice sites at (i + 1/2) l, so a size of 32.8 l holds 33 sites (0.99 a for a = 32.8 l),
    and a face on a site is claimed by both blocks that meet there (fluid and wall atoms 0.06 l
    apart after the standoff shift)."""
    for key, size in sizes.items():
        n = size / l
        # (a size far below l passed as the whole number 0 and gave a deck without fluid)
        if n < 0.5:
            raise ValueError(f"{name}: {key} = {size:g} is less than one particle spacing l = {l:g}")
        if not _is_whole(n):
            raise ValueError(f"{name}: {key}/l must be a whole number of particles, got {key}/l = {n:.6g} "
                             f"(the block would be {math.floor(n + 0.5) * l:.6g} m, not {key} = {size:g}){note}")


def _on_lattice(x, l, down=False):
    """x moved up (down) to a whole number of spacings l, unless it is one already (then x
    itself, so that the decks of whole sizes keep their digits)."""
    n = x / l
    return x if _is_whole(n) else (math.floor(n) if down else math.ceil(n)) * l


def _ramp(name, ramp, t_end):
    """ValueError unless ramp is (t0, t1) with finite 0 <= t0 < t1; a warning when the run ends
    before t0 (its volumes never change: a review's bubbles(t_end=0.05))."""
    if not (isinstance(ramp, (tuple, list)) and len(ramp) == 2 and all(_finite(t) for t in ramp)
            and 0 <= ramp[0] < ramp[1]):
        raise ValueError(f"{name}: ramp is (t0, t1), the times the volume change starts and ends, "
                         f"with 0 <= t0 < t1, got {ramp!r}")
    if _finite(t_end) and t_end <= ramp[0]:
        warnings.warn(f"{name}: t_end = {t_end:g} s ends before the ramp starts (t0 = {ramp[0]:g} s): the "
                      "volumes never change in this run", stacklevel=4)


def _band_at_largest(name, hfac, ratio, dim):
    """ValueError if h/l leaves fix vcsph's [0.7, 4] at the largest or the smallest volume of a
    schedule from V_ref to ratio x V_ref (h/l = hfac / r^(1/d)): the run would stop there."""
    hl = hfac / max(ratio, 1.0) ** (1.0 / dim)
    if hl < HL_MIN:
        raise ValueError(f"{name}: at the largest volume ({max(ratio, 1.0):g} V_ref) h/l = {hl:.3g} < {HL_MIN:g}, "
                         f"where fix vcsph stops; raise hfac to at least {HL_MIN * max(ratio, 1.0) ** (1.0 / dim):.3g} "
                         "or lower ratio")
    hl = hfac / min(ratio, 1.0) ** (1.0 / dim)
    if hl > HL_MAX:
        raise ValueError(f"{name}: at the smallest volume ({min(ratio, 1.0):g} V_ref) h/l = {hl:.3g} > {HL_MAX:g}, "
                         "where fix vcsph stops; lower hfac or raise ratio")


def _interval(thermo, nsteps, rows):
    """The thermo interval: the caller's (0 too: first and last step only), else about `rows`
    rows over the run's step budget."""
    return thermo if thermo is not None else max(1, nsteps // rows)


def _below(name, lower, upper, **values):
    """ValueError unless values[lower] < values[upper] (a layer inside its column, fluid below a rim)."""
    if not values[lower] < values[upper]:
        raise ValueError(f"{name}: {lower} must be below {upper}, got {lower}={values[lower]!r}, "
                         f"{upper}={values[upper]!r}")


def _counts(name, **values):
    """ValueError unless each value is an int (not a bool) >= 0 (run 0, thermo 0 and dump 0
    mean setup only, first and last step only, and no dump)."""
    for key, v in values.items():
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
            raise ValueError(f"{name}: {key} must be an integer >= 0, got {v!r}")


def _granular(name, phi, cohesion, rate):
    """The granular keyword's ranges (fix vcsph refuses others): phi in (0, 90) degrees,
    cohesion and the cohesion-loss rate finite and >= 0."""
    if not (_finite(phi) and 0 < phi < 90):
        raise ValueError(f"{name}: phi (friction angle, degrees) must be in (0, 90), got {phi!r}")
    for key, v in (("cohesion", cohesion), ("rate", rate)):
        if not (_finite(v) and v >= 0):
            raise ValueError(f"{name}: {key} must be a finite number >= 0, got {v!r}")


def _tol(name, tol):
    """ValueError unless fix vcsph's tol is in (0, 1)."""
    if not (isinstance(tol, numbers.Real) and 0 < tol < 1):
        raise ValueError(f"{name}: tol must be a number in (0, 1), got {tol!r}")


def _hl_band(name, hl):
    """ValueError unless h/l lies in fix vcsph's band (ALGORITHM.md 1)."""
    if not HL_MIN <= hl <= HL_MAX:
        raise ValueError(f"{name}: h/l = {hl:.4g} is outside [{HL_MIN:g}, {HL_MAX:g}] (fix vcsph stops outside it); "
                         "1.2 is a good default")


def _wall_layers(kernel, dim, h, l):
    """(layers, gap): the walls' thickness in spacings (>= 2h) and the fluid's rest standoff
    from them beyond one spacing (ALGORITHM.md 6)."""
    nl = math.ceil(2.0 * h / l - 1e-9)
    return nl, wall_standoff(kernel, dim, h, l, nl)


def _header(name, dim, comment, l, h, nsteps, nl, rho=RHO_WATER):
    """A deck's first lines: what wrote it and how to run it, and the variables l, h, rho,
    nsteps (an index: -var nsteps N overrides it) and the wall thickness nb = nl l."""
    # the name is in the dump's file name, the comment on one comment line (a space or a
    # newline gave decks that LAMMPS stopped on; Python API fuzz pass)
    if not (isinstance(name, str) and name and not any(c.isspace() or c in "/\\$" for c in name)):
        raise ValueError(f"scene name must be a word without spaces, '/', '\\' or '$' (it names the dump file), got {name!r}")
    if comment is not None and ("\n" in str(comment) or "\r" in str(comment)):
        raise ValueError(f"{name}: comment must be one line, got {comment!r}")
    return [f"# VCSPH scene '{name}' ({dim}D): written by vcsph.scenes; {comment}".rstrip("; "),
            "# run: lmp -in in.FILE [-var nsteps N]  (the plugin loads itself once vcsph is installed)",
            "",
            f"variable        l equal {_fmt(l)}                # particle spacing (m)",
            f"variable        h equal {_fmt(h)}                # smoothing length, support 2h",
            f"variable        rho equal {_fmt(rho)}       # rest density (kg/m^{dim})",
            f"variable        nsteps index {nsteps}",
            f"variable        nb equal {nl}*${{l}}             # wall thickness >= 2h"]


def _tank(name, dim, l, fluid, tank, hfac, kernel, mu, tol, dt, nsteps, thermo, adapt,
          dump, extra_thermo="", extra_cmds="", comment="", touch=(), h=None, mass=None,
          inner_walls=(), pre_fix="", fix_extra="", post_atoms="", far_x=None, far_y=None, post_gap="",
          wall="slip", rho=RHO_WATER):
    """Common deck: fluid block `fluid` = (x0,x1,y0,y1[,z0,z1]) inside an open-topped
    tank of inner size `tank` = (Lx, Ly[, Lz]) whose inner corner is the origin.
    inner_walls: extra wall blocks (same lattice); h: smoothing length (default hfac*l);
    mass: per-particle mass expression (default rho l^d); post_gap: deck lines after the
    fluid has moved to its wall standoff."""
    _common(name, dim, adapt, l=l, dt=dt, hfac=hfac if h is None else None, h=h)
    _counts(name, nsteps=nsteps, thermo=thermo, dump=dump)
    if any(not (math.isfinite(x) and x > 0) for x in tank):
        raise ValueError(f"{name}: tank sizes must be finite and > 0, got {tank}")
    h = h if h is not None else hfac * l
    _hl_band(name, h / l)
    if kernel not in ("wendland", "cubic"):
        raise ValueError(f"{name}: unknown kernel {kernel!r}; use 'wendland' or 'cubic'")
    # fix vcsph warns there (and a review's hydrostatic column at h/l = 0.8 blew up): say it
    # when the deck is written
    if h / l < 0.85:
        warnings.warn(f"{name}: h/l = {h / l:.4g} is below fix vcsph's safe band (>= 0.85): the lattice "
                      "sum departs from 1 and the fluid may not reach its volume", stacklevel=4)
    if kernel == "cubic" and h / l > 1.3:
        warnings.warn(f"{name}: h/l = {h / l:.4g} > 1.3 with the cubic spline: particles pair up "
                      "(fix vcsph warns too; Wendland does not pair)", stacklevel=4)
    if not (isinstance(mu, numbers.Real) and math.isfinite(mu) and mu >= 0):
        raise ValueError(f"{name}: viscosity mu must be a number >= 0 (0: none), got {mu!r}")
    _tol(name, tol)
    nl, gap = _wall_layers(kernel, dim, h, l)
    lines = _header(name, dim, comment, l, h, nsteps, nl, rho) + [
             "",
             "units           si",
             f"dimension       {dim}",
             "boundary        f fm p" if dim == 2 else "boundary        f f fm",
             "atom_style      atomic",
             "atom_modify     map array",
             ("lattice         sq ${l} origin 0.5 0.5 0.0" if dim == 2
              else "lattice         sc ${l} origin 0.5 0.5 0.5"),
             ]
    Lx, Ly = tank[0], tank[1]
    if dim == 2:
        top = max(Ly, fluid[3]) * 1.0
        lines += [
            # z: one lattice plane (LAMMPS 29Sep2021's create_atoms fills every z plane in 2D)
            f"region          box block $(-v_nb-v_l) $({_fmt(Lx)}+v_nb+v_l) $(-v_nb-v_l) {_fmt(top * 1.5)} $(-0.5*v_l) $(0.5*v_l) units box",
            "create_box      3 box",
            f"region          fluid block {_fmt(fluid[0])} {_fmt(fluid[1])} {_fmt(fluid[2])} {_fmt(fluid[3])} INF INF units box",
            f"region          inner block 0 {_fmt(Lx)} 0 {_fmt(top * 1.5)} INF INF units box side out",
            f"region          outer block -${{nb}} $({_fmt(Lx)}+v_nb) -${{nb}} {_fmt(top)} INF INF units box",
        ]
    else:
        Lz = tank[2]
        top = max(Lz, fluid[5])
        lines += [
            f"region          box block $(-v_nb-v_l) $({_fmt(Lx)}+v_nb+v_l) $(-v_nb-v_l) $({_fmt(Ly)}+v_nb+v_l) $(-v_nb-v_l) {_fmt(top * 1.5)} units box",
            "create_box      3 box",
            f"region          fluid block {_fmt(fluid[0])} {_fmt(fluid[1])} {_fmt(fluid[2])} {_fmt(fluid[3])} {_fmt(fluid[4])} {_fmt(fluid[5])} units box",
            f"region          inner block 0 {_fmt(Lx)} 0 {_fmt(Ly)} 0 {_fmt(top * 1.5)} units box side out",
            f"region          outer block -${{nb}} $({_fmt(Lx)}+v_nb) -${{nb}} $({_fmt(Ly)}+v_nb) -${{nb}} {_fmt(top)} units box",
        ]
    far = []
    if "x" in touch:  # walls the fluid touches on the far side move out by two gaps
        far += [f"region          farx block {_fmt(far_x if far_x is not None else Lx)} INF INF INF INF INF units box",
                "group           farxr region farx",
                "group           farx intersect farxr wall",    # group adds atoms: a new name
                "displace_atoms  farx move $(2*v_gap) 0 0 units box"]
    if "y" in touch and dim == 3:
        far += [f"region          fary block INF INF {_fmt(far_y if far_y is not None else Ly)} INF INF INF units box",
                "group           faryr region fary",
                "group           fary intersect faryr wall",
                "displace_atoms  fary move 0 $(2*v_gap) 0 units box"]
    lines += [
        "region          wall intersect 2 outer inner",
        "create_atoms    1 region fluid",
        "create_atoms    2 region wall",
        *[f"region          iw{k} block " + " ".join(_fmt(c) for c in blk) + (" INF INF" if dim == 2 else "")
          + f" units box\ncreate_atoms    2 region iw{k}" for k, blk in enumerate(inner_walls)],
        *([post_atoms.strip("\n")] if post_atoms else []),
        f"mass            * {mass or f'$(v_rho*v_l^{dim})'}",
        "group           fluid type 1 3",
        "group           wall type 2",
        f"variable        gap equal {gap:.6g}          # rest standoff beyond one spacing (ALGORITHM.md 6)",
        "displace_atoms  fluid move ${gap} ${gap} " + ("0" if dim == 2 else "${gap}") + " units box",
        "",
        *far,
        *([post_gap.strip("\n")] if post_gap else []),
        "",
        f"pair_style      vcsph ${{h}} kernel {kernel}" + (f" viscosity standard {_fmt(mu)}" if mu > 0 else " viscosity none")
        + (" wall noslip" if wall == "noslip" else ""),
        "pair_coeff      * *",
        "neighbor        ${l} bin                  # skin l: a step moves <= l/4 (adapt), x* as much again",
        "neigh_modify    every 1 delay 0 check yes",
        "",
        f"fix             grav fluid gravity {_fmt(G)} vector 0 {'-1 0' if dim == 2 else '0 -1'}",
        *([pre_fix.strip("\n")] if pre_fix else []),
        f"fix             sph fluid vcsph boundary wall tol {_fmt(tol)}" + (f" adapt {_fmt(adapt[0])} {_fmt(adapt[1])}" if adapt else "") + fix_extra,
        "compute         sph fluid vcsph/atom",
        f"timestep        {_fmt(dt)}",
        "",
        *([c for c in extra_cmds.strip("\n").split("\n")] if extra_cmds else []),
        "# f_sph: 1 iterations, 2 mean density error, 3 max density error, 4 dt, 5 fluid volume, 6 mean iterations, 7 unconverged steps",
        f"thermo_style    custom step time ke f_sph[1] f_sph[2] f_sph[3] f_sph[4] f_sph[5] f_sph[6]{extra_thermo}",
        "thermo_modify   norm no format float %.10g",
        f"thermo          {thermo}",
    ]
    if dump:
        lines += [f"dump            d all custom {dump} dump.{name}.lammpstrj id type x y z vx vy vz c_sph[1] c_sph[3] c_sph[4] c_sph[5] c_sph[6]",
                  "dump_modify     d sort id"]
    lines += ["run             ${nsteps}", ""]
    return "\n".join(lines)


@_none_checked
def hydrostatic(dim=2, l=0.01, W=0.2, H=0.4, hfac=1.2, kernel="wendland", mu=WATER_MU,
                tol=0.01, dt=1.0e-3, nsteps=1000, thermo=100, dump=0, D=None):
    """Resting water column of width W and height H (depth D in 3D) in a tank."""
    _common("hydrostatic", dim, l=l, W=W, H=H, hfac=hfac, dt=dt, D=D)
    _whole("hydrostatic", l, W=W, H=H, **({"D": D if D is not None else W} if dim == 3 else {}))
    if dim == 2:
        fluid, tank = (0, W, 0, H), (W, H * 1.2)
    else:
        D = D if D is not None else W
        fluid, tank = (0, W, 0, D, 0, H), (W, D, H * 1.2)
    return _tank(f"hydrostatic{'' if dim == 2 else '-3d'}", dim, l, fluid, tank, hfac, kernel,
                 mu, tol, dt, nsteps, thermo, None, dump, touch=("x", "y"),
                 comment=f"column W={W} H={H} l={l}: pressure should reach rho g (H - y)")


def _halt_at(t_end):
    """Deck lines that stop a run at simulated time t_end (index variable tend: -var tend T
    overrides it), whatever the adaptive time step did to the step count."""
    return (f"variable        tend index {_fmt(t_end)}\n"
            "variable        tnow equal time\n"
            "fix             stop all halt 1 v_tnow >= ${tend} error continue")


@_none_checked
def dam_break(dim=2, a=0.1, l=None, L=5.0, hfac=1.2, kernel="wendland", mu=WATER_MU, tol=0.01,
              dt=2.0e-4, t_end=0.25, thermo=None, dump=0, D=None, adapt=(5.0e-4, 0.25), fix_extra="",
              gate=None, wall_h=2.4, wall="slip"):
    """Martin & Moyce dam break: column a wide and 2a high at the back wall of a tank
    L*a long. Thermo column v_front is the surge-front position x (m). fix_extra: more
    fix vcsph keywords (e.g. "iter 1 50"). gate (2D): instead of releasing the column at
    once, hold it with a boundary plate as thick as the walls and 2.2a high at its face,
    lifted at `gate` m/s from t = 0 (velocity + fix nve + fix setforce: fix move forbids
    the adaptive dt); the step is capped so that the plate moves at most l/4 per step, and
    thermo's ke is the fluid's alone. wall_h: the tank walls' height in a; past t = 0.6 s
    (a = 0.1) the surge, back from the far wall, throws a jet up the back wall that falls
    outside walls 2.4a high (fix vcsph then stops: an atom left the box), so longer runs
    want taller walls (12a held the 2D deck to t = 1.5 s). wall: pair vcsph's wall slip (free-slip
    floor and walls) or noslip."""
    _common("dam_break", dim, adapt, a=a, l=l, L=L, hfac=hfac, dt=dt, t_end=t_end, D=D, gate=gate,
            wall_h=wall_h)
    if not wall_h > 2:
        raise ValueError(f"dam_break: wall_h (the walls' height in a) must exceed the column's 2, got {wall_h}")
    _choice("dam_break", "wall", wall, ("slip", "noslip"))
    l = l if l is not None else a / 20.0
    if not a > 0 or not L > 1:
        raise ValueError(f"dam_break: needs a > 0 and a tank longer than the column (L > 1), got a={a}, L={L}")
    # the column holds whole lattice cells: a/l = 32.8 made it 33 l = 0.99 a wide, and Z = x/a
    # then starts at 0.99
    _whole("dam_break", l, a=a)
    if dim == 3:
        _whole("dam_break", l, " (D defaults to a/2)" if D is None else "", D=D if D is not None else a / 2)
    walls, post, comment = (), "", f"a={a} l={l}: front x/a against t sqrt(2g/a)"
    if gate is not None:
        if dim != 2 or gate <= 0:
            raise ValueError("dam_break: gate is a lift speed > 0 (m/s), 2D only")
        if adapt:
            adapt = (min(adapt[0], 0.25 * l / gate), adapt[1])
            dt = adapt[0]    # from the first step: the plate's fix nve uses the step's old dt
        else:
            dt = min(dt, 0.25 * l / gate)
    nsteps = int(round(t_end / dt))  # with adapt, t_end is reached earlier (dt grows)
    thermo = _interval(thermo, nsteps, 50)
    if dim == 2:
        fluid, tank = (0, a, 0, 2 * a), (L * a, wall_h * a)
    else:
        D = D if D is not None else a / 2
        fluid, tank = (0, a, 0, D, 0, 2 * a), (L * a, D, wall_h * a)
    extra = ("compute         xmax fluid reduce max x\n"
             "variable        front equal c_xmax+0.5*${l}\n"
             + _halt_at(t_end))
    if gate is not None:
        walls = [(a, f"$({_fmt(a)}+v_nb)", 0, 2.2 * a)]
        # the plate at the fluid's rest standoff (the fluid moves by one gap, the plate by two)
        post = (f"region          gate block {_fmt(a - l / 4)} $({_fmt(a)}+v_nb+0.25*v_l) 0 INF INF INF units box\n"
                "group           gater region gate\n"
                "group           gate intersect gater wall\n"
                "displace_atoms  gate move $(2*v_gap) 0 0 units box")
        extra = (f"velocity        gate set 0 {_fmt(gate)} 0 units box\n"
                 "fix             lift gate nve\n"
                 "fix             hold gate setforce 0 0 0\n"
                 "compute         kefluid fluid ke\n" + extra)
        comment += f"; gate lifted at {gate} m/s"
    deck = _tank(f"dam-break{'' if dim == 2 else '-3d'}", dim, l, fluid, tank, hfac, kernel, mu,
                 tol, dt, nsteps, thermo, adapt, dump, extra_thermo=" v_front",
                 extra_cmds=extra, comment=comment, inner_walls=walls,
                 touch=("y",), fix_extra=_words(fix_extra), post_gap=post, wall=wall)
    # the plate's kinetic energy (26 J at 4 m/s) would swamp the flow's in thermo's ke
    return deck.replace("custom step time ke ", "custom step time c_kefluid ") if gate is not None else deck


@_none_checked
def channel_planes(l=1.0e-3, n=20, hfac=1.2, dim=2):
    """(y0, y1): the no-slip planes of scenes.channel, half way between each wall's face row
    and the fluid's (the fluid n rows across at the walls' rest standoff gap: y0 = gap/2,
    y1 = n l + 3 gap/2), for its spacing l, hfac (h = hfac l) and dim."""
    _choice("channel_planes", "dim", dim, (2, 3))
    _positive("channel_planes", l=l, hfac=hfac)
    _hl_band("channel_planes", hfac)
    _counts("channel_planes", n=n)
    _, gap = _wall_layers("wendland", dim, hfac * l, l)
    return gap / 2, n * l + 1.5 * gap


@_none_checked
def channel(form="laplacian", wall="noslip", l=1.0e-3, n=20, nx=10, hfac=1.2, mu=1.0, g=0.1, top_u=0.0,
            tol=0.001, dt=5.0e-5, t_end=0.3, thermo=None, dump=0, dim=2, nz=4):
    """Channel periodic in x (and in z, nz columns deep, in 3D) between walls of boundary particles (3 layers at h = 1.2 l),
    n rows of fluid across at the walls' rest standoff: Poiseuille flow under fix gravity g
    along x, or Couette flow under the top wall moving at top_u (velocity, fix nve and fix
    setforce: a wall another fix moves). pair vcsph viscosity `form` mu with `wall` slip or
    noslip; fixed dt (below the viscous limit 0.125 h^2 rho/mu); the no-slip planes:
    channel_planes. Thermo:
    c_umean (the fluid's mean vx) and v_uexact, the steady mean of the analytic profile."""
    _common("channel", dim, None, l=l, hfac=hfac, dt=dt, t_end=t_end)
    _choice("channel", "form", form, ("laplacian", "standard"))
    _choice("channel", "wall", wall, ("noslip", "slip"))
    _counts("channel", n=n, nx=nx, nz=nz, dump=dump, **({} if thermo is None else {"thermo": thermo}))
    _tol("channel", tol)
    if n < 2 or nx < 1 or nz < 1:
        raise ValueError(f"channel: needs n >= 2 rows across and nx, nz >= 1 columns, got n={n}, nx={nx}, nz={nz}")
    _positive("channel", mu=mu)
    for key, v in (("g", g), ("top_u", top_u)):
        if not _finite(v):
            raise ValueError(f"channel: {key} must be a finite number, got {v!r}")
    _hl_band("channel", hfac)
    h, nu = hfac * l, mu / RHO_WATER
    if dt > 0.125 * h * h / nu:
        raise ValueError(f"channel: dt = {dt:g} s is above the viscous limit 0.125 h^2 rho/mu = "
                         f"{0.125 * h * h / nu:.3g} s; lower dt")
    nb, gap = _wall_layers("wendland", dim, h, l)
    y0, y1 = channel_planes(l, n, hfac, dim)
    nsteps = int(round(t_end / dt))
    thermo = _interval(thermo, nsteps, 30)
    # the steady mean over the rows, which sit evenly between y0 and y1
    exact = g / (12.0 * nu) * (y1 - y0) ** 2 + top_u / 2.0
    what = (f"Poiseuille g={_fmt(g)}" if g else "") + (" + " if g and top_u else "") + \
        (f"Couette top wall at {_fmt(top_u)} m/s" if top_u else "")
    lines = _header("channel", dim, f"{what or 'fluid at rest'}, viscosity {form} {_fmt(mu)}, wall {wall}",
                    l, h, nsteps, nb) + [
             f"variable        H equal {n}*${{l}}               # fluid rows across",
             "",
             "units           si",
             f"dimension       {dim}",
             "boundary        p f p",
             "atom_style      atomic",
             "atom_modify     map array",
             "lattice         sq ${l} origin 0.5 0.5 0.0" if dim == 2 else "lattice         sc ${l} origin 0.5 0.5 0.5",
             f"region          box block 0 $({nx}*v_l) $(-v_nb-v_l) $(v_H+v_nb+v_l) "
             + ("$(-0.5*v_l) $(0.5*v_l) units box" if dim == 2 else f"0 $({nz}*v_l) units box"),
             "create_box      2 box",
             f"region          fluid block 0 $({nx}*v_l) 0 ${{H}} INF INF units box",
             f"region          lo block 0 $({nx}*v_l) -${{nb}} 0 INF INF units box",
             f"region          hi block 0 $({nx}*v_l) ${{H}} $(v_H+v_nb) INF INF units box",
             "create_atoms    1 region fluid",
             "create_atoms    2 region lo",
             "create_atoms    2 region hi",
             f"mass            * $(v_rho*v_l^{dim})",
             "group           fluid type 1",
             "group           wall type 2",
             "group           top region hi",
             f"variable        gap equal {gap:.6g}          # rest standoff beyond one spacing (ALGORITHM.md 6)",
             "displace_atoms  fluid move 0 ${gap} 0 units box",
             "displace_atoms  top move 0 $(2*v_gap) 0 units box",
             "",
             f"pair_style      vcsph ${{h}} kernel wendland viscosity {form} {_fmt(mu)} wall {wall}",
             "pair_coeff      * *",
             "neighbor        ${l} bin",
             "neigh_modify    every 1 delay 0 check yes",
             "",
             f"fix             push fluid gravity {_fmt(g)} vector 1 0 0",
             f"fix             sph fluid vcsph boundary wall tol {_fmt(tol)}",
             "compute         sph fluid vcsph/atom",
             ]
    if top_u:
        lines += [f"velocity        top set {_fmt(top_u)} 0 0 units box",
                  "fix             lift top nve",
                  "fix             hold top setforce 0 0 0"]
    lines += [f"timestep        {_fmt(dt)}",
              "",
              "compute         umean fluid reduce ave vx",
              f"variable        uexact equal {exact:.10g}     # the analytic profile's steady mean (m/s)",
              "compute         kefluid fluid ke",
              "# f_sph: 1 iterations, 2 mean density error, 3 max density error, 4 dt, 5 fluid volume, 6 mean iterations, 7 unconverged steps",
              "thermo_style    custom step time c_kefluid f_sph[1] f_sph[2] f_sph[3] c_umean v_uexact",
              "thermo_modify   norm no format float %.10g",
              f"thermo          {thermo}"]
    if dump:
        lines += [f"dump            d fluid custom {dump} dump.channel.lammpstrj id type x y z vx vy vz c_sph[1] c_sph[4]",
                  "dump_modify     d sort id"]
    lines += ["run             ${nsteps}", ""]
    return "\n".join(lines)


@_none_checked
def sloshing_omega(W, H, g=G):
    """Linear theory: angular frequency sqrt(g k tanh(k H)), k = pi/W, of the first sloshing
    mode of water H deep in a tank W wide (free-slip walls)."""
    _positive("sloshing_omega", W=W, H=H, g=g)
    k = math.pi / W
    return math.sqrt(g * k * math.tanh(k * H))


@_none_checked
def sloshing(W=0.2, H=0.1, l=0.005, steepness=0.1, periods=1.6, settle=1.0, hfac=1.2,
             kernel="wendland", mu=WATER_MU, tol=0.01, dt=2.0e-4, adapt=(5.0e-4, 0.25), thermo=5,
             dump=0):
    """First sloshing mode of a 2D tank against linear theory. The water (W wide, H deep)
    first settles until t = `settle` s under a fix viscous (damping time 0.025 s), then gets
    the velocity of the linear mode at its phase of maximum speed: potential flow
    u = -B k sin(kx) cosh(ky)/cosh(kH), v = B k cos(kx) sinh(ky)/cosh(kH), k = pi/W, x and y
    from the fluid's corner, with B k tanh(kH) = A omega, surface amplitude A = steepness/k.
    It runs `periods` periods of the linear mode (sloshing_omega); thermo column c_umean
    (the fluid's mean x velocity) oscillates as cos(omega (t - settle))."""
    _common("sloshing", 2, adapt, W=W, H=H, l=l, steepness=steepness, periods=periods,
            settle=settle, hfac=hfac, dt=dt)
    if steepness >= 0.5:
        raise ValueError(f"sloshing: steepness A k must be small (linear theory), got {steepness!r}")
    _whole("sloshing", l, W=W, H=H)
    k = math.pi / W
    omega = sloshing_omega(W, H)
    period = 2.0 * math.pi / omega
    Bk = steepness / k * omega / math.tanh(k * H)
    # step counts bound the runs (adapt grows dt from the first); fix halt ends them in time
    nsettle = int(math.ceil(settle / dt))
    nsteps = int(math.ceil(periods * period / dt))
    mode = (f"variable        kk equal {k!r}                # mode 1: k = pi/W\n"
            f"variable        Bk equal {Bk!r}     # B k = A omega / tanh(kH), A = {steepness / k:.4g} m\n"
            f"variable        chH equal {math.cosh(k * H)!r}\n"
            "variable        xr atom v_kk*(x-v_gap)\n"
            "variable        yr atom v_kk*(y-v_gap)\n"
            "variable        ux atom -v_Bk*sin(v_xr)*0.5*(exp(v_yr)+exp(-v_yr))/v_chH\n"
            "variable        uy atom v_Bk*cos(v_xr)*0.5*(exp(v_yr)-exp(-v_yr))/v_chH\n"
            "compute         umean fluid reduce ave vx\n"
            + _halt_at(settle + periods * period))
    settle_cmds = (f"variable        tsettle index {_fmt(settle)}\n"
                   f"variable        nsettle index {nsettle}\n"
                   "fix             settled all halt 1 v_tnow >= ${tsettle} error continue\n"
                   "run             ${nsettle}\n"
                   "unfix           settled\n"
                   "unfix           damp\n"
                   "velocity        fluid set v_ux v_uy 0 units box\n")
    deck = _tank("sloshing", 2, l, (0, W, 0, H), (W, H * 1.5), hfac, kernel, mu, tol, dt, nsteps,
                 thermo, adapt, dump, extra_thermo=" c_umean", extra_cmds=mode, touch=("x",),
                 comment=(f"tank W={W} H={H} l={l}, A k={steepness}: linear theory omega = "
                          f"{omega:.6g} rad/s, period {period:.6g} s"))
    # the settling damper (unfixed after the settle run) is defined before fix vcsph, whose
    # adapt takes its first step from the setup forces of the fixes defined before it
    deck = deck.replace("fix             sph ", "fix             damp fluid viscous $(v_rho*v_l^2/0.025)\n"
                        "fix             sph ", 1)
    return deck.replace("run             ${nsteps}", settle_cmds + "run             ${nsteps}", 1)


def schedule_expr(points):
    """LAMMPS equal-style expression of a piecewise-linear ratio r(time) through
    points [(t0, r0), (t1, r1), ...], constant before t0 and after the last point."""
    if not points:
        raise ValueError("schedule_expr: no points")
    if isinstance(points, str) or not all(
            isinstance(p, (tuple, list)) and len(p) == 2 and all(_finite(v) for v in p) for p in points):
        raise ValueError(f"schedule_expr: points must be (time, ratio) pairs of finite numbers, got {points!r}")
    if any(tb <= ta for (ta, _), (tb, _) in zip(points, points[1:])):
        raise ValueError(f"schedule_expr: the times must increase, got {[t for t, _ in points]}")
    if any(not r > 0 for _, r in points):
        raise ValueError(f"schedule_expr: the ratios must be > 0, got {[r for _, r in points]}")
    r0, terms = points[0][1], []
    for (ta, ra), (tb, rb) in zip(points, points[1:]):
        if rb != ra:
            # clamp((t - ta)/(tb - ta), 0, 1) with LAMMPS's logical operators
            terms.append(f"{_fmt(rb - ra)}*((time>{_fmt(ta)})*(time<{_fmt(tb)})*(time-{_fmt(ta)})/{_fmt(tb - ta)}"
                         f"+(time>={_fmt(tb)}))")
    return f'"{_fmt(r0)}' + "".join(("" if t.startswith("-") else "+") + t for t in terms) + '"'


def _words(extra):
    """More fix vcsph keywords, appended after one space however the caller spaced them."""
    return " " + " ".join(str(extra).split()) if str(extra).strip() else ""


def _bucket_layout(dim, l0, Wb, hfac, schedule):
    """(r0, h, wall thickness nb, inner left face x0) of scenes.bucket; checks the schedule."""
    schedule_expr(schedule)    # checks the points
    r0 = schedule[0][1]
    h = hfac * l0 / r0 ** (1.0 / dim)
    nb = math.ceil(2.0 * h / l0 - 1e-9) * l0
    # room for the overflow beside the bucket, on a cell face (not on a lattice site, which the
    # fluid and the wall blocks meeting there would both claim)
    return r0, h, nb, 2 * nb + _on_lattice(0.2 * Wb, l0)


@_none_checked
def bucket_x0(dim=2, l0=0.005, Wb=0.2, hfac=1.3, schedule=None):
    """x of the bucket's inner left face in scenes.bucket (its right face is x0 + Wb), for the
    bucket's dim, l0, Wb, hfac and schedule."""
    _choice("bucket_x0", "dim", dim, (2, 3))
    _positive("bucket_x0", l0=l0, Wb=Wb, hfac=hfac)
    return _bucket_layout(dim, l0, Wb, hfac, PAPER_BUCKET if schedule is None else schedule)[3]


PAPER_BUCKET = [(0.0, 1.5), (0.3, 1.5), (0.8, 1.0), (1.2, 1.0), (1.7, 2.0)]


@_none_checked
def bucket(dim=2, l0=0.005, Wb=0.2, H150=0.12, Hb=0.14, hfac=1.3, kernel="wendland",
           mu=WATER_MU, tol=0.01, schedule=PAPER_BUCKET, t_end=2.2, dt=2.0e-4,
           adapt=(5.0e-4, 0.25), thermo=None, dump=0, D=None):
    """Paper Fig. 1: fluid in an open bucket starts at 150 % volume, contracts to 100 %,
    expands to 200 % and overflows. l0 is the spacing at the start (r = schedule[0]);
    V_ref = l0^d / r0, h = hfac * V_ref^(1/d); masses rho V_ref."""
    _common("bucket", dim, adapt, l0=l0, Wb=Wb, H150=H150, Hb=Hb, hfac=hfac, dt=dt, t_end=t_end, D=D)
    _below("bucket", "H150", "Hb", H150=H150, Hb=Hb)
    _whole("bucket", l0, Wb=Wb, H150=H150, **({"D": D if D is not None else Wb} if dim == 3 else {}))
    r0, h, nb, x0 = _bucket_layout(dim, l0, Wb, hfac, schedule)
    # h/l = hfac / r^(1/d) over the schedule: inside fix vcsph's band at its largest and smallest r
    _band_at_largest("bucket", hfac, max(r for _, r in schedule), dim)
    _band_at_largest("bucket", hfac, min(r for _, r in schedule), dim)
    L = 2 * x0 + Wb
    nsteps = int(round(t_end / dt))
    thermo = _interval(thermo, nsteps, 100)
    if dim == 2:
        fluid, tank = (x0, x0 + Wb, 0, H150), (L, Hb * 1.6)
        walls = [(x0 - nb, x0, 0, Hb), (x0 + Wb, x0 + Wb + nb, 0, Hb)]
    else:
        D = D if D is not None else Wb
        fluid, tank = (x0, x0 + Wb, x0, x0 + D, 0, H150), (L, 2 * x0 + D, Hb * 1.6)
        walls = [(x0 - nb, x0, x0 - nb, x0 + D + nb, 0, Hb), (x0 + Wb, x0 + Wb + nb, x0 - nb, x0 + D + nb, 0, Hb),
                 (x0, x0 + Wb, x0 - nb, x0, 0, Hb), (x0, x0 + Wb, x0 + D, x0 + D + nb, 0, Hb)]
    area = Wb * (D if dim == 3 else 1.0)
    pre = (f"variable        vref equal {_fmt(l0)}^{dim}/{_fmt(r0)}     # V_ref: 100 % volume\n"
           f"variable        ratio equal {schedule_expr(schedule)}\n"
           f"variable        target equal v_ratio*count(fluid)*v_vref   # scheduled volume\n"
           + _halt_at(t_end))
    mass = f"$({_fmt(RHO_WATER)}*{_fmt(l0)}^{dim}/{_fmt(r0)})"
    return _tank(f"bucket{'' if dim == 2 else '-3d'}", dim, l0, fluid, tank, 0.0, kernel, mu, tol, dt,
                 nsteps, thermo, adapt, dump, extra_thermo=" v_ratio v_target", h=h, mass=mass,
                 inner_walls=walls, pre_fix=pre, fix_extra=" vref v_vref volume fluid v_ratio",
                 touch=("x", "y"), far_x=x0 + Wb, far_y=x0 + (D if dim == 3 else 0.0),
                 comment=f"bucket {Wb} wide, {Hb} high (area {area:.4g}); r(t) {schedule}")


def _column(name, dim, l, W, H, D, t_end, dt, thermo):
    """(up, nsteps, thermo, fluid, tank) of a column W wide (and D deep in 3D) and H high in a
    tank of that size and 2.2 H height: the layout that rayleigh_taylor and bubbles share."""
    _whole(name, l, W=W, H=H, **({"D": D if D is not None else W} if dim == 3 else {}))
    nsteps = int(round(t_end / dt))
    if dim == 2:
        fluid, tank = (0, W, 0, H), (W, 2.2 * H)
    else:
        D = D if D is not None else W
        fluid, tank = (0, W, 0, D, 0, H), (W, D, 2.2 * H)
    return ("y" if dim == 2 else "z"), nsteps, _interval(thermo, nsteps, 100), fluid, tank


@_none_checked
def rayleigh_taylor(dim=2, l=0.005, W=0.2, H1=0.1, H=0.2, A=0.01, ratio=2.0, ramp=(0.1, 0.6),
                    density="weighted", hfac=1.3, kernel="wendland", mu=WATER_MU, tol=0.01,
                    t_end=1.67, dt=2.0e-4, adapt=(5.0e-4, 0.25), thermo=None, dump=0, D=None,
                    surface="relative"):
    """Paper Fig. 4: two layers of equal-volume particles with a wavy interface
    y = H1 + A cos(2 pi x / W); the lower layer (type 1, group lower) grows to `ratio` times
    its volume over `ramp` and rises through the upper one (type 3, group upper).
    density: weighted (paper Eq. 8 and 10) or unweighted (Solenthaler & Pajarola 2008).
    surface: fix vcsph keyword `surface` (relative: no pairing of zero-pressure surface
    particles where the rising layer reaches the free surface; doc/fix_vcsph.rst)."""
    _common("rayleigh_taylor", dim, adapt, l=l, W=W, H1=H1, H=H, ratio=ratio, hfac=hfac, t_end=t_end, dt=dt, D=D)
    _below("rayleigh_taylor", "H1", "H", H1=H1, H=H)
    _choice("rayleigh_taylor", "density", density, ("weighted", "unweighted"))
    _choice("rayleigh_taylor", "surface", surface, ("floor", "relative", "bilateral"))
    if not _finite(A):
        raise ValueError(f"rayleigh_taylor: A (interface amplitude, m) must be a finite number, got {A!r}")
    if not abs(A) < min(H1, H - H1):
        raise ValueError(f"rayleigh_taylor: |A| = {abs(A)!r} must be below both layers' depths "
                         f"(H1 = {H1!r}, H - H1 = {H - H1!r}), or whole columns hold one layer")
    _ramp("rayleigh_taylor", ramp, t_end)
    _band_at_largest("rayleigh_taylor", hfac, ratio, dim)
    up, nsteps, thermo, fluid, tank = _column("rayleigh_taylor", dim, l, W, H, D, t_end, dt, thermo)
    h = hfac * l
    post = (f'variable        wavy atom "{up}<{_fmt(H1)}+{_fmt(A)}*cos(2*PI*x/{_fmt(W)})"\n'
            "group           lowtmp variable wavy\n"
            "group           alltmp type 1\n"
            "group           uptmp subtract alltmp lowtmp\n"
            "set             group uptmp type 3\n"
            "group           lowtmp delete\ngroup           alltmp delete\ngroup           uptmp delete")
    pre = ("group           lower type 1\ngroup           upper type 3\n"
           f"variable        ratio equal {schedule_expr([(ramp[0], 1.0), (ramp[1], ratio)])}\n"
           + _halt_at(t_end))
    name = f"rayleigh-taylor{'' if density == 'weighted' else '-unweighted'}{'' if dim == 2 else '-3d'}"
    return _tank(name, dim, l, fluid, tank, hfac, kernel, mu, tol, dt, nsteps, thermo, adapt, dump,
                 extra_thermo=" v_ratio", h=h, post_atoms=post, pre_fix=pre,
                 fix_extra=f" volume lower v_ratio density {density}" + ("" if surface == "floor" else f" surface {surface}"),
                 touch=("x", "y"),
                 comment=f"lower layer V x{ratio} over t in {ramp}; density {density}")


@_none_checked
def bubbles(dim=2, l=0.005, W=0.2, H=0.2, every=7, ratio=3.0, ramp=(0.1, 0.6), hfac=1.6,
            kernel="wendland", mu=WATER_MU, tol=0.01, t_end=1.5, dt=2.0e-4, adapt=(5.0e-4, 0.25),
            thermo=None, dump=0, D=None, surface="relative"):
    """A liquid full of bubbles: every `every`-th fluid particle (by atom ID) of the lower
    half of a column (type 3, group bubbles) grows to `ratio` times its volume over `ramp`
    at constant mass, so it becomes lighter than the liquid around it and rises through it,
    and the liquid level rises by the volume the bubbles gain. Thermo c_yb is the bubbles'
    mean height, c_top the highest fluid particle's. hfac is chosen for the grown bubbles
    (h/l = hfac / ratio^(1/d) >= 0.85: 0.92 at the defaults). surface: fix vcsph keyword
    `surface` (relative: zero-pressure particles at the free surface, where the bubbles
    gather, do not pair; doc/fix_vcsph.rst)."""
    _common("bubbles", dim, adapt, l=l, W=W, H=H, ratio=ratio, hfac=hfac, t_end=t_end, dt=dt, D=D)
    _choice("bubbles", "surface", surface, ("floor", "relative", "bilateral"))
    if not (isinstance(every, numbers.Integral) and not isinstance(every, bool) and every >= 1):
        raise ValueError(f"bubbles: every (one bubble per this many lower-half particles) must be an "
                         f"integer >= 1, got {every!r}")
    _ramp("bubbles", ramp, t_end)
    _band_at_largest("bubbles", hfac, ratio, dim)
    up, nsteps, thermo, fluid, tank = _column("bubbles", dim, l, W, H, D, t_end, dt, thermo)
    # fluid atoms only (type 1): the walls, created after them, share the ID sequence
    post = (f'variable        bub atom "(type==1)*({up}<{_fmt(H / 2)})*((id%{every})==0)"\n'
            "group           bubtmp variable bub\n"
            "set             group bubtmp type 3\n"
            "group           bubtmp delete")
    pre = ("group           bubbles type 3\n"
           f"variable        ratio equal {schedule_expr([(ramp[0], 1.0), (ramp[1], ratio)])}\n"
           f"compute         yb bubbles reduce ave {up}\n"
           f"compute         top fluid reduce max {up}\n"
           + _halt_at(t_end))
    lo, hi = min(ratio, 1.0), max(ratio, 1.0)
    return _tank("bubbles" + ("" if dim == 2 else "-3d"), dim, l, fluid, tank, hfac, kernel, mu, tol,
                 dt, nsteps, thermo, adapt, dump, extra_thermo=" v_ratio c_yb c_top", h=hfac * l,
                 post_atoms=post, pre_fix=pre,
                 fix_extra=f" volume bubbles v_ratio vrange {_fmt(lo)} {_fmt(hi)}"
                 + ("" if surface == "floor" else f" surface {surface}"),
                 touch=("x", "y"),
                 comment=f"every {every}th particle of the lower half grows to V x{ratio} over t in {ramp}")


@_none_checked
def snow_compaction(dim=2, l=0.005, W=0.2, H=0.1, ratio=0.5, ramp=(0.1, 1.1), phi=35.0, cohesion=0.0,
                    rate=1.0, rho=400.0, hfac=1.1, t_end=1.5, dt=2.0e-4, adapt=(5.0e-4, 0.25),
                    pressurememory=False, thermo=None, dump=0, D=None, name="snow-compaction"):
    """Snow compacting: a granular layer of density rho (kg/m^d) filling a box W wide (and D
    deep in 3D) to H, whose particles shrink to `ratio` (< 1) times their volume over `ramp`
    at constant mass. Granular pressure only pushes (ALGORITHM.md 8), so the layer contracts
    as its weight compacts it: in the box, whose walls fix its width, its height follows
    ratio x H. Thermo c_yb is the layer's mean height, v_yb0 the mean height of a layer that
    compacts with the schedule keeping its width, ratio(t) H/2, c_top the highest particle's.
    A cohesion well above the layer's weight stress rho g H holds its skeleton instead, and
    the shrinking grains leave pores (pressurememory: fix vcsph keyword, yes for a cohesive
    skeleton that must not creep; doc/granular_limits.rst). hfac is h/l at the start (h/l
    grows to hfac / ratio^(1/d): 1.56 in 2D at the defaults)."""
    _common("snow_compaction", dim, adapt, l=l, W=W, H=H, ratio=ratio, hfac=hfac, t_end=t_end, dt=dt, D=D)
    _granular("snow_compaction", phi, cohesion, rate)
    _positive("snow_compaction", rho=rho)
    if not ratio < 1.0:
        raise ValueError(f"snow_compaction: ratio must be below 1 (the grains shrink), got {ratio!r}")
    if not isinstance(pressurememory, (bool, np.bool_)):  # NumPy's too
        raise ValueError(f"snow_compaction: pressurememory is True or False, got {pressurememory!r}")
    _ramp("snow_compaction", ramp, t_end)
    _band_at_largest("snow_compaction", hfac, ratio, dim)
    up, nsteps, thermo, fluid, tank = _column("snow_compaction", dim, l, W, H, D, t_end, dt, thermo)
    pre = (f"variable        ratio equal {schedule_expr([(ramp[0], 1.0), (ramp[1], ratio)])}\n"
           f"compute         yb fluid reduce ave {up}\n"
           f"compute         top fluid reduce max {up}\n"
           f"variable        yb0 equal v_ratio*{_fmt(H / 2)}\n"
           + _halt_at(t_end))
    return _tank(name + ("" if dim == 2 else "-3d"), dim, l, fluid, tank, hfac, "wendland", 0.0,
                 0.01, dt, nsteps, thermo, adapt, dump, extra_thermo=" v_ratio c_yb v_yb0 c_top", pre_fix=pre,
                 rho=rho,
                 fix_extra=f" volume fluid v_ratio vrange {_fmt(ratio)} 1 surface relative granular fluid "
                 f"{_fmt(phi)} {_fmt(cohesion)} {_fmt(rate)}" + (" pressurememory yes" if pressurememory else ""),
                 touch=("x", "y"),
                 comment=f"granular layer {W} x {H}, V x{ratio} over {ramp}, phi={phi}, C={cohesion}")


@_none_checked
def two_layer_column(dim=2, l=0.01, W=0.2, H1=0.2, H=0.4, hfac=1.6, kernel="wendland",
                     mu=WATER_MU, tol=0.01, dt=1.0e-3, nsteps=1000, thermo=100, dump=0, D=None,
                     density="weighted"):
    """A resting column whose upper part (type 3, y > H1) has twice the particle volume of
    the lower part (type 1), at equal masses: density rho below, rho/2 above. h = hfac * l
    (1.6: h/l = 1.13 above, where the large particles keep 12 lattice neighbours; at 1.3 they
    have 8 and the small particles crowd the interface by 6 %, measured in tests/test_interfaces)."""
    if dim != 2:
        raise ValueError("two_layer_column: 2D only")
    _common("two_layer_column", dim, l=l, W=W, H1=H1, H=H, hfac=hfac, dt=dt)
    _below("two_layer_column", "H1", "H", H1=H1, H=H)
    _whole("two_layer_column", l, W=W, H1=H1)
    _choice("two_layer_column", "density", density, ("weighted", "unweighted"))
    _band_at_largest("two_layer_column", hfac, 2.0, dim)  # the upper particles: h/l = hfac / 2^(1/d)
    l2 = l * 2.0 ** (1.0 / dim)
    oy = (H1 / l2 + 0.5) % 1.0
    post = (f"lattice         sq {_fmt(l2)} origin 0.5 {oy:.12g} 0.0\n"
            f"region          upper block 0 {_fmt(W)} {_fmt(H1)} {_fmt(H)} INF INF units box\n"
            "create_atoms    3 region upper\n"
            "lattice         sq ${l} origin 0.5 0.5 0.0")
    pre = (f'variable        vref atom "(type==3)*{_fmt(2 * l**dim)}+(type!=3)*{_fmt(l**dim)}"\n'
           "group           lower type 1\ngroup           upper type 3")
    fluid, tank = (0, W, 0, H1), (W, H * 1.2)
    return _tank("two-layer-column", dim, l, fluid, tank, hfac, kernel, mu, tol, dt, nsteps, thermo,
                 None, dump, h=hfac * l, post_atoms=post, pre_fix=pre,
                 fix_extra=" vref v_vref" + ("" if density == "weighted" else " density unweighted"),
                 touch=("x",), comment=f"lower {H1} at spacing {l}, upper to {H} at {l2:.4g} (V x2, equal masses)")


@_none_checked
def column_collapse(dim=2, a=0.05, aspect=1.0, l=None, L=None, phi=30.0, cohesion=0.0, rate=1.0,
                    hfac=1.3, kernel="wendland", tol=0.01, t_end=1.0, dt=2.0e-4,
                    adapt=(5.0e-4, 0.25), thermo=None, dump=0, D=None, extra_fix="", name=None, comment=None):
    """Granular column collapse (2D planar, or 3D with depth D, default a): a column a wide
    and aspect*a high at the back wall of a long tank, released at t = 0. Granular mode of fix
    vcsph (ALGORITHM.md 8): friction angle phi (deg), cohesion (Pa), cohesion-intensity rate
    (1/s); no viscosity. a (and D) must be whole numbers of l (default l: a / ceil(12 a /
    min(a, H)), at least 12 spacings across the smaller side); the height is filled with whole
    rows, round(aspect a / l) of them. Thermo column v_front is the deposit's front x (m); the
    runout is (front - a)/a."""
    _common("column_collapse", dim, adapt, a=a, aspect=aspect, l=l, L=L, hfac=hfac, t_end=t_end, dt=dt, D=D)
    _granular("column_collapse", phi, cohesion, rate)
    H = aspect * a
    # at least 12 spacings across the smaller side, and a whole number across a (a low column,
    # H = 0.7 a: a / 18, not H / 12, which gave a/l = 17.1 and a rounded column width)
    l = l if l is not None else a / math.ceil(12.0 * a / min(a, H) - 1e-9)
    L = L if L is not None else max(4.0, 3.0 * aspect + 2.0)
    if not L > 1:  # L is the tank's length in column widths
        raise ValueError(f"column_collapse: the tank must be longer than the column (L > 1), got L={L!r}")
    _whole("column_collapse", l, a=a, **({"D": D if D is not None else a} if dim == 3 else {}))
    nsteps = int(round(t_end / dt))
    thermo = _interval(thermo, nsteps, 50)
    if dim == 2:
        fluid, tank = (0, a, 0, H), (L * a, 1.2 * H)
    else:
        D = D if D is not None else a
        fluid, tank = (0, a, 0, D, 0, H), (L * a, D, 1.2 * H)
    extra = ("compute         xmax fluid reduce max x\n"
             "variable        front equal c_xmax+0.5*${l}\n"
             + _halt_at(t_end))
    name = name or f"column-collapse{'' if dim == 2 else '-3d'}"
    return _tank(name, dim, l, fluid, tank, hfac, kernel, 0.0,
                 tol, dt, nsteps, thermo, adapt, dump, extra_thermo=" v_front", extra_cmds=extra,
                 fix_extra=f" granular fluid {_fmt(phi)} {_fmt(cohesion)} {_fmt(rate)}" + _words(extra_fix),
                 touch=("y",), comment=comment or f"granular column a={a} aspect={aspect} phi={phi} C={cohesion}")


def critical_height(cohesion, phi, rho=RHO_WATER):
    """Mohr-Coulomb critical height of a vertical cut, H_c = 4 c / (rho g) tan(45 + phi/2) (m),
    of cohesion c (Pa), friction angle phi (degrees) and density rho."""
    _granular("critical_height", phi, cohesion, 0.0)
    _positive("critical_height", rho=rho)
    return 4.0 * cohesion / (rho * G) * math.tan(math.radians(45.0 + 0.5 * phi))


@_none_checked
def cohesive_cut(height=0.5, a=0.05, phi=30.0, cohesion=200.0, memory=True, t_end=1.5, dump=0,
                 name="cohesive-cut", **kw):
    """Issue 4 item 4: a free-standing cohesive column (a vertical cut) `height` times the
    Mohr-Coulomb critical height high, a wide, at the back wall, released at t = 0 (2D; kw go
    to column_collapse).
    memory: `pressurememory yes`, with which a cut below H_c stands (doc/fix_vcsph.rst).
    No cohesion loss (rate 0), so the cut keeps its strength while it deforms."""
    _positive("cohesive_cut", height=height, a=a, cohesion=cohesion)
    Hc = critical_height(cohesion, phi)
    return column_collapse(a=a, aspect=height * Hc / a, phi=phi, cohesion=cohesion, rate=0.0, t_end=t_end,
                           dump=dump, name=name, extra_fix=" pressurememory yes" if memory else "",
                           comment=f"cohesive cut {_fmt(height)} H_c (H_c = {Hc:.4f} m) "
                                   f"a={a} phi={phi} C={cohesion}", **kw)


@_none_checked
def instant_snow(dim=2, a=0.06, H=0.06, l=0.005, ratio=3.0, ramp=(0.2, 1.2), phi=35.0,
                 cohesion=0.0, rate=1.0, hfac=1.5, t_end=1.6, dt=2.0e-4, adapt=(5.0e-4, 0.25),
                 L=None, thermo=None, dump=0, D=None):
    """Paper Fig. 3, 'instant snow': a granular pile (a wide, H high, centred on a floor, its
    faces on cell faces of the lattice) whose particles grow to `ratio` times their volume over
    `ramp`; it must spread, not compress. h = hfac l must stay at h/l >= 0.7 at the largest
    volume (h/l = hfac/r^(1/d); the default hfac and ratio give 1.04 in 2D), or the builder
    refuses."""
    _common("instant_snow", dim, adapt, a=a, H=H, l=l, ratio=ratio, hfac=hfac, t_end=t_end, dt=dt, L=L, D=D)
    _granular("instant_snow", phi, cohesion, rate)
    _ramp("instant_snow", ramp, t_end)
    _band_at_largest("instant_snow", hfac, ratio, dim)
    _whole("instant_snow", l, a=a, H=H)
    L = L if L is not None else 8.0 * a
    _below("instant_snow", "a", "L", a=a, L=L)  # the pile inside the floor's length
    if dim == 3 and D is not None:
        _below("instant_snow", "a", "D", a=a, D=D)
    nsteps = int(round(t_end / dt))
    thermo = _interval(thermo, nsteps, 80)
    x0 = _on_lattice(0.5 * (L - a), l, down=True)  # down: the pile stays on the floor
    if dim == 2:
        fluid, tank = (x0, x0 + a, 0, H), (L, 2.0 * H)
    else:
        D = D if D is not None else L
        y0 = _on_lattice(0.5 * (D - a), l, down=True)
        fluid, tank = (x0, x0 + a, y0, y0 + a, 0, H), (L, D, 2.0 * H)
    pre = (f"variable        ratio equal {schedule_expr([(ramp[0], 1.0), (ramp[1], ratio)])}\n"
           "variable        target equal v_ratio*count(fluid)*${l}^" + str(dim) + "\n"
           + _halt_at(t_end))
    return _tank(f"instant-snow{'' if dim == 2 else '-3d'}", dim, l, fluid, tank, hfac, "wendland", 0.0,
                 0.01, dt, nsteps, thermo, adapt, dump, extra_thermo=" v_ratio v_target", pre_fix=pre,
                 fix_extra=f" volume fluid v_ratio granular fluid {_fmt(phi)} {_fmt(cohesion)} {_fmt(rate)}",
                 comment=f"granular pile {a} x {H}, V x{ratio} over {ramp}, phi={phi}")


@_none_checked
def sand_pile(dim=2, H=0.09, theta0=60.0, l=0.003, phi=30.0, cohesion=0.0, rate=1.0, hfac=1.3,
              dpfit="shear", t_end=1.5, dt=2.0e-4, adapt=(5.0e-4, 0.25), L=None, thermo=None,
              dump=0, extra_fix=""):
    """Sand pile (2D): a triangular heap H high with flanks at theta0 degrees, centred on a
    floor, released at t = 0. A heap steeper than its angle of repose slumps until its flanks
    reach it (analysis.heap_angles measures them); dpfit shear is the cone that holds an
    infinite slope at phi (ALGORITHM.md 8)."""
    if dim != 2:
        raise ValueError("sand_pile: 2D only")
    _common("sand_pile", dim, adapt, H=H, l=l, hfac=hfac, t_end=t_end, dt=dt, L=L)
    _choice("sand_pile", "dpfit", dpfit, ("shear", "bui"))
    _granular("sand_pile", phi, cohesion, rate)
    if not (isinstance(theta0, numbers.Real) and 0 < theta0 < 90):
        raise ValueError(f"sand_pile: theta0 (flank angle, degrees) must be in (0, 90), got {theta0!r}")
    half = H / math.tan(math.radians(theta0))
    L = L if L is not None else 2.0 * half + 2.5 * H / math.tan(math.radians(max(phi - 10.0, 5.0)))
    if not 2.0 * half < L:
        raise ValueError(f"sand_pile: the heap's base 2 H / tan(theta0) = {2.0 * half:.6g} must be shorter "
                         f"than the floor L, got L={L!r}")
    xc = 0.5 * L
    nsteps = int(round(t_end / dt))
    thermo = _interval(thermo, nsteps, 50)
    t, c = math.sin(math.radians(theta0)), math.cos(math.radians(theta0))
    cut = (f"region          flankL plane {_fmt(xc)} {_fmt(H)} 0 {-t:.6g} {c:.6g} 0 units box\n"
           f"region          flankR plane {_fmt(xc)} {_fmt(H)} 0 {t:.6g} {c:.6g} 0 units box\n"
           "region          above union 2 flankL flankR\n"
           "region          cut intersect 2 fluid above\n"
           "delete_atoms    region cut")
    extra = ("compute         ymax fluid reduce max y\n"
             "variable        top equal c_ymax+0.5*${l}\n"
             + _halt_at(t_end))
    fix = f" granular fluid {_fmt(phi)} {_fmt(cohesion)} {_fmt(rate)}" + (" dpfit shear" if dpfit == "shear" else "")
    return _tank("sand-pile", dim, l, (xc - half, xc + half, 0, H), (L, 1.2 * H), hfac, "wendland", 0.0,
                 0.01, dt, nsteps, thermo, adapt, dump, extra_thermo=" v_top", extra_cmds=extra,
                 post_atoms=cut, fix_extra=fix + _words(extra_fix),
                 comment=f"heap H={H} flanks {theta0} deg, phi={phi} C={cohesion}")


EXAMPLES = {
    "examples/hydrostatic/in.hydrostatic": lambda: hydrostatic(dim=2),
    "examples/hydrostatic/in.hydrostatic-3d": lambda: hydrostatic(dim=3, l=0.02, W=0.2, H=0.3, D=0.1, dt=1.0e-3, nsteps=600),
    "examples/dam-break/in.dam-break": lambda: dam_break(dim=2, dump=250),
    "examples/dam-break/in.dam-break-3d": lambda: dam_break(dim=3, a=0.1, l=0.01, D=0.05, t_end=0.15),
    "examples/bucket/in.bucket": lambda: bucket(dim=2, dump=500),
    "examples/two-layer-column/in.two-layer-column": lambda: two_layer_column(dump=1000),
    "examples/column-collapse/in.column-collapse": lambda: column_collapse(aspect=2.0, dump=1000),
    "examples/sand-pile/in.sand-pile": lambda: sand_pile(phi=30.0, theta0=36.0, dump=500),
    "examples/cohesive-cut/in.cohesive-cut": lambda: cohesive_cut(height=0.5, dump=1000),
    "examples/cohesive-cut/in.cohesive-cut-tall": lambda: cohesive_cut(height=2.0, t_end=0.5, dump=500,
                                                                        name="cohesive-cut-tall"),
    "examples/instant-snow/in.instant-snow": lambda: instant_snow(l=0.003, dump=800),
    "examples/instant-snow/in.instant-snow-3d": lambda: instant_snow(dim=3, l=0.006, L=0.3, dump=0),
    "examples/rayleigh-taylor/in.rayleigh-taylor": lambda: rayleigh_taylor(dump=1000),
    "examples/rayleigh-taylor/in.rayleigh-taylor-unweighted": lambda: rayleigh_taylor(dump=1000, density="unweighted"),
    "examples/bubbles/in.bubbles": lambda: bubbles(dump=500),
    "examples/snow-compaction/in.snow-compaction": lambda: snow_compaction(dump=1000),
    "examples/snow-compaction/in.snow-compaction-cohesive": lambda: snow_compaction(
        cohesion=1000.0, pressurememory=True, dump=1000, name="snow-compaction-cohesive"),
    "examples/sloshing/in.sloshing": lambda: sloshing(),
    "examples/channel/in.channel": lambda: channel(dump=6000),
    "examples/channel/in.channel-couette": lambda: channel(g=0.0, top_u=0.005, dump=6000),
    "examples/bucket/in.bucket-3d": lambda: bucket(dim=3, l0=0.01, Wb=0.1, D=0.1, H150=0.06, Hb=0.07,
                                                   adapt=(1.0e-3, 0.25), dt=5.0e-4),
}


# the arguments that several builders share, appended to each builder's docstring where it does
# not say them itself (a Python user review: help(hydrostatic) named none of its arguments)
_SHARED_ARGS = {
    "dim": "2, or 3 where the builder has a 3D scene (the defaults are the 2D scene's sizes: see "
           "EXAMPLES for the 3D example calls)",
    "l": "particle spacing (m)",
    "hfac": "h = hfac x spacing (the support is 2h)",
    "kernel": "'wendland' (Wendland C2) or 'cubic' (cubic spline)",
    "mu": "dynamic viscosity (Pa s) of pair_style vcsph's viscosity (0: none)",
    "tol": "fix vcsph's tol: the mean density error each step's solve must reach",
    "dt": "the timestep command's value (with adapt, only the first step's seed)",
    "adapt": "(dtmax, cfl) of fix vcsph's adapt keyword, or None for the fixed step dt",
    "nsteps": "the deck's step count (variable nsteps; lmp -var nsteps N overrides it)",
    "t_end": "simulated time at which fix halt ends the run (s; variable tend, -var tend T)",
    "thermo": "thermo output every this many steps (where the default is None: the builder's choice)",
    "dump": "dump custom every this many steps (0: no dump)",
    "D": "depth along z in 3D (m; None: the builder's default; a 2D scene refuses it)",
    "W": "width of the fluid column (m)",
    "H": "height of the fluid column or pile (m)",
    "L": "inner length of the tank (m; dam_break and column_collapse: in units of a; None: the "
         "builder's default)",
    "a": "width of the column or pile (m)",
    "phi": "granular friction angle (degrees)",
    "cohesion": "granular cohesion C (Pa)",
    "rate": "rate of the cohesion intensity beta (1/s)",
    "extra_fix": "more keywords for the fix vcsph command",
    "name": "the scene's name (the dump file's name and the deck's first line)",
    "comment": "text for the deck's first comment line",
    "Wb": "inner width of the bucket (m)",
    "H150": "fill height at the start, 150 % of the reference volume (m)",
    "Hb": "height of the bucket's walls above its floor (m)",
    "nx": "fluid columns along x (the periodic length nx l)",
}


def _document_shared_args():
    for fn in (hydrostatic, dam_break, bucket, two_layer_column, column_collapse, sand_pile,
               cohesive_cut, instant_snow, rayleigh_taylor, bubbles, snow_compaction, sloshing, channel):
        doc = fn.__doc__ or ""
        lines = [f"      {k}: {v}" for k, v in _SHARED_ARGS.items()
                 if k in inspect.signature(fn).parameters and not re.search(rf"\b{re.escape(k)}\b", doc)]
        if lines:
            fn.__doc__ = doc.rstrip() + "\n\n    Arguments shared with other builders:\n" + "\n".join(lines) + "\n"


_document_shared_args()


def write_examples(root="."):
    """Write every deck of EXAMPLES under the folder root (root/examples/...)."""
    for rel, fn in EXAMPLES.items():
        p = Path(root) / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(fn())
        print("wrote", p)


def main(argv=None):
    """`python -m vcsph.scenes [ROOT]` (argv: its arguments, default sys.argv[1:])."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m vcsph.scenes",
                                 description="Write the example decks (ROOT/examples/<scene>/in.<scene>) "
                                             "from the scene builders.")
    ap.add_argument("root", nargs="?", default=".", help="folder that gets examples/ (default: .)")
    root = ap.parse_args(argv).root
    try:
        write_examples(root)
    except OSError as e:  # a message, not a traceback (Python fuzz pass)
        raise SystemExit(f"python -m vcsph.scenes: cannot write {e.filename or root}: {e.strerror or e}")


if __name__ == "__main__":
    main()
