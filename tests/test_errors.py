"""Bad input stops with a LAMMPS ERROR that names the problem (never a crash or a hang)."""
import io
import math
import re

import numpy as np
import pytest

from conftest import ROOT, run_deck, run_python
from vcsph import analysis, lattice, scenes
from vcsph.analysis import read_dump, read_thermo

BASE = """
units si
dimension 2
boundary f f p
atom_style {style}
lattice sq 0.01 origin 0.5 0.5 0.0
region box block -0.05 0.15 -0.05 0.15 -0.5 0.5 units box
create_box 2 box
region fl block 0 0.1 0 0.1 INF INF units box
region wl block -0.03 0 -0.03 0.1 INF INF units box
create_atoms 1 region fl
create_atoms 2 region wl
mass * 0.1
group fluid type 1
group wall type 2
"""
PAIR = "pair_style vcsph {h}\npair_coeff * *\n"
FIX = "fix sph fluid vcsph boundary wall {fix}\n"
RUN = "timestep 1e-4\nrun 2\n"


def deck(style="atomic", h=0.012, fix="", pair=True, extra=""):
    d = BASE.format(style=style)
    if pair:
        d += PAIR.format(h=h)
    return d + FIX.format(fix=fix) + extra + RUN


CASES = {
    "missing pair style": (deck(pair=False), "Fix vcsph requires pair_style vcsph"),
    "pair without fix": (BASE.format(style="atomic") + PAIR.format(h=0.012) + RUN,
                         "Pair style vcsph requires fix vcsph"),
    "h too small": (deck(h=0.006), "h too small for the spacing"),
    "h not positive": (deck(h=-1), "smoothing length h must be > 0"),
    "no h, no lattice": (deck(h="").replace("pair_style vcsph ", "lattice none 1.0\npair_style vcsph "),
                         "no smoothing length h given and no lattice defined"),
    "compute extra argument": (deck(extra="compute c all vcsph/atom 3\n"),
                               "Illegal compute vcsph/atom command: it takes no arguments beyond the group"),
    "zero tolerance": (deck(fix="tol 0"), "tol must be in (0,1)"),
    # V up to 100 l^2, where h/l = 0.12: below h/l = 0.5 the lattice sums vanish and the table
    # held deltahat = inf (no run reached those nodes: h/l < 0.7 stops it first)
    "vrange beyond the resolution": (deck(fix="vrange 0.5 100"),
                                     "asks for the delta table up to V = 0.01, where h/l = 0.12 < 0.7; lower rmax"),
    "negative tolerance": (deck(fix="tol -0.01"), "tol must be in (0,1)"),
    "unknown fix keyword": (deck(fix="colour blue"), "Unknown fix vcsph keyword: colour"),
    "unknown pair keyword": (BASE.format(style="atomic") + "pair_style vcsph 0.012 smooth yes\n",
                             "Unknown pair_style vcsph keyword: smooth (the keywords: kernel viscosity wall)"),
    "unknown kernel": (BASE.format(style="atomic") + "pair_style vcsph 0.012 kernel gauss\n",
                       "unknown kernel gauss"),
    "bad iter": (deck(fix="iter 5 2"), "iter needs 1 <= min <= max"),
    "missing keyword value": (deck(fix="tol"), "Illegal fix vcsph command: keyword tol needs 1 value"),
    "boundary group missing": (deck(fix="").replace("boundary wall", "boundary walls"),
                               "boundary group walls does not exist"),
    "boundary overlaps fluid": (deck(extra="group wall type 1 2\n"),
                                "are in both the fluid group fluid and the boundary group wall"),
    # ellipsoid has masses (per-atom, set below) but also orientations, which SPH particles lack
    "wrong atom style": (deck(style="ellipsoid").replace("mass * 0.1", "set group all mass 0.1"),
                         "atom style ellipsoid gives particles an orientation"),
    "no spacing": (BASE.format(style="atomic") + PAIR.format(h=0.012) + "lattice none 1.0\n"
                   + FIX.format(fix="") + RUN, "the particle spacing is unknown"),
    "two fixes": (deck(extra="fix sph2 wall vcsph\n"), "Only one fix vcsph"),
    "second integrator": (deck(extra="fix move all nve\n"),
                          "fix move (nve) also integrates 100 atoms of the fluid group fluid"),
    # they replace the force the other fixes left, in post_force; the pressure force comes
    # after them (final_integrate), so on fluid atoms nothing was held (fuzz pass: setforce
    # 0 NULL NULL left vx and the thermo exactly as without it)
    "setforce on fluid": (deck(extra="fix sf fluid setforce 0.0 NULL NULL\n"),
                          "fix sf (setforce) acts on 100 atoms of the fluid group fluid"),
    "aveforce on all": (deck(extra="fix af all aveforce 0.0 NULL NULL\n"),
                        "fix af (aveforce) acts on 100 atoms of the fluid group fluid"),
    # the fix takes one kernel and h; it said "requires pair_style vcsph" of two
    "two vcsph sub-styles": (BASE.format(style="atomic")
                             + "pair_style hybrid/overlay vcsph 0.012 vcsph 0.015\n"
                               "pair_coeff * * vcsph 1\npair_coeff * * vcsph 2\n" + FIX.format(fix="") + RUN,
                             "pair_style hybrid holds more than one vcsph sub-style"),
    # fix move would stop the run at adapt's first dt change with no word of fix vcsph
    "fix move with adapt": (deck(fix="adapt 1e-4 0.25", extra="fix mv wall move linear 0 0 0\n"),
                            "keyword adapt changes the time step, which fix mv (move) does not allow"),
    # fix deform's box path goes by steps at the first dt
    "fix deform with adapt": (deck(fix="adapt 1e-4 0.25", extra="fix df all deform 1 y scale 1.01 remap x\n"),
                              "fix df (deform) moves the box by step count"),
    "fix meso/move with adapt": (deck(style="sph", fix="adapt 1e-4 0.25", extra="fix mv wall meso/move linear 0 0 0\n"),
                                 "which fix mv (meso/move) does not allow"),
    "fix pour with adapt": (deck(style="sphere", fix="adapt 1e-4 0.25",
                                 extra="region pr block 0 0.1 0.11 0.14 -0.5 0.5 units box\n"
                                       "fix g fluid gravity 9.81 vector 0 -1 0\n"
                                       "fix p fluid pour 10 1 1234 region pr diam one 0.01\n")
                            .replace("mass * 0.1", "set group all mass 0.1"),
                            "which fix p (pour) does not allow"),
    "compute without fix": (BASE.format(style="atomic") + "compute c all vcsph/atom\nrun 0\n",
                            "Compute vcsph/atom requires fix vcsph"),
    "bad viscosity": (BASE.format(style="atomic") + "pair_style vcsph 0.012 viscosity standard -1\n",
                      "viscosity mu must be >= 0"),
    "granular group missing": (deck(fix="granular sand 30 0 1"), "granular group sand does not exist"),
    "granular angle": (deck(fix="granular fluid 95 0 1"), "friction angle must be in (0,90)"),
    "granular cohesion": (deck(fix="granular fluid 30 -5 1"), "cohesion must be >= 0"),
    "granular outside fluid": (deck(fix="granular all 30 0 1"), "are not in the fix group"),
    # a second keyword replaced the first group and material, silently (a review)
    "granular twice": (deck(fix="granular fluid 30 0 1 granular fluid 40 0 1"),
                       "keyword granular given twice; one fix vcsph has one granular group"),
    "stressfactor alone": (deck(fix="stressfactor 0.3"), "need keyword granular"),
    "dpfit alone": (deck(fix="dpfit shear"), "need keyword granular"),
    "dpfit value": (deck(fix="granular fluid 30 0 1 dpfit mohr"), "dpfit must be bui or shear"),
    "granular rate": (deck(fix="granular fluid 30 0 -1"), "beta rate must be >= 0"),
    "stressfactor value": (deck(fix="granular fluid 30 0 1 stressfactor 1.5"), "stressfactor must be in (0,1]"),
    "surface value": (deck(fix="surface open"), "surface must be floor, relative or bilateral"),
    "lost value": (deck(fix="lost maybe"), "lost must be error or ignore"),
    # 2D bound 3 (2/omega - 1)/(4 d): 0.375 at omega 1 (0.4 is refused), 0.125 at omega 1.5
    "stressfactor diverges": (deck(fix="granular fluid 30 0 1 stressfactor 0.4"),
                              "stressfactor 0.4 makes the coupled pressure-stress iteration diverge"),
    "stressfactor diverges at omega": (deck(fix="omega 1.5 granular fluid 30 0 1 stressfactor 0.3"),
                                       "limit 3 (2/omega - 1)/(4 d) = 0.125 at omega 1.5 in 2D"),
    "wallfriction alone": (deck(fix="wallfriction 0.5"), "need keyword granular"),
    "stressmemory alone": (deck(fix="stressmemory no"), "need keyword granular"),
    "pressurememory alone": (deck(fix="pressurememory yes"), "need keyword granular"),
    "pressurememory without stressmemory": (deck(fix="granular fluid 30 0 1 stressmemory no pressurememory yes"),
                                            "pressurememory yes keeps p beside a kept stress; it needs stressmemory yes"),
    "pressurememory value": (deck(fix="granular fluid 30 0 1 pressurememory maybe"), "Expected boolean"),
    "stressfactor default alone": (deck(fix="stressfactor 0.5"), "need keyword granular"),
    "dpfit default alone": (deck(fix="dpfit bui"), "need keyword granular"),
    "stressmemory value": (deck(fix="granular fluid 30 0 1 stressmemory maybe"), "Expected boolean"),
    "wallfriction value": (deck(fix="granular fluid 30 0 1 wallfriction -1"), "wallfriction must be >= 0"),
    "bad pair_coeff": (BASE.format(style="atomic") + "pair_style vcsph 0.012\npair_coeff * * 1.0\n",
                       "pair_coeff takes only the two type ranges"),
    # found by fuzzing: each of these hung (delta table sums without bounds), ran on silently,
    # or stopped with a message naming another problem
    "h too large": (deck(h=10), "h too large for the spacing at step 0: h/l = 1000 > 4"),
    "volume schedule far below h": (deck(fix="volume fluid v_r", extra="variable r equal 1e-6\n"),
                                    "h too large for the spacing at step 0"),
    "vrange too wide": (deck(fix="vrange 1e-10 1"), "vrange 1e-10 1 asks for the delta table down to"),
    "kgrid too large": (deck(fix="kgrid 100000"), "kgrid must be in [5, 101] in 2D"),
    # an empty name read as "no vref" and cancelled an earlier vref without a word
    "vref without a name": (deck(fix="vref v_"), "vref needs a variable v_name, got v_"),
    "volume without a name": (deck(fix="volume fluid v_"), "volume fluid needs a variable v_name, got v_"),
    # omega 1e-300 ran without any pressure, and under adapt its dt fell to 1e-154 in silence
    "omega too small": (deck(fix="omega 0.01"), "omega must be in [0.1,1.9]"),
    # ALGORITHM.md audit: at omega 2 the worst mode's factor reached -1.024 (cubic 3D, h/l 1.7)
    "omega near 2": (deck(fix="omega 1.95"), "near 2 the worst density mode is no longer damped), got 1.95"),
    # an infinite velocity from the deck read as a bad force or an unstable first step
    "velocity not finite": (deck(extra="variable big atom 1e300*1e300\nset atom 37 vx v_big\n"),
                            "atom 37 has a velocity that is not finite at the setup of step 0"),
    "samples too many": (deck(fix="samples 100000000"), "samples (per doubling of V) must be in [2, 256]"),
    "spacing underflows": (deck(fix="spacing 1e-200"), "spacing 1e-200 gives the volume l^2 = 0"),
    "respa": (deck(extra="run_style respa 2 2 pair 2\n"), "does not support run_style respa"),
    "zero timestep": (deck().replace("timestep 1e-4", "timestep 0"), "the time step must be > 0"),
    "negative timestep": (deck().replace("timestep 1e-4", "timestep -1e-4"), "the time step must be > 0"),
    "dtmax underflows": (deck(fix="adapt 1e-300 0.25"), "adapt dtmax must be > 0, finite, and 1/dtmax^2 finite"),
    "negative dtmax": (deck(fix="adapt -1e-4 0.25"), "adapt dtmax must be > 0"),
    "dt/reset with adapt": (deck(fix="adapt 1e-4 0.25", extra="fix dtr all dt/reset 1 NULL 1e-3 0.001 units box\n"),
                            "keyword adapt sets the time step, and so does fix dtr (dt/reset)"),
    "zero mass": (deck(style="sphere", extra="variable z atom 0.0\nset atom 5 mass v_z\n")
                  .replace("mass * 0.1", "set group all mass 0.1"),
                  "fluid atom 5 has a mass that is not positive and finite"),
    "z velocity in 2D": (deck(extra="set group fluid vz 1.0\n"), "2D run, but fluid atom 1 has a z velocity"),
    "zero skin": (deck(extra="neighbor 0.0 bin\n"), "needs a neighbor skin > 0"),
    "h as a variable": (BASE.format(style="atomic") + "variable h equal 0.012\npair_style vcsph v_h\n",
                        "expected the smoothing length h (a number) or a keyword, got v_h"),
    "tiny h": (deck(h=1e-308), "h too small for the spacing at step 0"),
    # second fuzzing pass: a dynamic boundary group left the walls without V_b (silently), a
    # dynamic fluid group gave "has no atoms", and the compute kept a pointer to a deleted fix
    "dynamic boundary group": (deck(fix="").replace("boundary wall", "boundary bdyn")
                               .replace("group wall type 2\n", "group wall type 2\nvariable bv atom type==2\n"
                                        "group bdyn dynamic all var bv every 1\n"),
                               "boundary group bdyn is dynamic"),
    "dynamic fluid group": (deck().replace("fix sph fluid", "fix sph dyn")
                            .replace("group wall type 2\n", "group wall type 2\n"
                                     "group dyn dynamic fluid region fl every 1\n"),
                            "fluid group dyn is dynamic"),
    # a free surface under "surface bilateral" blows up at step 1 whatever the step: the start
    # WARNED of its deficit and of what removes it, and the ERROR names that, not the time step
    "instability after a far start": (deck(fix="surface bilateral adapt 1e-4 0.25",
                                           extra="fix g fluid gravity 9.81 vector 0 -1 0\nneighbor 0.01 bin\n"),
                                      "the run started far from rest density (the WARNING at its start): "
                                      "mend what it names"),
    # a force of 1e8 N from step 3, which adapt's choice at the end of step 2 cannot foresee; with
    # adapt on, the message no longer says "use keyword adapt"
    "instability with adapt": (deck(fix="adapt 1e-4 0.25",
                                    extra="variable fx equal (step>=3)*1e8\nfix kick fluid addforce v_fx 0 0\n"
                                          "neighbor 0.01 bin\n").replace("run 2", "run 6"),
                               "instability at step 3: atom 1 has a non-finite state or moved more than h in "
                               "one step; the adaptive step did not hold it: lower the adapt cfl or dtmax"),
    # the fluid beside BASE's wall starts 5 % over (a WARNING), but a step of 3e-2 s under
    # gravity is what blows up: the few % move atoms by about e l per step, far below h, so
    # the ERROR keeps the time-step advice (a review: it blamed the start)
    "instability from the time step beside the walls": (
        deck(extra="fix g fluid gravity 9.81 vector 0 -1 0\n").replace("timestep 1e-4", "timestep 3e-2"),
        "instability at step 2: atom 1 has a non-finite state or moved more than h in one step; reduce "
        "the time step (or use keyword adapt)"),
    "compute after unfix": (deck(extra="compute c fluid vcsph/atom\ncompute s fluid reduce sum c_c[1]\n")
                            + "unfix sph\nprint \"V = $(c_s)\"\n", "Compute vcsph/atom requires fix vcsph"),
    # third fuzzing pass: a subnormal dt^2 (1/dt^2 = inf) passed the check and blew up as an
    # "instability"; minimize ran silently with no pressure; NaN forces of a core fix were
    # reported as an unstable time step; run pre no after a new fix vcsph crashed
    "dt squared subnormal": (deck().replace("timestep 1e-4", "timestep 1e-160"),
                             "the time step must be > 0 with 1/dt^2 finite"),
    "dtmax squared subnormal": (deck(fix="adapt 1e-160 0.25"), "1/dtmax^2 finite"),
    "minimize": (deck().replace("run 2", "minimize 1e-4 1e-6 10 100"), "Fix vcsph does not support minimize"),
    # MPI audit: a force that is NaN at the setup only (here from a variable of step 0) passed
    # into adapt's first dt, which became dtmax (1 s here), and step 1 blew up
    "setup force not finite under adapt": (
        BASE.format(style="atomic") + PAIR.format(h=0.012)
        + "variable fb atom ((step==0)*(id==7)*1e308*10)-((step==0)*(id==7)*1e308*10)\n"
        + "fix af fluid addforce 0 v_fb 0\n" + FIX.format(fix="adapt 1.0 0.25") + RUN,
        "the force on atom 7 at the setup of the run (step 0) is not finite, and adapt would choose"),
    "gravity along z in 2D": (deck(extra="fix g fluid gravity 9.81 vector 0 0 -1\n"),
                              "the non-pressure force on atom 1 (pair viscosity, fix gravity and other fixes) "
                              "is not finite at step 1"),
    # the fluid driven into the wall at 20 m/s (0.2 l a step): mean error 1.4 %, max 18 %, above
    # what a healthy run leaves, so "unstable" (at 1 m/s, 0.3 % and 5 %, the stall message)
    "omega far below 1": (deck(fix="omega 0.1 tol 1e-4 maxfail 1", extra="velocity fluid set -20 0 0 units box\n"),
                          "the solver is unstable: reduce the time step (or raise omega 0.1 toward 1)"),
    "new fix with run pre no": (deck() + "unfix sph\nfix sph fluid vcsph boundary wall\nrun 2 pre no post no\n",
                                "fix vcsph or the pair style was redefined since the last setup; run with `pre yes`"),
    # user review: a new pair_style vcsph h with run pre no kept the old kernel, delta table
    # and rows (only the viscosity saw the new h); pair_coeff 1 2 none under hybrid was ignored
    # (the fix's rows pair every fluid and wall atom)
    # doc review: tol 1e-9 with iter 3 4 stalled at a mean error of 6e-3, called "unstable";
    # viscosity none 1e-3 said "Unknown keyword 1e-3"; fix pour with adapt offered fix move's remedy
    "iteration cap below a tight tol": (deck(fix="tol 1e-9 iter 3 4 maxfail 2",
                                             extra="fix g fluid gravity 9.81 vector 0 -1 0\n").replace("run 2", "run 5"),
                                        "the error stays this small, so this is no instability: raise iter max (now 4)"),
    "wall without a condition": (BASE.format(style="atomic") + "pair_style vcsph 0.012 wall\n",
                                 "keyword wall needs slip or noslip"),
    "unknown wall condition": (BASE.format(style="atomic") + "pair_style vcsph 0.012 wall sticky\n",
                               "unknown wall condition sticky; use slip or noslip"),
    "viscosity none with a value": (BASE.format(style="atomic") + "pair_style vcsph 0.012 viscosity none 1e-3\n",
                                    "viscosity none takes no mu (got 1e-3); for a viscous fluid use viscosity standard 1e-3"),
    # diff review: run pre no skips the init that sizes the reverse comm for wall noslip
    # (newton off: the Shepard sums could overrun the buffers of the last init)
    "new wall condition with run pre no": (deck() + "pair_style vcsph 0.012 wall noslip\npair_coeff * *\nrun 2 pre no post no\n",
                                           "a pair_style command set wall noslip since the last setup"),
    "new pair style with run pre no": (deck() + "pair_style vcsph 0.013\npair_coeff * *\nrun 2 pre no post no\n",
                                       "a pair_style command changed h or the kernel since the last setup"),
    # ... and with a command that initialises outside a run (write_data) in between, which
    # set the new kernel up but not the fix's table: the run went on silently (diff review)
    "new pair style, write_data, run pre no": (deck() + "pair_style vcsph 0.013\npair_coeff * *\n"
                                               "write_data x.data\nrun 2 pre no post no\n",
                                               "a pair_style command changed h or the kernel since the last setup"),
    # LAMMPS review: hybrid/scaled 0.0 vcsph ran the whole incompressible solve unscaled
    "hybrid/scaled": (deck().replace("pair_style vcsph 0.012\npair_coeff * *\n",
                                     "pair_style hybrid/scaled 0.5 vcsph 0.012\npair_coeff * * vcsph\n"),
                      "Fix vcsph does not support pair_style hybrid/scaled"),
    "hybrid map without vcsph for fluid-wall": (
        deck().replace("pair_style vcsph 0.012\npair_coeff * *\n",
                       "pair_style hybrid vcsph 0.012 zero 0.01\npair_coeff * * vcsph\npair_coeff 1 2 zero\n"),
        "pair_style hybrid does not give type pair 1 2 to vcsph"),
    # fourth fuzzing pass: pair_modify compute no crashed at setup (the step's start is in the
    # pair's compute: no delta table); fix adapt of h was accepted and ignored, and of mu with
    # no viscosity form changed nothing
    "pair_modify compute no": (deck(extra="pair_modify compute no\n"), "pair vcsph must be computed every step"),
    "hybrid sub-style compute no": (deck(h="0.012").replace("pair_style vcsph 0.012\npair_coeff * *\n",
                                    "pair_style hybrid/overlay vcsph 0.012 zero 0.01\npair_coeff * * vcsph\n"
                                    "pair_coeff * * zero\npair_modify pair vcsph compute no\n"),
                                    "remove pair_modify compute no (or its pair vcsph form)"),
    "fix adapt of h": (deck(extra="variable hh equal 0.012-0.08*time\nfix ad all adapt 1 pair vcsph h * * v_hh\n"),
                       "Pair style vcsph: h cannot change during a run"),
    "fix adapt of mu without a form": (deck(extra="variable m equal 1.0\nfix ad all adapt 1 pair vcsph mu * * v_m\n"),
                                       "mu can change only with a viscosity form"),
    "only tolmax fails": (deck(fix="tol 0.5 tolmax 1e-9 iter 3 3 maxfail 2",
                               extra="fix g fluid gravity 9.81 vector 0 -1 0\n").replace("run 2", "run 5"),
                          # an unreachable tolmax on a healthy column is no instability (doc review)
                          "; only the max is above tolmax 1e-09 (the average meets tol 0.5)); the error stays "
                          "this small, so this is no instability"),
    "fix adapt of mu below 0": (deck(h="0.012 viscosity standard 0").replace(
                                "fix sph fluid", "variable m equal -1\nfix ad all adapt 1 pair vcsph mu * * v_m\nfix sph fluid"),
                                "fix adapt set the viscosity mu to -1"),
    # review: fix vcsph takes a = f/m (no force->ftm2v), so metal units fell at 1e-4 g; atom
    # IDs off (every tag 0) merged atoms in the tag-keyed sums
    "units metal": (deck().replace("units si", "units metal"), "units metal convert force/mass to acceleration"),
    "units real": (deck().replace("units si", "units real"), "use units si, cgs, lj, micro or nano"),
    "fix atom/swap": (deck(extra="fix sw all atom/swap 10 1 12345 300.0 types 1 2\n"),
                      "fix sw (atom/swap) evaluates pair energies by calling the pair style outside the time step"),
    # found by a review: commands compute the pair outside the step too (no fix to name at init)
    "dynamical_matrix": ((deck() + "dynamical_matrix all regular 1e-6\n").replace(
        "atom_style atomic\n", "atom_style atomic\natom_modify map array\n"), "pair vcsph was computed a second time in step 2"),
    "atom IDs off": (deck().replace("atom_style atomic\n", "atom_style atomic\natom_modify id no\n"),
                     "Fix vcsph needs atom IDs: remove atom_modify id no"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_gives_error(workdir, name):
    text, msg = CASES[name]
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc != 0, f"{name}: run did not fail"
    assert "ERROR" in out and msg in out, f"{name}: expected '{msg}' in\n{out[-1500:]}"
    assert "Segmentation" not in out and "signal" not in out.lower()


@pytest.mark.parametrize("kw", ["omega 0.1", "omega 1.9"])
def test_the_ends_of_the_omega_range_run(workdir, kw):
    # the control of "omega too small" / "omega near 2": the bounds themselves are accepted and
    # the two steps converge (a < 1.9 or > 0.1 slip fails here)
    rc, log, out = run_deck(deck(fix=kw), workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    # non-convergence is only a WARNING: that the steps converge is said here (test audit)
    assert "did not converge" not in out and "not converged" not in out, out[-1500:]


def test_wall_pairs_may_be_excluded_and_late_fluid_atoms_get_the_spacing_volume(workdir):
    # wall-wall pairs are no SPH pair: excluding them is allowed; an atom created after the fix
    # and added to the fluid group then gets V = spacing^2 like any new fluid atom (it used to
    # stop with "the particle spacing is unknown")
    text = deck(extra="neigh_modify exclude type 2 2\ncompute c fluid vcsph/atom\n"
                      "compute vmin fluid reduce min c_c[1]\ncompute vmax fluid reduce max c_c[1]\n"
                      "thermo_style custom step c_vmin c_vmax\n")
    text += ("create_atoms 1 single 0.05 0.12 0 units box\ngroup fluid type 1\n"
             "thermo_modify format float %.10g\nrun 1\n")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    assert "does not apply to the SPH sums" not in out    # wall-wall pairs are in no row
    th = read_thermo(log)[-1]
    assert "101 atoms in group fluid" in out
    # 10 digits printed: V = 1e-4 exactly for all 101 fluid atoms
    assert th["c_vmin"][-1] == pytest.approx(1e-4, rel=1e-9) and th["c_vmax"][-1] == pytest.approx(1e-4, rel=1e-9)



def test_fluid_type_atoms_in_no_group_are_named(workdir):
    # create_atoms between runs without a new group command: the 6 new atoms of the fluid's type
    # are in neither group and silently took no part (frozen, invisible to the SPH). Setup now
    # warns with their count and the first ID; after `group fluid type 1` the warning is gone
    text = deck() + ("region nw block 0.02 0.05 0.115 0.125 INF INF units box\n"
                     "create_atoms 1 region nw\nrun 1\nprint \"REGROUP\"\ngroup fluid type 1\nrun 1\n")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    before, after = out.split("REGROUP")
    assert "Created 6 atoms" in before
    msg = "6 atoms (the first: atom 140) have a type of the fluid group fluid but are in neither it"
    assert msg in before and before.count("neither it nor the boundary group") == 1
    assert "neither it nor" not in after and "106 atoms in group fluid" in after


@pytest.mark.parametrize("wall_group", [False, True])
def test_atoms_of_other_types_in_no_group_are_named_once(workdir, wall_group):
    # an obstacle of a third type left out of the boundary group: the fluid passed through it
    # with no word (a review: thermo bit-identical to the run without it). Once per fix, over
    # two runs; in the boundary group it is silent
    text = deck().replace("create_box 2 box", "create_box 3 box").replace(
        "group wall type 2", "region ob block 0.11 0.14 0 0.03 INF INF units box\n"
        "create_atoms 3 region ob\ngroup wall type 2" + (" 3" if wall_group else ""))
    rc, log, out = run_deck(text.replace("run 2", "run 2\nrun 2"), workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    n = int(re.findall(r"Created (\d+) atoms", out)[2])  # fluid, wall, obstacle
    assert n > 0
    msg = (f"WARNING: Fix vcsph: {n} atoms (the first: atom 140) are in neither the fluid group "
           "fluid nor the boundary group wall, so the fluid passes through them")
    assert out.count(msg) == (0 if wall_group else 1), out[-1500:]
    assert ("are in neither the fluid group" in out) == (not wall_group)


@pytest.mark.parametrize("exclude", ["type 1 1", "group fluid wall"])
def test_excluding_fluid_pairs_warns_and_leaves_the_sph_sums_whole(workdir, exclude):
    # fix vcsph builds the fluid's neighbour rows itself, so neigh_modify exclude cannot take
    # fluid-fluid or fluid-wall pairs out of the SPH sums (an earlier version, on a LAMMPS list,
    # stopped with an ERROR because it did); now it says so in a WARNING and the run is the
    # same as without the exclusion: thermo equal to the 10 printed digits (the arithmetic is
    # the same: the rows never see the exclusions)
    extra = "thermo_style custom step ke f_sph[2] f_sph[3]\nthermo_modify format float %.10g\n"
    logs = []
    for k, ex in enumerate(["", f"neigh_modify exclude {exclude}\n"]):
        rc, log, out = run_deck(deck(extra=ex + extra), workdir / str(k), check=False)
        assert rc == 0 and "ERROR" not in out, out[-1500:]
        assert ("does not apply to the SPH sums" in out) == bool(ex)
        logs.append(read_thermo(log)[-1])
    for col in ("KinEng", "f_sph[2]", "f_sph[3]"):
        assert np.array_equal(logs[0][col], logs[1][col]) and logs[0][col][-1] != 0.0


def test_walls_that_join_the_fluid_get_the_spacing_volume_and_a_new_fix_feeds_the_compute(workdir):
    # wall atoms moved into the fluid group kept V_b as their volume (kinetic energy x10 in
    # one step); they now get l^2 like any atom that joins late. Then the fix is redefined and
    # the compute read before the new fix's first step (it segfaulted): V of the 110 fluid atoms
    text = deck(extra="compute c fluid vcsph/atom\ncompute vmin fluid reduce min c_c[1]\n"
                      "compute vmax fluid reduce max c_c[1]\ncompute vs fluid reduce sum c_c[1]\n"
                      "thermo_style custom step c_vmin c_vmax\nthermo_modify format float %.10g\n")
    text += ("region gr block -0.03 0 0.05 0.1 INF INF units box\ngroup gate region gr\n"
             "group gate intersect gate wall\ngroup wall subtract wall gate\n"
             "group fluid union fluid gate\nrun 1\n"
             "unfix sph\nfix sph fluid vcsph boundary wall tol 0.005\nprint \"VSUM $(c_vs:%.10g)\"\n")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    assert "15 atoms in group gate" in out
    th = read_thermo(log)[-1]
    # 10 digits printed: every fluid volume 1e-4 (V_b of these wall atoms: 9.85e-5 to 1.5e-4)
    assert th["c_vmin"][-1] == pytest.approx(1e-4, rel=1e-9) and th["c_vmax"][-1] == pytest.approx(1e-4, rel=1e-9)
    vsum = float(out.split("VSUM ")[-1].split()[0])
    assert vsum == pytest.approx(115 * 1e-4, rel=1e-9)


def test_vref_on_a_restart_with_an_empty_rank_does_not_hang(workdir):
    # the rank that owns no atoms read no restart flag and alone evaluated the vref variable,
    # whose count() is collective: the run hung in mismatched MPI calls
    text = ("processors 2 1 1\n" + deck(extra="thermo 1\n").replace(
        "-0.05 0.15 -0.05 0.15", "-0.05 0.5 -0.05 0.15").replace("run 2", "run 2\nwrite_restart r.restart\n")
        + "clear\nprocessors 2 1 1\nread_restart r.restart\nneighbor 0.01 bin\n"
        "variable vr equal 2e-4*count(fluid)/100\nfix sph fluid vcsph boundary wall vref v_vr\n"
        "compute c fluid vcsph/atom\ncompute vs fluid reduce sum c_c[1]\n"
        "thermo_style custom step c_vs\nthermo_modify format float %.10g\nrun 1\n")
    rc, log, out = run_deck(text, workdir, np=2, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    # the restart's volumes are kept on every rank (vref, here 2e-4, applies at the first run
    # only): sum 100 x 1e-4
    assert read_thermo(log)[-1]["c_vs"][-1] == pytest.approx(1e-2, rel=1e-9)
    # and the deck is told so, once (before, the keyword was dropped without a word)
    assert out.count("WARNING: Fix vcsph: keyword vref is not applied: the restart file gave") == 1


@pytest.mark.parametrize("spacing,warns", [("0.012", True), ("0.01", False), ("", False)])
def test_spacing_on_a_restart_that_holds_other_volumes_warns(workdir, spacing, warns):
    # the file's V_ref (l = 0.01) stand; spacing only sizes atoms created later, so a different
    # one is said to leave the read atoms alone (the file's own l is silent)
    text = (deck().replace("run 2", "run 2\nwrite_restart r.restart\n")
            + "clear\nread_restart r.restart\nneighbor 0.01 bin\n"
            f"fix sph fluid vcsph boundary wall {'spacing ' + spacing if spacing else ''}\n"
            "compute c fluid vcsph/atom\ncompute vs fluid reduce sum c_c[1]\n"
            "thermo_style custom step c_vs\nthermo_modify format float %.10g\nrun 1\n")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc == 0 and "ERROR" not in out, out[-1500:]
    assert read_thermo(log)[-1]["c_vs"][-1] == pytest.approx(1e-2, rel=1e-9)  # 100 x 1e-4 kept
    msg = "WARNING: Fix vcsph: keyword spacing 0.012 gives l^2 = 0.000144 only to fluid atoms"
    assert (msg in out) == warns, out[-1500:]


@pytest.mark.parametrize("call,msg", [
    ("scenes.hydrostatic(mu=-1)", "viscosity mu must be a number >= 0"),
    ("scenes.hydrostatic(hfac=300)", "is outside [0.7, 4]"),
    ("scenes.hydrostatic(l=0)", "l must be a finite number > 0, got 0"),
    # found by fuzzing the builders: each raised a bare ZeroDivisionError / TypeError /
    # IndexError, or wrote a deck other than the one asked for (a typo'd choice)
    ("scenes.hydrostatic(dim=0)", "dim must be one of 2, 3"),
    ("scenes.hydrostatic(mu=float('nan'))", "viscosity mu must be a number >= 0"),
    ("scenes.hydrostatic(W=float('inf'))", "W must be a finite number > 0"),
    ("scenes.dam_break(dt=0)", "dt must be a finite number > 0, got 0"),
    ("scenes.dam_break(adapt=5e-4)", "adapt is (dtmax, cfl) or None"),
    ("scenes.bucket(schedule='abc')", "points must be (time, ratio) pairs"),
    ("scenes.sand_pile(theta0=0)", "theta0 (flank angle, degrees) must be in (0, 90)"),
    ("scenes.sand_pile(dpfit='Shear')", "dpfit must be one of 'shear', 'bui'"),
    ("scenes.two_layer_column(density='weigthed')", "density must be one of 'weighted', 'unweighted'"),
    ("scenes.hydrostatic(kernel='gauss')", "unknown kernel 'gauss'"),
    ("scenes.dam_break(L=0.5)", "tank longer than the column"),
    ("scenes.channel(form='lapalcian')", "form must be one of 'laplacian', 'standard'"),
    ("scenes.channel(wall='sticky')", "wall must be one of 'noslip', 'slip'"),
    ("scenes.channel(dt=5e-4)", "above the viscous limit 0.125 h^2 rho/mu = 0.00018 s"),
    ("scenes.channel(n=1)", "needs n >= 2 rows across"),
    ("scenes.dam_break(wall='sticky')", "wall must be one of 'slip', 'noslip', got 'sticky'"),
    # Python API review: decks that fix vcsph would stop (h/l out of its band over a schedule,
    # the large particles of the two-layer column) or that LAMMPS would reject
    ("scenes.bucket(schedule=[(0, 1.5), (0.5, 1.5), (1.5, 4.0)])", "at the largest volume (4 V_ref) h/l = 0.65 < 0.7"),
    ("scenes.bucket(schedule=[(0, 1.5), (0.5, 0.1)])", "at the smallest volume (0.1 V_ref) h/l = 4.11 > 4"),
    ("scenes.two_layer_column(hfac=0.9)", "at the largest volume (2 V_ref) h/l = 0.636 < 0.7"),
    ("scenes.channel(thermo=-1)", "thermo must be an integer >= 0, got -1"),
    ("scenes.channel(tol=5.0)", "channel: tol must be a number in (0, 1), got 5.0"),
    # a string read "got 0.01", which looks valid (Python user review): repr shows it is one
    ("scenes.hydrostatic(tol='0.01')", "hydrostatic: tol must be a number in (0, 1), got '0.01'"),
    ("scenes.hydrostatic(mu='0.001')", "viscosity mu must be a number >= 0 (0: none), got '0.001'"),
    ("scenes.dam_break(dt=2e-3)", "dt = 0.002 exceeds adapt's dtmax 0.0005"),
    ("scenes.rayleigh_taylor(A=0.5)", "|A| = 0.5 must be below both layers' depths"),
    ("analysis.front_errors([0, 1, float('nan')], [1, 2, 3], [1], [1.5])", "T and Z must be finite"),
    ("analysis.front_lags([2, 1, 0], [1, 2, 3], [1], [1.5])", "T must increase"),
    ("analysis.front_errors([0, 1, 2], [1, 2, 3], [1, 1.5], [1.5])", "Tref and Zref must be of one length"),
    ("analysis.front_isoline([0.0], [0.0], [1e-4], 0.01, step=-1e-4)", "step must be a finite distance > 0"),
    ("analysis.fill_volume({'x': np.array([0.0, 0.01]), 'y': np.array([0.0, 0.0]), 'z': np.array([0.0, 0.0]), "
     "'type': np.array([1, 1]), 'c_sph[1]': np.array([1e-4, 1e-4])}, 0.0, 0.1, dim=3, y0=-1, y1=1)",
     "dim=3 but the frame is planar"),
    ("analysis.interface_measures({'x': np.array([0.0, 0.01]), 'y': np.array([0.0, 0.0]), 'z': np.array([0.0, 0.0]), "
     "'type': np.array([1, 3]), 'c_sph[1]': np.array([1e-4, 1e-4])}, dim=1)", "dim must be 2 or 3, got 1"),
    ("scenes.dam_break(wall_h=2.0)", "wall_h (the walls' height in a) must exceed the column's 2, got 2.0"),
    ("scenes.dam_break(wall_h=float('nan'))", "wall_h must be a finite number > 0"),
    ("scenes.schedule_expr([(0.0, 1.5), (0.0, 1.0)])", "the times must increase"),
    ("lattice.kernel('gauss', 2, 1.0)", "unknown kernel 'gauss'"),
    ("lattice.lattice_sums('wendland', 2, 2.0, 1e-4)", "h/l = 200 > 8"),
    # fourth pass: the granular arguments went into the deck unchecked
    ("scenes.column_collapse(phi=0)", "phi (friction angle, degrees) must be in (0, 90), got 0"),
    ("scenes.instant_snow(phi=90)", "phi (friction angle, degrees) must be in (0, 90), got 90"),
    ("scenes.sand_pile(cohesion=-5)", "cohesion must be a finite number >= 0, got -5"),
    ("scenes.column_collapse(rate=float('nan'))", "rate must be a finite number >= 0, got nan"),
    # Python user pass: accepted, then refused by LAMMPS obscurely, run silently with the fluid
    # above the rim, or named another builder
    ("scenes.hydrostatic(nsteps=-5)", "nsteps must be an integer >= 0, got -5"),
    ("scenes.hydrostatic(nsteps=2.5)", "nsteps must be an integer >= 0, got 2.5"),
    ("scenes.dam_break(dump=-1)", "dump must be an integer >= 0, got -1"),
    ("scenes.dam_break(adapt=(5e-4, 2.0))", "adapt's cfl must be in (0, 1]"),
    ("scenes.two_layer_column(H1=0.5, H=0.4)", "two_layer_column: H1 must be below H"),
    ("scenes.rayleigh_taylor(H1=0.3)", "rayleigh_taylor: H1 must be below H"),
    ("scenes.bucket(H150=0.2)", "bucket: H150 must be below Hb"),
    ("scenes.hydrostatic(dim=2.0)", "dim must be the integer 2 or 3, got 2.0"),
    ("scenes.cohesive_cut(cohesion=0)", "cohesive_cut: cohesion must be a finite number > 0, got 0"),
    ("scenes.cohesive_cut(height=-1)", "cohesive_cut: height must be a finite number > 0"),
    ("scenes.critical_height(-1, 30)", "critical_height: cohesion must be a finite number >= 0"),
    ("scenes.bucket_x0(l0=-1)", "bucket_x0: l0 must be a finite number > 0"),
    ("scenes.schedule_expr([(0, 1.5), (True, 1.0)])", "points must be (time, ratio) pairs"),
    # sizes that put the material outside its tank: these wrote decks whose fluid and wall
    # atoms shared lattice sites (a review)
    ("scenes.column_collapse(L=0.5)", "column_collapse: the tank must be longer than the column"),
    ("scenes.instant_snow(L=0.03)", "instant_snow: a must be below L"),
    ("scenes.instant_snow(dim=3, D=0.03)", "instant_snow: a must be below D"),
    ("scenes.sand_pile(L=0.05)", "sand_pile: the heap's base"),
    ("scenes.dam_break(a=0.1, l=0.003)", "dam_break: a/l must be a whole number of particles, got a/l = 33.3333"),
    ("scenes.dam_break(dim=3, a=0.1, l=0.01, D=0.045)", "dam_break: D/l must be a whole number"),
    # Python review: a bucket 37.5 l0 wide put its inner face on lattice sites that the fluid
    # and the wall blocks both filled (atoms 0.06 l0 apart, "instability at step 1"); other
    # builders rounded their blocks silently (hydrostatic W = 0.205 built 0.200, a column
    # 0.05 wide at l = 0.003 built 0.051 and measured its runout against a = 0.05)
    ("scenes.bucket(Wb=0.1875)", "bucket: Wb/l must be a whole number of particles, got Wb/l = 37.5"),
    ("scenes.bucket(dim=3, l0=0.01, Wb=0.1, D=0.105, H150=0.06, Hb=0.07)", "bucket: D/l must be a whole number"),
    ("scenes.hydrostatic(W=0.205)", "hydrostatic: W/l must be a whole number"),
    ("scenes.column_collapse(a=0.05, l=0.003)", "column_collapse: a/l must be a whole number"),
    ("scenes.instant_snow(H=0.0625)", "instant_snow: H/l must be a whole number"),
    ("scenes.sloshing(H=0.1025)", "sloshing: H/l must be a whole number"),
    ("scenes.rayleigh_taylor(W=0.2025)", "rayleigh_taylor: W/l must be a whole number"),
    # ... accepted and ignored, or refused by another name, or by LAMMPS mid-run
    ("scenes.hydrostatic(dim=2, D=0.05)", "hydrostatic: D is the depth of a 3D scene"),
    ("scenes.bucket(dim=2, D=0.05)", "bucket: D is the depth of a 3D scene"),
    ("scenes.rayleigh_taylor(ramp=(0.6, 0.1))", "rayleigh_taylor: ramp is (t0, t1)"),
    ("scenes.rayleigh_taylor(ramp=(0.6,))", "rayleigh_taylor: ramp is (t0, t1)"),
    ("scenes.rayleigh_taylor(ramp=(0.1, 0.6, 0.9))", "rayleigh_taylor: ramp is (t0, t1)"),
    ("scenes.instant_snow(ramp='0.2 1.2')", "instant_snow: ramp is (t0, t1)"),
    ("scenes.rayleigh_taylor(A=float('nan'))", "rayleigh_taylor: A (interface amplitude, m) must be a finite number"),
    ("scenes.instant_snow(ratio=6)", "instant_snow: at the largest volume (6 V_ref) h/l = 0.612 < 0.7"),
    # Python API fuzz pass: decks that LAMMPS then stopped on (no fluid; a dump file name with
    # a space; a comment's second line read as a command)
    ("scenes.hydrostatic(W=1e-9)", "hydrostatic: W = 1e-09 is less than one particle spacing l = 0.01"),
    ("scenes.bucket(H150=1e-9)", "bucket: H150 = 1e-09 is less than one particle spacing"),
    ("scenes.column_collapse(name='my collapse', dump=10)", "scene name must be a word without spaces"),
    ("scenes.column_collapse(comment='first\\nsecond')", "column-collapse: comment must be one line"),
    ("scenes.rayleigh_taylor(ratio=4)", "rayleigh_taylor: at the largest volume (4 V_ref) h/l = 0.65 < 0.7"),
    ("scenes.bucket_x0(schedule=[])", "schedule_expr: no points"),
    ("scenes.rayleigh_taylor(ratio=0.1, hfac=1.5)", "at the smallest volume (0.1 V_ref) h/l = 4.74 > 4"),
    ("scenes.bubbles(every=0)", "bubbles: every (one bubble per this many lower-half particles) must be an integer >= 1"),
    ("scenes.bubbles(every=2.5)", "bubbles: every (one bubble per this many lower-half particles) must be an integer >= 1"),
    ("scenes.bubbles(ratio=9)", "bubbles: at the largest volume (9 V_ref) h/l = 0.533 < 0.7"),
    ("scenes.bubbles(ramp=(0.6, 0.1))", "bubbles: ramp is (t0, t1)"),
    ("scenes.bubbles(W=0.2025)", "bubbles: W/l must be a whole number"),
    ("scenes.bubbles(surface='x')", "bubbles: surface must be one of"),
    ("scenes.snow_compaction(ratio=1.0)", "snow_compaction: ratio must be below 1 (the grains shrink), got 1.0"),
    ("scenes.snow_compaction(ratio=0.05)", "snow_compaction: at the smallest volume (0.05 V_ref) h/l = 4.92 > 4"),
    ("scenes.snow_compaction(pressurememory='yes')", "snow_compaction: pressurememory is True or False"),
    ("scenes.snow_compaction(rho=0)", "snow_compaction: rho must be a finite number > 0"),
    ("scenes.snow_compaction(phi=95)", "snow_compaction: phi (friction angle, degrees) must be in (0, 90)"),
    ("scenes.snow_compaction(H=0.1025)", "snow_compaction: H/l must be a whole number"),
    # the scene helpers (fuzz pass: sloshing_omega(-0.2, 0.1) gave 11.9 rad/s, H < 0 a bare "math
    # domain error"; channel_planes(hfac=9) an error from deep inside lattice_sums)
    ("scenes.sloshing_omega(-0.2, 0.1)", "sloshing_omega: W must be a finite number > 0, got -0.2"),
    ("scenes.sloshing_omega(0.2, -0.1)", "sloshing_omega: H must be a finite number > 0"),
    ("scenes.channel_planes(l=0)", "channel_planes: l must be a finite number > 0"),
    ("scenes.channel_planes(n=2.5)", "channel_planes: n must be an integer >= 0"),
    ("scenes.channel_planes(dim=1)", "channel_planes"),
    ("scenes.channel_planes(hfac=9)", "channel_planes: h/l = 9 is outside"),
])
def test_scene_builders_reject_bad_arguments(call, msg):
    # they used to write decks that LAMMPS refused obscurely, divide by zero, or allocate GiB
    from vcsph import lattice, scenes  # noqa: F401
    with pytest.raises(ValueError, match=re.escape(msg)):
        eval(call)


def test_read_thermo_of_a_missing_file_raises(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_thermo(tmp_path / "no.log")
    # a path with a space was taken for a log's text: [] and None, no error (Python review)
    for f in (read_thermo, analysis.loop_time):
        with pytest.raises(FileNotFoundError, match="no log file"):
            f(str(tmp_path / "no such dir" / "log.lammps"))


def test_read_thermo_keeps_a_run_that_stopped_with_an_error():
    # a run that an ERROR stopped has no "Loop time" line: when the mended deck runs again in
    # the same log, that run's rows must stay a block of their own (they were dropped)
    log = ("Step Time KinEng\n 0 0 1\n 10 0.1 2\nWARNING: something (fix_vcsph.cpp:1)\n 20 0.2 3\n"
           "ERROR: Fix vcsph: instability at step 25 (fix_vcsph.cpp:2)\nLast command: run 100\n"
           "Step Time KinEng\n 20 0.2 3\n 30 0.3 4\nLoop time of 0.1 on 1 procs for 10 steps with 5 atoms\n")
    blocks = read_thermo(log)
    assert [list(b["Step"]) for b in blocks] == [[0, 10, 20], [20, 30]]
    assert list(blocks[0]["KinEng"]) == [1, 2, 3]


def test_measures_take_frames_of_lists_and_name_missing_columns(tmp_path):
    # a frame of lists compared `type != 2` as one bool: fill_volume measured one particle
    # (0.00098 for 0.024) and plot_particles drew one point per group (Python API fuzz pass)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(10), np.arange(6)))
    fr = {"type": np.ones(60, int), "x": 0.005 + 0.01 * i, "y": 0.005 + 0.01 * j, "z": np.zeros(60),
          "c_sph[1]": np.full(60, 1e-4)}
    as_lists = {k: v.tolist() for k, v in fr.items()}
    assert analysis.fill_volume(as_lists, 0.0, 0.1)[0] == analysis.fill_volume(fr, 0.0, 0.1)[0] == pytest.approx(0.006)
    assert analysis.pile_area(as_lists)[0] == pytest.approx(analysis.pile_area(fr)[0])
    for call in (lambda f: analysis.fill_volume(f, 0.0, 0.1), analysis.pile_area, analysis.surface_columns,
                 lambda f: analysis.plot_particles(f, tmp_path / "p.png", color="c_sph[1]")):
        with pytest.raises(ValueError, match=r"the frame has no column c_sph\[1\]"):
            call({k: v for k, v in fr.items() if k != "c_sph[1]"})


def test_oscillation_fit_refuses_what_has_no_frequency_to_fit():
    # each returned a frequency (2.94 for a constant, 9.4e8 for a guess above the sampling's
    # limit, 3.01 for reversed time); the control is a damped cosine: omega to 1e-6, gamma to
    # its final grid step (0.5 omega_guess / 25 / 5^4 = 9e-5)
    t = np.linspace(0.0, 4.0, 161)
    y = 0.1 + np.exp(-0.05 * t) * np.cos(3.0 * t)
    w, g, a, r = analysis.oscillation_fit(t, y, 2.9)
    assert w == pytest.approx(3.0, rel=1e-6) and g == pytest.approx(0.05, abs=1e-4)
    for args, msg in (((t, np.ones_like(t), 3.0), "y does not vary"), ((t, y, 1e9), "above the sampling's limit"),
                      ((t[::-1], y, 3.0), "t must increase")):
        with pytest.raises(ValueError, match=msg):
            analysis.oscillation_fit(*args)


def test_read_thermo_takes_headers_without_step_and_flags_normalized_runs():
    # a thermo_style whose first column is not Step was dropped, so read_thermo(log)[-1] was
    # an earlier run; and runs printed with norm yes read as extensive (Python API fuzz pass)
    mem = "Per MPI rank memory allocation (min/avg/max) = 3 | 3 | 3 Mbytes\n"
    log = ("units si\n" + mem + "   Step   KinEng\n 0 1\n 50 2\nLoop time of 0.1 on 1 procs for 50 steps with 5 atoms\n\n"
           "thermo_style custom time step ke\nthermo_modify norm yes\n" + mem
           + "   Time   Step   KinEng\n 0.5 50 0.4\n 0.6 60 0.2\nLoop time of 0.1 on 1 procs for 10 steps with 5 atoms\n")
    with pytest.warns(UserWarning, match="thermo normalization is on"):
        blocks = read_thermo(log)
    assert [list(b) for b in blocks] == [["Step", "KinEng"], ["Time", "Step", "KinEng"]]
    assert list(blocks[-1]["Step"]) == [50, 60] and list(blocks[-1]["KinEng"]) == [0.4, 0.2]
    assert [b.norm for b in blocks] == [False, True]
    # lj units normalize by default, `norm no` turns it off; no warning then
    with pytest.warns(UserWarning, match="thermo normalization is on"):
        assert read_thermo("units lj\n" + mem + "Step KinEng\n 0 1\n")[0].norm
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not read_thermo("units lj\nthermo_modify norm no\n" + mem + "Step KinEng\n 0 1\n")[0].norm


def test_wall_standoff_holds_the_first_row_at_rest_at_large_h():
    # the standoff's bisection was bracketed by [0, l/2]: beyond h/l ~ 2.9 (2D Wendland) the
    # root lies past l/2 and l/2 came back (measured now 0.078, 0.279, 0.513, 0.626 l): the gap
    # grows with h past l/2
    from vcsph import lattice
    gaps = [lattice.wall_standoff("wendland", 2, hl, 1.0, math.ceil(2 * hl)) for hl in (1.2, 2.0, 3.0, 3.5)]
    assert gaps == sorted(gaps) and gaps[2] > 0.5 and gaps[3] > gaps[2], gaps


def test_scene_faces_lie_on_cell_faces_and_the_bucket_deck_runs(workdir):
    # a bucket 38 l0 wide: 0.2 Wb = 7.6 l0 of room beside it put its faces off the lattice's
    # cell faces; the room is rounded up to 8 l0, so x0 is a whole number of spacings, and the
    # deck runs (the review's 37.5 l0 wide bucket, whose faces sat on lattice sites, stopped at
    # step 1 and is refused now)
    from vcsph import scenes
    x0 = scenes.bucket_x0(Wb=0.19)
    assert abs(x0 / 0.005 - round(x0 / 0.005)) < 1e-9
    # walls 3 l0 thick (2h = 2.1 l0 at r = 1.5); a whole room keeps its digits (the example decks)
    assert scenes.bucket_x0() == 2 * (3 * 0.005) + 0.2 * 0.2
    # instant_snow centres its pile on the floor and rounds its left face down to the lattice:
    # rounded up, a floor a quarter spacing longer than the pile left it hanging over the end
    x0, x1 = map(float, re.search(r"region +fluid block (\S+) (\S+)",
                                   scenes.instant_snow(a=0.06, l=0.005, L=0.06125)).groups())
    assert x0 == 0.0 and x1 == 0.06
    _, log, _ = run_deck(scenes.bucket(Wb=0.19, H150=0.05, Hb=0.07, t_end=0.005), workdir)
    assert read_thermo(log)[-1]["f_sph[2]"].max() < 0.01


def test_python_measures_refuse_what_they_would_misread(tmp_path):
    # Python review: each of these returned a wrong or empty answer without a word
    T, Z = analysis.reference_front("koshizuka-oka-1996")  # its one series, 0.146m (was: empty)
    assert len(T) == 9 and T[0] == 0.0 and Z[-1] == 3.624
    with pytest.raises(ValueError, match="no data for source 'martin-moyce-1952', series '9in'; the table holds "
                                         "martin-moyce-1952 2.25in, martin-moyce-1952 1.125in, koshizuka-oka-1996 0.146m"):
        analysis.reference_front("martin-moyce-1952", "9in")
    # a 3D frame (z varies) measured as 2D, the default: a 5 x 4 x 3 block of 1 cm cells gave a
    # fill volume 56 times too large and l_small 0.001 instead of 0.01
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(5), np.arange(4), np.arange(3)))
    fr = dict(x=(i + 0.5) * 0.01, y=(j + 0.5) * 0.01, z=(k + 0.5) * 0.01, type=np.where(k == 2, 3, 1),
              **{"c_sph[1]": np.full(60, 1e-6)})
    for call in (lambda: analysis.fill_volume(fr, 0.0, 0.05), lambda: analysis.interface_measures(fr),
                 lambda: analysis.heap_angles(fr)):
        with pytest.raises(ValueError, match="the frame's z varies"):
            call()
    assert analysis.fill_volume(fr, 0.0, 0.05, dim=3, y0=0.0, y1=0.04)[0] == pytest.approx(0.05 * 0.04 * 0.03)
    assert analysis.interface_measures(fr, dim=3)["l_small"] == pytest.approx(0.01)
    with pytest.raises(ValueError, match=re.escape("front_ZT: pass one thermo block, e.g. read_thermo(log)[-1], not a list")):
        analysis.front_ZT([{"Time": np.zeros(1), "v_front": np.zeros(1)}], 0.1)
    # thermo 0 (first and last step) became the builder's default interval
    from vcsph import scenes
    for deck in (scenes.dam_break(thermo=0), scenes.bucket(thermo=0), scenes.sand_pile(thermo=0),
                 scenes.column_collapse(thermo=0), scenes.instant_snow(thermo=0), scenes.rayleigh_taylor(thermo=0)):
        assert re.search(r"^thermo +0$", deck, re.M)
    # the plots switched the session to Agg (an interactive user lost plt.show()); they draw on a
    # Figure of their own now
    import matplotlib
    before = matplotlib.get_backend()
    matplotlib.use("svg")  # a backend other than Agg, as a user's session may have
    try:
        analysis.plot_volume([0, 1], [1, 2], [1, 2], tmp_path / "v.png", dim=3)
        assert matplotlib.get_backend() == "svg" and (tmp_path / "v.png").stat().st_size > 0
    finally:
        matplotlib.use(before)


def test_instability_reports_step_and_atom(workdir):
    # a fixed dt 50x too large for a falling column: the fix must stop with step and atom ID
    text = deck(fix="", extra="fix g fluid gravity 9.81 vector 0 -1 0\nvelocity fluid set 0 -30 0 units box\n")
    text = text.replace("timestep 1e-4", "timestep 5e-3")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc != 0
    m = re.search(r"ERROR: Fix vcsph: instability at step (\d+): atom (\d+) has a non-finite state", out)
    assert m, out[-1500:]
    assert int(m.group(1)) >= 1 and 1 <= int(m.group(2)) <= 100  # a fluid atom (created first)


def test_non_finite_state_is_reported(workdir):
    # one fluid atom given an infinite velocity between runs, under `run ... pre no`, which
    # skips the setup's velocity check: the first step's check names it and the step
    extra = "variable big atom 1e300*1e300\n"
    d = deck(fix="", extra=extra).replace("run 2", "run 2\nset atom 37 vx v_big\nrun 2 pre no")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc != 0
    assert "ERROR: Fix vcsph: instability at step 3: atom 37 has a non-finite state" in out


@pytest.mark.parametrize("lost", ["error", "ignore"])
def test_escaping_atom_is_reported(workdir, lost):
    # fluid thrown up at 2 m/s in a box closed by an f face 5 cm above it and no lid: without
    # the check LAMMPS stops with "Lost atoms: original 139 current 138", no ID. The fix names
    # the step, the escaping atom (lowest ID among those beyond the face) and where it is, alike
    # on 1 and 2 ranks; `lost ignore` with thermo_modify lost ignore lets it leave.
    extra = "velocity fluid set 0 2 0 units box\n"
    if lost == "ignore":
        extra += "thermo_modify lost ignore\n"
    text = deck(fix=f"lost {lost}", extra=extra).replace("run 2", "run 800")
    msgs = []
    for np_ in (1, 2):
        rc, log, out = run_deck(text, workdir / f"np{np_}", np=np_, check=False)
        if lost == "ignore":
            assert rc == 0, out[-1500:]
            natoms = int(re.findall(r"for 800 steps with (\d+) atoms", out)[-1])
            assert natoms < 139  # fluid left through the open top (139 = 100 fluid + 39 wall; 67 remain)
            continue
        assert rc != 0
        m = re.search(r"ERROR: Fix vcsph: atom (\d+) left the box through a fixed \(f\) boundary by step "
                      r"(\d+), at \(\S+, (\S+), \S+\)", out)
        assert m, out[-1500:]
        assert 1 <= int(m.group(1)) <= 100 and int(m.group(2)) < 800
        assert float(m.group(3)) >= 0.15  # beyond the box's top face
        assert "Lost atoms" not in out  # caught before LAMMPS dropped it
        msgs.append(m.group(0).split(" left ")[1])
    if lost == "error":
        # same step and place: the lowest ID beyond the face is the same physical atom here
        # (the top row's left end; create_atoms numbers atoms by rank, so the IDs differ)
        assert msgs[0] == msgs[1]


def test_atoms_kept_in_by_a_wall_fix_or_moved_walls_are_no_error(workdir):
    # the escape check runs where LAMMPS would drop atoms (pre_exchange of a reneighbouring
    # step): fluid that fix wall/reflect puts back inside is not lost, and a time-integrating
    # fix on the walls only (fix move) does not overlap the fluid group; all 139 atoms stay
    extra = ("velocity fluid set 0 2 0 units box\n"
             "fix refl fluid wall/reflect xlo EDGE xhi EDGE ylo EDGE yhi EDGE\n"
             "fix mv wall move linear 0 0 0\n")
    rc, log, out = run_deck(deck(extra=extra).replace("run 2", "run 800"), workdir, check=False)
    assert rc == 0, out[-1500:]
    assert int(re.findall(r"for 800 steps with (\d+) atoms", out)[-1]) == 139


@pytest.mark.parametrize("np_", [1, 2])
def test_collapsing_adaptive_step_is_reported(workdir, np_):
    # `surface bilateral` (no free-surface floor) on the dam break: the surface particles pull
    # together with ever larger tension, the kinetic energy grows about fivefold per step while
    # PCISPH still converges, and the adaptive dt follows it down (3e-7 s at step 10, 3.6e-10 s
    # at step 26, where the check stops it: below 1e-6 of the 5e-4 s cap). Without the check the
    # run went on for 670 steps to KE 1e45 J before a non-finite state stopped it.
    from vcsph import scenes

    text = scenes.dam_break(dim=2, a=0.1, t_end=0.05, thermo=1).replace(" adapt 0.0005 0.25", " adapt 0.0005 0.25 surface bilateral")
    rc, log, out = run_deck(text, workdir, np=np_, check=False)
    assert rc != 0
    assert "ERROR: Fix vcsph: instability at step" in out and "ask for a time step of" in out
    assert "with a free surface use surface floor or relative" in out
    step = int(out.split("instability at step ")[1].split(":")[0])
    assert step < 50  # caught while the state is still finite
    # found at the end of the step before, raised at this one: that step's output is written
    assert read_thermo(log)[-1]["Step"][-1] == step - 1
    atom = int(re.search(r"fastest atom (\d+) at", out).group(1))
    assert 1 <= atom <= 800  # a fluid atom: the dam break creates its 800 fluid atoms first


def test_small_viscous_time_step_is_not_an_instability(workdir):
    # a very viscous fluid (mu = 1e4 Pa s) needs dt <= 0.125 h^2 rho / mu = 4.5e-7 s, 1e-3 of
    # the cap 5e-4 s: a legitimate limit of the scene, which the instability check above must
    # not take for a collapse (it compares the motion's limits with the scene's; a check against
    # the cap alone at 1e-3, its first version, stopped this run)
    from vcsph import scenes
    from vcsph.analysis import read_thermo

    text = scenes.dam_break(dim=2, a=0.1, t_end=0.05).replace("viscosity standard 0.001", "viscosity standard 1e4")
    text = text.replace("run             ${nsteps}", "run             20")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc == 0, out[-1500:]
    dt = read_thermo(log)[-1]["f_sph[4]"][-1]
    assert dt == pytest.approx(0.125 * 0.006**2 * 1000.0 / 1e4, rel=1e-6)


def test_exhausted_iterations_report_step_and_atom(workdir):
    # a tolerance no 3 iterations can meet: the first non-converged step warns, `maxfail 5`
    # consecutive ones stop the run, both naming the step and the atom with the largest error
    text = deck(fix="tol 1e-9 iter 3 3 maxfail 5", extra="fix g fluid gravity 9.81 vector 0 -1 0\n")
    text = text.replace("run 2", "run 20")
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc != 0
    assert "WARNING: Fix vcsph: PCISPH not converged in 3 iterations at step 1" in out
    err = [l for l in out.splitlines() if l.startswith("ERROR")][0]
    assert "did not converge for 5 consecutive steps (step 5," in err
    atom = int(err.split(" at atom ")[1].split(")")[0])
    assert 1 <= atom <= 100  # a fluid atom: create_atoms numbers the 10 x 10 fluid block first


def test_maxfail_counts_consecutive_steps_across_runs(workdir):
    # a Python driver or a deck that steps with `run 1` (pre yes): init reset the count of
    # consecutive failures at every run, so `maxfail 3` never stopped it (fuzz pass); a run
    # of 1 step after another is one long run for this count
    text = deck(fix="tol 1e-9 iter 3 3 maxfail 3", extra="fix g fluid gravity 9.81 vector 0 -1 0\n")
    text = text.replace("run 2\n", "run 1\n" * 6)
    rc, log, out = run_deck(text, workdir, check=False)
    assert rc != 0, out[-1500:]
    err = [l for l in out.splitlines() if l.startswith("ERROR")][0]
    assert "did not converge for 3 consecutive steps (step 3," in err, err


def periodic_box(boundary="p p p", box="0 0.1 0 0.1", fix="", extra="", run="timestep 1e-3\nrun 40\n"):
    """A 2D box filled with fluid at the lattice spacing (full periodic: every support full)."""
    return ("units si\ndimension 2\n" f"boundary {boundary}\n" "atom_style atomic\n"
            "lattice sq 0.01 origin 0.5 0.5 0.0\n" f"region box block {box} -0.5 0.5 units box\n"
            "create_box 1 box\ncreate_atoms 1 box\nmass * 0.1\ngroup fluid type 1\n"
            "pair_style vcsph 0.012\npair_coeff * *\n"
            f"fix sph fluid vcsph{' ' + fix if fix else ''}\n" + extra + run)


@pytest.mark.parametrize("lx", ["0.09", "0.1"])
def test_solver_failures_say_when_the_fluid_cannot_fit_in_the_box(workdir, lx):
    # a periodic box full of fluid squeezed by fix deform to 90 % of the fluid's volume: no
    # iteration count or time step makes it fit, yet the failures said "reduce the time step"
    # only. Every failure message of the squeezed run (the first warning at step 6, the stop
    # after 20 failed steps) must say it; the same run with the box left as it is (lx 0.1)
    # converges throughout and says nothing of it
    rc, log, out = run_deck(periodic_box(extra=f"fix df all deform 1 x final 0 {lx} units box remap x\n"),
                            workdir, check=False)
    hint = "is more than the box's"
    if lx == "0.1":
        assert rc == 0 and hint not in out and "not converged" not in out, out[-1500:]
        return
    fails = [l for l in out.splitlines() if l.startswith(("WARNING: Fix vcsph: PCISPH", "ERROR"))]
    assert fails and all(hint in l and "cannot fit" in l for l in fails), out[-2000:]
    box = float(fails[0].split("the box's ")[1].split(",")[0])
    assert 0.009 <= box < 0.01   # the squeezed box at that step, below the fluid's 0.01


@pytest.mark.parametrize("boundary,box,fail", [
    ("p p p", "0 0.2 0 0.2", "tol 1e-9 iter 3 3 maxfail 2"),
    ("s s p", "0 0.1 0 0.1", "surface floor omega 0.1 tol 1e-4 maxfail 1")])
def test_fitting_fluid_gets_no_cannot_fit_hint(workdir, boundary, box, fail):
    # the controls for the hint: a full periodic box at exactly rest density (400 x 1e-4 sums
    # to 0.04000000000000012 against a box of 0.04000000000000001, so the bare comparison
    # hinted), and a shrink-wrapped box, which spans only the atom centres (0.0081 against the
    # fluid's 0.01); both runs fail by their settings, and neither message may blame the box
    d = periodic_box(boundary, box, fix=fail, extra="velocity fluid ramp vy 1 -1 y 0 0.1 units box\n")
    rc, log, out = run_deck(d, workdir, check=False)
    # stopped by the solver, not by a keyword check (omega 1e-6 became a keyword error and
    # left this control empty; review)
    assert rc != 0 and re.search(r"ERROR: Fix vcsph: (PCISPH|the solver)", out), out[-1500:]
    assert "is more than the box's" not in out, out[-1500:]


@pytest.mark.parametrize("ts", ["0", "-1e-4"])
def test_adapt_after_an_unusable_timestep_takes_the_estimate_again(workdir, ts):
    # adapt grows dt by at most 1.2x from the step before; a `timestep` of 0 or < 0 between
    # runs gave that cap nothing to grow from (dt stayed 0 and the run blew up, or ran with
    # dt < 0, time going backwards). Now the next step takes the estimate as a first step
    # does: every step of the second run has dt > 0 and time increases
    d = (BASE.format(style="atomic") + PAIR.format(h=0.012)
         + "fix g fluid gravity 9.81 vector 0 -1 0\n" + FIX.format(fix="adapt 1e-4 0.25")
         + "timestep 1e-4\nthermo_style custom step time f_sph[4]\nthermo 1\nrun 2\n"
         + f"timestep {ts}\nrun 3\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    th = read_thermo(log)[-1]
    assert np.all(th["f_sph[4]"][1:] > 0) and np.all(np.diff(th["Time"]) > 0), th


def test_atoms_that_join_the_fluid_later_get_vref(workdir):
    # keyword vref is applied once per atom: an atom created and put in the fluid group after
    # the first run gets V_ref = V = v_vr at the next run (it had V = 0 and the run stopped
    # with an error blaming the variables); the atoms that had V_ref keep theirs
    d = (BASE.format(style="atomic") + PAIR.format(h=0.012) + "variable vr atom 1e-4*(1+0.02*(id==7))\n"
         + FIX.format(fix="vref v_vr") + "compute c fluid vcsph/atom\n"
         + "compute vmin fluid reduce min c_c[1]\ncompute vmax fluid reduce max c_c[1]\n"
         + "variable n equal count(fluid)\nthermo_style custom step v_n c_vmin c_vmax\n"
         + RUN + "create_atoms 1 single 0.05 0.12 0 units box\ngroup fluid type 1\nrun 2\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    th = read_thermo(log)[-1]
    assert th["v_n"][-1] == 101
    # min: the 100 old atoms' and the new atom's 1e-4 (exactly: the variable's value), max: atom 7's
    assert th["c_vmin"][-1] == pytest.approx(1e-4, rel=1e-12)
    assert th["c_vmax"][-1] == pytest.approx(1.02e-4, rel=1e-12)


def test_boundary_atoms_deposited_during_a_run_get_their_volume_at_once(workdir):
    # fix deposit into the boundary group: the new wall atoms had V_b = 0 (no pressure from
    # them) until the next run. Now every V_b is computed again at the step they appear, so the
    # V_b at the end of the run equal, bit for bit, those of a fresh setup (run 0 recomputes
    # all of them from the same frozen wall positions)
    d = (BASE.format(style="atomic") + PAIR.format(h=0.012) + FIX.format(fix="")
         + "compute c all vcsph/atom\nvariable nw equal count(wall)\n"
         + "region dep block 0.02 0.08 0.11 0.13 -0.001 0.001 units box\n"
         + "fix dp wall deposit 4 2 4 1234 region dep near 0.008 attempt 50\n"
         + "thermo_style custom step v_nw\nthermo 4\ntimestep 1e-4\nrun 20\nunfix dp\n"
         + "write_dump wall custom dump.mid id c_c[1] modify sort id format float %.17g\n"
         + "run 0\nwrite_dump wall custom dump.fresh id c_c[1] modify sort id format float %.17g\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    assert read_thermo(log)[0]["v_nw"][-1] >= 39 + 3    # deposits happened (39 wall atoms before)
    mid, fresh = read_dump(workdir / "dump.mid", 0), read_dump(workdir / "dump.fresh", 0)
    assert np.array_equal(mid["id"], fresh["id"])
    assert np.all(mid["c_c[1]"] > 0) and np.array_equal(mid["c_c[1]"], fresh["c_c[1]"])


def test_a_run_without_fluid_atoms_reports_zero_errors(workdir):
    # all fluid atoms thrown out of the box (lost ignore): the max density error showed the
    # reduction's sentinel -1e300; with no fluid atom both errors are 0
    d = (BASE.format(style="atomic") + PAIR.format(h=0.012) + "fix sph fluid vcsph lost ignore\n"
         + "velocity fluid set 0 2 0 units box\ntimestep 1e-3\n"
         + "thermo_style custom step atoms f_sph[2] f_sph[3]\nthermo_modify lost ignore\nthermo 25\nrun 150\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-2000:]
    th = read_thermo(log)[0]
    gone = th["Atoms"] == 39    # only the 39 wall atoms remain
    assert gone.any() and np.all(th["f_sph[2]"][gone] == 0) and np.all(th["f_sph[3]"][gone] == 0)


def test_read_dump_refuses_empty_and_cut_short_frames(tmp_path):
    # a frame whose atom lines stop before NUMBER OF ATOMS came back silently short (2 atoms
    # of 4), an empty file raised a bare IndexError; a frame of 0 atoms is valid (empty arrays)
    head = ("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 1\n"
            "ITEM: ATOMS id x y\n")
    p = tmp_path / "dump.t"
    p.write_text(head.format(n=2) + "1 0.1 0.2\n2 0.3 0.4\n")
    assert np.array_equal(read_dump(p)["x"], [0.1, 0.3])
    p.write_text(head.format(n=0))
    assert len(read_dump(p)["id"]) == 0
    for text, msg in (("", "holds no dump frame"), (head.format(n=4) + "1 0.1 0.2\n2 0.3 0.4\n", "cut short")):
        p.write_text(text)
        with pytest.raises(ValueError, match=msg):
            read_dump(p)


def test_frame_measures_refuse_frames_without_the_particles_they_measure():
    # on a frame with no fluid in the bucket (or no particle of a type) these raised numpy's
    # "zero-size array" or "mean of empty slice" from deep inside; each must name itself
    walls = dict(x=np.array([0.0, 1.0]), y=np.array([0.0, 0.0]), z=np.zeros(2),
                 type=np.array([2, 2]), **{"c_sph[1]": np.array([1e-4, 1e-4])})
    for call, msg in ((lambda: analysis.fill_volume(walls, 0.2, 0.8), "fill_volume: no fluid"),
                      (lambda: analysis.fill_volume(dict(walls, z=np.array([0.0, 0.01])), 0.2, 0.8, dim=3), "needs y0 and y1"),
                      (lambda: analysis.surface_columns(walls), "surface_columns: the frame holds no"),
                      (lambda: analysis.pile_area(walls), "surface_columns"),
                      (lambda: analysis.interface_measures(walls), "interface_measures: needs two"),
                      (lambda: analysis.interface_measures(dict(walls, **{"c_sph[1]": np.zeros(2)}), small_type=2,
                                                           large_type=2), "have no volume"),
                      (lambda: analysis.front_ZT({"Time": np.zeros(1)}, 0.1), "front_ZT: the thermo block has no column v_front"),
                      (lambda: analysis.group_count("12 atoms in group wall\n", "fluid"), "group_count")):
        with pytest.raises(ValueError, match=msg):
            call()
    # the pile measures read y as the height: a 3D frame (z up) is refused, not misread
    with pytest.raises(ValueError, match="surface_columns: measures a 2D pile"):
        analysis.heap_angles(dict(walls, type=np.array([1, 1])), dim=3)
    with pytest.raises(ValueError, match="must be finite"):
        t = np.linspace(0, 1, 20)
        analysis.oscillation_fit(t, np.where(t > 0.5, np.nan, np.cos(6 * t)), 6.0)
    # and the same helpers still measure a frame that has what they need
    one = dict(walls, type=np.array([1, 1]), y=np.array([0.1, 0.3]))
    assert analysis.surface_columns(one)[1].max() == pytest.approx(0.3 + 0.5e-2)
    assert analysis.group_count("12 atoms in group wall\n", "wall") == 12


def test_fill_volume_takes_columns_across_both_directions_in_3d():
    # a 3D bucket's fill height was the mean over x-slabs of their highest particle, so one
    # raised particle lifted its whole slab (a review: +3.1 % on a jittered block against
    # +1.2 % in 2D). A 10 x 10 x 6 block at spacing l with one particle raised by 3 l: n x n
    # columns of at least 2l (n = int(10 l / 2 l), 4 here, l = V^(1/3) being 1 ulp above 0.01),
    # one of them 3 l higher, so H = 6 l + 3 l / n^2 exactly (slabs: 3 l / n)
    l = 0.01
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(10), np.arange(10), np.arange(6)))
    x, y, z = (i + 0.5) * l, (j + 0.5) * l, (k + 0.5) * l
    z[-1] += 3 * l
    fr = dict(x=x, y=y, z=z, type=np.ones(x.size, int), **{"c_sph[1]": np.full(x.size, l ** 3)})
    vol, H, ll = analysis.fill_volume(fr, 0.0, 0.1, dim=3, y0=0.0, y1=0.1)
    assert ll == pytest.approx(l, rel=1e-12)
    n = int(0.1 / (2 * ll))
    assert n in (4, 5)
    assert H == pytest.approx(6 * l + 3 * l / n ** 2, rel=1e-12)
    assert vol == pytest.approx(H * 0.01, rel=1e-12)


@pytest.mark.parametrize("walls,warns", [
    ("fix rg wall rigid single\n", True),                                   # moved by its forces
    ("fix nv wall nve\n", True),
    ("velocity wall set 0.1 0 0 units box\nfix nv wall nve\nfix sf wall setforce 0 0 0\n", False),
    ("fix mv wall move linear 0.1 0 0\n", False),                           # prescribed motion
    ("velocity wall set 0.1 0 0 units box\nfix nv wall nve/noforce\n", False),
])
def test_boundary_atoms_moved_by_forces_warn_of_the_one_way_coupling(workdir, walls, warns):
    # frozen boundaries (ALGORITHM.md 6) get no reaction in this build: a body of boundary
    # particles that a fix moves by its forces fell through the fluid at exactly -g t with no
    # word; prescribed motion (fix move, nve/noforce, or nve with setforce) is what the
    # coupling supports
    rc, log, out = run_deck(deck(extra=walls), workdir, check=False)
    assert rc == 0, out[-1500:]
    assert ("no reaction force on boundary particles" in out) == warns, out[-1500:]


@pytest.mark.parametrize("vr,surface,warns", [
    ("1.05e-4", "floor", "error"), ("1.0e-4", "floor", None), ("0.95e-4", "floor", None),
    ("0.95e-4", "bilateral", "deficit"), ("1.0e-4", "bilateral", "deficit"),
    ("0.8e-4", "floor", "apart"), ("0.64e-4", "relative", "apart"), ("0.9e-4", "floor", None)])
def test_volumes_that_do_not_match_the_spacing_warn_at_the_start(workdir, vr, surface, warns):
    # V_ref 5 % above the lattice cell l^2 = 1e-4: the mean density error at the start is
    # 4.3 %, and the first step threw the fluid apart, reported as an instability that a
    # smaller time step made worse; the matching volume starts below 0.5 % (as the examples).
    # Volumes 5 % below it are harmless under the default floor (the fluid settles), but
    # surface bilateral pulls a deficit together: 9.6 % mean deficit there, and 5.6 % for the
    # matching volumes, whose free surface lacks neighbours; both blew up at step 1 with no word
    # but "reduce the time step". Volumes 20 % and more below it under the floor: no atom
    # comes near its rest density, and the fluid fell freely without pressure and without a
    # word (fuzz pass); they also lie further apart than V^(1/d) (here 1.12 and 1.25 of it),
    # which 10 % too small volumes (1.05) do not reach. The check runs once per fix (a second
    # run 0 is silent).
    d = deck(fix=f"vref v_vr surface {surface}", extra=f"variable vr equal {vr}\n")
    d = d.replace("run 2", "run 0\nrun 0")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-1500:]
    said = {"error": out.count("do not match how closely the particles are placed; the first step"),
            "deficit": out.count("mean density deficit"),
            "apart": out.count("the particles are placed further apart than their volumes")}
    for k, n in said.items():
        assert n == (1 if k == warns else 0), (k, out[-1500:])


@pytest.mark.parametrize("rows", ["0 0.01", "0.05 0.07", "0.05 0.06"])
def test_start_check_is_silent_for_films_at_the_right_volumes(workdir, rows):
    # a row on a floor, a free sheet of two rows, a lone row: every atom lacks neighbours (the
    # densest 14 to 30 % below rest), yet the volumes match the spacing, so no atom lies
    # further apart than V^(1/d) from its nearest and nothing may be blamed (review: these warned)
    d = BASE.format(style="atomic").replace("region fl block 0 0.1 0 0.1", f"region fl block 0 0.1 {rows}")
    d = d.replace("region wl block -0.03 0 -0.03 0.1", "region wl block -0.03 0.13 -0.03 0")
    d += PAIR.format(h=0.012) + FIX.format(fix="") + "compute c fluid vcsph/atom\ncompute e fluid reduce max c_c[5]\n"
    d += "thermo_style custom step c_e\nrun 0\n"
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0 and "WARNING" not in out, out[-1500:]
    emax = read_thermo(log)[-1]["c_e"][0]
    assert emax < -0.1  # the first check alone (no atom within 10 % of rest) would have warned


def test_start_check_is_silent_for_a_full_bilateral_box(workdir):
    # the control for the deficit warning: a periodic box filled at the matching spacing has
    # every particle's support full, so surface bilateral has no deficit to warn of
    rc, log, out = run_deck(periodic_box(fix="surface bilateral", run="timestep 1e-4\nrun 0\n"), workdir, check=False)
    assert rc == 0 and "WARNING" not in out, out[-1500:]


def test_total_volume_is_extensive_under_thermo_norm(workdir):
    # f_ID[5] (total fluid volume) is the one extensive entry of the vector: with
    # thermo_modify norm yes LAMMPS divides it by the 139 atoms exactly as it divides the same
    # sum from compute reduce; the other entries (errors, dt) are not divided
    d = (deck(extra="compute c fluid vcsph/atom\ncompute vf fluid reduce sum c_c[1]\n"
              "thermo_style custom step f_sph[4] f_sph[5] c_vf\nthermo_modify norm yes format float %.15g\n"))
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc == 0, out[-1500:]
    with pytest.warns(UserWarning, match="thermo normalization is on"):  # and read_thermo says so
        th = read_thermo(log)[-1]
    assert th.norm
    assert th["f_sph[5]"][-1] == pytest.approx(th["c_vf"][-1], rel=1e-12)
    assert th["f_sph[5]"][-1] == pytest.approx(100 * 1e-4 / 139, rel=1e-9) and th["f_sph[4]"][-1] == 1e-4


def test_scenes_command_line_has_help_and_writes_under_its_root(tmp_path):
    # `python -m vcsph.scenes --help` wrote all 15 decks into ./--help/examples/
    p = run_python(["-m", "vcsph.scenes", "--help"], tmp_path)
    assert p.returncode == 0 and "usage: python -m vcsph.scenes" in p.stdout and not any(tmp_path.iterdir())
    p = run_python(["-m", "vcsph.scenes", "out"], tmp_path)
    assert p.returncode == 0 and (tmp_path / "out/examples/dam-break/in.dam-break").is_file(), p.stdout[-1000:]


def test_log_helpers_take_a_path_or_the_text(tmp_path):
    # read_thermo took both, loop_time silently gave None and group_count "no line" for a path
    text = ("  12 atoms in group wall\nStep Time\n 0 0\n 5 0.1\n"
            "Loop time of 0.25 on 2 procs for 5 steps with 30 atoms\n")
    log = tmp_path / "log.lammps"
    log.write_text(text)
    for src in (text, log, str(log)):
        assert analysis.loop_time(src) == (0.25, 2, 5, 30)
        assert analysis.group_count(src, "wall") == 12
        assert list(analysis.read_thermo(src)[-1]["Time"]) == [0.0, 0.1]
    assert analysis.loop_time("") is None  # a run that printed nothing
    assert analysis.loop_time(text.splitlines()[-1]) == (0.25, 2, 5, 30)  # one line of a log
    with pytest.raises(FileNotFoundError, match="loop_time: no log file"):
        analysis.loop_time(tmp_path / "missing")


@pytest.mark.parametrize("np_", [1, 2])
def test_atoms_at_one_place_are_an_error_and_a_crowded_start_warns(workdir, np_):
    # an atom created on top of a fluid atom (a create_atoms command run twice): the kernel
    # gradient vanishes there, so no pressure parts the two (before the check they were still
    # 1.4e-10 m apart after 200 steps, with no word). The extra atom is ID 140 (100 fluid and
    # 39 wall atoms come first); its twin is a fluid atom. The ERROR comes from every rank
    # (a reduction), also when the pair lies on one rank only.
    at = "create_atoms 1 single {} 0.005 0 units box\ngroup fluid type 1\n"
    rc, log, out = run_deck(deck(extra=at.format("0.005")), workdir / "same", np=np_, check=False)
    assert rc != 0
    m = re.search(r"ERROR: Fix vcsph: atoms (\d+) and (\d+) are 0 apart at step 0", out)
    assert m, out[-1500:]
    ids = sorted(int(g) for g in m.groups())
    assert ids[1] == 140 and 1 <= ids[0] <= 100, ids
    # 0.3 l from a lattice atom: parted by the first step, but that atom pair is 22 % above
    # rest density while the mean (0.94 %) stays below the mean's warning (2 %); before, no word
    rc, log, out = run_deck(deck(extra=at.format("0.008")), workdir / "near", np=np_, check=False)
    assert rc == 0, out[-1500:]
    m = re.search(r"WARNING: Fix vcsph: at the start atom (\d+) is (\S+) % above its rest density", out)
    assert m, out[-1500:]
    assert 15 < float(m.group(2)) < 30  # 22.0 % measured; the warning's threshold is 15 %
    # the crowding lifts atoms beside the wall too (14.6 % two rows away): the wall check, which
    # would blame the wall, leaves this start to the crowding warning
    assert AT_WALL not in out, out[-1500:]
    # the control: the plain lattice is silent of crowding (beside BASE's wall the fluid starts
    # 5 % over, which the wall check names)
    rc, log, out = run_deck(deck(), workdir / "plain", np=np_, check=False)
    assert rc == 0 and not re.search(r"at the start atom \d+ is", out), out[-1500:]
    assert re.search(r"at the start atom \d+, next to the boundary group, is 5\.0\d % above", out), out[-1500:]


@pytest.mark.parametrize("np_,first", [(1, "run 2"), (2, "run 2"), (1, "run 0")])
def test_an_atom_crowded_in_between_runs_warns_at_the_next_setup(workdir, np_, first):
    # the start check ran only at the fix's first setup: an atom created 0.3 l from a fluid
    # atom after a first run (also after a first `run 0`) got no word, and in a dam break the
    # run later stopped with an instability that blamed adapt (a review)
    at = "create_atoms 1 single 0.008 0.005 0 units box\ngroup fluid type 1\n"
    text = deck().replace("run 2", f"{first}\n{at}run 2\nrun 1")
    rc, log, out = run_deck(text, workdir, np=np_, check=False)
    assert rc == 0, out[-1500:]
    m = re.findall(r"WARNING: Fix vcsph: at the start of this run atom (\d+) is (\S+) % above its rest "
                   r"density: atoms placed since the last run", out)
    # once: the next run's setup, after the first step parted the pair (atom 140 is the new one,
    # or its partner at the same error); 22 % at the first setup, threshold 15 %
    assert len(m) == 1, out[-1500:]
    assert int(m[0][0]) in (1, 140) and 15 < float(m[0][1]) < 30, m  # the new atom or atom 1, 0.3 l away
    # the control: later runs of the lattice alone are silent
    rc, log, out = run_deck(deck().replace("run 2", f"{first}\nrun 2\nrun 1"), workdir / "plain",
                            np=np_, check=False)
    assert rc == 0 and "since the last run" not in out, out[-1500:]
    # a crowded start says so once: a `run 0` and the run after it (no step, no new atom
    # between) do not repeat it as atoms "placed since the last run" (a review)
    rc, log, out = run_deck(deck(extra=at).replace("run 2", f"{first}\nrun 2"), workdir / "start",
                            np=np_, check=False)
    assert rc == 0, out[-1500:]
    assert out.count("above its rest density (the mean error") == 1, out[-1500:]
    assert "since the last run" not in out, out[-1500:]
    assert "WARNING: Fix vcsph: at the start atom" in out


def test_atoms_that_the_steps_pair_warn_and_atoms_placed_on_one_another_stop(workdir):
    # h = 2 l in the sloshing tank: during the settling two zero-pressure surface particles pair
    # (atoms 737 and 777, 2.5e-6 m apart at step 2000, y within l of the surface) and move as
    # one; the coincidence check of the next run's setup stopped the deck with an error that
    # blamed create_atoms (found when rerunning bench/sloshing.py). It now warns, once
    from vcsph import scenes

    text = scenes.sloshing(hfac=2.0, periods=0.05)
    rc, log, out = run_deck(text, workdir / "paired", check=False)
    assert rc == 0, out[-1500:]
    assert out.count("the steps brought them together, as zero-pressure particles at a free surface") == 1
    # an atom created on top of another between runs is still the input mistake
    at = "create_atoms 1 single $(x[1]) $(y[1]) 0 units box\ngroup fluid type 1\n"  # on atom 1 (needs the map)
    d = deck().replace("atom_style atomic", "atom_style atomic\natom_modify map array")
    rc, log, out = run_deck(d.replace("run 2", f"run 2\n{at}run 2"), workdir / "placed", check=False)
    assert rc != 0 and "remove one with delete_atoms overlap" in out, out[-1500:]


def test_an_atom_moved_beyond_a_fixed_face_between_runs_is_named_at_setup(workdir):
    # a set command (or a step that an ERROR stopped, which leaves its state) put fluid atom 5
    # above the box's f face between two runs: the run's setup exchanges atoms before any step,
    # and LAMMPS stopped with "Lost atoms: original 139 current 138", naming none
    d = deck().replace("run 2", "run 2\nset atom 5 y 0.2\nrun 2")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc != 0
    assert ("ERROR: Fix vcsph: at the setup of the run from step 2 atom 5 lies beyond a fixed (f) "
            "boundary, at (") in out, out[-1500:]
    assert "Lost atoms" not in out


def test_a_tolerance_below_what_the_iterations_reach_is_not_called_an_instability(workdir):
    # tol 1e-12: 50 iterations leave the error near 1e-7 on this column, step after step; the
    # stop said "the solver is unstable: reduce the time step" of a run that is fine
    text = deck(fix="tol 1e-12 maxfail 3", extra="fix g fluid gravity 9.81 vector 0 -1 0\n")
    rc, log, out = run_deck(text.replace("run 2", "run 5"), workdir, check=False)
    assert rc != 0
    err = [l for l in out.splitlines() if l.startswith("ERROR")][0]
    avg = float(re.search(r"average error (\S+),", err).group(1))
    assert avg < 1e-2, err  # the condition of the wording (mean 1 %, max 10 %)
    # the cap on iterations may be the cause as well (a review: tol 2e-5 with iter 3 5 stopped
    # so, and iter 3 50 met it), so the stop names both
    assert ("the error stays this small, so this is no instability: raise iter max (now 50) "
            "or tol (or tolmax)") in err, err
    assert "unstable" not in err


def test_a_fluid_that_evaporates_under_a_schedule_leaves_the_delta_table_alone(workdir):
    # fix evaporate takes every fluid atom in its first step (lost ignore) under a volume
    # schedule: with no fluid volume to cover, the table was rebuilt and widened every step
    # ("delta table extended" each step, each build slower than the last)
    from vcsph import scenes

    text = scenes.dam_break(dim=2, a=0.1, t_end=0.05, thermo=1).replace(
        "fix             sph fluid vcsph boundary wall tol 0.01 adapt 0.0005 0.25",
        "variable r equal 1.0\nregion all block INF INF INF INF INF INF units box\n"
        "fix evap fluid evaporate 1 2000 all 1234\n"
        "fix             sph fluid vcsph boundary wall tol 0.01 adapt 0.0005 0.25 volume fluid v_r "
        "lost ignore")
    rc, log, out = run_deck(text.replace("run             ${nsteps}", "run             30"), workdir, check=False)
    assert rc == 0, out[-1500:]
    nwall = int(re.search(r"(\d+) atoms in group wall", out).group(1))
    assert f"for 30 steps with {nwall} atoms" in out  # every fluid atom went
    assert "delta table extended" not in out
    # and the run says so, once (it went on with no word; fuzz pass)
    assert out.count("WARNING: Fix vcsph: at step 1 the fluid group fluid holds no atom any more") == 1, out[-1500:]


def test_demo_shows_the_lammps_error_when_the_run_fails(tmp_path, monkeypatch):
    # with the plugin not loaded the demo's lmp stops at pair_style vcsph; the demo printed only
    # a CalledProcessError traceback, the cause hidden in the log (Python review). It must exit
    # non-zero with LAMMPS's ERROR line and the log's path
    monkeypatch.setenv("VCSPH_NO_AUTOLOAD", "1")
    p = run_python(["-m", "vcsph.demo", "--out", str(tmp_path / "d")], tmp_path)
    assert p.returncode != 0
    assert "vcsph.demo: LAMMPS failed" in p.stdout and "ERROR: Unrecognized pair style 'vcsph'" in p.stdout, p.stdout[-2000:]
    assert "Traceback" not in p.stdout and f"log: {tmp_path / 'd' / 'log.bucket'}" in p.stdout


def test_the_command_lines_say_when_they_cannot_write(tmp_path):
    # an --out / root under a plain file (root ignores permissions, a file parent fails for all):
    # a traceback ended both before (Python fuzz pass); each must exit non-zero with one line
    # that names the folder and the cause
    blocker = tmp_path / "file"
    blocker.write_text("")
    p = run_python(["-m", "vcsph.demo", "--out", str(blocker / "d")], tmp_path)
    assert p.returncode != 0 and "Traceback" not in p.stdout, p.stdout[-2000:]
    assert f"vcsph.demo: cannot write the demo's folder {blocker / 'd'}: Not a directory; pass --out DIR" in p.stdout
    p = run_python(["-m", "vcsph.scenes", str(blocker)], tmp_path)
    assert p.returncode != 0 and "Traceback" not in p.stdout, p.stdout[-2000:]
    assert re.search(rf"python -m vcsph.scenes: cannot write {re.escape(str(blocker))}\S*: Not a directory", p.stdout)


@pytest.mark.parametrize("field,value,msg", [
    ("kernel", 7, "the restart file holds kernel 7, which this plugin does not know"),
    ("form", 3, "the restart file holds viscosity form 3, which this plugin does not know"),
])
def test_restart_with_an_unknown_pair_setting_is_an_error(tmp_path, field, value, msg):
    # pair vcsph's restart record is h, kernel, viscosity form (| 256 for wall noslip), mu:
    # a file from a newer VCSPH may hold values this one does not know; read as they are, an
    # unknown form ran without viscosity and without a word (review)
    import struct
    run_deck(deck(extra="pair_style vcsph 0.012 kernel wendland viscosity laplacian 0.25 wall noslip\n"
                        "pair_coeff * *\n").replace("run 2", "run 2\nwrite_restart r.bin"), tmp_path / "w")
    raw = (tmp_path / "w" / "r.bin").read_bytes()
    rec = struct.pack("<dii", 0.012, 1, 2 | 256) + struct.pack("<d", 0.25)
    assert raw.count(rec) == 1  # the record, once
    new = struct.pack("<dii", 0.012, value if field == "kernel" else 1, (value if field == "form" else 2) | 256)
    (tmp_path / "r.bin").write_bytes(raw.replace(rec, new + struct.pack("<d", 0.25)))
    rc, _, out = run_deck("read_restart r.bin\n", tmp_path, check=False)
    assert rc != 0 and msg in out, out[-2000:]
    # the file unchanged reads
    (tmp_path / "ok").mkdir()
    (tmp_path / "ok" / "r.bin").write_bytes(raw)
    rc, _, out = run_deck("read_restart r.bin\n", tmp_path / "ok", check=False)
    assert rc == 0, out[-2000:]


@pytest.mark.parametrize("kw,announced", [("kgrid 41 samples 64 vrange 0.03 2", True), ("", False)])
def test_a_long_delta_table_build_is_announced(workdir, kw, announced):
    # kgrid 41 with 128 samples per doubling over vrange 0.05 2 ran over a minute after
    # "Current step: 0" with no word, which read as a hang (fuzz pass; 98 s for kgrid 41 vrange
    # 0.03 5 before the grid's symmetry wedge, 0.6 s after). A build estimated above ~2 s
    # (here 392 samples, 2 to 4 s) is announced and timed; the deck's own table (control) is not
    from vcsph import scenes

    d = scenes.EXAMPLES["examples/hydrostatic/in.hydrostatic-3d"]().replace(
        "fix             sph fluid vcsph boundary wall tol 0.01", f"fix             sph fluid vcsph boundary wall tol 0.01 {kw}")
    assert kw in d
    rc, log, out = run_deck(d, workdir, variables={"nsteps": 0}, check=False)
    assert rc == 0, out[-1500:]
    m = re.search(r"Fix vcsph: delta table of (\d+) samples built in (\S+) s", out)
    assert ("building the delta table for V in [2.4e-07, 1.6e-05] (64 samples per doubling, 41^3 wave vectors)"
            in out) == announced, out[-1500:]
    assert bool(m) == announced
    if m:  # 64 per doubling over V_ref x [0.03, 2] (log2 of 66.7 = 6.06 doublings) and the end nodes
        assert 64 * 6.06 < int(m.group(1)) < 64 * 6.06 + 5


def test_builders_name_an_argument_given_none():
    # None for an argument whose default is not None reached the arithmetic as a TypeError
    # (71 cases of the Python API fuzz pass); each builder and helper now names the argument.
    # Arguments whose default is None (None = "derive it") are left out; every other one is tried
    import inspect

    from vcsph import scenes

    funcs = [scenes.hydrostatic, scenes.dam_break, scenes.channel_planes, scenes.channel, scenes.sloshing,
             scenes.bucket_x0, scenes.bucket, scenes.rayleigh_taylor, scenes.two_layer_column,
             scenes.column_collapse, scenes.cohesive_cut, scenes.instant_snow, scenes.sand_pile]
    tried = 0
    for f in funcs:
        for key, par in inspect.signature(f).parameters.items():
            if par.default is None or par.kind == par.VAR_KEYWORD:
                continue
            if key == "adapt":  # None: a fixed dt (the control: that deck says no adapt)
                assert " adapt " not in f(adapt=None) and " adapt " in f()
                continue
            with pytest.raises(ValueError, match=f"{f.__name__}: {key} must not be None"):
                f(**{key: None})
            tried += 1
    with pytest.raises(ValueError, match="sloshing_omega: H must not be None"):
        scenes.sloshing_omega(0.2, None)
    assert tried > 100


def test_delete_atoms_overlap_before_the_fix_names_itself(workdir):
    # a user review put delete_atoms overlap (as the coincident-atoms ERROR advises) after
    # pair_style and before fix vcsph; the ERROR spoke only of read_restart. After the fix it runs
    d = BASE.format(style="atomic") + PAIR.format(h=0.012)
    rc, log, out = run_deck(d + "delete_atoms overlap 0.001 all all\n", workdir, check=False)
    assert rc != 0 and "(delete_atoms overlap, write_data" in out, out[-1500:]
    rc, log, out = run_deck(d + FIX.format(fix="") + "delete_atoms overlap 0.001 all all\n" + RUN,
                            workdir, check=False, name="in.b")
    assert rc == 0 and "ERROR" not in out, out[-1500:]


@pytest.mark.parametrize("cmd", ["write_data x.data", "write_restart r2.restart", "balance 1.0 x uniform"])
def test_commands_that_move_atoms_before_the_fix_is_defined_again_stop(workdir, cmd):
    # after read_restart, these initialize the styles and move or sort the atoms, and LAMMPS then
    # drops the per-atom state it holds for a fix not defined yet: a LAMMPS review's build that
    # let them pass found the volumes gone at the fix command (1 and 2 ranks). The pair's init
    # stops them, saying so; the fix defined first (control) restores the volumes and runs
    run_deck(deck() + "write_restart r.restart\n", workdir)
    rest = "read_restart r.restart\n"
    rc, log, out = run_deck(rest + cmd + "\n" + FIX.format(fix="") + RUN, workdir, check=False, name="in.b")
    assert rc != 0 and ("Pair style vcsph requires fix vcsph (it owns the particle volumes and integrates); "
                        "define it before commands that initialise the force field outside a run") in out, out[-1500:]
    assert "after read_restart these would lose the volumes" in out, out[-1500:]
    rc, log, out = run_deck(rest + FIX.format(fix="") + cmd + "\n" + RUN, workdir, check=False, name="in.c")
    assert rc == 0 and "ERROR" not in out, out[-1500:]


LEAK_SCRIPT = r'''
import ctypes
from lammps import lammps
class MallInfo(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]
libc = ctypes.CDLL("libc.so.6")
libc.mallinfo2.restype = MallInfo
L = lammps(cmdargs=["-log", "none", "-screen", "none"])
L.commands_string("""
units si
dimension 2
atom_style atomic
lattice sq 0.01
region b block 0 10 0 10 -0.5 0.5
create_box 2 b
create_atoms 1 region b
mass * 0.1
pair_style vcsph 0.012
pair_coeff * *
""")
BAD = ["fix f all vcsph boundary nogroup omega 1 nosuchkeyword 3",
       "fix f all vcsph boundary w wallfriction 0.3",
       "fix f all vcsph granular 30 stressfactor 5",
       "fix f all vcsph tol -1"]
def fail_all():
    n = 0
    for c in BAD:
        try:
            L.command(c)
        except Exception:
            n += 1
    return n
for k in range(20):
    fail_all()
before = libc.mallinfo2().uordblks
failed = sum(fail_all() for k in range(200))
print("FAILED", failed, "GROWTH", libc.mallinfo2().uordblks - before)
'''


def test_failed_fix_commands_leak_nothing_in_library_mode(tmp_path):
    # A Python driver catches the ERROR of a bad fix command (an exception in library mode) and
    # goes on. The constructor's objects are owned by unique_ptr now; before, each failed command
    # kept 624-684 bytes (valgrind: 4 blocks definitely lost per command, and this script's
    # malloc count grew by 684 per command). Those commands' strings and LAMMPS's exception are
    # freed, so after a warm-up the heap in use does not grow at all; 800 failed commands at
    # one leaked block of 8 bytes would still show 6400.
    (tmp_path / "leak.py").write_text(LEAK_SCRIPT)
    p = run_python(["leak.py"], tmp_path)
    m = re.search(r"FAILED (\d+) GROWTH (-?\d+)", p.stdout)
    assert m, p.stdout[-2000:]
    assert int(m.group(1)) == 800, p.stdout[-2000:]
    assert int(m.group(2)) < 800, p.stdout[-2000:]


WALL_THERMO = "thermo_style custom step ke f_sph[2] f_sph[3]\nthermo 1\n"
AT_WALL = "next to the boundary group, is"


def test_fluid_one_spacing_from_the_walls_warns_and_the_standoff_silences_it(workdir):
    # BASE builds walls and fluid on one lattice, as a user's create_atoms deck does: the
    # wall's face row has an Akinci V_b above l^d, so the fluid column beside it starts 5 %
    # over its rest density, and the first steps throw it off (no gravity here: all of the
    # kinetic energy is that kick). Moved off by the rest standoff, it starts at rest
    from vcsph.lattice import wall_standoff
    gap = wall_standoff("wendland", 2, 0.012, 0.01, 3)
    assert 0.07 < gap / 0.01 < 0.085   # the 0.0776 l that the doc quotes
    plain = deck(extra=WALL_THERMO)
    moved = plain.replace("group wall type 2\n",
                          f"group wall type 2\ndisplace_atoms fluid move {gap} 0 0 units box\n")
    ke, said = {}, {}
    for name, d in (("plain", plain), ("moved", moved)):
        _, log, out = run_deck(d, workdir / name)
        said[name] = AT_WALL in out
        ke[name] = read_thermo(log)[-1]["KinEng"][-1]
        said[name + " reach"] = "mend the start that a WARNING above named first" in out
        said[name + " skin"] = "skin closer even with a fresh neighbour list" in out
    # the kick also outruns the neighbour list at step 1, whose warning used to advise a smaller
    # time step (which makes the kick faster): it names the start
    assert said == {"plain": True, "plain reach": True, "plain skin": True,
                    "moved": False, "moved reach": False, "moved skin": False}
    # measured 7.8 J against 0.036 J after two steps of 1e-4 s: the warning is about a real kick
    assert ke["plain"] > 50 * ke["moved"], ke


@pytest.mark.parametrize("shift, pct", [(0.0, 12.4), (-0.001, 20.2)])
def test_walls_thinner_than_the_support_are_named_as_such(workdir, shift, pct):
    # one layer of wall (2h = 2.4 l needs three): its V_b is larger still, 12.4 % over density
    # beside it, 20.2 % with the fluid 0.1 l closer, past the crowding warning's 15 %, which
    # named "overlapping regions?" there (user review); the wall's warning is given instead
    d = deck(extra=WALL_THERMO).replace("region wl block -0.03 0", "region wl block -0.01 0")
    if shift:
        d = d.replace("group wall type 2\n", f"group wall type 2\ndisplace_atoms fluid move {shift} 0 0 units box\n")
    _, log, out = run_deck(d, workdir, check=False)
    m = re.search(AT_WALL + r" (\S+) % above", out)
    assert m and float(m.group(1)) == pytest.approx(pct, abs=0.05), out[-2000:]
    assert "or the walls are thinner than 2h = 0.024" in out, out[-2000:]
    assert "overlapping regions?" not in out, out[-2000:]


def test_a_mean_error_that_only_the_wall_rows_make_gets_the_wall_warning(workdir):
    # a channel four rows wide, periodic in x, between two walls on the fluid's lattice: the
    # rows at the walls (4.08 %) lift the mean to 2.06 %, above the mean warning's 2 %, which
    # blamed the volumes (review); the rows between are at rest, so the wall warning is given
    d = """
units si
dimension 2
boundary p f p
atom_style atomic
lattice sq 0.01 origin 0.5 0.5 0.0
region box block 0 0.1 -0.05 0.09 -0.5 0.5 units box
create_box 2 box
region fl block INF INF 0 0.04 INF INF units box
region wl1 block INF INF -0.03 0 INF INF units box
region wl2 block INF INF 0.04 0.07 INF INF units box
create_atoms 1 region fl
create_atoms 2 region wl1
create_atoms 2 region wl2
mass * 0.1
group fluid type 1
group wall type 2
pair_style vcsph 0.012
pair_coeff * *
fix sph fluid vcsph boundary wall
run 0
"""
    _, log, out = run_deck(d, workdir)
    assert re.search(AT_WALL + r" 4\.08 % above its rest density \(mean error 2\.06 %\)", out), out[-2000:]
    assert "far above tol: the particle volumes" not in out, out[-2000:]


def test_an_instability_after_a_far_start_names_the_start_not_the_time_step(workdir):
    # a second fluid lattice offset by half a spacing (83 % mean error): the first step throws
    # the atoms apart, and the ERROR used to advise a smaller time step, which makes it worse
    d = deck().replace("create_atoms 2 region wl\n",
                       "create_atoms 2 region wl\nlattice sq 0.01 origin 0 0 0\ncreate_atoms 1 region fl\n")
    rc, log, out = run_deck(d, workdir, check=False)
    assert rc != 0 and "instability at step 1" in out, out[-2000:]
    assert "the run started far from rest density" in out and "reduce the time step" not in out, out[-2000:]


@pytest.mark.parametrize("skin, warns", [(None, True), (0.01, False)])
def test_a_skin_far_below_the_spacing_under_adapt_is_warned_of(workdir, skin, warns):
    # LAMMPS's si default skin 0.001 is 0.1 l here: adapt's skin term then takes over from cfl
    # (the user review's dam break took 2020 steps instead of 510); the scenes' skin l does not
    extra = WALL_THERMO + (f"neighbor {skin} bin\n" if skin else "")
    d = deck(fix="adapt 1e-3 0.25", extra=extra)
    _, log, out = run_deck(d, workdir)
    assert ("the neighbour skin 0.001 is 0.1 l" in out and "give neighbor 0.01 bin (a skin of 4 cfl l" in out) == warns, out[-2000:]


COHESION_CREEPS = "so a standing cohesive face creeps whatever the cohesion; give pressurememory yes"


@pytest.mark.parametrize("fix, warns", [
    ("granular fluid 30 200 0", True),
    ("granular fluid 30 200 0 pressurememory yes", False),
    ("granular fluid 30 200 0 pressurememory no", False),   # said: the creep is meant
    ("granular fluid 30 0 1", False),                       # no cohesion, nothing to hold
])
def test_cohesion_without_kept_pressure_warns(workdir, fix, warns):
    # a user review's cohesive column at 0.07 H_c bulged 0.62 widths in 1.5 s, as much at
    # 1000 times the cohesion, with no word; pressurememory yes held it (doc/granular_limits.rst)
    rc, log, out = run_deck(deck(fix=fix), workdir, check=False)
    assert rc == 0, out[-1500:]
    assert (COHESION_CREEPS in out) == warns, out[-1500:]


@pytest.mark.parametrize("phi, warns", [("0.5", True), ("30", False)])
def test_a_friction_angle_that_looks_like_radians_warns(workdir, phi, warns):
    rc, log, out = run_deck(deck(fix=f"granular fluid {phi} 0 1"), workdir, check=False)
    assert rc == 0, out[-1500:]
    assert ("is in degrees: an angle in radians?" in out) == warns, out[-1500:]


def test_the_wall_warning_names_a_command_whose_standoff_silences_it(workdir):
    # end to end, as a user would: the warning's command prints a variable line; the fluid
    # inset by it from BASE's wall starts at rest (no warning, and 200x less kinetic energy
    # after two steps, as measured for the standoff in the test above)
    _, log, out = run_deck(deck(extra=WALL_THERMO), workdir / "plain")
    m = re.search(r"python -m vcsph\.lattice standoff (\w+) (\d) (\S+) (\S+) LAYERS, with the walls' rows", out)
    assert m, out[-2000:]
    assert m.groups() == ("wendland", "2", "0.012", "0.01"), m.groups()
    # BASE's walls have 3 rows (the default); a one-layer wall needs LAYERS 1 (0.1756 l: a review
    # followed the 3-row figure there and still started 6.9 % over, with 15.6 J)
    thin = deck(extra=WALL_THERMO).replace("region wl block -0.03 0", "region wl block -0.01 0")
    for name, layers, d, pct in (("thick", [], deck(extra=WALL_THERMO), "0.0776"), ("thin", ["1"], thin, "0.1756")):
        p = run_python(["-m", "vcsph.lattice", "standoff", *m.groups(), *layers], workdir)
        assert p.returncode == 0, p.stdout
        line = re.search(rf"^variable gap equal \S+ +# {pct} l: .*$", p.stdout, re.M)
        assert line, p.stdout
        # the whole printed line goes into the deck, its comment too
        moved = d.replace("group wall type 2\n",
                          f"group wall type 2\n{line.group(0)}\ndisplace_atoms fluid move ${{gap}} 0 0 units box\n")
        _, log, out = run_deck(moved, workdir / name)
        assert AT_WALL not in out, out[-2000:]
        assert read_thermo(log)[-1]["KinEng"][-1] < 0.1, out[-2000:]   # 0.036 J measured (7.8 J without)


FINE_WALLS = """
units si
dimension 2
boundary p f p
atom_style atomic
region box block 0 0.1 -0.05 0.15 -0.5 0.5 units box
create_box 2 box
region fl block INF INF 0 0.1 INF INF units box
region wl block INF INF -0.025 0 INF INF units box
lattice sq 0.01 origin 0.5 0.5 0.0
create_atoms 1 region fl
lattice sq 0.005 origin 0.5 0.5 0.0
create_atoms 2 region wl
mass 1 0.1
mass 2 0.025
group fluid type 1
group wall type 2
GAP
pair_style vcsph 0.012
pair_coeff * *
fix sph fluid vcsph boundary wall spacing 0.01
compute c fluid vcsph/atom
compute e fluid reduce max c_c[5]
run 0
print "MAXERR $(c_e:%.6g)"
"""


def test_the_standoff_for_walls_on_a_finer_spacing_holds_the_first_row_at_rest(workdir):
    # a floor of 5 rows at half the fluid's spacing, both built from their own lattice at the
    # region face: the first fluid row starts 10.8 % over rest density (the start warning);
    # --wall-spacing gives the gap for these walls (0.1965 l, against 0.0776 l for walls on the
    # fluid's spacing, which leaves it 6.2 % over), and the fluid starts within 0.1 % (0.04 %
    # measured, in the second row: the first is at 2e-8)
    from vcsph import lattice
    _, log, out = run_deck(FINE_WALLS.replace("GAP\n", ""), workdir / "plain")
    assert AT_WALL in out and "--wall-spacing LW" in out, out[-2000:]
    assert float(re.search(r"MAXERR (\S+)", out).group(1)) > 0.1, out[-2000:]
    p = run_python(["-m", "vcsph.lattice", "standoff", "wendland", "2", "0.012", "0.01",
                    "--wall-spacing", "0.005"], workdir)
    line = re.search(r"^variable gap equal \S+ +# 0\.1965 l: .*5 wall layers of spacing 0\.5 l.*$",
                     p.stdout, re.M)
    assert line, p.stdout
    moved = FINE_WALLS.replace("GAP\n", f"{line.group(0)}\ndisplace_atoms fluid move 0 ${{gap}} 0 units box\n")
    _, log, out = run_deck(moved, workdir / "moved")
    assert AT_WALL not in out, out[-2000:]
    assert abs(float(re.search(r"MAXERR (\S+)", out).group(1))) < 1e-3, out[-2000:]
    with pytest.raises(ValueError, match="walls coarser than the fluid"):
        lattice.wall_standoff("wendland", 2, 0.012, 0.01, 2, lw=0.015)


@pytest.mark.parametrize("how", ["read_restart", "fix again"])
def test_an_evolved_state_is_not_blamed_on_the_placement(workdir, how):
    # the hydrostatic column after 50 steps holds 3.87 % beside the floor (the solver's own
    # steady error there, tol bounds the mean): a fix that takes that state over, from a restart
    # file or defined again after the steps, named it as fluid placed too close to the walls
    # (API review); the fresh deck's start is at 0.5 % and silent, so this counts only words
    from vcsph import scenes
    d = scenes.EXAMPLES["examples/hydrostatic/in.hydrostatic"]()
    fixline = next(line for line in d.splitlines() if line.startswith("fix") and "vcsph" in line)
    thermo = next(line for line in d.splitlines() if line.startswith("thermo_style"))
    first = d.replace("run             ${nsteps}", "run 50\nwrite_restart r.50")
    if how == "read_restart":
        _, _, out = run_deck(first, workdir / "a")
        second = ("read_restart ../a/r.50\ngroup fluid type 1 3\ngroup wall type 2\nneighbor 0.01 bin\n"
                  "fix grav fluid gravity 9.81 vector 0 -1 0\n" + fixline + "\n" + thermo + "\nrun 0\n")
        _, _, out2 = run_deck(second, workdir / "b")
    else:
        _, _, out2 = run_deck(first + f"\nunfix sph\n{fixline}\nrun 0\n", workdir / "a")
    assert AT_WALL not in out2 and "overlapping regions?" not in out2, out2[-2000:]
    # the state is one the placement check would name: its max error (f_sph[3] at the setup,
    # step 50) is above the check's 3 %, so the silence comes from the rule, not the state
    rows = read_thermo(io.StringIO(out2))[-1]
    assert rows["Step"][-1] == 50 and rows["f_sph[3]"][-1] > 0.03, rows


def test_a_crowded_atom_is_named_at_a_first_setup_above_step_0_too(workdir):
    # the placement rule leaves the wall rows of an evolved state alone, not a crowded atom: a
    # deck at step 10 (reset_timestep, or steps of other fixes first) with an atom 0.3 l from a
    # lattice atom is named as at step 0 (22 %; diff review: it was silent), and the later
    # setups' check_crowding covers atoms created between runs of one fix
    at = "create_atoms 1 single 0.008 0.005 0 units box\ngroup fluid type 1\nreset_timestep 10\n"
    rc, log, out = run_deck(deck(extra=at), workdir, check=False)
    assert rc == 0, out[-1500:]
    m = re.search(r"WARNING: Fix vcsph: at the start atom (\d+) is (\S+) % above its rest density", out)
    assert m and 15 < float(m.group(2)) < 30, out[-1500:]
    # the wall rows of that placed start (5 % beside BASE's wall) are not named above step 0
    rc, log, out = run_deck(deck(extra="reset_timestep 10\n"), workdir / "plain", check=False)
    assert rc == 0 and AT_WALL not in out, out[-1500:]


LJ_LATTICE = """
units lj
dimension 2
boundary p p p
atom_style atomic
lattice sq2 0.02
region box block 0 4 0 4 -0.5 0.5
create_box 1 box
create_atoms 1 box
mass 1 0.2
pair_style vcsph 0.017
pair_coeff * *
fix sph all vcsph FIX
run 0
"""
LJ_HINT = "under units lj the lattice command's scale is a reduced density, not a spacing (its sites give l = 7.071 here)"


@pytest.mark.parametrize("fix, hinted", [("", True), ("spacing 0.01414", False), ("spacing 1", False)])
def test_an_lj_lattice_as_the_spacing_is_named_in_the_h_l_error(workdir, fix, hinted):
    # lattice sq2 0.02 under units lj is a reduced density: sites 7.07 apart (V = 50), and the
    # h/l ERROR asked for h >= 6 (migration review, from LAMMPS's SPH water_collapse deck, whose
    # particles are 0.01414 apart); it now says where that l comes from. With keyword spacing
    # the lattice plays no part: spacing 1 still fails h/l, without the hint
    rc, log, out = run_deck(LJ_LATTICE.replace("FIX", fix), workdir, check=False)
    assert (LJ_HINT in out) == hinted, out[-1500:]
    assert (rc != 0) == (fix != "spacing 0.01414"), out[-1500:]


GROUP_SWAP = """
region left block 0 0.03 INF INF INF INF units box
group a region left
variable r equal 1.05
fix sph fluid vcsph boundary wall volume a v_r
thermo_style custom step f_sph[5]
thermo_modify format float %.10g
timestep 1e-4
run 2
group a delete
region right block 0.07 0.1 INF INF INF INF units box
group b region right
"""


@pytest.mark.parametrize("again", [True, False])
def test_a_schedule_follows_its_group_by_name_under_run_pre_no(workdir, again):
    # a group deleted and defined again between runs takes a new index, and the old one goes to
    # the next new group (b, 30 fluid atoms): run pre no skips init, where the schedule's group
    # was looked up, so it scaled b's atoms instead of a's (style review). Total fluid volume:
    # 100 atoms of 1e-4 m^2 and 5 % more for each scheduled one: a's 20 give 0.0101, b's 30 0.01015
    d = BASE.format(style="atomic") + PAIR.format(h=0.012) + GROUP_SWAP
    d += ("region low block INF INF 0 0.02 INF INF units box\ngroup a region low\n" if again else "")
    rc, log, out = run_deck(d + "run 1 pre no\n", workdir, check=False)
    if again:
        assert rc == 0, out[-1500:]
        assert read_thermo(log)[-1]["f_sph[5]"][-1] == pytest.approx(0.0101, rel=1e-12), out[-1500:]
    else:
        assert rc != 0 and "volume group a no longer exists (deleted since the run began)" in out, out[-1500:]


@pytest.mark.parametrize("args, says", [
    (["0.012", "0.01", "--wall-spacing", "0.015"], "LW = 0.015 is coarser than the fluid's l = 0.01"),
    (["0.012", "0.01", "--wall-spacing", "0.0005"], "h/LW = 24 is above 16"),
    (["0.012", "0.01", "--wall-spacing", "-0.005"], "h, l and LW must be positive and finite"),
    (["0.05", "0.01"], "h/l = 5 is outside fix vcsph's [0.7, 4]"),
])
def test_the_standoff_command_refuses_what_it_cannot_compute(workdir, args, says):
    # walls coarser than the fluid leave a first row whose density depends on where each atom
    # sits over the wall lattice (a floor at 1.5 l: 3.8 % under on average, the one aligned row
    # sum said 5.1 %, and its gap over-corrected to 1.3 % over), very fine walls cost (32 h/LW)^(d-1)
    # terms per row, and fluid outside fix vcsph's h/l band would stop at the ERROR anyway:
    # argparse's exit 2, not a gap (the function itself raises for the coarse walls)
    p = run_python(["-m", "vcsph.lattice", "standoff", "wendland", "2", *args], workdir)
    assert p.returncode == 2 and says in p.stdout, p.stdout


def test_read_thermo_names_what_it_cannot_read(tmp_path):
    # a Python user review: these gave [] (and then a bare IndexError), or None from loop_time
    log = ROOT / "examples" / "dam-break" / "log.13Dec26.dam-break.g++.1"
    n = len(read_thermo(log))
    assert n >= 1
    # an open file and bytes are read like the path
    with open(log) as f:
        assert len(read_thermo(f)) == n
    assert len(read_thermo(log.read_bytes())) == n
    # a mistyped path, with a space in it or around it
    for bad in (str(tmp_path / "my run" / "log.dam"), "my run/log.dam", str(log) + " "):
        with pytest.raises(FileNotFoundError, match="no log file"):
            read_thermo(bad)
        with pytest.raises(FileNotFoundError, match="no log file"):
            analysis.loop_time(bad)
    # one line of a log's text is still read as text, also with a CRLF or a space after it
    # (a review: the first version of the path check refused those)
    for end in ("", "\r\n", " "):
        assert analysis.loop_time("Loop time of 0.4 on 1 procs for 500 steps with 1406 atoms" + end) == (0.4, 1, 500, 1406)
    assert analysis.group_count("600 atoms in group fluid\r\n", "fluid") == 600
    assert analysis.loop_time("output of step 2.5") is None
    for empty in ("", b""):
        with pytest.raises(FileNotFoundError, match="empty log"):
            read_thermo(empty)
    # a dump, and thermo styles it does not read
    with pytest.raises(ValueError, match="this is a dump file"):
        read_thermo("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\n")
    with pytest.raises(ValueError, match="multi and yaml are not read"):
        read_thermo("------------ Step              0 ----- CPU =            0 (sec) -------------\nTotEng = 0\n")
    with pytest.raises(ValueError, match="multi and yaml are not read"):
        read_thermo("---\nkeywords: ['Step', 'Temp']\ndata:\n  - [0, 0]\n...\n")
    # a binary file given by mistake (a UnicodeDecodeError from the codec), and an input deck
    # (returned [] without a word; a log that a `log` command opened mid-deck looks the same,
    # so it is a warning); a log of no run with its banner gives [] silently
    (tmp_path / "r.restart").write_bytes(b"LammpS RestartT\0\x90\x01\0\0")
    with pytest.raises(ValueError, match="r.restart is not a text log"):
        read_thermo(tmp_path / "r.restart")
    deck_path = ROOT / "examples" / "dam-break" / "in.dam-break"
    with pytest.warns(UserWarning, match=r"no thermo block and no LAMMPS banner in this text \(an input deck"):
        assert read_thermo(deck_path) == []
    assert read_thermo("LAMMPS (22 Jul 2025 - Update 4)\nunits si\nERROR: Unknown command\n") == []


def test_python_helpers_refuse_what_a_review_misused():
    import warnings as w
    from vcsph import scenes
    import vcsph
    frame3d = {"type": np.array([1, 1]), "x": np.zeros(2), "y": np.zeros(2), "z": np.array([0.0, 1.0]),
               "c_sph[4]": np.zeros(2), "c_sph[1]": np.zeros(2)}
    with pytest.raises(ValueError, match="3D frame"):
        analysis.plot_particles(frame3d, "x.png")
    with pytest.raises(ValueError, match="3D frame"):
        analysis.plot_frames([frame3d], "x.png")
    with pytest.raises(ValueError, match="no frames"):
        analysis.plot_frames([], "x.png")
    with pytest.raises(TypeError, match=r"expects a lammps.lammps instance \(or a PyLammps\), got str"):
        vcsph.load("x")
    with pytest.raises(TypeError, match="frame is an integer index"):
        analysis.read_dump("no.dump", frame="1")
    with pytest.raises(ValueError, match="must be numbers > 0, got a=0"):
        analysis.front_ZT({"Time": np.zeros(1), "v_front": np.zeros(1)}, 0)
    T, Z = analysis.front_ZT({"Time": [0.0, 0.1], "v_front": [0.1, 0.2]}, 0.1)   # lists work
    assert Z[1] == pytest.approx(2.0) and T[1] == pytest.approx(0.1 * math.sqrt(2 * 9.81 / 0.1))
    # h/l the fix warns about is said when the deck is written, and the safe band is silent
    with w.catch_warnings(record=True) as got:
        w.simplefilter("always")
        scenes.hydrostatic(hfac=0.8)
        scenes.hydrostatic(kernel="cubic", hfac=1.4)
        scenes.hydrostatic(hfac=0.85)
        scenes.hydrostatic(kernel="cubic", hfac=1.3)
    msgs = [str(g.message) for g in got]
    assert len(msgs) == 2 and "below fix vcsph's safe band" in msgs[0] and "particles pair up" in msgs[1], msgs


_FR = {"type": np.array([1, 1, 3]), "x": np.array([0.0, 0.01, 0.02]), "y": np.zeros(3), "z": np.zeros(3),
       "c_sph[1]": np.full(3, 1e-4)}
_T = np.linspace(0.0, 1.0, 20)


@pytest.mark.parametrize("call, exc, says", [
    # Python user review: each of these came back as numpy's, matplotlib's, inspect's or the
    # codec's own error (or KeyError) from inside the helper, naming neither it nor the argument
    (lambda: analysis.interface_measures({k: v for k, v in _FR.items() if k != "c_sph[1]"}, 1, 3),
     ValueError, r"interface_measures: the frame has no column c_sph\[1\]"),
    (lambda: analysis.interface_measures(_FR, "1", "3"), ValueError, "small_type and large_type are atom types"),
    (lambda: analysis.interface_measures(_FR, 1, 3, reach=-1), ValueError, "reach must be a finite number > 0"),
    (lambda: analysis.fill_volume(_FR, "0", 0.2), ValueError, "fill_volume: x0 must be a finite number, got '0'"),
    (lambda: analysis.fill_volume(_FR, None, 0.2), ValueError, "fill_volume: x0 must be a finite number"),
    (lambda: analysis.fill_volume(_FR, 0.2, 0.0), ValueError, "need x0 < x1"),
    (lambda: analysis.front_isoline([0.0], [0.0], [1e-4], "0.016"), ValueError, "front_isoline: h must be a finite number > 0"),
    (lambda: analysis.front_isoline([0.0], [0.0], [1e-4], 0.01, kind="gauss"), ValueError, "front_isoline: kind must be"),
    (lambda: analysis.oscillation_fit(_T, np.sin(10 * _T), "10"), ValueError, "oscillation_fit: omega_guess must be a finite number > 0"),
    (lambda: analysis.oscillation_fit({"Time": _T}, np.sin(_T), 10), ValueError, r"t must be an array of numbers, got dict \(a thermo block"),
    (lambda: analysis.front_errors(_T, None, [1.0], [2.0]), ValueError, "front_errors: Z must be an array of numbers, got NoneType"),
    (lambda: analysis.front_errors(_T, _T, 1.0, 2.0), ValueError, "front_errors: Tref must be one-dimensional"),
    (lambda: analysis.front_errors(_T, _T, [1.0], [2.0], window=1.5), ValueError, r"window must be \(T_min, T_max\)"),
    (lambda: analysis.front_lags(_T, _T, [1.0], [2.0], window=(2, 1)), ValueError, r"front_lags: window must be"),
    (lambda: analysis.plot_frames(_FR, "f.png"), ValueError, r"takes a list of frames; for one frame pass \[frame\]"),
    (lambda: analysis.plot_volume([0, 1, 2], [1, 2], [1, 2, 3], "v.png"), ValueError, "of one length, got 3, 2, 3"),
    (lambda: analysis.plot_volume([0, 1], None, [1, 2], "v.png"), ValueError, "target must be an array of numbers"),
    (lambda: analysis.plot_volume([0, 1], [1, 2], [1, 2], None), ValueError, "path is the PNG's file name"),
    (lambda: analysis.read_dump("ITEM: TIMESTEP\n0\n"), ValueError, r"read_dump: takes the dump file's path, got str \(the dump's text"),
    (lambda: analysis.read_dump(None), ValueError, "read_dump: takes the dump file's path, got NoneType"),
    (lambda: analysis.group_count("3 atoms in group 3", 3), ValueError, "group is a group's name, got 3"),
    (lambda: analysis.pair_forces_2d(*([np.zeros(3)] * 7), np.zeros(2), 0.01), ValueError, "must be arrays of one length"),
    (lambda: analysis.close_pairs(_FR, below=0), ValueError, "close_pairs: below must be a finite number > 0"),
    (lambda: analysis.close_pairs(dict(_FR, type=np.array([2, 2, 1]))), ValueError, "close_pairs: needs two or more fluid"),
    (lambda: analysis.close_pairs(dict(_FR, z=np.array([0.0, 0.0, 0.01]))), ValueError, "close_pairs: the frame's z varies"),
    (lambda: lattice.kernel("wendland", 4, 0.01), ValueError, "kernel: dim must be 2 or 3, got 4"),
    (lambda: lattice.kernel("wendland", 2, "0.01"), ValueError, "kernel: h must be a finite number > 0"),
    (lambda: lattice.wall_standoff("wendland", 2, 0.012, 0.01, 0), ValueError, "layers .* must be an integer >= 1, got 0"),
    (lambda: scenes.hydrostatic(foo=1), TypeError, r"hydrostatic\(\): got an unexpected keyword argument 'foo'"),
])
def test_python_helpers_name_the_bad_argument(tmp_path, monkeypatch, call, exc, says):
    monkeypatch.chdir(tmp_path)  # no plot may land in the tests' folder
    with pytest.raises(exc, match=says):
        call()


@pytest.mark.parametrize("dim", [2, 3])
def test_close_pairs_counts_a_planted_pair(dim):
    # a lattice of spacing l (every nearest neighbour at 1 l) with one atom moved to 0.3 l from
    # its neighbour in the top layer: exactly those two are paired, both at the top, and the
    # closest distance is the planted one; a particle's own spacing comes from its V
    l, n = 0.01, 6
    g = np.meshgrid(*([np.arange(n) * l] * dim), indexing="ij")
    P = np.stack([a.ravel() for a in g], axis=1)
    top = np.flatnonzero(np.isclose(P[:, -1], P[:, -1].max()))
    a, b = top[0], top[1]  # neighbours along x in the top layer
    P[b] = P[a] + np.eye(dim)[0] * 0.3 * l
    fr = {"type": np.ones(len(P), int), "x": P[:, 0], "y": P[:, 1], "c_sph[1]": np.full(len(P), l ** dim)}
    fr["z"] = P[:, 2] if dim == 3 else np.zeros(len(P))
    got = analysis.close_pairs(fr, dim=dim)
    assert got["n"] == 2 and got["n_top"] == 2 and got["of"] == n ** dim
    assert got["min"] == pytest.approx(0.3, rel=1e-12) and got["median"] == pytest.approx(1.0, rel=1e-12)
    # walls (type 2) are left out, and a threshold above the planted pair's 0.3 but below
    # the lattice's 1 still counts the two
    fr["type"][top[-1]] = 2
    assert analysis.close_pairs(fr, below=0.9, dim=dim)["of"] == n ** dim - 1


def test_python_helpers_take_what_they_say(tmp_path):
    # the other side of the checks above: the inputs they are for still work, NumPy scalars,
    # 0-d arrays, array windows and open files among them (a claims check found the first
    # checks refusing those)
    assert analysis.fill_volume(_FR, np.array(-0.005), np.float32(0.025))[1] == pytest.approx(0.005)
    assert analysis.front_errors(_T, 2 * _T, [0.5], [1.0], window=np.array([0.0, 1.0]))[0][3] == pytest.approx(0.0)
    assert lattice.kernel("wendland", 2, np.array(0.01))[0](0.0) > 0
    assert analysis.interface_measures(_FR, 1.0, np.int64(3))["l_small"] == pytest.approx(0.01)
    # a NumPy bool (numpy 2 names its type 'bool': a check by type name refused it)
    assert " pressurememory yes" in scenes.snow_compaction(pressurememory=np.bool_(True))
    assert " pressurememory" not in scenes.snow_compaction(pressurememory=np.False_)
    buf = io.BytesIO()
    analysis.plot_volume([0, 1], [1, 2], [1, 2], buf)
    assert buf.getvalue()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="pair_forces_2d: h must be a finite number > 0"):
        analysis.pair_forces_2d(*([np.zeros(3)] * 8), "0.01")
    frames = (f for f in [dict(_FR, **{"c_sph[1]": np.full(3, 1e-4)})])
    analysis.plot_frames(frames, tmp_path / "g.png")  # a generator (it had no len())
    assert (tmp_path / "g.png").stat().st_size > 0
    assert analysis.front_errors(list(_T), list(2 * _T), (0.5,), (1.0,), window=[0, 1]) == [(0.5, 1.0, pytest.approx(1.0), pytest.approx(0.0))]
    assert analysis.fill_volume(_FR, np.float64(-0.005), 0.025)[1] == pytest.approx(0.005)
    import warnings as w
    with w.catch_warnings(record=True) as got:  # a run that ends before the volumes start to change
        w.simplefilter("always")
        scenes.bubbles(t_end=0.05)
        scenes.bubbles(t_end=0.2)
    msgs = [str(g.message) for g in got]
    assert len(msgs) == 1 and "t_end = 0.05 s ends before the ramp starts (t0 = 0.1 s)" in msgs[0], msgs
    assert got[0].filename == __file__  # the caller's line, not the builder's


def test_load_takes_a_pylammps_and_refuses_other_objects(tmp_path):
    # PyLammps turns unknown attributes into LAMMPS commands, so load's attribute check let it
    # through to a failing call (review); it now loads into the instance PyLammps wraps. Without
    # the autoload the styles are missing before and present after
    (tmp_path / "pyl.py").write_text(
        "import os\nos.environ['VCSPH_NO_AUTOLOAD'] = '1'\nimport lammps, vcsph\n"
        "p = lammps.PyLammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
        "have = lambda: ('fix', 'vcsph') in {tuple(x) for x in p.lmp.available_plugins()}\n"
        "before = have()\nvcsph.load(p)\nprint('BEFORE', before, 'AFTER', have())\n"
        "for bad in ('x', None, 3):\n"
        "    try:\n        vcsph.load(bad)\n    except TypeError as e:\n        print('REFUSED', type(bad).__name__)\n"
        # a closed instance took the load silently (review)
        "q = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none'])\nq.close()\n"
        "try:\n    vcsph.load(q)\nexcept RuntimeError as e:\n    print('CLOSED', e)\n")
    p = run_python(["pyl.py"], tmp_path)
    assert "BEFORE False AFTER True" in p.stdout, p.stdout[-2000:]
    assert p.stdout.count("REFUSED") == 3, p.stdout[-2000:]
    assert "CLOSED vcsph.load: this lammps instance is closed" in p.stdout, p.stdout[-2000:]
