/* ----------------------------------------------------------------------
   VCSPH: fix vcsph (see doc/fix_vcsph.rst): the per-particle state and
   the solver (ALGORITHM.md 2-9); its checks are in fix_vcsph_checks.cpp
------------------------------------------------------------------------- */

#include "fix_vcsph.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "lattice.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "pair_vcsph.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include "vcsph_compat.h"
#include "vcsph_delta_table.h"
#include "vcsph_fluid_rows.h"
#include "vcsph_granular.h"
#include "vcsph_lattice.h"
#include "vcsph_pair_math.h"
#include "vcsph_pcisph.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace VCSPH;

enum { COMM_VOL = 1, COMM_VPHI, COMM_VSTAR, COMM_PRESS, COMM_VEL, COMM_STRESS, COMM_VWALL };

// when adapt chooses: for the next step at a step's end or at a run's setup (or a timestep
// command between runs); inside a step, for atoms created in it (the step's dt may only shrink)
enum { DT_STEP_END, DT_SETUP, DT_COMMAND, DT_CREATED };

/* ---------------------------------------------------------------------- */

// Radius R of the smallest sphere around the bounding box's centre c that holds the balls
// (centre Delta_i, radius r_i) of all ranks' atoms, plus the point 0 if zero is set. For any
// two atoms |Delta_i - Delta_j| <= 2 R: a common drift of the displacements costs nothing.
// ball(i, cen) fills cen and returns r_i, or < 0 for an atom that takes no part.
template <class Ball> static double ball_spread(MPI_Comm world, int n, int zero, Ball ball)
{
  double box[6], cen[3];
  for (int d = 0; d < 6; d++) box[d] = zero ? 0.0 : -1e300;
  for (int i = 0; i < n; i++) {
    if (ball(i, cen) < 0.0) continue;
    for (int d = 0; d < 3; d++) {
      box[d] = max_keep_nan(box[d], cen[d]);
      box[3 + d] = max_keep_nan(box[3 + d], -cen[d]);
    }
  }
  double gbox[6];
  MPI_Allreduce(box, gbox, 6, MPI_DOUBLE, MPI_MAX, world);
  if (gbox[0] < -1e299) return 0.0;    // no atoms
  double c[3], r = 0.0;
  for (int d = 0; d < 3; d++) c[d] = 0.5 * (gbox[d] - gbox[3 + d]);
  // a non-finite box (NaN or +-inf positions somewhere): the same answer on every rank, also on
  // one without atoms, whose r would be sqrt(NaN) (diff review)
  if (!std::isfinite(c[0] + c[1] + c[2])) return INFINITY;
  if (zero) r = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  for (int i = 0; i < n; i++) {
    const double ri = ball(i, cen);
    if (ri < 0.0) continue;
    double dd = 0.0;
    for (int d = 0; d < 3; d++) dd += (cen[d] - c[d]) * (cen[d] - c[d]);
    r = max_keep_nan(r, sqrt(dd) + ri);
  }
  double gr;
  MPI_Allreduce(&r, &gr, 1, MPI_DOUBLE, MPI_MAX, world);
  return gr;
}

FixVCSPH::FixVCSPH(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), vref(nullptr), vol(nullptr), press(nullptr), vphi(nullptr), err(nullptr),
    sgr(nullptr), beta(nullptr), yld(nullptr), gfac(nullptr), bgroupbit(0), pair(nullptr),
    nmax_scratch(0), vstar(nullptr), xstar(nullptr), anp(nullptr), ap(nullptr), pq(nullptr),
    vphistar(nullptr), dhat(nullptr), siglat(nullptr), rhorest(nullptr), efloor(nullptr),
    vol_old(nullptr), edef(nullptr), ncache_max(0), cache_j(nullptr), cache_first(nullptr),
    cache_num(nullptr), cache_g(nullptr), maxlocal_cache(0), vstar0(nullptr), cand_j(nullptr),
    cand_first(nullptr), cand_num(nullptr), vanchor(0.0), vanchor_h(0), wall_movers(0), vel_sent(0),
    dt_moved(0.0), xwn(nullptr), nmax_xwn(0), vtens(nullptr), nmax_vtens(0), virial_now(0),
    virial_at_init(0), static_walls(0), boundary_new(0), stepped_file(0), warned_start(0),
    start_far(0), start_warned(0), warned_skin(0), warned_inputs(0), warned_others(0),
    created_since(0), xlist(nullptr), maxxlist(0), nxlist(-1), warned_reach(0), warned_missed(0),
    rows_nlocal(-1), rows_nall(-1), rows_lastcall(-1)
{
  vwall = nullptr;    // wall noslip's scratch (wall_velocities)
  nmax_vwall = 0;
  // owned through unique_ptr, so that an ERROR below (an exception in library mode) leaks none
  table = std::make_unique<VCSPH::DeltaTable>();
  dp = std::make_unique<VCSPH::DruckerPrager>();
  rows = std::make_unique<VCSPH::FluidRows>();
  dim = domain->dimension;
  tol = 0.01;
  tolmax = 0.0;
  omega = 1.0;
  spacing = 0.0;
  kmin = 3;
  kmax = 50;
  samples = 16;
  kgrid = (dim == 3) ? 17 : 41;
  surface_floor = 1;
  maxfail = 20;
  lost_ignore = 0;
  adaptive = 0;
  dtmax = 0.0;
  cfl = 0.25;
  weighted = 1;
  granular = 0;
  ggroupbit = 0;
  gphi = gcoh = grate = 0.0;
  gmu_wall = -1.0;
  gstress = -1.0;    // resolved below: 0.3/d
  gshear = 0;
  gmemory = 1;
  gpmemory = 0;
  int gpmemory_given = 0;
  fbnd = nullptr;
  pkeep = nullptr;
  strial = nullptr;
  vrange_lo = vrange_hi = 0.0;
  vref_ivar = -1;
  vref_atomstyle = 0;
  vref_done = 0;
  vref_from_file = 0;
  spacing_given = 0;
  lj_lattice = 0;
  steps_total = setup_steps_total = 0;
  setup_nfluid = -1;
  warned_gshrink = 0;
  warned_empty = 0;
  warned_paired = 0;
  ratio_atom = vol_new = nullptr;
  nmax_ratio = 0;

  int iarg = 3, granular_kw = 0;    // a keyword that needs `granular` was given
  while (iarg < narg) {
    auto need = [&](int n) {
      if (iarg + n >= narg)
        error->all(FLERR, "Illegal fix vcsph command: keyword {} needs {} value(s)", arg[iarg], n);
    };
    // a keyword with one word as value: its index in words, or an ERROR that lists them
    auto choice = [&](std::initializer_list<const char *> words) {
      need(1);
      int k = 0;
      std::string list;
      for (const char *w : words) {
        if (strcmp(arg[iarg + 1], w) == 0) return k;
        list += std::string(k == 0 ? "" : (k + 1 == (int) words.size() ? " or " : ", ")) + w;
        k++;
      }
      error->all(FLERR, "Fix vcsph: {} must be {}, got {}", arg[iarg], list, arg[iarg + 1]);
      return -1;
    };
    if (strcmp(arg[iarg], "tol") == 0) {
      need(1);
      tol = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(tol > 0.0 && tol < 1.0))
        error->all(FLERR,
                   "Fix vcsph: tol must be in (0,1) (a relative density error, e.g. 0.01), got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "tolmax") == 0) {
      need(1);
      tolmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (tolmax < 0.0)
        error->all(FLERR, "Fix vcsph: tolmax must be >= 0 (0 turns it off), got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "iter") == 0) {
      need(2);
      kmin = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      kmax = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (kmin < 1 || kmax < kmin)
        error->all(FLERR, "Fix vcsph: iter needs 1 <= min <= max, got {} {}", arg[iarg + 1],
                   arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "boundary") == 0) {
      need(1);
      bgroup_id = arg[iarg + 1];
      iarg += 2;
    } else if (strcmp(arg[iarg], "spacing") == 0) {
      need(1);
      spacing = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      spacing_given = 1;
      if (!(spacing > 0.0))
        error->all(FLERR, "Fix vcsph: spacing must be > 0, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "omega") == 0) {
      need(1);
      omega = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      // below 0.1 the capped factor corrects a tenth of the worst mode per iteration at most:
      // not a safety margin but a fluid that the iterations no longer hold incompressible
      // (fuzz pass: 1e-300 ran without pressure, and under adapt dt fell to 1e-154 in silence).
      // Above 1.9 the worst mode's factor 1 - omega x nears -1: the default k-grid finds
      // lambda_max up to about 1 % low, so at omega 2 it reached -1.024 (cubic 3D, h/l 1.7;
      // ALGORITHM.md audit), an undamped oscillation
      if (!(omega >= 0.1 && omega <= 1.9))
        error->all(FLERR,
                   "Fix vcsph: omega must be in [0.1,1.9] (1 is the stable default; below 0.1 "
                   "the pressure correction is too weak to hold the fluid, near 2 the worst "
                   "density mode is no longer damped), got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "samples") == 0) {
      need(1);
      samples = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (samples < 2 || samples > 256)
        error->all(FLERR,
                   "Fix vcsph: samples (per doubling of V) must be in [2, 256] (16 is the "
                   "default), got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "kgrid") == 0) {
      need(1);
      kgrid = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      // the table's cost grows as kgrid^d per sample (its symmetry wedge, vcsph_delta_table.h):
      // 101^2 in 2D, 41^3 in 3D (16 times the 3D default's; 0.6 s for vrange 0.03 5)
      const int kgmax = (domain->dimension == 3) ? 41 : 101;
      if (kgrid < 5 || kgrid > kgmax)
        error->all(
            FLERR,
            "Fix vcsph: kgrid must be in [5, {}] in {}D (the delta table costs kgrid^{} lattice "
            "sums per sample), got {}",
            kgmax, domain->dimension, domain->dimension, arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "surface") == 0) {
      static const int mode[] = {SURFACE_FLOOR, SURFACE_RELATIVE, SURFACE_BILATERAL};
      surface_floor = mode[choice({"floor", "relative", "bilateral"})];
      iarg += 2;
    } else if (strcmp(arg[iarg], "adapt") == 0) {
      need(2);
      adaptive = 1;
      dtmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      cfl = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!usable_dt(dtmax))
        error->all(FLERR,
                   "Fix vcsph: adapt dtmax must be > 0, finite, and 1/dtmax^2 finite (the pressure "
                   "update divides by dt^2), got {}",
                   arg[iarg + 1]);
      if (!(cfl > 0.0 && cfl <= 1.0))
        error->all(FLERR, "Fix vcsph: adapt cfl must be in (0,1], got {}", arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "volume") == 0) {
      need(2);
      if (strncmp(arg[iarg + 2], "v_", 2) != 0 || !arg[iarg + 2][2])
        error->all(FLERR, "Fix vcsph: volume {} needs a variable v_name, got {}", arg[iarg + 1],
                   arg[iarg + 2]);
      schedules.push_back({arg[iarg + 1], arg[iarg + 2] + 2, 0, -1, -1, 0});
      iarg += 3;
    } else if (strcmp(arg[iarg], "vref") == 0) {
      need(1);
      // an empty name would read as "no vref" and cancel an earlier one
      if (strncmp(arg[iarg + 1], "v_", 2) != 0 || !arg[iarg + 1][2])
        error->all(FLERR, "Fix vcsph: vref needs a variable v_name, got {}", arg[iarg + 1]);
      vref_var = arg[iarg + 1] + 2;
      iarg += 2;
    } else if (strcmp(arg[iarg], "density") == 0) {
      weighted = 1 - choice({"weighted", "unweighted"});
      iarg += 2;
    } else if (strcmp(arg[iarg], "vrange") == 0) {
      need(2);
      vrange_lo = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      vrange_hi = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(vrange_lo > 0.0 && vrange_hi >= vrange_lo))
        error->all(FLERR, "Fix vcsph: vrange needs 0 < rmin <= rmax (ratios to V_ref), got {} {}",
                   arg[iarg + 1], arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "granular") == 0) {
      need(4);
      // one granular group and material per fix; a second keyword replaced the first, silently
      if (granular)
        error->all(FLERR,
                   "Fix vcsph: keyword granular given twice; one fix vcsph has one granular "
                   "group and material (put the granular atoms in one group)");
      granular = 1;
      ggroup_id = arg[iarg + 1];
      gphi = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      gcoh = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      grate = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      if (!(gphi > 0.0 && gphi < 90.0))
        error->all(FLERR, "Fix vcsph: granular friction angle must be in (0,90) degrees, got {}",
                   arg[iarg + 2]);
      if (gcoh < 0.0)
        error->all(FLERR, "Fix vcsph: granular cohesion must be >= 0 (Pa), got {}", arg[iarg + 3]);
      if (grate < 0.0)
        error->all(FLERR, "Fix vcsph: granular beta rate must be >= 0 (1/s), got {}",
                   arg[iarg + 4]);
      iarg += 5;
    } else if (strcmp(arg[iarg], "stressfactor") == 0) {
      need(1);
      gstress = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      granular_kw = 1;
      if (!(gstress > 0.0 && gstress <= 1.0))
        error->all(FLERR, "Fix vcsph: stressfactor must be in (0,1], got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "stressmemory") == 0) {
      need(1);
      gmemory = VCSPH::logical(FLERR, arg[iarg + 1], lmp);
      granular_kw = 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "pressurememory") == 0) {
      need(1);
      gpmemory = VCSPH::logical(FLERR, arg[iarg + 1], lmp);
      gpmemory_given = 1;
      granular_kw = 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "dpfit") == 0) {
      granular_kw = 1;
      gshear = choice({"bui", "shear"});
      iarg += 2;
    } else if (strcmp(arg[iarg], "wallfriction") == 0) {
      need(1);
      gmu_wall = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      granular_kw = 1;
      if (gmu_wall < 0.0)
        error->all(FLERR, "Fix vcsph: wallfriction must be >= 0, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "maxfail") == 0) {
      need(1);
      maxfail = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (maxfail < 1) error->all(FLERR, "Fix vcsph: maxfail must be >= 1, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "lost") == 0) {
      lost_ignore = choice({"error", "ignore"});
      iarg += 2;
    } else
      error->all(FLERR,
                 "Unknown fix vcsph keyword: {} (the keywords: tol tolmax iter boundary spacing "
                 "volume vref vrange density omega samples kgrid surface adapt maxfail lost "
                 "granular dpfit wallfriction stressfactor stressmemory pressurememory)",
                 arg[iarg]);
  }

  // V_ref of new fluid atoms = spacing^d; after read_restart the volumes come from the file
  if (spacing == 0.0 && domain->lattice && domain->lattice->style != Lattice::NONE) {
    spacing = VCSPH::lattice_spacing(domain->lattice, dim);
    // under units lj the lattice command's scale is a reduced density, not a length (migration
    // review: lattice sq2 0.02 gave V = 50 per site, and the h/l ERROR asked for h >= 6)
    lj_lattice = strcmp(update->unit_style, "lj") == 0;
  }
  const double vspacing = pow(spacing, dim);
  if (spacing > 0.0 && !(vspacing > 0.0 && std::isfinite(vspacing)))
    error->all(FLERR,
               "Fix vcsph: spacing {} gives the volume l^{} = {}, which is not a positive finite "
               "number; use other length units",
               spacing, dim, vspacing);

  time_integrate = 1;
  create_attribute = 1;
  force_reneighbor = 1;    // final_integrate asks for a build before x* outruns the list
  next_reneighbor = -1;
  vector_flag = 1;
  size_vector = 7;
  global_freq = 1;
  // intensive but [5], the total fluid volume (thermo_modify norm yes divides it by the atoms)
  extvector = -1;    // extlist is allocated at the end, after the last ERROR here
  restart_global = 1;
  restart_peratom = 1;
  // the SPH virial (pressure and friction here, viscosity in the pair style) only with
  // fix_modify virial yes: LAMMPS asks for it on every thermo step and, under fix halt 1, on
  // every step, where it cost 9 % of the 2D dam break; the scenes need no pressure from it
  virial_global_flag = virial_peratom_flag = 1;
  thermo_virial = 0;
  if (!granular && granular_kw)
    error->all(FLERR,
               "Fix vcsph: keywords wallfriction, stressfactor, stressmemory, pressurememory and "
               "dpfit need keyword granular");
  if (gpmemory && !gmemory)
    error->all(
        FLERR,
        "Fix vcsph: pressurememory yes keeps p beside a kept stress; it needs stressmemory yes");
  comm_forward = granular ? 6 : 3;
  maxexchange = nperatom();
  if (granular) {
    // stress factor f: the pressure and the stress both answer the normal strain rate along a
    // mode's gradient, so the worst lattice mode is multiplied per iteration by
    // 1 - omega (1 + 4 d f / 3) (ALGORITHM.md 8, "cap it like delta"); f = 0.3/d makes that
    // -0.4 in 2D and 3D, and f must stay below the bound where it reaches -1
    const double fmax = 3.0 * (2.0 / omega - 1.0) / (4.0 * dim);    // > 0: omega <= 1.9
    // 0.3/d written out: 0.3/3 is one ulp below the documented 0.1 (an explicit 0.1 differed)
    const double fdef = MIN(dim == 2 ? 0.15 : 0.1, 0.8 * fmax);
    if (gstress < 0.0) gstress = fdef;
    if (gstress >= fmax)
      error->all(
          FLERR,
          "Fix vcsph: stressfactor {} makes the coupled pressure-stress iteration diverge "
          "(limit 3 (2/omega - 1)/(4 d) = {:.4g} at omega {} in {}D); use a stressfactor below "
          "that limit (the default here is {:.3g}, 0.8 of it at most)",
          gstress, fmax, omega, dim, fdef);
    dp->setup(gphi * VCSPH_PI / 180.0, gshear);
    if (comm->me == 0 && gphi < 2.0)
      error->warning(
          FLERR, "Fix vcsph: granular friction angle {} is in degrees: an angle in radians?", gphi);
    // cohesion with the pressure restarted every step: a standing cohesive face creeps, as
    // fast at 1000 times the cohesion (a user review: 0.62 widths in 1.5 s at 0.07 H_c)
    if (comm->me == 0 && gcoh > 0.0 && gmemory && !gpmemory_given)
      error->warning(FLERR,
                     "Fix vcsph: granular cohesion {} with pressurememory no (the default): the "
                     "pressure restarts from 0 every step, so a standing cohesive face creeps "
                     "whatever the cohesion; give pressurememory yes to hold it (pressurememory "
                     "no says that the creep is meant)",
                     gcoh);
    if (gmu_wall < 0.0) gmu_wall = tan(gphi * VCSPH_PI / 180.0);
  }

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);

  niter_last = nfail_consec = warned_fail = 0;
  err_avg = err_max = vol_total = acc_max_last = 0.0;
  dt_chosen = 0;
  dt_last_chosen = dt_step = dt_grow_from = 0.0;
  created_dt = warned_created = 0;
  warned_rerun = 0;
  fluid_new = step_open = 0;
  begun_step = -1;
  warned_dt_given = 0;
  vrate_step = 0.0;
  gmean[0] = gmean[1] = gmean[2] = 0.0;
  warned_rate = warned_band_lo = warned_band_hi = 0;
  nsteps_run = niter_run = nfail_run = 0;
  boundary_stale = 1;
  vb_valid = vb_kernel = vb_sig_valid = vb_check = 0;
  vb_count = -1;
  vb_h = 0.0;
  for (double &s : vb_sig) s = 0.0;
  for (double &b : boxlist) b = 0.0;
  table_ready = 0;
  table_h = 0.0;
  table_kernel = -1;
  comm_mode = 0;
  extlist = new int[size_vector]{0, 0, 0, 0, 1, 0, 0};
}

FixVCSPH::~FixVCSPH()
{
  delete[] extlist;
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(vref);
  memory->destroy(vol);
  memory->destroy(press);
  memory->destroy(vphi);
  memory->destroy(err);
  memory->destroy(sgr);
  memory->destroy(beta);
  memory->destroy(yld);
  memory->destroy(fbnd);
  memory->destroy(pkeep);
  memory->destroy(strial);
  memory->destroy(vstar);
  memory->destroy(vstar0);
  memory->destroy(vwall);
  memory->destroy(cand_j);
  memory->destroy(cand_first);
  memory->destroy(cand_num);
  memory->destroy(xstar);
  memory->destroy(xwn);
  memory->destroy(vtens);
  memory->destroy(anp);
  memory->destroy(ap);
  memory->destroy(vphistar);
  memory->destroy(dhat);
  memory->destroy(siglat);
  memory->destroy(rhorest);
  memory->destroy(efloor);
  memory->destroy(edef);
  memory->destroy(vol_old);
  memory->destroy(gfac);
  memory->destroy(pq);
  memory->destroy(ratio_atom);
  memory->destroy(vol_new);
  memory->destroy(cache_j);
  memory->destroy(cache_g);
  memory->destroy(cache_first);
  memory->destroy(cache_num);
  memory->destroy(xlist);
}

// adapt chooses the next step's dt at the end of each step, as fix dt/reset does
int FixVCSPH::setmask()
{ return FINAL_INTEGRATE | PRE_EXCHANGE | POST_NEIGHBOR | END_OF_STEP; }

// asked of every atom in each prediction of the PCISPH loop (no inline: the compiler inlines it
// in this file, the checks call it)
bool FixVCSPH::moved_wall(int i) const
{ return wall_movers && (atom->mask[i] & bgroupbit) && (atom->mask[i] & wall_movers); }

double FixVCSPH::mass_of(int i) const
{ return atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]]; }

/* ---------------------------------------------------------------------- */

void FixVCSPH::init()
{
  virial_at_init = thermo_virial;    // computes (compute pressure) list the virial fixes here
  // write_data, write_restart, balance, delete_atoms, velocity, ... call init outside a run
  // (whichflag 0): the run's checks, volumes and per-run state wait for the run (a deck that
  // wrote its walls before creating the fluid stopped with "fluid group has no atoms")
  if (update->whichflag == 0) {
    give_joined_volumes();    // a restart file written now carries them (its reader may
                              // define no lattice)
    return;
  }
  check_run_setup();
  init_boundary_group();
  check_hybrid_map();
  double vmin, vmax;
  bigint nnovol;
  check_fluid_atoms(vmin, vmax, nnovol);
  check_other_fixes();
  if (granular) init_granular_group();
  init_volume_inputs(vmin, vmax, nnovol);

  // the delta table is (re)built at setup, once the volumes of this run are known
  table_ready = 0;
  boundary_stale = 1;
  vb_check = 1;    // unless the walls are those of the V_b kept (boundary_reusable)
  nsteps_run = niter_run = nfail_run = 0;
  warned_fail = 0;    // once per run; nfail_consec counts on across runs (run 1 loops)
}

// init: the boundary group (static, distinct from the fluid group), the neigh_modify exclusions
void FixVCSPH::init_boundary_group()
{
  bgroupbit = 0;
  if (!bgroup_id.empty()) {
    const int ig = group->find(bgroup_id);
    if (ig < 0) error->all(FLERR, "Fix vcsph: boundary group {} does not exist", bgroup_id);
    bgroupbit = group->bitmask[ig];
    if (group->dynamic[ig])
      error->all(FLERR,
                 "Fix vcsph: boundary group {} is dynamic; the boundary volumes are computed "
                 "once per run for a fixed set of atoms: use a static group",
                 bgroup_id);
    if (bgroupbit == groupbit)
      error->all(FLERR, "Fix vcsph: the boundary group must differ from the fluid group");
    if (group->count(ig) == 0 && comm->me == 0)
      error->warning(FLERR, "Fix vcsph: boundary group {} has no atoms: the fluid has no walls",
                     bgroup_id);
  }
  check_exclusions();
}

// atoms that joined the fluid group after they were created: V_ref = spacing^d like a new atom
// (without a vref variable, which gives them theirs at the setup)
void FixVCSPH::give_joined_volumes()
{
  if (!vref_var.empty() || !(spacing > 0.0)) return;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && vref[i] == 0.0) vref[i] = vol[i] = pow(spacing, dim);
}

// init: the granular group lies inside the fluid group
void FixVCSPH::init_granular_group()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const int ig = group->find(ggroup_id);
  if (ig < 0) error->all(FLERR, "Fix vcsph: granular group {} does not exist", ggroup_id);
  ggroupbit = group->bitmask[ig];
  if (group->dynamic[ig])
    error->all(FLERR, "Fix vcsph: granular group {} is dynamic; use a static group", ggroup_id);
  bigint nout = 0, ball;
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & ggroupbit) && !(mask[i] & groupbit)) nout++;
  MPI_Allreduce(&nout, &ball, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (ball)
    error->all(FLERR, "Fix vcsph: {} atoms of granular group {} are not in the fix group {}", ball,
               ggroup_id, group->names[igroup]);
  if (group->count(ig) == 0 && comm->me == 0)
    error->warning(FLERR, "Fix vcsph: granular group {} has no atoms: the whole fluid is a liquid",
                   ggroup_id);
}

// init: the volume schedules' and vref's variables; without vref, the h/l bands of the volumes
// present and an ERROR for fluid atoms without a volume
void FixVCSPH::init_volume_inputs(double vmin, double vmax, bigint nnovol)
{
  // schedules: groups inside the fluid group, equal- or atom-style variables
  for (auto &sc : schedules) find_schedule(sc, true);
  if (!vref_var.empty()) vref_ivar = find_variable(vref_var, "vref", vref_atomstyle, true);
  if (vref_var.empty()) {
    double gmin;
    MPI_Allreduce(&vmin, &gmin, 1, MPI_DOUBLE, MPI_MIN, world);
    if (gmin > 0.0 && schedules.empty()) {
      // before the boundary search, whose cells are 2h wide: the h/l limits with these volumes
      double gmax;
      MPI_Allreduce(&vmax, &gmax, 1, MPI_DOUBLE, MPI_MAX, world);
      check_resolution(gmin, gmax);
    }
    bigint all;
    MPI_Allreduce(&nnovol, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (all || (schedules.empty() && !(gmin > 0.0)))
      error->all(
          FLERR,
          "Fix vcsph: fluid particles without a volume: the particle spacing is unknown; "
          "define a lattice or use keyword spacing (or vref). After read_restart, define fix "
          "vcsph with the ID it had when the restart file was written: that fix restores the "
          "volumes");
  }
}

void FixVCSPH::setup(int vflag)
{
  warned_empty = 0;
  // no pressure solve at a setup (a run's first thermo line, run 0, each rerun snapshot): not
  // the last step's virial, which was taken at that step's x^n; vatom sized and zeroed for the
  // current atoms. A later run's setup tallies the last step's pressures at the positions now
  // (below), as the output keeps p and e (state_stats)
  for (int k = 0; k < 6; k++) virial[k] = 0.0;
  v_init(vflag);
  const int after_error = step_open;
  check_orphans();
  check_inputs_once();
  check_velocities();
  int mine = 0;
  for (int i = 0; i < atom->nlocal && !mine; i++)
    mine = (atom->mask[i] & bgroupbit) && !moved_wall(i);
  MPI_Allreduce(&mine, &static_walls, 1, MPI_INT, MPI_MAX, world);
  // a run after one that an error stopped inside a step (a Python driver may catch it, mend
  // the deck and run on): the last step's accelerations and dt belong to the failed state, so
  // adapt starts as at the fix's first run, from the setup forces and without the 1.2x cap
  if (step_open) {
    acc_max_last = 0.0;
    dt_chosen = 0;
    nfail_consec = 0;    // a maxfail stop is not carried into the mended run
    unstable.clear();
    step_open = 0;
  }
  // the first adaptive step needs an acceleration scale: the setup forces (pair, gravity)
  if (acc_max_last == 0.0) {
    double amx = 0.0, asum[4] = {0.0, 0.0, 0.0, 0.0};
    double **f = atom->f;
    tagint badforce = NO_ATOM;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(atom->mask[i] & groupbit)) continue;
      const double m = mass_of(i);
      for (int d = 0; d < 3; d++) asum[d] += f[i][d] / m;
      asum[3] += 1.0;
      const double a = sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]) / m;
      if (!std::isfinite(a)) badforce = MIN(badforce, atom->tag[i]);
      amx = max_keep_nan(amx, a);
    }
    // adapt's first dt comes from these forces: a NaN one passed dt_motion's limit and gave
    // dtmax (MPI audit); prepare_step checks the forces of the steps
    const tagint who = adaptive ? lowest_tag(badforce) : NO_ATOM;
    if (who != NO_ATOM)
      error->all(FLERR,
                 "Fix vcsph: the force on atom {} at the setup of the run (step {}) is not finite, "
                 "and adapt would choose the first time step from it: check the pair style and "
                 "the fixes that add forces",
                 who, update->ntimestep);
    store_accel_stats(amx, asum);
    if (adaptive) check_later_forces();
  }
  // two atoms at one place: an input mistake, unless this fix's steps since the last setup
  // brought them together with no atom added (zero-pressure surface particles that pair)
  const bigint nfluid = fluid_atoms_in(groupbit);
  check_coincident(steps_total != setup_steps_total && nfluid == setup_nfluid);
  const double deficit = state_stats(!stepped());
  check_setup_state(deficit, nfluid);
  // thermo press continues across runs: the pressure force of the kept p (and granular s) at
  // x now, from the row sums the setup's density pass took (virial_now). Before the first step
  // p = 0; after an error inside a step p is that step's unfinished state; a rerun snapshot
  // zeroes it (rerun_snapshot)
  if (evflag && virial_now && stepped() && !after_error) {
    pressure_halves(atom->nlocal);
    tally_virial();
  }
  setup_steps_total = steps_total;
  setup_nfluid = nfluid;
  // adapt: this run's first dt from the state now; the same as the last step's end_of_step
  // chose unless something changed between the runs (v, skin, mu, adapt's values, timestep)
  dt_at_setup[0] = update->dt;
  dt_at_setup[1] = dt_last_chosen;
  dt_at_setup[2] = dt_grow_from;
  if (adaptive) choose_dt(DT_SETUP);
  check_shorter_step();
}

// output at the first step: the volume at x^n, and before this fix's first step (fresh) p = 0
// and the density error at x^n; at the setup of a later run p, e and the solver figures stay
// those of the last step, so dumps and thermo at a run boundary read as in one long run.
// Returns the mean density deficit at x^n (fresh only), for the start check
double FixVCSPH::state_stats(int fresh)
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double sum[4] = {0.0, 0.0, 0.0, 0.0}, emx = -1.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (fresh) {
      double dh, sl;
      table->lookup(vol[i], dh, sl);
      err[i] = vphi[i] / sl - 1.0;
      press[i] = 0.0;
      // the deficit that surface bilateral corrects as well (granular pressure is unilateral)
      if (!surface_floor && !(granular && (mask[i] & ggroupbit))) sum[3] += MAX(-err[i], 0.0);
    }
    sum[0] += MAX(err[i], 0.0);    // later runs: the kept e (0 for atoms created since)
    sum[1] += 1.0;
    sum[2] += vol[i];
    emx = max_keep_nan(emx, err[i]);
  }
  double all[4];
  MPI_Allreduce(sum, all, 4, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&emx, &err_max, 1, MPI_DOUBLE, MPI_MAX, world);
  err_avg = all[0] / MAX(all[1], 1.0);
  if (all[1] == 0.0) err_max = 0.0;
  vol_total = all[2];
  if (fresh) niter_last = 0;
  return all[3] / MAX(all[1], 1.0);
}

void FixVCSPH::end_of_step()
{
  // rerun calls end_of_step after each snapshot's setup, with no time step in between (no
  // begin_step outside a setup, which opens a step)
  if (!step_open) {
    rerun_snapshot();
    return;
  }
  if (adaptive) choose_dt(DT_STEP_END);
  if (unstable.empty()) step_open = 0;
  begun_step = -1;    // reset_timestep back and `run ... pre no` may begin this step number again
}

// a snapshot of rerun reads as the start of a run: V, the density and its error at the
// snapshot, p = 0 (p is the multiplier of a time step's solve, which rerun does not run; the
// last step's p would read as the snapshot's), and the time step as before the rerun
void FixVCSPH::rerun_snapshot()
{
  if (!warned_rerun && comm->me == 0)
    error->warning(FLERR,
                   "Fix vcsph: rerun computes V and the density at each snapshot, but not the "
                   "pressure (it comes from the solve of a time step): compute vcsph/atom gives "
                   "p = 0 and the density error at the snapshot{}, f_{}[1] is 0, and the time "
                   "step stays {:.6g}",
                   granular ? " (granular stress and cohesion as the last step left them)" : "", id,
                   dt_at_setup[0]);
  warned_rerun = 1;
  state_stats(1);
  // p = 0: no pressure virial at the snapshot (the setup tallied the last step's p); v_init
  // with the snapshot's flags zeroes what the setup's tallied
  if (evflag) v_init(step_vflag());
  if (adaptive && update->dt != dt_at_setup[0]) {
    apply_dt(dt_at_setup[0]);
    dt_last_chosen = dt_at_setup[1];
    dt_grow_from = dt_at_setup[2];
  }
}

/* ----------------------------------------------------------------------
   called by pair vcsph before the density pass
------------------------------------------------------------------------- */

void FixVCSPH::begin_step()
{
  vel_sent = 0;    // v changed since the last force computation
  // a neighbour build without the post-neighbor step (fixes that rebuild inside a step, such
  // as fix nh/uef, or the MC fixes): the rows would hold stale indices
  if (atom->nlocal != rows_nlocal || atom->nlocal + atom->nghost != rows_nall ||
      neighbor->lastcall != rows_lastcall)
    build_rows();
  grow_scratch();
  // atoms new to a group since the last step: created in this step (fix deposit, pour), or,
  // with `run ... pre no`, which skips the setup that would give them their volume, created or
  // moved between groups since. Fluid atoms without V_ref (update_volumes gives them one);
  // boundary atoms created, without V_b or from the fluid (V_ref > 0): every V_b again, on
  // every rank (those near the new atoms change too). One reduction per step (adapt's check of
  // created atoms reduces apart)
  if (!update->setupflag) {
    step_open = 1;
    const int *mask = atom->mask;
    // (flags and the boundary count summed: a count other than the last V_b's means atoms left;
    // and the fluid count)
    bigint mine[4] = {created_since, boundary_new, 0, 0}, any[4];
    for (int i = 0; i < atom->nlocal; i++) {
      if (mask[i] & groupbit) {
        mine[3]++;
        if (!(vref[i] > 0.0)) mine[0] = 1;
      }
      if (!(mask[i] & bgroupbit)) continue;
      mine[2]++;
      if (!has_boundary_volume(i)) mine[1] = 1;
    }
    MPI_Allreduce(mine, any, 4, MPI_LMP_BIGINT, MPI_SUM, world);
    fluid_new = any[0] > 0;
    if (any[1] > 0 || (vb_count >= 0 && any[2] != vb_count)) boundary_stale = 1;
    // a fluid that lost all its atoms during the run (fix evaporate, lost ignore): the run goes
    // on without SPH, as a run that starts so is an error; say so once per run (fuzz pass)
    if (any[3] == 0 && !warned_empty) {
      warned_empty = 1;
      if (comm->me == 0)
        error->warning(FLERR,
                       "Fix vcsph: at step {} the fluid group {} holds no atom any more (lost, "
                       "evaporated or deleted): the run goes on without SPH",
                       update->ntimestep, group->names[igroup]);
    }
  }
  if (vb_check && update->setupflag) {
    vb_check = 0;
    if (boundary_reusable()) boundary_stale = 0;
  }
  if (boundary_stale) {
    boundary_volumes();
    // the walls the V_b are for (post_run takes them again at a run's end: moving walls)
    boundary_signature(vb_sig);
    vb_sig_valid = 1;
    vb_count = (bigint) vb_sig[0];
  }
  boundary_new = 0;
  // ALGORITHM.md 7 step 3 (dt was chosen at the last step's end, by choose_dt), then
  // V = V(t^(n+1)) for the whole step
  const int setup = update->setupflag;
  // one solver step per time step: a second pair compute in it comes from a command or style
  // that evaluates pair energies outside the step (compute fep, dynamical_matrix, the MC fixes)
  if (setup) {
    begun_step = -1;
  } else {
    if (update->ntimestep == begun_step)
      error->all(FLERR,
                 "Fix vcsph: pair vcsph was computed a second time in step {}: a command, compute "
                 "or fix evaluates pair energies outside the time step (compute fep, "
                 "dynamical_matrix, third_order, fix gcmc, ...), which pair vcsph (the start of "
                 "each solver step, no energy) does not support",
                 update->ntimestep);
    begun_step = update->ntimestep;
    // a new pair_style vcsph command sets h or the kernel at once, but the delta table, the
    // rows and V_b follow only at a run's init; `run ... pre no` (also after write_data and the
    // like, which init outside a run) skips it
    if (table_ready && (pair->h != table_h || pair->kernel_type != table_kernel))
      error->all(FLERR,
                 "Pair style vcsph: a pair_style command changed h or the kernel since the last "
                 "setup; run with `pre yes` (the default), so that the kernel, the delta table and "
                 "the neighbour rows follow");
    // init sized the reverse comm (comm_reverse) for the wall condition of its time: noslip
    // needs it (the other way round the buffers are only larger than needed)
    if (pair->wall_noslip && !comm_reverse)
      error->all(FLERR,
                 "Pair style vcsph: a pair_style command set wall noslip since the last setup; "
                 "run with `pre yes` (the default), so that the communication buffers follow");
  }
  if (!unstable.empty()) {
    // found at the end of the last step (choose_dt), raised here so that its output was written
    const std::string msg = unstable;
    unstable.clear();
    error->all(FLERR, "Fix vcsph: instability at step {}: {}", update->ntimestep, msg);
  }
  dt_moved = update->dt;    // walls that another fix moves went dt v in this step
  // atoms created in this step's pre_exchange (fix deposit, pour): the step's dt may shrink
  // (the walls keep dt_moved: they moved before)
  if (adaptive && !setup && neighbor->lastcall == update->ntimestep) {
    int any;
    MPI_Allreduce(&created_dt, &any, 1, MPI_INT, MPI_MAX, world);
    if (any) choose_dt(DT_CREATED);
  }
  // a later run's setup reports the last step's (before any step, e.g. after run 0, the deck's)
  if (!setup || dt_step == 0.0 || (!stepped() && !stepped_file)) dt_step = update->dt;
  if (adaptive && !setup) {
    // a step run with adapt's choice: later choices grow from it by at most 1.2x
    dt_chosen = 1;
    dt_grow_from = update->dt;
    // `run ... pre no` skips the setup: a timestep command's dt is then this step's, unbounded
    if (update->dt != dt_last_chosen && !warned_dt_given) {
      warned_dt_given = 1;
      if (comm->me == 0)
        error->warning(FLERR,
                       "Fix vcsph: step {} runs with the time step {:.6g} of a timestep command, "
                       "since `run ... pre no` skips the setup where adapt would bound it; adapt "
                       "chooses the next ones",
                       update->ntimestep, update->dt);
    }
  }
  update_volumes(setup);
  comm_ghosts(COMM_VOL);
}

// a variable by its name, at init and again at each use: `run ... pre no` skips init, where a
// deleted and redefined variable would be found again (its index shifts, and another variable
// would be read)
int FixVCSPH::find_variable(const std::string &name, const char *what, int &atomstyle, bool at_init)
{
  const int iv = input->variable->find(name.c_str());
  if (iv < 0)
    error->all(FLERR, "Fix vcsph: {} variable {} {}", what, name,
               at_init ? "does not exist" : "no longer exists (deleted since the run began)");
  atomstyle = input->variable->atomstyle(iv);
  if (!atomstyle && !input->variable->equalstyle(iv))
    error->all(FLERR, "Fix vcsph: {} variable {} must be equal- or atom-style", what, name);
  return iv;
}

// a schedule's group and variable by name, at init and at each use: a group deleted and defined
// again between runs takes a new index, and its old one may be another group's by then (style
// review: run ... pre no scheduled that group instead)
void FixVCSPH::find_schedule(Schedule &sc, bool at_init)
{
  sc.igroup = group->find(sc.group);
  if (sc.igroup < 0)
    error->all(FLERR, "Fix vcsph: volume group {} {}", sc.group,
               at_init ? "does not exist" : "no longer exists (deleted since the run began)");
  sc.groupbit = group->bitmask[sc.igroup];
  sc.ivar = find_variable(sc.var, "volume", sc.atomstyle, at_init);
}

// r of one schedule (equal style); atom style fills ratio_atom
double FixVCSPH::eval_ratio(Schedule &sc)
{
  find_schedule(sc, false);
  if (sc.atomstyle) {
    input->variable->compute_atom(sc.ivar, sc.igroup, ratio_atom, 1, 0);
    return 0.0;
  }
  return input->variable->compute_equal(sc.ivar);
}

/* ----------------------------------------------------------------------
   volume schedule, ALGORITHM.md 2: V_i = V_ref,i r_g(t^(n+1)); costs nothing
   without schedules (only the setup of a run looks at the volumes)
------------------------------------------------------------------------- */

void FixVCSPH::update_volumes(int setup)
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) vol_old[i] = vol[i];
  // scratch only for what the deck asks for: schedules, a vref variable
  if ((setup || !schedules.empty() || vref_ivar >= 0) && atom->nmax > nmax_ratio) {
    nmax_ratio = atom->nmax;
    memory->grow(ratio_atom, nmax_ratio, "vcsph:ratio_atom");
    memory->grow(vol_new, nmax_ratio, "vcsph:vol_new");
  }
  // fluid atoms new since the last step (begin_step): with a vref variable they take V_ref from
  // it (V_ref 0 until now), as the fluid did at its first setup, else l^d (atoms that fix
  // deposit or pour created have it already); the range and the table below see their volumes
  const int created = setup ? 0 : fluid_new;
  if (created) {
    if (vref_ivar >= 0)
      apply_vref(0);
    else if (spacing > 0.0)
      for (int i = 0; i < nlocal; i++)
        if ((mask[i] & groupbit) && !(vref[i] > 0.0)) vref[i] = vol[i] = pow(spacing, dim);
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) vol_old[i] = vol[i];    // a new atom's V starts here, no jump
  }
  created_since = 0;
  if (!setup && schedules.empty() && !created) return;

  int vref_new = 0;    // atoms without V_ref yet: those that joined the fluid group since
  if (setup &&
      vref_ivar >= 0) {    // one decision for all ranks (a rank without atoms read no flag)
    int mine[2] = {vref_done, 0}, any[2];
    for (int i = 0; i < nlocal && !mine[1]; i++) mine[1] = (mask[i] & groupbit) && vref[i] == 0.0;
    MPI_Allreduce(mine, any, 2, MPI_INT, MPI_MAX, world);
    vref_done = any[0];
    vref_new = any[1];
  }
  // V_ref from the deck, once per atom: later runs and restarts keep it; atoms that joined
  // the fluid group since get it at the next run
  if (setup && vref_ivar >= 0 && (!vref_done || vref_new)) apply_vref(!vref_done);
  // V_ref is final from the first setup on (with or without keyword vref): a restart file
  // written since carries it, and a vref keyword of the reading deck leaves it
  if (setup) vref_done = 1;
  if (!schedules.empty()) {
    modify->clearstep_compute();
    // into vol_new: every variable (one may read compute vcsph/atom) sees V^n, not V_ref
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) vol_new[i] = vref[i];
    for (auto &sc : schedules) {
      const double r = eval_ratio(sc);
      for (int i = 0; i < nlocal; i++)
        if ((mask[i] & groupbit) && (mask[i] & sc.groupbit))
          vol_new[i] = vref[i] * (sc.atomstyle ? ratio_atom[i] : r);
    }
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) vol[i] = vol_new[i];
    modify->addstep_compute(update->ntimestep + 1);
  }

  // bad values, rate of change, range
  tagint bad = NO_ATOM, shrunk = NO_ATOM;
  // min V; max V, max |ln(V/V_old)|, a granular atom that the schedule shrank in this step
  double mn = 1e300, mx[3] = {0.0, 0.0, 0.0};
  const int gshrink = granular && !setup && !warned_gshrink;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (!(vol[i] > 0.0) || !std::isfinite(vol[i])) {
      bad = MIN(bad, atom->tag[i]);
      continue;
    }
    mn = MIN(mn, vol[i]);
    mx[0] = MAX(mx[0], vol[i]);
    // at the setup of a later run: the jump from the last run's end (reset_timestep, a changed
    // variable), which the first step must absorb like a schedule step
    if ((!setup || stepped() || stepped_file) && vol_old[i] > 0.0)
      mx[1] = MAX(mx[1], fabs(log(vol[i] / vol_old[i])));
    if (gshrink && (mask[i] & ggroupbit) && vol[i] < vol_old[i])
      mx[2] = 1.0, shrunk = MIN(shrunk, atom->tag[i]);
  }
  const tagint gbad = lowest_tag(bad);
  if (gbad != NO_ATOM)
    error->all(FLERR,
               "Fix vcsph: the volume of atom {} is not positive and finite at step {}: "
               "check the volume/vref variables (r must stay > 0)",
               gbad, update->ntimestep);
  double gmn, gmx[3];
  MPI_Allreduce(&mn, &gmn, 1, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(mx, gmx, 3, MPI_DOUBLE, MPI_MAX, world);
  vrate_step = gmx[1];
  // unilateral pressure and a stress with a tension cut-off (ALGORITHM.md 8): nothing pulls
  // granular particles together, so a free granular body keeps its size under a contraction
  // (a block under r = 1 -> 0.7 without gravity: area unchanged, ke 0, f_ID[2] = 0)
  if (gmx[2] > 0.0) {
    warned_gshrink = 1;
    const tagint who = lowest_tag(shrunk);
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: the volume schedule shrinks granular particles (atom {} at step "
                     "{}); granular pressure is unilateral and its stress has a tension cut-off "
                     "(ALGORITHM.md 8), so nothing pulls them together: the material contracts "
                     "only where gravity or other loads compact it, and f_ID[2], f_ID[3] count "
                     "compression only, so they do not show the lag",
                     who, update->ntimestep);
  }
  if (gmx[1] > tol && !warned_rate) {
    warned_rate = 1;
    // name the atom (lowest ID among the largest changes): a new atom starts at V_ref, so a
    // schedule far from 1 jumps it at once (fix deposit, or create_atoms and group between runs)
    const tagint who = lowest_fluid_tag([&](int i) {
      return vol[i] > 0.0 && std::isfinite(vol[i]) && vol_old[i] > 0.0 &&
          fabs(log(vol[i] / vol_old[i])) == gmx[1];
    });
    if (comm->me == 0 && setup)
      error->warning(
          FLERR,
          "Fix vcsph: at the start of this run (step {}) the volume schedule puts V {:.3g} % "
          "away from where the last run ended (atom {}; reset_timestep, a changed variable, a "
          "restart "
          "file whose time differs, or atoms new to the fluid group, which start at V_ref?); the "
          "first "
          "step must absorb that jump (|ln(V'/V)| should stay below tol = {:.3g}): continue the "
          "schedule's time, or ramp the change over at least {:.0f} steps",
          update->ntimestep, 100.0 * (exp(gmx[1]) - 1.0), who, tol, ceil(gmx[1] / tol));
    else if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: the volume schedule changes V by {:.3g} % in one step at step {} "
                     "(atom {}{}), faster than the solver follows (|ln(V'/V)| should stay below "
                     "tol = {:.3g}): "
                     "a doubling needs at least {:.0f} steps",
                     100.0 * (exp(gmx[1]) - 1.0), update->ntimestep, who,
                     created ? "; atoms were created in this step, and a new atom starts at V_ref"
                             : "",
                     tol, ceil(log(2.0) / tol));
  }
  // no fluid atom left anywhere (lost ignore, fix evaporate): no volume for the table to cover
  if (gmn > gmx[0]) return;
  check_resolution(gmn, gmx[0]);
  ensure_table(gmn, gmx[0], setup);
}

// V = V_ref from the vref variable for every fluid atom (all) or those without V_ref yet
// (vref 0: created, or new to the fluid group); collective: every rank evaluates
void FixVCSPH::apply_vref(int all)
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  vref_ivar = find_variable(vref_var, "vref", vref_atomstyle);
  double r = 0.0;
  // as the schedules' evaluation: computes the variable reads are invoked afresh
  modify->clearstep_compute();
  if (vref_atomstyle)
    input->variable->compute_atom(vref_ivar, igroup, ratio_atom, 1, 0);
  else
    r = input->variable->compute_equal(vref_ivar);
  modify->addstep_compute(update->ntimestep + 1);
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && (all || vref[i] == 0.0))
      vol[i] = vref[i] = vref_atomstyle ? ratio_atom[i] : r;
}

// the delta table spans every volume of the run; extended (rebuilt) when V leaves it
void FixVCSPH::ensure_table(double vmin, double vmax, int setup)
{
  if (table_ready && table->covers(vmin) && table->covers(vmax)) return;
  double lo = vmin, hi = vmax;
  if (vrange_lo > 0.0) {
    double vr[2] = {1e300, 0.0}, g[2];
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) vr[0] = MIN(vr[0], vref[i]), vr[1] = MAX(vr[1], vref[i]);
    MPI_Allreduce(&vr[0], &g[0], 1, MPI_DOUBLE, MPI_MIN, world);
    MPI_Allreduce(&vr[1], &g[1], 1, MPI_DOUBLE, MPI_MAX, world);
    lo = MIN(lo, vrange_lo * g[0]);
    hi = MAX(hi, vrange_hi * g[1]);
    const double hl = pair->h / pow(lo, 1.0 / dim);
    if (hl > HL_MAX || !(lo > 0.0))
      error->all(FLERR,
                 "Fix vcsph: vrange {} {} asks for the delta table down to V = {:.4g}, where h/l "
                 "= {:.4g} > {}; raise rmin",
                 vrange_lo, vrange_hi, lo, hl, HL_MAX);
    // and up to where h/l is HL_MIN: beyond it check_resolution stops any run, and the
    // lattice sums vanish below h/l = 0.5 (deltahat and ln S not finite)
    const double hl_hi = pair->h / pow(hi, 1.0 / dim);
    if (hl_hi < HL_MIN)
      error->all(FLERR,
                 "Fix vcsph: vrange {} {} asks for the delta table up to V = {:.4g}, where h/l "
                 "= {:.4g} < {}; lower rmax",
                 vrange_lo, vrange_hi, hi, hl_hi, HL_MIN);
  }
  if (table_ready) {
    // extend by a quarter doubling beyond the new volume so that a ramp rebuilds rarely
    lo = MIN(lo / pow(2.0, 0.25), table->vmin());
    hi = MAX(hi * pow(2.0, 0.25), table->vmax());
    if (comm->me == 0 && !setup)
      utils::logmesg(lmp, "Fix vcsph: delta table extended to V in [{:.4g}, {:.4g}] at step {}\n",
                     lo, hi, update->ntimestep);
  }
  // nodes anchored at the scene's l^d, chosen once for the fix's life and kept by restart
  // files (read_restart restores no lattice): the default volume is a node, and tables of
  // later runs or of a restarted run interpolate alike. Without a known spacing h^d, taken
  // again at each setup (pair_style may set another h between runs; a restart has the same h)
  if (vanchor <= 0.0 || vanchor_h) {
    const double va = spacing_anchor();
    vanchor_h = !(va > 0.0);
    vanchor = vanchor_h ? pow(pair->h, dim) : va;
  }
  // a build of many seconds (large kgrid, samples or vrange; fuzz pass: over a minute with no
  // word, which read as a hang) is announced, and its time logged; each rank builds its share
  const bool announce = comm->me == 0 &&
      VCSPH::DeltaTable::cost(*pair->kernel, lo, hi, samples, kgrid, comm->nprocs) > 1.0e8;
  const double t0 = MPI_Wtime();
  if (announce)
    utils::logmesg(lmp,
                   "Fix vcsph: building the delta table for V in [{:.4g}, {:.4g}] ({} samples per "
                   "doubling, {}^{} wave vectors): this takes a while; keywords samples, kgrid and "
                   "vrange set its size\n",
                   lo, hi, samples, kgrid, dim);
  // the ranks share the samples (every rank needs the whole table, and gets it bit for bit)
  table->build(*pair->kernel, lo, hi, samples, omega, kgrid, vanchor, comm->me, comm->nprocs);
  if (comm->nprocs > 1)
    for (auto *col : {&table->ln_delta, &table->ln_sigma, &table->ln_S})
      MPI_Allreduce(MPI_IN_PLACE, col->data(), table->nsample, MPI_DOUBLE, MPI_SUM, world);
  if (announce)
    utils::logmesg(lmp, "Fix vcsph: delta table of {} samples built in {:.3g} s\n", table->nsample,
                   MPI_Wtime() - t0);
  table_ready = 1;
  table_h = pair->h;
  table_kernel = pair->kernel_type;
}

// the anchor kept (from the spacing or a restart file), else l^d of a known spacing, else 0
double FixVCSPH::spacing_anchor() const
{
  if (vanchor > 0.0 && !vanchor_h) return vanchor;
  return spacing > 0.0 ? pow(spacing, dim) : 0.0;
}

// the boundary atoms' count and sums of their unwrapped positions u (a periodic re-wrap at the
// setup changes nothing): sum u (a shift), sum |u|^2 (a stretch), sum tag (u_x + u_y + u_z)
// (atoms that trade places), with sum |u| and sum tag |u| for the tolerances, then the box
// lengths, periodic flags and tilts (where the periodic images are, if any); collective
void FixVCSPH::boundary_signature(double *sig)
{
  double mine[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, u[3];
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & bgroupbit)) continue;
    domain->unmap(atom->x[i], atom->image[i], u);
    const double t = (double) atom->tag[i];
    mine[0] += 1.0;
    for (int d = 0; d < 3; d++) {
      mine[1 + d] += u[d];
      mine[4] += fabs(u[d]);
      mine[5] += u[d] * u[d];
      mine[6] += t * u[d];
      mine[7] += t * fabs(u[d]);
    }
  }
  MPI_Allreduce(mine, sig, 8, MPI_DOUBLE, MPI_SUM, world);
  for (int d = 0; d < 3; d++) sig[8 + d] = domain->prd[d];
  for (int d = 0; d < 3; d++) sig[11 + d] = (double) domain->periodicity[d];
  sig[14] = domain->xy;
  sig[15] = domain->xz;
  sig[16] = domain->yz;
}

// at a run's setup: may the V_b kept from the last run (or read from a restart file) stay?
// Yes while h, the kernel, the boundary atoms and their positions are those they were
// computed for, and no boundary atom is new (V_b 0) or came from the fluid (V_ref > 0).
// Moving walls keep the V_b of the first run's setup, as an uninterrupted run does (an
// extension: ALGORITHM.md 6 has frozen walls only)
int FixVCSPH::boundary_reusable()
{
  if (!vb_valid || !vb_sig_valid || !bgroupbit || pair->h != vb_h ||
      pair->kernel->type != vb_kernel)
    return 0;
  int changed = 0, any;
  for (int i = 0; i < atom->nlocal && !changed; i++)
    if ((atom->mask[i] & bgroupbit) && !has_boundary_volume(i)) changed = 1;
  MPI_Allreduce(&changed, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) return 0;
  double sig[NSIG];
  boundary_signature(sig);
  // the sums' round-off depends on the order the ranks add in: 1e-10 of the sums of
  // magnitudes is far above it; a collective move of 1e-10 of the walls' extent passes
  // (V_b change by about as much), a single atom must move further to be seen
  const double tol = 1e-10 * MAX(sig[4], vb_sig[4]), tolt = 1e-10 * MAX(sig[7], vb_sig[7]);
  if (sig[0] != vb_sig[0]) return 0;
  for (int d = 1; d <= 3; d++)
    if (!(fabs(sig[d] - vb_sig[d]) <= tol)) return 0;
  if (!(fabs(sig[5] - vb_sig[5]) <= 1e-10 * MAX(sig[5], vb_sig[5]))) return 0;
  if (!(fabs(sig[6] - vb_sig[6]) <= tolt)) return 0;
  // (a file of an earlier version has no flags and tilts: NaN, not compared). The box length
  // counts along periodic axes only, where it sets the walls' images: a shrink-wrapped face
  // is wrapped again at a setup, so a run split where the last step built no lists saw a
  // "new" box around a moving gate and took its V_b again (rank/restart review: 570 atoms
  // 1.8 mm off after 10 steps for a split at step 200)
  for (int d = 8; d < NSIG; d++) {
    if (d < 11 && !domain->periodicity[d - 8]) continue;
    if (sig[d] != vb_sig[d] && !std::isnan(vb_sig[d])) return 0;
  }
  // atoms in neither group hold no volume (as boundary_volumes leaves them)
  for (int i = 0; i < atom->nlocal; i++)
    if (!(atom->mask[i] & (groupbit | bgroupbit))) vol[i] = 0.0;
  vb_count = (bigint) sig[0];
  return 1;
}

// the walls' signature at the run's end: the next run's setup keeps V_b if it still matches
void FixVCSPH::post_run()
{
  boundary_signature(vb_sig);
  vb_sig_valid = 1;
}

// boundary volumes V_b (ALGORITHM.md 6): at setup, and again in a step that boundary atoms
// joined or left (begin_step)
void FixVCSPH::boundary_volumes()
{
  boundary_stale = 0;
  vb_valid = 1;
  vb_h = pair->h;
  vb_kernel = pair->kernel->type;
  const int *mask = atom->mask;
  double **x = atom->x;
  const Kernel &k = *pair->kernel;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  for (int i = 0; i < nlocal; i++)
    if (!(mask[i] & (groupbit | bgroupbit))) vol[i] = 0.0;
  if (!bgroupbit) return;

  // boundary particles (owned and ghost) sorted by a cell of edge 2h: a search of its own,
  // independent of the fluid rows, which hold no row of a wall atom
  std::vector<int> idx;
  double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < nall; i++) {
    if (!(mask[i] & bgroupbit)) continue;
    for (int d = 0; d < dim; d++) {
      lo[d] = idx.empty() ? x[i][d] : MIN(lo[d], x[i][d]);
      hi[d] = idx.empty() ? x[i][d] : MAX(hi[d], x[i][d]);
    }
    idx.push_back(i);
  }
  const double cell = k.support;
  bigint n[3] = {1, 1, 1};
  double ncells = 1.0;
  for (int d = 0; d < dim; d++) ncells *= (hi[d] - lo[d]) / cell + 1.0;
  if (!(ncells <= 1e18))    // cell keys are 64-bit integers (and no NaN position)
    error->one(FLERR,
               "Fix vcsph: the boundary particles span {:.3g} cells of 2h, too many for the "
               "boundary-volume search; use fewer, closer boundary particles per rank (or is h = "
               "{:.4g} far too "
               "small for the particle spacing?)",
               ncells, pair->h);
  for (int d = 0; d < dim; d++) n[d] = (bigint) ((hi[d] - lo[d]) / cell) + 1;
  auto cell_of = [&](const double *xi, bigint *c) {
    for (int d = 0; d < 3; d++)
      c[d] = d < dim ? MIN(n[d] - 1, (bigint) ((xi[d] - lo[d]) / cell)) : 0;
  };
  auto key_of = [&](const bigint *c) {
    return (c[0] * n[1] + c[1]) * n[2] + c[2];
  };
  std::vector<std::pair<bigint, int>> sorted;
  sorted.reserve(idx.size());
  for (int i : idx) {
    bigint c[3];
    cell_of(x[i], c);
    sorted.emplace_back(key_of(c), i);
  }
  std::sort(sorted.begin(), sorted.end());

  // V_b = 1 / sum_k W_bk over boundary particles k, self included (ALGORITHM.md 6)
  const int zr = dim == 3 ? 1 : 0;
  for (int i : idx) {
    if (i >= nlocal) continue;
    bigint c[3];
    cell_of(x[i], c);
    double s = k.W(0.0);
    for (int ox = -1; ox <= 1; ox++)
      for (int oy = -1; oy <= 1; oy++)
        for (int oz = -zr; oz <= zr; oz++) {
          const bigint cc[3] = {c[0] + ox, c[1] + oy, c[2] + oz};
          if (cc[0] < 0 || cc[1] < 0 || cc[2] < 0 || cc[0] >= n[0] || cc[1] >= n[1] ||
              cc[2] >= n[2])
            continue;
          const bigint key = key_of(cc);
          auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(key, -1));
          for (; it != sorted.end() && it->first == key; ++it) {
            const int j = it->second;
            if (j == i) continue;
            const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
            const double dz = (dim == 3) ? x[i][2] - x[j][2] : 0.0;
            const double rsq = dx * dx + dy * dy + dz * dz;
            if (rsq < k.support_sq) s += k.W(sqrt(rsq));
          }
        }
    vol[i] = 1.0 / s;
    vref[i] = 0.0;    // no reference volume: an atom that later joins the fluid gets l^d
  }
}

// varphi_i = sum_j V_j W(pos_i - pos_j), self and boundary included (ALGORITHM.md 3, 6);
// unweighted (Solenthaler & Pajarola 2008): fluid neighbours count with V_i instead of V_j
// gout (x^n pass only): gradient-consistency factor G_i = (1/d) sum_j V_j r_ij (-dW/dr),
// each neighbour's own V_j in both density forms (doc/compute_vcsph_atom.rst),
// the SPH gradient of a linear field on this neighbourhood; p G / varphi^2 is the pressure
// that the pressure force actually applies (ALGORITHM.md 5), for output. The same pass
// caches gradW_ij at x^n for every fluid i and neighbour j inside 2h: the viscosity and the
// forces of every PCISPH iteration reuse them (ALGORITHM.md 5, 7): the kernel is evaluated
// once per step per row entry at x^n (a half-pair version measured slower, doc/internals.md),
// and once per pair in each prediction (density_half)
void FixVCSPH::density(const VCSPH::FluidRows &list, double **pos, double *out, double *gout,
                       int cand)
{
  const int *mask = atom->mask;
  const double w0 = pair->kernel->W(0.0);
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)    // boundary: 1 keeps p_b/varphi_b^2 = 0/1 finite
    out[i] = (mask[i] & groupbit) ? vol[i] * w0 : 1.0;
  if (gout) {
    // G of atoms without a row (joined the fluid under run pre no) is 0, not stale scratch
    for (int i = 0; i < nlocal; i++) gout[i] = 0.0;
    density_gradients(list, pos, out, gout);
  } else
    density_half(list, pos, out, cand);
}

// V_j of the density sum at i: the neighbour's own (weighted form, and boundary particles) or V_i.
// A macro, so that the weighted form never loads mask[j] (an inline function taking the mask
// bit as an argument made the decks 4-6 % slower)
#define VOL_OF(i, j) ((weighted || !(mask[j] & groupbit)) ? vol[j] : vol[i])

// density at x^n with the gradient cache and G: every pair of i's row, both directions
void FixVCSPH::density_gradients(const VCSPH::FluidRows &list, double **pos, double *out,
                                 double *gout)
{
  // the step's virial wanted (tally_virial): each row's x_ij (x) gradW_ij sums, taken here
  virial_now = virial_wanted();
  if (virial_now && atom->nmax > nmax_vtens) {
    nmax_vtens = atom->nmax;
    memory->grow(vtens, nmax_vtens, 18, "vcsph:vtens");
  }
  if (dim == 3)
    virial_now ? density_gradients_t<3, 1>(list, pos, out, gout)
               : density_gradients_t<3, 0>(list, pos, out, gout);
  else
    virial_now ? density_gradients_t<2, 1>(list, pos, out, gout)
               : density_gradients_t<2, 0>(list, pos, out, gout);
}

// the virial flags that computes ask for at this step (Integrate::ev_set marks the step), in
// the form of Fix::v_init's argument
int FixVCSPH::step_vflag() const
{
  return (update->vflag_global == update->ntimestep ? VIRIAL_PAIR : 0) |
      (update->vflag_atom == update->ntimestep ? VIRIAL_ATOM : 0);
}

// a compute asks for the virial at this step and fix_modify virial is on
bool FixVCSPH::virial_wanted() const
{ return thermo_virial && step_vflag(); }

template <int DIM, int VIR>
void FixVCSPH::density_gradients_t(const VCSPH::FluidRows &list, double **pos, double *out,
                                   double *gout)
{
  const double *xp = pos[0];    // memory->create/grow arrays: nall x 3, contiguous
  grow_gradient_cache(list);
  int n = 0;
  const int *mask = atom->mask;
  const Kernel k = *pair->kernel;    // locals: the int stores to cache_j cannot alias them
  constexpr int dim = DIM;
  const int weighted = this->weighted, groupbit = this->groupbit;
  const double *vol = this->vol;
  int *cache_j = this->cache_j, *cache_first = this->cache_first, *cache_num = this->cache_num;
  double *cache_g = this->cache_g;
  // the rows are those of fluid atoms and hold fluid and boundary atoms only (build_rows)
  for (int ii = 0; ii < list.inum; ii++) {
    const int i = list.ilist[ii];
    const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
    double s = out[i], g = 0.0;
    // VIR: sums of (dW/r) x_ij (x) x_ij over fluid (times V_j, and bare) and wall (times V_b)
    // neighbours, xx yy zz xy xz yz
    double tf[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, tu[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
           tw[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    cache_first[i] = n;
    const int *jlist = list.firstneigh[i];
    const int jnum = list.numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj];
      const double dx = xi - xp[3 * j], dy = yi - xp[3 * j + 1];
      const double dz = (dim == 3) ? zi - xp[3 * j + 2] : 0.0;
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= k.support_sq) continue;
      const double r = sqrt(rsq);
      double w, dw;
      k.eval(r, w, dw);
      s += VOL_OF(i, j) * w;
      g -= vol[j] * r * dw;
      if (rsq > 0.0) {
        const double sg = dw / r;
        cache_j[n] = j;
        cache_g[3 * n] = sg * dx;
        cache_g[3 * n + 1] = sg * dy;
        cache_g[3 * n + 2] = sg * dz;
        n++;
        if (VIR) {
          const double t[6] = {sg * dx * dx, sg * dy * dy, sg * dz * dz,
                               sg * dx * dy, sg * dx * dz, sg * dy * dz};
          if (!(mask[j] & groupbit))
            for (int c = 0; c < 6; c++) tw[c] += vol[j] * t[c];
          else {
            for (int c = 0; c < 6; c++) tf[c] += vol[j] * t[c];
            if (!weighted)
              for (int c = 0; c < 6; c++) tu[c] += t[c];
          }
        }
      }
    }
    out[i] = s;
    gout[i] = g / dim;
    cache_num[i] = n - cache_first[i];
    if (VIR)
      for (int c = 0; c < 6; c++)
        vtens[i][c] = tf[c], vtens[i][6 + c] = tw[c], vtens[i][12 + c] = tu[c];
  }
}

// density at x*: one kernel evaluation per pair. A pair of owned fluid atoms is taken in the
// row of its lower index and adds to both ends; boundary and ghost neighbours add to i only
// (the ghost's owner takes the pair again). CAND_RECORD scans the neighbour list and records
// the pairs within (1 + CAND_MARGIN) 2h, CAND_USE sums over those.
void FixVCSPH::density_half(const VCSPH::FluidRows &list, double **pos, double *out, int cand)
{
  if (dim == 3)
    density_half_t<3>(list, pos, out, cand);
  else
    density_half_t<2>(list, pos, out, cand);
}

template <int DIM>
void FixVCSPH::density_half_t(const VCSPH::FluidRows &list, double **pos, double *out, int cand)
{
  const double *xp = pos[0];    // memory->create/grow arrays: nall x 3, contiguous
  const double cand_rsq = (1.0 + CAND_MARGIN) * (1.0 + CAND_MARGIN) * pair->kernel->support_sq;
  int nc = 0;
  const int *mask = atom->mask;
  const Kernel k = *pair->kernel;    // a copy: the stores to out[j] cannot alias it
  const int nlocal = atom->nlocal;
  constexpr int dim = DIM;
  const int weighted = this->weighted, groupbit = this->groupbit;
  const double *vol = this->vol;
  int *cand_j = this->cand_j;
  auto add = [&](int i, int j, double rsq, double &s) {
    const double w = k.W(sqrt(rsq));
    s += VOL_OF(i, j) * w;
    if (j < nlocal && (mask[j] & groupbit)) out[j] += VOL_OF(j, i) * w;
  };
  for (int ii = 0; ii < list.inum; ii++) {
    const int i = list.ilist[ii];
    const double xi = xp[3 * i], yi = xp[3 * i + 1], zi = xp[3 * i + 2];
    double s = 0.0;
    if (cand == CAND_USE) {
      const int last = cand_first[i] + cand_num[i];
      for (int c = cand_first[i]; c < last; c++) {
        const int j = cand_j[c];
        const double dx = xi - xp[3 * j], dy = yi - xp[3 * j + 1];
        const double dz = (dim == 3) ? zi - xp[3 * j + 2] : 0.0;
        const double rsq = dx * dx + dy * dy + dz * dz;
        if (rsq < k.support_sq) add(i, j, rsq, s);
      }
    } else {
      if (cand == CAND_RECORD) cand_first[i] = nc;
      const int *jlist = list.firsthalf[i];    // j's row has the owned fluid j < i
      const int jnum = list.numhalf[i];
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj];
        const double dx = xi - xp[3 * j], dy = yi - xp[3 * j + 1];
        const double dz = (dim == 3) ? zi - xp[3 * j + 2] : 0.0;
        const double rsq = dx * dx + dy * dy + dz * dz;
        if (cand == CAND_RECORD && rsq < cand_rsq) cand_j[nc++] = j;
        if (rsq < k.support_sq) add(i, j, rsq, s);
      }
      if (cand == CAND_RECORD) cand_num[i] = nc - cand_first[i];
    }
    out[i] += s;
  }
}

#undef VOL_OF

void FixVCSPH::comm_varphi()
{ comm_ghosts(COMM_VPHI); }

// positions at t^n for the density pass at x^n (ALGORITHM.md 7 step 1). Walls that another
// fix moves are already at x^(n+1): that fix moved them by dt v in this step's
// initial_integrate, before any force. Taken back to x - dt v (exact at constant velocity),
// the fluid meets them where they were, and a tank moving at constant velocity gives the flow
// of one at rest. At setup nothing has moved yet; without moving walls this is atom->x.
double **FixVCSPH::positions_n()
{
  double **x = atom->x;
  if (!wall_movers || update->setupflag) return x;
  if (atom->nmax > nmax_xwn) {
    nmax_xwn = atom->nmax;
    memory->grow(xwn, nmax_xwn, 3, "vcsph:xwn");
  }
  comm_velocity();    // the ghost walls' v
  double **v = atom->v;
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) {
    const double back = moved_wall(i) ? dt_moved : 0.0;
    for (int d = 0; d < 3; d++) xwn[i][d] = d < dim ? x[i][d] - back * v[i][d] : x[i][d];
  }
  return xwn;
}

// ghost velocities (viscosity; moving walls in positions_n), unless comm_modify
// vel yes already sends them; once per force computation, since v does not change within it
void FixVCSPH::comm_velocity()
{
  if (comm->ghost_velocity || vel_sent) return;
  comm_ghosts(COMM_VEL);
  vel_sent = 1;
}

void FixVCSPH::comm_ghosts(int mode)
{
  comm_mode = mode;
  forward_comm(comm, this,
               (mode == COMM_STRESS)                                                ? 6
                   : (mode == COMM_VSTAR || mode == COMM_VEL || mode == COMM_VWALL) ? 3
                                                                                    : 1);
}

/* ----------------------------------------------------------------------
   wall noslip (pair vcsph): the velocity a boundary atom b has in the viscous sums, after
   Adami et al. 2012, v_b = 2 v_w - v~_b with v~_b = sum_f v_f W_bf / sum_f W_bf (the fluid's
   Shepard average around b; v_w its own, nonzero for walls another fix moves): the velocity
   the fluid sees then passes v_w at the wall face, so the wall holds the fluid there (with
   v_b = v_w, the Poiseuille flow of tests/test_viscosity.py runs 18 % (laplacian) and 45 %
   (standard) fast: a slip length of 0.6 l and 1.5 l). The sums run over the fluid rows (pair
   f b once, b owned or ghost), reach b's owner by reverse comm and v_b the ghosts by forward
   comm. Needs the ghosts' v (comm_velocity) first; x: positions at x^n (positions_n).
------------------------------------------------------------------------- */

void FixVCSPH::wall_velocities(double **x)
{
  if (!bgroupbit) return;    // no walls: the rows hold fluid atoms only
  const int nall = atom->nlocal + atom->nghost;
  if (atom->nmax > nmax_vwall) {
    nmax_vwall = atom->nmax;
    memory->grow(vwall, nmax_vwall, 4, "vcsph:vwall");
  }
  for (int i = 0; i < nall; i++) vwall[i][0] = vwall[i][1] = vwall[i][2] = vwall[i][3] = 0.0;
  double **v = atom->v;
  const int *mask = atom->mask;
  const VCSPH::Kernel &k = *pair->kernel;
  const VCSPH::FluidRows &list = fluid_rows();
  for (int ii = 0; ii < list.inum; ii++) {
    const int i = list.ilist[ii];
    const int *jlist = list.firstneigh[i];
    const int jnum = list.numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj];
      if (!(mask[j] & bgroupbit)) continue;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
      const double dz = (dim == 3) ? x[i][2] - x[j][2] : 0.0;
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= k.support_sq) continue;
      const double w = k.W(sqrt(rsq));
      for (int d = 0; d < 3; d++) vwall[j][d] += w * v[i][d];
      vwall[j][3] += w;
    }
  }
  comm_mode = COMM_VWALL;
  reverse_comm(comm, this, 4);
  for (int b = 0; b < atom->nlocal; b++) {
    if (!(mask[b] & bgroupbit)) continue;
    const double den = vwall[b][3];
    // v_w: a frozen wall is at rest whatever v it was given (velocity all ..., a read_data)
    const int moved = moved_wall(b);
    for (int d = 0; d < 3; d++) {
      const double vw = moved ? v[b][d] : 0.0;
      vwall[b][d] = (den > 0.0) ? 2.0 * vw - vwall[b][d] / den : vw;
    }
  }
  comm_ghosts(COMM_VWALL);
}

int FixVCSPH::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < 4; c++) buf[m++] = vwall[i][c];
  return m;
}

void FixVCSPH::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < 4; c++) vwall[list[k]][c] += buf[m++];
}

// room for the gradient cache that the x^n density pass fills, and for the candidate pairs
// that the same step's first prediction records (at most one per neighbour-list entry, on the
// same list: the x^n pass runs in every force computation before final_integrate)
void FixVCSPH::grow_gradient_cache(const VCSPH::FluidRows &list)
{
  const int nlocal = atom->nlocal;
  const int cand = kmax > 1;
  if (nlocal > maxlocal_cache) {
    maxlocal_cache = atom->nmax;
    memory->grow(cache_first, maxlocal_cache, "vcsph:cache_first");
    memory->grow(cache_num, maxlocal_cache, "vcsph:cache_num");
    if (cand) memory->grow(cand_first, maxlocal_cache, "vcsph:cand_first");
    if (cand) memory->grow(cand_num, maxlocal_cache, "vcsph:cand_num");
  }
  const bigint total = list.npairs();
  // the cache is indexed by int (3 entries per pair in cache_g): 1.2 total + 16 stays << INT_MAX
  if (total > MAXSMALLINT / 4)
    error->one(FLERR,
               "Fix vcsph: {} pairs on one rank overflow the pair cache's int indices; run on more "
               "MPI ranks",
               total);
  if (total > ncache_max) {
    ncache_max = (int) (1.2 * total) + 16;
    memory->grow(cache_j, ncache_max, "vcsph:cache_j");
    memory->grow(cache_g, 3 * ncache_max, "vcsph:cache_g");
    if (cand) memory->grow(cand_j, ncache_max, "vcsph:cand_j");
  }
  for (int i = 0; i < nlocal; i++) cache_num[i] = 0;
}

// the per-atom half of the bracket in pq, p/varphi^2 (weighted) or V^2 p/varphi^2 (SP08), for
// the fluid atoms below n: once per atom instead of once per pair, the same operations, so the
// same bits (vcsph_pair_math.h)
void FixVCSPH::pressure_halves(int n)
{
  // locals: a store through pq could alias the members, which the loop would then reload
  const int *mask = atom->mask;
  const int groupbit = this->groupbit, weighted = this->weighted;
  const double *vol = this->vol, *press = this->press, *vphi = this->vphi;
  double *q = pq;
  for (int j = 0; j < n; j++)
    if (mask[j] & groupbit)
      q[j] = weighted ? pressure_half(press[j], vphi[j])
                      : pressure_half_sp08(vol[j], press[j], vphi[j]);
}

// a_p = F_p / m, F_p of ALGORITHM.md 5 (or its SP08 form); boundary: the one-term form
void FixVCSPH::pressure_accel()
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int groupbit = this->groupbit, weighted = this->weighted;
  const double *vol = this->vol;
  pressure_halves(nall);
  const double *q = pq;
  const int *cj = cache_j;
  const double *cg = cache_g;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double Vi = vol[i];
    const double qb = pressure_bracket_boundary(press[i], vphi[i]), qi = q[i];
    double fx = 0.0, fy = 0.0, fz = 0.0, bx = 0.0, by = 0.0, bz = 0.0;
    const int first = cache_first[i], last = first + cache_num[i];
    for (int c = first; c < last; c++) {
      const int j = cj[c];
      double b;
      if (!(mask[j] & groupbit)) {
        b = Vi * vol[j] * qb;
        bx -= b * cg[3 * c];
        by -= b * cg[3 * c + 1];
        bz -= b * cg[3 * c + 2];
      } else if (weighted)
        b = Vi * vol[j] * (qi + q[j]);
      else
        b = qi + q[j];
      fx -= b * cg[3 * c];
      fy -= b * cg[3 * c + 1];
      fz -= b * cg[3 * c + 2];
    }
    const double minv = 1.0 / mass_of(i);
    ap[i][0] = fx * minv;
    ap[i][1] = fy * minv;
    ap[i][2] = fz * minv;
    if (granular) fbnd[i][0] = bx, fbnd[i][1] = by, fbnd[i][2] = bz;
  }
}

// virial of the applied pair forces (pressure, granular friction), sum over pairs x_ij (x) F_ij
// at x^n, for thermo press and compute stress/atom, from the rows' sums of the x^n pass
// (vtens). With F_ij = -b_ij gradW_ij, gradW_ij = (dW/r) x_ij and b_ij = V_i V_j (q_i + q_j),
// each pair is in two rows (on one rank or two), so sum_pairs b_ij (dW/r) x_ij (x) x_ij =
// sum_i V_i q_i sum_j V_j (dW/r) x_ij (x) x_ij: atom i holds the part of its own pressure (SP08:
// q_i times the bare sum); a wall pair, whose wall takes no force, is all i's. The friction
// bracket V_i V_j (S_i/varphi_i^2 + S_j/varphi_j^2) splits the same way, into V_i T_i
// S_i/varphi_i^2. After the loop: pq, press, sgr hold the last iteration's values
void FixVCSPH::tally_virial()
{
  if (!virial_now)    // the x^n pass of this step did not take the sums (cannot happen: same test)
    error->all(FLERR, "Fix vcsph: the virial was asked for at step {} without its row sums",
               update->ntimestep);
  // the atoms whose rows the x^n pass summed (after `group` and `run ... pre no` a new fluid
  // atom has none until the next build: no SPH force and no virial in that step)
  const VCSPH::FluidRows &list = *rows;
  for (int ii = 0; ii < list.inum; ii++) {
    const int i = list.ilist[ii];
    const double *tf = vtens[i], *tw = vtens[i] + 6, *tu = vtens[i] + 12;
    const double Vi = vol[i];
    const double cw = -Vi * pressure_bracket_boundary(press[i], vphi[i]);
    double w[6];
    if (weighted) {
      const double cf = -Vi * pq[i];
      for (int c = 0; c < 6; c++) w[c] = cf * tf[c] + cw * tw[c];
    } else {
      const double cf = -pq[i];
      for (int c = 0; c < 6; c++) w[c] = cf * tu[c] + cw * tw[c];
    }
    if (granular) {    // + V_i (T_i S_i)/varphi_i^2, T and S symmetric, TS not: LAMMPS keeps
      // one xy, xz, yz, so its symmetric part (exact where T is isotropic, as in the bulk)
      const double *S = sgr[i];
      const double a = Vi / (vphi[i] * vphi[i]);
      w[0] += a * (tf[0] * S[0] + tf[3] * S[3] + tf[4] * S[4]);
      w[1] += a * (tf[3] * S[3] + tf[1] * S[1] + tf[5] * S[5]);
      w[2] += a * (tf[4] * S[4] + tf[5] * S[5] + tf[2] * S[2]);
      w[3] += 0.5 * a *
          (tf[0] * S[3] + tf[3] * S[1] + tf[4] * S[5] + tf[3] * S[0] + tf[1] * S[3] + tf[5] * S[4]);
      w[4] += 0.5 * a *
          (tf[0] * S[4] + tf[3] * S[5] + tf[4] * S[2] + tf[4] * S[0] + tf[5] * S[3] + tf[2] * S[4]);
      w[5] += 0.5 * a *
          (tf[3] * S[4] + tf[1] * S[5] + tf[5] * S[2] + tf[4] * S[3] + tf[5] * S[1] + tf[2] * S[5]);
    }
    v_tally(i, w);
  }
}

/* ----------------------------------------------------------------------
   granular stress inside the PCISPH iteration, ALGORITHM.md 8:
   L_i = sum_j V_j (v*_j - v*_i) (x) gradW_ij, increment Dinv dev(sym L), then
   Drucker-Prager radial return with cohesion beta_i C: of s itself (stressmemory no,
   s from 0 each step) or of the step's trial s^n + sum of increments (stressmemory yes),
   s^n turned by the Jaumann rate at the first iteration
------------------------------------------------------------------------- */

void FixVCSPH::stress_update(double dt, int first_iter)
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dtinv2 = 1.0 / (dt * dt);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & ggroupbit)) continue;
    double L[3][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    const int first = cache_first[i], last = first + cache_num[i];
    for (int c = first; c < last; c++) {
      const int j = cache_j[c];
      if (!(mask[j] & groupbit)) continue;
      velocity_gradient_pair(L, vol[j], vstar[i], vstar[j], &cache_g[3 * c]);
    }
    const double Dinv = stress_factor(gstress, dim, rhorest[i], dhat[i], dt);
    const double tiny = roundoff_stress(dhat[i], dtinv2, rhorest[i]);
    double ds[6];
    deviatoric_strain_rate(L, dim, ds);
    double *si = sgr[i];
    if (gmemory) {
      // return mapping of the whole trial s^n + sum_k Dinv D_k with this iteration's p: the
      // small p of the first iterations (p restarts from zero by default) does not erase s^n; s^n
      // turns with the material once per step (Jaumann, spin of the first prediction)
      double *st = strial[i];
      if (first_iter) jaumann_rotate(st, L, dt);
      for (int k = 0; k < 6; k++) si[k] = (st[k] += Dinv * ds[k]);
      yld[i] = dp_return(si, press[i], beta[i] * gcoh, *dp, tiny) ? 1.0 : 0.0;
    } else {
      for (int k = 0; k < 6; k++) si[k] += Dinv * ds[k];
      if (dp_return(si, press[i], beta[i] * gcoh, *dp, tiny)) yld[i] = 1.0;
    }
  }
}

// friction force of paper Eq. 11 between all fluid-group pairs (s = 0 outside the granular
// group), so that mixed pairs stay antisymmetric
void FixVCSPH::friction_accel()
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double f[3] = {0.0, 0.0, 0.0};
    const double vi2inv = 1.0 / (vphi[i] * vphi[i]);
    const int first = cache_first[i], last = first + cache_num[i];
    for (int c = first; c < last; c++) {
      const int j = cache_j[c];
      if (!(mask[j] & groupbit)) continue;
      friction_pair(sgr[i], vi2inv, sgr[j], 1.0 / (vphi[j] * vphi[j]), vol[i] * vol[j],
                    &cache_g[3 * c], f);
    }
    const double minv = 1.0 / mass_of(i);
    for (int d = 0; d < 3; d++) ap[i][d] += f[d] * minv;
  }
}

// Coulomb friction against the walls (ALGORITHM.md 6), with the last wall force
void FixVCSPH::wall_friction(int i, double *vel, double dt) const
{ coulomb_wall(vel, fbnd[i], gmu_wall, dt, mass_of(i), dim); }

/* ----------------------------------------------------------------------
   time step control, ALGORITHM.md 9
------------------------------------------------------------------------- */

void FixVCSPH::choose_dt(int when)
{
  // from the state the next step starts from (or, DT_CREATED, this step's)
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double **v = atom->v, **x = atom->x;
  // max |v|; min V, min deltahat, min rest density
  // (and max |v| of walls that another fix moves: they too must stay within the list's reach)
  double mx[2] = {0.0, 0.0}, mn[3] = {1e300, 1e300, 1e300};
  // this rank's fastest fluid atom, kept with the value that enters the max: recomputing |v|^2
  // in a second loop may round differently (FMA contraction) and match no atom (style review)
  tagint fastest = NO_ATOM;
  for (int i = 0; i < nlocal; i++) {
    if (moved_wall(i))
      mx[1] = max_keep_nan(mx[1], v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    if (!(mask[i] & groupbit)) continue;
    const double v2 = nan_as_inf(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    if (v2 > mx[0] || (v2 == mx[0] && atom->tag[i] < fastest)) fastest = atom->tag[i];
    mx[0] = max_keep_nan(mx[0], v2);
    // an atom created in this step has no V yet (update_volumes gives it one after this)
    if (!(vol[i] > 0.0)) continue;
    double dh, sl;
    table->lookup(vol[i], dh, sl);
    mn[0] = MIN(mn[0], vol[i]);
    mn[1] = MIN(mn[1], dh);
    mn[2] = MIN(mn[2], mass_of(i) / vol[i]);
  }
  double gmx[2], gmn[3];
  MPI_Allreduce(mx, gmx, 2, MPI_DOUBLE, MPI_MAX, world);
  const double vwall = sqrt(gmx[1]);
  MPI_Allreduce(mn, gmn, 3, MPI_DOUBLE, MPI_MIN, world);
  gmx[1] = acc_max_last;

  // |g| H of ALGORITHM.md 9: |g| = |mean a_np| of the last step, H = fluid extent along it.
  // Taken from the geometry, not from p_max: p_max scales with 1/dt^2 in a transient and
  // would feed back on dt.
  double gH = 0.0;
  const double *g = gmean;
  const double gnorm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (gnorm > 0.0) {
    double ext[2] = {-1e300, -1e300};    // max of s and of -s, s = x . g / |g|
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double s = (x[i][0] * g[0] + x[i][1] * g[1] + x[i][2] * g[2]) / gnorm;
      ext[0] = max_keep_nan(ext[0], s);
      ext[1] = max_keep_nan(ext[1], -s);
    }
    double gext[2];
    MPI_Allreduce(ext, gext, 2, MPI_DOUBLE, MPI_MAX, world);
    gH = gnorm * (gext[0] + gext[1] + pow(gmn[0], 1.0 / dim));
  }

  const double h = pair->h;
  const double vmax = sqrt(gmx[0]), amax = gmx[1];
  const double lmin = pow(gmn[0], 1.0 / dim);
  // limits set by the motion (speed, acceleration) and by the scene (cap, viscosity, depth)
  const double dtmotion = dt_motion(cfl, lmin, vmax, h, amax);
  const double dtscene = dt_scene(dtmax, h, gmn[2], pair->mu, tol, gmn[1], gH);
  double dt = MIN(dtmotion, dtscene);
  // x* = x + dt v* must stay inside the neighbour list: a step may use a quarter of the skin
  const double vskin = MAX(vmax, vwall);
  if (vskin > 0.0 && neighbor->skin > 0.0) dt = MIN(dt, 0.25 * neighbor->skin / vskin);
  // LAMMPS's default skin (0.001 m in si, 0.3 sigma in lj) is far below most spacings, and the
  // skin term then halves the step or more (user review: 2020 steps instead of 510 with a skin
  // of l in the 2D dam break, where the column also rose)
  if (when == DT_SETUP && !warned_skin && neighbor->skin < 2.0 * cfl * lmin) {
    warned_skin = 1;
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: the neighbour skin {:.4g} is {:.3g} l (l = V_min^(1/d) = "
                     "{:.4g}), and adapt keeps each step's move below skin/4: that can limit the "
                     "time step {:.3g} times more than cfl {} does; give neighbor {:.4g} bin (a "
                     "skin of 4 cfl l, from which cfl binds; the example decks use the skin l)",
                     neighbor->skin, neighbor->skin / lmin, lmin, 4.0 * cfl * lmin / neighbor->skin,
                     cfl, 4.0 * cfl * lmin);
  }
  // grow gently, the estimates lag one step; the first choice of the fix's life (not of a run:
  // a restart or a second run continues the ramp) takes the estimate, since a deck's initial
  // timestep may be far below it (LAMMPS's SI default 1e-8 s) and PCISPH removes the initial
  // density error within that one step, whatever its length
  // the cap grows from the last step's dt, or from one that a timestep command has set since
  // (29Sep2021's timestep command tells no fix: a dt that adapt did not choose)
  if (update->dt != dt_last_chosen) dt_grow_from = update->dt;
  if (dt_chosen && dt_grow_from > 0.0) dt = MIN(dt, DT_GROWTH * dt_grow_from);
  if (when == DT_CREATED) dt = MIN(dt, update->dt);
  // speeds or accelerations that ask for a step a million times below what the scene allows
  // (cap, viscosity, depth) belong to no flow of this resolution: an instability, which the
  // position check would see only once the state is no longer finite
  if (dtmotion < 1e-6 * dtscene) {
    const tagint who = lowest_tag(mx[0] == gmx[0] ? fastest : NO_ATOM);
    const std::string msg = fmt::format(
        "speeds and accelerations ask for a time step "
        "of {:.3g}, below 1e-6 of the {:.3g} that the cap, viscosity and depth allow (fastest "
        "atom {} at {:.3g} velocity units, largest acceleration {:.3g}); {}",
        dtmotion, dtscene, who, vmax, amax,
        surface_floor ? "check the resolution and the forces"
                      : "with a free surface use surface floor or relative");
    // at a step's end: stop at the next step, after this one's output (or now at the run's end)
    if (when != DT_STEP_END || update->ntimestep >= update->laststep)
      error->all(FLERR, "Fix vcsph: instability at step {}: {}", update->ntimestep, msg);
    unstable = msg;
    return;
  }
  // a limit that no state of a resolved fluid gives (a V or deltahat of 0): never run with it
  if (!usable_dt(dt))
    error->all(FLERR,
               "Fix vcsph: adapt found no usable time step at step {} ({:.3g}; the motion allows "
               "{:.3g}, the cap, viscosity and depth {:.3g}): check the fluid's volumes and masses",
               update->ntimestep, dt, dtmotion, dtscene);
  dt_last_chosen = dt;
  created_dt = 0;
  if (dt == update->dt) return;

  const double dt_old = update->dt;
  if (when == DT_CREATED) {
    // this step runs with the smaller dt: the steps before it ran with the old one
    update->atime += (update->ntimestep - 1 - update->atimestep) * dt_old;
    update->atimestep = update->ntimestep - 1;
    if (!warned_created && comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: atoms created in step {} (fix deposit) ask for a time "
                     "step of {:.4g} against the {:.4g} chosen at the end of the step before: such "
                     "steps take the smaller one (said once){}",
                     update->ntimestep, dt, dt_old,
                     wall_movers ? fmt::format(", but the walls that other fixes move made this "
                                               "step's initial_integrate with {:.4g}",
                                               dt_old)
                                 : std::string());
    warned_created = 1;
  } else {
    // the steps so far ran with the old dt; the new one applies from the next step on, for
    // every fix alike (as fix dt/reset does)
    update->update_time();
  }
  apply_dt(dt);
  // output->setup follows a run's setup; inside a step its next outputs count from step n-1
  if (when == DT_CREATED)
    reset_output_dt(output, update, 1);
  else if (when != DT_SETUP)
    reset_output_dt(output, update, 0);
}

// the new dt for LAMMPS, the pair style and the other fixes (as fix dt/reset does)
void FixVCSPH::apply_dt(double dt)
{
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (int i = 0; i < modify->nfix; i++)
    if (modify->fix[i] != this) modify->fix[i]->reset_dt();
}

// LAMMPS 2022 and later: the timestep command between runs tells every fix; adapt bounds that
// dt at once (a `run ... pre no` has no setup), and later choices grow from it by 1.2x
void FixVCSPH::reset_dt()
{
  if (!adaptive) return;
  dt_grow_from = update->dt;    // also when it equals adapt's last choice
  // only with the pair style and the table of the last setup (the deck may have replaced them)
  if (!table_ready || !dt_chosen || force->pair_match("vcsph", 1) != pair || update->setupflag)
    return;
  choose_dt(DT_COMMAND);
}

// global max |a| and mean a_np (count in asum[3]) that steer the next adaptive dt
void FixVCSPH::store_accel_stats(double amx, const double *asum)
{
  double gsum[4];
  MPI_Allreduce(&amx, &acc_max_last, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(asum, gsum, 4, MPI_DOUBLE, MPI_SUM, world);
  for (int d = 0; d < 3; d++) gmean[d] = gsum[d] / MAX(gsum[3], 1.0);
}

/* ----------------------------------------------------------------------
   one PCISPH step, ALGORITHM.md 7 (steps 4 to 6); x^n forces are in f. prepare_step,
   pcisph_loop, tally_virial (where asked), advance, then the checks and report_unconverged
------------------------------------------------------------------------- */

void FixVCSPH::final_integrate()
{
  const double dt = update->dt;
  prepare_step();

  // stressmemory: the first prediction already carries the friction of the kept stress (and
  // with pressurememory the force of the kept pressure, whose boundary part then replaces the
  // last step's F_b in the first prediction's wall friction), so a_p starts from them, not 0
  if (granular && gpmemory) {
    comm_ghosts(COMM_PRESS);
    pressure_accel();
  }
  if (granular && gmemory) {
    comm_ghosts(COMM_STRESS);
    friction_accel();
  }

  const Outcome out = pcisph_loop(dt);

  // compute pressure lists the fixes with a virial at init, and the pair follows thermo_virial:
  // a fix_modify virial since then (run ... pre no skips init) would keep a stale fix virial in
  // press (yes -> no) or count the viscosity without the pressure force (no -> yes)
  if (thermo_virial != virial_at_init)
    error->all(FLERR,
               "Fix vcsph: fix_modify virial changed since the last init; run with pre yes (the "
               "default) after fix_modify");
  // the virial where a compute asks for it at this step (the x^n pass's test: virial_wanted)
  v_init(step_vflag());
  if (evflag) tally_virial();

  advance(dt, out);

  // before the list-reach warnings, whose figures an unstable step makes meaningless
  check_stability();
  // predictions that left the list's reach after all (an acceleration far above the last
  // step's): pairs near 2h may have been missing in this step; rebuild at the next
  if (out.reach_max > out.reach_half) {    // the same value on every rank
    next_reneighbor = update->ntimestep + 1;
    if (!warned_missed && comm->me == 0)
      error->warning(
          FLERR,
          "Fix vcsph: at step {} the predictions x* brought atoms up to {:.3g} skin "
          "closer than at the neighbour list's build (beyond what the list holds), so pairs "
          "near 2h may have been missed in this step; the list is rebuilt at the next",
          update->ntimestep, 2.0 * out.reach_max / neighbor->skin);
    warned_missed = 1;
  }
  check_list_reach(dt, out.reach_half, out.xlist_ok);

  niter_last = out.iter;
  nsteps_run++;
  steps_total++;
  niter_run += out.iter;

  if (out.done)
    nfail_consec = 0;
  else
    report_unconverged();

  // the drift moved the owned atoms only (Verlet moves them in initial_integrate, before its
  // forward comm): where output or an end_of_step fix follows, which may pair atoms by
  // position (compute coord/atom, rdf, ...), their ghosts get x^(n+1) too
  if (output_follows()) comm->forward_comm();
}

// per fluid atom at the step's start: table lookup, rest density, a_np = f/m, p (no warm start),
// granular trial state, error floor; stops on a volume outside the table or a non-finite force
void FixVCSPH::prepare_step()
{
  grow_scratch();
  double **f = atom->f;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  int outside = 0;
  tagint badforce = NO_ATOM;    // non-pressure force not finite (pair, gravity and other fixes)
  tagint outside_atom = NO_ATOM;
  const DeltaTableView tv = table->view();
  for (int i = 0; i < nlocal; i++) {
    ap[i][0] = ap[i][1] = ap[i][2] = 0.0;
    if (!(mask[i] & groupbit)) {
      press[i] = 0.0;
      continue;
    }
    if (!table->covers(vol[i])) {
      outside++;
      outside_atom = MIN(outside_atom, atom->tag[i]);
    }
    tv.lookup(vol[i], dhat[i], siglat[i]);
    const double m = mass_of(i);
    rhorest[i] = m / vol[i];
    anp[i][0] = f[i][0] / m;
    anp[i][1] = f[i][1] / m;
    anp[i][2] = f[i][2] / m;
    if (!std::isfinite(anp[i][0] + anp[i][1] + anp[i][2])) badforce = MIN(badforce, atom->tag[i]);
    // no warm start (ALGORITHM.md 7, step 4); pressurememory: the kept part of the granular p
    press[i] = (gpmemory && (mask[i] & ggroupbit)) ? pkeep[i] : 0.0;
    if (granular && (mask[i] & ggroupbit)) {
      if (gmemory)
        for (int c = 0; c < 6; c++) strial[i][c] = sgr[i][c];
      else
        for (int c = 0; c < 6; c++) sgr[i][c] = 0.0;
      yld[i] = 0.0;
    } else if (granular) {    // fluid outside the granular group: no stress, whatever was read
      for (int c = 0; c < 6; c++) sgr[i][c] = 0.0;
    }
    // free-surface floor (ALGORITHM.md 7) and the deficit at x^n of surface relative (a
    // VCSPH extension, doc/fix_vcsph.rst)
    efloor[i] = error_floor(surface_floor, vol[i], vol_old[i]);
    if (surface_floor == SURFACE_RELATIVE) edef[i] = error_deficit(vphi[i], siglat[i], efloor[i]);
  }
  int flags[2] = {outside, badforce != NO_ATOM}, anyflags[2];
  MPI_Allreduce(flags, anyflags, 2, MPI_INT, MPI_SUM, world);
  if (anyflags[1]) {
    const tagint who = lowest_tag(badforce);
    error->all(
        FLERR,
        "Fix vcsph: the non-pressure force on atom {} (pair viscosity, fix gravity and other "
        "fixes) is not finite at step {}, before the pressure solve: check the fixes that add "
        "forces "
        "(e.g. fix gravity with a z component in 2D)",
        who, update->ntimestep);
  }
  const int anyout = anyflags[0];
  if (anyout) {
    const tagint who = lowest_tag(outside_atom);
    double vmine = -1.0, vwho;
    for (int i = 0; i < nlocal; i++)
      if (atom->tag[i] == who) vmine = vol[i];
    MPI_Allreduce(&vmine, &vwho, 1, MPI_DOUBLE, MPI_MAX, world);
    error->all(FLERR,
               "Fix vcsph: {} particle volumes left the delta table [{:.4g}, {:.4g}] at step {} "
               "(atom {}: V = {:.4g}); give keyword vrange the range of the volume schedule",
               anyout, table->vmin(), table->vmax(), update->ntimestep, who, vwho);
  }
}

/* ----------------------------------------------------------------------
   the PCISPH loop, ALGORITHM.md 7 step 5 (step 4, p = 0: prepare_step): predict, density error at
   x*, pressure update, pressure force, until the criterion holds or kmax
------------------------------------------------------------------------- */

FixVCSPH::Outcome FixVCSPH::pcisph_loop(double dt)
{
  const VCSPH::FluidRows &list = *rows;
  const double dtinv2 = 1.0 / (dt * dt);
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;

  // the build's positions still match the atoms on every rank (collective: ball_spread reduces)
  int stale = !xlist || nlocal != nxlist, anystale;
  MPI_Allreduce(&stale, &anystale, 1, MPI_INT, MPI_MAX, world);
  const int xlist_ok = !anystale;
  const double reach_half = 0.5 * neighbor->skin - box_moved();
  int iter = 0, done = 0;
  double eavg = 0.0, emax = 0.0, reach = 0.0, reach_max = 0.0;
  // atoms whose v*, x* change between iterations: the fluid and the walls that other fixes
  // move (owned), the fluid (ghosts: walls' x* = x + 0 v* = x); the static walls are set once
  std::vector<int> &act = active_scratch;
  act.clear();
  for (int i = 0; i < nlocal; i++) {
    if ((mask[i] & groupbit) || moved_wall(i))
      act.push_back(i);
    else {
      vstar[i][0] = vstar[i][1] = vstar[i][2] = 0.0;
      xstar[i][0] = x[i][0], xstar[i][1] = x[i][1], xstar[i][2] = x[i][2];
    }
  }
  const int nact_local = (int) act.size();
  for (int i = nlocal; i < nall; i++) {
    if (mask[i] & groupbit)
      act.push_back(i);
    else
      for (int d = 0; d < 3; d++) xstar[i][d] = x[i][d];
  }
  const int nact = (int) act.size();
  while (iter < kmax) {
    // predict
    for (int a = 0; a < nact_local; a++) {
      const int i = act[a];
      if (mask[i] & groupbit) {
        for (int d = 0; d < 3; d++) vstar[i][d] = v[i][d] + dt * (anp[i][d] + ap[i][d]);
        if (dim == 2) vstar[i][2] = 0.0;
        // the wall friction acts on the prediction too (with the last wall force), so that the
        // stress solve sees the row the wall holds; applied only after the loop, that row moves
        // with the material above it inside the iterations and the stress cannot hold a slope
        if (granular && (mask[i] & ggroupbit)) wall_friction(i, vstar[i], dt);
        for (int d = 0; d < 3; d++) xstar[i][d] = x[i][d] + dt * vstar[i][d];
      } else {
        // a wall that another fix moves is at x^(n+1) already (positions_n): x* = x, v* = v
        for (int d = 0; d < 3; d++) vstar[i][d] = v[i][d];
        if (dim == 2) vstar[i][2] = 0.0;
        for (int d = 0; d < 3; d++) xstar[i][d] = x[i][d];
      }
    }
    comm_ghosts(COMM_VSTAR);
    for (int a = nact_local; a < nact; a++) {    // ghost fluid (ghost walls: x* = x, set above)
      const int i = act[a];
      for (int d = 0; d < 3; d++) xstar[i][d] = x[i][d] + dt * vstar[i][d];
    }
    // this step's own predictions against the list's reach (check_list_reach bounded them
    // with the last step's acceleration; later iterations move x* by dt |v* - v*_0| more)
    auto spread_now = [&]() {
      return ball_spread(world, nlocal, static_walls, [&](int i, double *cen) {
        if (!(mask[i] & groupbit) && !moved_wall(i)) return -1.0;
        for (int d = 0; d < 3; d++) cen[d] = xstar[i][d] - xlist[i][d];
        return 0.0;
      });
    };
    if (iter == 0 && xlist_ok) reach_max = reach = spread_now();

    // density error at x* and pressure update (paper Eq. 7). The first prediction scans the
    // whole neighbour list (2h + skin) and records the pairs within (1 + CAND_MARGIN) 2h;
    // later predictions move x* by dt^2 |a_p - a_p,0| only, so while no atom (owned or
    // ghost) has moved more than a quarter of that margin since, every pair within 2h is a
    // recorded one and the candidates give the same sum (to round-off: a pair of owned
    // fluid atoms is evaluated once, in the lower index's row)
    int cand = kmax > 1 ? CAND_RECORD : CAND_NONE;
    if (iter > 0) {
      double dmax2 = 0.0;    // (a moved wall's v* = v: 0 for it)
      for (int i : act) {
        double dd = 0.0;
        for (int d = 0; d < 3; d++)
          dd += (vstar[i][d] - vstar0[i][d]) * (vstar[i][d] - vstar0[i][d]);
        dmax2 = max_keep_nan(dmax2, dd);
      }
      const double lim = 0.25 * CAND_MARGIN * pair->kernel->support / dt;
      cand = dmax2 <= lim * lim ? CAND_USE : CAND_NONE;
      if (xlist_ok) {    // the cheap bound (dmax2 of all ranks), the measured spread if it fails
        double g2;
        MPI_Allreduce(&dmax2, &g2, 1, MPI_DOUBLE, MPI_MAX, world);
        double r = reach + dt * sqrt(g2);
        if (r > reach_half) r = spread_now();
        reach_max = MAX(reach_max, r);
      }
    } else if (cand == CAND_RECORD) {
      for (int i : act)
        for (int d = 0; d < 3; d++) vstar0[i][d] = vstar[i][d];
    }
    density(list, xstar, vphistar, nullptr, cand);
    double loc[2] = {0.0, 0.0}, lmax = -1e300;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      double e;
      if (granular && (mask[i] & ggroupbit)) {
        // unilateral pressure, projected (ALGORITHM.md 8): it can undo an overshoot
        e = vphistar[i] / siglat[i] - 1.0;
        press[i] =
            unilateral_pressure(press[i], pressure_increment(dhat[i], dtinv2, rhorest[i], e));
        e = MAX(e, 0.0);
      } else {
        e = fluid_error(vphistar[i], siglat[i], surface_floor,
                        surface_floor == SURFACE_RELATIVE ? edef[i] : 0.0, efloor[i]);
        press[i] += pressure_increment(dhat[i], dtinv2, rhorest[i], e);
      }
      err[i] = e;
      loc[0] += MAX(e, 0.0);
      loc[1] += 1.0;
      lmax = max_keep_nan(lmax, e);
    }
    double glob[2];
    MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, world);
    MPI_Allreduce(&lmax, &emax, 1, MPI_DOUBLE, MPI_MAX, world);
    eavg = glob[0] / MAX(glob[1], 1.0);
    if (glob[1] == 0.0) emax = 0.0;    // no fluid atom left (thermo shows 0, not the sentinel)

    if (granular) stress_update(dt, iter == 0);
    comm_ghosts(COMM_PRESS);
    pressure_accel();
    if (granular) {
      comm_ghosts(COMM_STRESS);
      friction_accel();
    }
    iter++;
    if (converged(iter, kmin, eavg, tol, emax, tolmax)) {
      done = 1;
      break;
    }
  }
  return {iter, done, eavg, emax, reach_max, reach_half, xlist_ok};
}

// symplectic Euler (ALGORITHM.md 7, step 6) with the loop's a_p; the step's statistics
void FixVCSPH::advance(double dt, const Outcome &out)
{
  const double dtinv2 = 1.0 / (dt * dt);
  const int iter = out.iter;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  // f becomes the total force
  double amx = 0.0, asum[4] = {0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = mass_of(i);
    for (int d = 0; d < 3; d++) asum[d] += anp[i][d];
    asum[3] += 1.0;
    double aa = 0.0;
    for (int d = 0; d < dim; d++) {
      const double a = anp[i][d] + ap[i][d];
      v[i][d] += dt * a;
      f[i][d] += m * ap[i][d];
      aa += a * a;
    }
    if (granular && (mask[i] & ggroupbit)) {
      wall_friction(i, v[i], dt);
      beta[i] = cohesion_intensity(beta[i], yld[i] > 0.0, grate * dt);
      if (gpmemory)
        pkeep[i] =
            kept_pressure(press[i], iter, dhat[i], dtinv2, rhorest[i], vphi[i] / siglat[i] - 1.0);
    }
    for (int d = 0; d < dim; d++) x[i][d] += dt * v[i][d];
    amx = max_keep_nan(amx, aa);
  }
  store_accel_stats(sqrt(amx), asum);
  err_avg = out.eavg;
  err_max = out.emax;
  double vloc = 0.0;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) vloc += vol[i];
  MPI_Allreduce(&vloc, &vol_total, 1, MPI_DOUBLE, MPI_SUM, world);
}

// thermo, dump or restart output at this step, or another fix's end_of_step (Modify calls
// it where the step is a multiple of its nevery); the same on every rank
bool FixVCSPH::output_follows() const
{
  const bigint step = update->ntimestep;
  if (step == output->next) return true;
  for (int k = 0; k < modify->nfix; k++)
    if (modify->fix[k] != this && (modify->fmask[k] & END_OF_STEP) &&
        step % modify->fix[k]->nevery == 0)
      return true;
  return false;
}

// positions at this neighbour build: the list holds every pair within 2h + skin of them
void FixVCSPH::post_neighbor()
{ build_rows(); }

// the fluid's neighbour rows (2h + skin) at the positions now, with those positions and the
// box shape for the reach checks (also when begin_step rebuilds them: a build without
// post_neighbor, whose atoms may have moved or been sorted at an unchanged count)
void FixVCSPH::build_rows()
{
  double **x = atom->x;
  if (atom->nmax > maxxlist) {
    maxxlist = atom->nmax;
    memory->grow(xlist, maxxlist, 3, "vcsph:xlist");
  }
  nxlist = atom->nlocal;
  for (int i = 0; i < nxlist; i++)
    for (int d = 0; d < 3; d++) xlist[i][d] = x[i][d];
  box_shape(boxlist);
  rows_nlocal = atom->nlocal;
  rows_nall = atom->nlocal + atom->nghost;
  rows_lastcall = neighbor->lastcall;
  const int bad = rows->build(x, atom->mask, rows_nlocal, rows_nall, groupbit, groupbit | bgroupbit,
                              pair->kernel->support + neighbor->skin, dim);
  if (bad >= 0)
    error->one(FLERR,
               "Fix vcsph: atom {} is at ({:.6g}, {:.6g}, {:.6g}) at the neighbour build of "
               "step {}: {}",
               atom->tag[bad], x[bad][0], x[bad][1], x[bad][2], update->ntimestep,
               (atom->mask[bad] & bgroupbit)
                   ? "it is a boundary atom, which fix vcsph does not move: check the fix or "
                     "command that moves the walls"
                   : (adaptive ? "the run went unstable; lower the adapt cfl or dtmax"
                               : "the run went unstable; use a smaller time step or keyword "
                                 "adapt"));
}

// the box's edge lengths and tilts, which set the ghosts' periodic image shifts
void FixVCSPH::box_shape(double *b) const
{
  const double s[6] = {domain->xprd, domain->yprd, domain->zprd,
                       domain->xy,   domain->xz,   domain->yz};
  for (int d = 0; d < 6; d++) b[d] = s[d];
}

void FixVCSPH::setup_post_neighbor()
{
  next_reneighbor = -1;
  post_neighbor();
}

// how far a ghost's periodic image shift can have moved since the build (fix deform, npt)
double FixVCSPH::box_moved() const
{
  if (!domain->box_change) return 0.0;
  double box[6];
  box_shape(box);
  double s = 0.0;
  for (int d = 0; d < 6; d++) s += (box[d] - boxlist[d]) * (box[d] - boxlist[d]);
  return sqrt(s);
}

// ALGORITHM.md 7 step 5 sums over the same neighbour list at x* (moving walls, which go beyond
// the frozen walls of ALGORITHM.md 6, included). The list holds the pairs within 2h + skin at
// its build; LAMMPS rebuilds once an atom has moved skin/2, but the predictions x* = x + dt' v*
// of the next step lie further. A pair within 2h at x* is in the list if it closed in by at
// most the skin since the build, which holds while the displacements Delta_i = x*_i - x_list,i
// fit in a sphere of radius skin/2 (ball_spread). Bounds for the next step: dt' in [lo, hi] dt
// (adapt: (0, 1.2], its growth cap; else exactly dt), v* = v + dt' a with the last step's a;
// walls moved by another fix are at x in the next x^n pass and at x + dt v in its predictions
// (so with them the fluid's ball holds x too); a post_integrate fix
// (wall/reflect) may reflect a fluid atom by up to 2 dt |v| and turn v, so the fluid ball then
// centres on x. Build one step early when the bound fails; final_integrate measures the
// predictions themselves too.
void FixVCSPH::check_list_reach(double dt, double half, int xlist_ok)
{
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  if (!xlist_ok) {    // atoms came or went since the build without one (on some rank)
    next_reneighbor = update->ntimestep + 1;
    return;
  }
  const double lo = adaptive ? 0.0 : 1.0, hi = adaptive ? DT_GROWTH : 1.0;
  const int reflect = modify->n_post_integrate > 0;
  auto ball = [&](int i, double *cen, int fresh) {
    const int fluid = mask[i] & groupbit, wall = moved_wall(i);
    if (!fluid && !wall) return -1.0;
    double vv = 0.0, aa = 0.0;
    for (int d = 0; d < dim; d++) {
      vv += v[i][d] * v[i][d];
      if (fluid) aa += (anp[i][d] + ap[i][d]) * (anp[i][d] + ap[i][d]);
    }
    const double sv = dt * sqrt(vv), sa = hi * hi * dt * dt * sqrt(aa);
    // shift of the centre along v (in units of dt v) and the ball's radius
    double along, r;
    if (wall) {
      // the next step's x^n pass takes it back to here, its x* is x + dt' v (the other fix
      // moves it by dt' v, positions_n takes it back)
      along = 0.5 * hi, r = 0.5 * hi * sv;
    } else if (reflect) {
      along = 0.0, r = (2.0 + hi) * sv + sa;
    } else {
      along = 0.5 * (lo + hi), r = 0.5 * (hi - lo) * sv + sa;
      // with moving walls the ball holds the next x^n pass (x itself) too: the smallest ball
      // around the old one and the point x (where the x^n pass meets the walls)
      if (wall_movers && along * sv > r) {
        const double half_span = 0.5 * (along * sv + r);
        along = half_span / sv, r = half_span;
      }
    }
    for (int d = 0; d < 3; d++)
      cen[d] = (fresh ? 0.0 : x[i][d] - xlist[i][d]) + (d < dim ? along * dt * v[i][d] : 0.0);
    return r;
  };
  const double R = ball_spread(world, nlocal, static_walls, [&](int i, double *cen) {
    return ball(i, cen, 0);
  });
  if (R > half) next_reneighbor = update->ntimestep + 1;
  // even a fresh list cannot hold the next predictions: the step is too long for the skin
  // (asked only when a build is due; right after one the two spreads are the same)
  if (warned_reach || R <= half) return;
  const double R0 = ball_spread(world, nlocal, static_walls, [&](int i, double *cen) {
    return ball(i, cen, 1);
  });
  // (a spread that is not finite comes from a state that check_stability names next)
  if (R0 > half && std::isfinite(R0) && comm->me == 0)
    error->warning(
        FLERR,
        "Fix vcsph: at step {} the next step's predictions x* = x + dt v* may bring two "
        "atoms {:.3g} skin closer even with a fresh neighbour list (more than the skin), so "
        "pairs near 2h can be missed; {}",
        update->ntimestep, 2.0 * R0 / neighbor->skin,
        // after a start WARNING the first steps' speeds may be its kick, which a smaller
        // step makes faster (user review): mend that first; the speed may also be the deck's
        (std::string(start_warned && steps_total < 2
                         ? "mend the start that a WARNING above named first (its kick may give "
                           "these speeds, and a smaller step makes it faster); otherwise "
                         : "") +
         (adaptive ? "use a larger neighbor skin"
                   : "use keyword adapt, a smaller timestep or a larger neighbor skin")));
  if (R0 > half) warned_reach = 1;
}

// right before LAMMPS exchanges atoms (reneighbouring steps, after the post_integrate fixes such
// as wall/reflect): a fluid atom beyond a fixed (f) box face would be dropped with only a count
// in the "Lost atoms" error, so name it, the step and its position instead
void FixVCSPH::pre_exchange()
{ check_fixed_faces(0); }

// a run's setup exchanges atoms too: an atom left beyond a fixed face between the runs (a set
// or displace_atoms command, or a step that an ERROR stopped, which leaves its state)
void FixVCSPH::setup_pre_exchange()
{ check_fixed_faces(1); }

double FixVCSPH::compute_vector(int n)
{
  switch (n) {
    case 0:
      return niter_last;
    case 1:
      return err_avg;
    case 2:
      return err_max;
    case 3:
      return dt_step > 0.0 ? dt_step : update->dt;
    case 4:
      return vol_total;
    case 5:
      return nsteps_run ? (double) niter_run / nsteps_run : 0.0;
    case 6:
      return (double) nfail_run;
  }
  // error->one: a library caller may ask on one rank only
  error->one(FLERR, "Fix vcsph: global vector index {} out of range 1-7", n + 1);
  return 0.0;
}

/* ----------------------------------------------------------------------
   per-atom arrays
------------------------------------------------------------------------- */

void FixVCSPH::grow_arrays(int nmax)
{
  memory->grow(vref, nmax, "vcsph:vref");
  memory->grow(vol, nmax, "vcsph:vol");
  memory->grow(press, nmax, "vcsph:press");
  memory->grow(vphi, nmax, "vcsph:vphi");
  memory->grow(err, nmax, "vcsph:err");
  if (granular) {
    memory->grow(sgr, nmax, 6, "vcsph:stress");
    memory->grow(beta, nmax, "vcsph:beta");
    memory->grow(yld, nmax, "vcsph:yielded");
    memory->grow(fbnd, nmax, 3, "vcsph:fbnd");
    memory->grow(pkeep, nmax, "vcsph:pkeep");
  }
}

void FixVCSPH::grow_scratch()
{
  if (atom->nmax <= nmax_scratch) return;
  nmax_scratch = atom->nmax;
  memory->grow(vstar, nmax_scratch, 3, "vcsph:vstar");
  memory->grow(vstar0, nmax_scratch, 3, "vcsph:vstar0");
  memory->grow(xstar, nmax_scratch, 3, "vcsph:xstar");
  memory->grow(anp, nmax_scratch, 3, "vcsph:anp");
  memory->grow(ap, nmax_scratch, 3, "vcsph:ap");
  memory->grow(vphistar, nmax_scratch, "vcsph:vphistar");
  memory->grow(dhat, nmax_scratch, "vcsph:dhat");
  memory->grow(siglat, nmax_scratch, "vcsph:siglat");
  memory->grow(rhorest, nmax_scratch, "vcsph:rhorest");
  memory->grow(efloor, nmax_scratch, "vcsph:efloor");
  if (surface_floor == SURFACE_RELATIVE) memory->grow(edef, nmax_scratch, "vcsph:edef");
  memory->grow(vol_old, nmax_scratch, "vcsph:vol_old");
  memory->grow(gfac, nmax_scratch, "vcsph:gfac");
  memory->grow(pq, nmax_scratch, "vcsph:pq");
  if (granular && gmemory) memory->grow(strial, nmax_scratch, 6, "vcsph:strial");
}

void FixVCSPH::copy_arrays(int i, int j, int)
{
  vref[j] = vref[i];
  vol[j] = vol[i];
  press[j] = press[i];
  vphi[j] = vphi[i];
  err[j] = err[i];
  // G is scratch of the last force computation, kept for compute vcsph/atom between runs: it
  // follows a sort or delete_atoms (it used to stay with the index: another atom's G; review)
  if (j < nmax_scratch) gfac[j] = (i < nmax_scratch) ? gfac[i] : 0.0;
  if (granular) {
    for (int c = 0; c < 6; c++) sgr[j][c] = sgr[i][c];
    beta[j] = beta[i];
    yld[j] = yld[i];
    for (int d = 0; d < 3; d++) fbnd[j][d] = fbnd[i][d];
    pkeep[j] = pkeep[i];
  }
}

void FixVCSPH::set_arrays(int i)
{
  if (atom->mask[i] & bgroupbit) boundary_new = 1;    // its V_b, and its neighbours', are due
  if (atom->mask[i] & groupbit) created_since = created_dt = 1;    // rate warning; adapt
  // with a vref variable V_ref comes from it at the step's volume update (update_volumes);
  // until then V = l^d, so that nothing reads V = 0
  const double v0 = pow(spacing, dim);
  vol[i] = (atom->mask[i] & groupbit) ? v0 : 0.0;
  vref[i] = (vref_ivar >= 0) ? 0.0 : vol[i];
  press[i] = err[i] = 0.0;
  vphi[i] = 1.0;
  if (i < nmax_scratch) gfac[i] = 0.0;    // no G until the next force computation
  if (granular) {
    for (int c = 0; c < 6; c++) sgr[i][c] = 0.0;
    beta[i] = 1.0;    // cohesive until it first yields
    yld[i] = 0.0;
    fbnd[i][0] = fbnd[i][1] = fbnd[i][2] = 0.0;
    pkeep[i] = 0.0;
  }
}

int FixVCSPH::pack_exchange(int i, double *buf)
{
  buf[0] = vref[i];
  buf[1] = vol[i];
  buf[2] = press[i];
  buf[3] = vphi[i];
  buf[4] = err[i];
  if (granular) {
    for (int c = 0; c < 6; c++) buf[5 + c] = sgr[i][c];
    buf[11] = beta[i];
    buf[12] = yld[i];
    for (int d = 0; d < 3; d++) buf[13 + d] = fbnd[i][d];
    buf[16] = pkeep[i];
  }
  return nperatom();
}

int FixVCSPH::unpack_exchange(int i, double *buf)
{
  vref[i] = buf[0];
  vol[i] = buf[1];
  press[i] = buf[2];
  vphi[i] = buf[3];
  err[i] = buf[4];
  if (i < nmax_scratch)
    gfac[i] = 0.0;    // G is not exchanged: none until the next force computation
  if (granular) {
    for (int c = 0; c < 6; c++) sgr[i][c] = buf[5 + c];
    beta[i] = buf[11];
    yld[i] = buf[12];
    for (int d = 0; d < 3; d++) fbnd[i][d] = buf[13 + d];
    pkeep[i] = buf[16];
  }
  return nperatom();
}

int FixVCSPH::pack_restart(int i, double *buf)
{
  // count, then V_ref and V (and for granular material the stress, beta, the wall force, the
  // kept pressure that the first prediction of the next step uses and the yielded flag)
  const int n = size_restart(i);
  buf[0] = n;
  buf[1] = vref[i];
  buf[2] = vol[i];
  if (granular) {
    for (int c = 0; c < 6; c++) buf[3 + c] = sgr[i][c];
    buf[9] = beta[i];
    for (int d = 0; d < 3; d++) buf[10 + d] = fbnd[i][d];
    buf[13] = pkeep[i];
    buf[14] = yld[i];    // output only (the step sets it again), for the setup's dumps
  }
  return n;
}

void FixVCSPH::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  const int n = static_cast<int>(extra[nlocal][m - 1]);
  vref[nlocal] = extra[nlocal][m++];
  vol[nlocal] = extra[nlocal][m++];
  if (granular && n >= 10) {
    for (int c = 0; c < 6; c++) sgr[nlocal][c] = extra[nlocal][m++];
    beta[nlocal] = extra[nlocal][m++];
  }
  // files written before the wall force / kept p existed: none (as for a new atom)
  if (granular) {
    for (int d = 0; d < 3; d++) fbnd[nlocal][d] = (n >= 13) ? extra[nlocal][m++] : 0.0;
    // the kept pressure only where it is kept: a file written with pressurememory yes, read
    // by a fix without it, leaves p^keep at 0
    pkeep[nlocal] = (n >= 14 && gpmemory) ? extra[nlocal][m] : 0.0;
    if (n >= 14) m++;
    yld[nlocal] = (n >= 15) ? extra[nlocal][m++] : 0.0;
  }
  // whether V_ref is final (keyword vref then not applied) comes with the global state,
  // restart(): a file written before the first run leaves vref to do its work
}

int FixVCSPH::size_restart(int)
{ return granular ? 15 : 3; }

int FixVCSPH::maxsize_restart()
{ return granular ? 15 : 3; }

// global state: the last step's accelerations steer the adaptive dt; vref was applied
void FixVCSPH::write_restart(FILE *fp)
{
  // slot 4: vref_done + 2 dt_chosen + 4 stepped + 8 (slot 5 holds the table anchor) + 16
  // (slots 6-7 hold the time and the step) + 32 (slots 8-10: adapt's last choice, the last
  // step's dt, the dt its cap grows from); older files lack the higher bits: 0
  // the anchor from the spacing, also before the first run (the reading deck may define no
  // lattice); one from h is taken again from the reading deck's h
  const double va = spacing_anchor();
  // + 64 (slots 11-23: the h and kernel of the V_b and the walls' signature, collective:
  // every rank calls write_restart) + 128 (slots 24-29: the signature's periodic flags and tilts)
  // inside a run (the restart command) the walls now, which moving walls carry on from; between
  // runs the signature of the V_b, so that walls changed since (delete_atoms, displace_atoms)
  // do not match it and the reading deck computes V_b again
  double sig[NSIG];
  if (update->whichflag)
    boundary_signature(sig);
  else
    for (int k = 0; k < NSIG; k++) sig[k] = vb_sig[k];
  const int vb_ok = vb_valid && (update->whichflag || vb_sig_valid);
  const int bits = vref_done + 2 * dt_chosen + 4 * (stepped() || stepped_file) + 8 * (va > 0.0) +
      16 + 32 + 64 * vb_ok + 128;
  const double tnow = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  double list[13 + NSIG] = {acc_max_last,      gmean[0], gmean[1],     gmean[2],
                            (double) bits,     va,       tnow,         (double) update->ntimestep,
                            dt_last_chosen,    dt_step,  dt_grow_from, vb_h,
                            (double) vb_kernel};
  for (int k = 0; k < NSIG; k++) list[13 + k] = sig[k];
  const int n = 13 + NSIG;
  if (comm->me == 0) {
    int size = n * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), n, fp);
  }
}

void FixVCSPH::restart(char *buf)
{
  auto list = (double *) buf;
  acc_max_last = list[0];
  gmean[0] = list[1];
  gmean[1] = list[2];
  gmean[2] = list[3];
  vref_done = vref_from_file = ((int) list[4]) & 1;
  dt_chosen = (((int) list[4]) >> 1) & 1;
  stepped_file = (((int) list[4]) >> 2) & 1;
  if ((((int) list[4]) >> 3) & 1) vanchor = list[5], vanchor_h = 0;
  if ((((int) list[4]) >> 4) & 1) restore_time(list[6], (bigint) list[7]);
  if ((((int) list[4]) >> 5) & 1)
    dt_last_chosen = list[8], dt_step = list[9], dt_grow_from = list[10];
  if ((((int) list[4]) >> 6) & 1) {
    vb_valid = vb_sig_valid = 1;
    vb_h = list[11];
    vb_kernel = (int) list[12];
    const int nsig = ((((int) list[4]) >> 7) & 1) ? NSIG : NSIG_V1;
    for (int k = 0; k < NSIG; k++) vb_sig[k] = k < nsig ? list[13 + k] : NAN;
  }
}

// The time LAMMPS keeps in a restart file is update->atime as of the last time-step change
// with its step (22Jul2025; a file of the restart command written during a run has the time
// since still to add), or nothing (29Sep2021); the next run's Integrate::init sets atimestep to
// the current step without adding that time, so the run would go on at an earlier t and every
// schedule of `time` would jump. Called as the fix reads its record (its fix command after
// read_restart): while LAMMPS's step is the file's and its time not folded to it
// (vcsph_compat.h restart_time_unfolded), take the file's time.
void FixVCSPH::restore_time(double file_time, bigint file_step)
{
  if (!restart_time_unfolded(update, file_step)) return;
  const double lost = update->atime;    // what the run would start from
  update->atime = file_time;
  update->atimestep = update->ntimestep;
  if (lost != file_time && comm->me == 0)
    utils::logmesg(
        lmp,
        fmt::format("Fix vcsph: the restart file holds step {} at t = {:.10g}; LAMMPS would "
                    "continue it at t = {:.10g} (a file written during a run, or by LAMMPS "
                    "29Sep2021), so fix vcsph sets t = {:.10g}\n",
                    file_step, file_time, lost, file_time));
}

int FixVCSPH::pack_forward_comm(int n, int *list, double *buf, int pbc_flag, int *pbc)
{
  int m = 0;
  if (comm_mode == COMM_STRESS) {
    for (int k = 0; k < n; k++)
      for (int c = 0; c < 6; c++) buf[m++] = sgr[list[k]][c];
    return m;
  }
  if (comm_mode == COMM_VWALL) {
    for (int k = 0; k < n; k++)
      for (int c = 0; c < 3; c++) buf[m++] = vwall[list[k]][c];
    return m;
  }
  if (comm_mode == COMM_VSTAR || comm_mode == COMM_VEL) {
    double **src = (comm_mode == COMM_VSTAR) ? vstar : atom->v;
    // fix deform remap v: an image across a sheared periodic boundary moves with the box
    // rate (as LAMMPS's own ghost velocities, AtomVec::pack_comm_vel)
    double dv[3] = {0.0, 0.0, 0.0};
    const int remap = pbc_flag && domain->deform_vremap;
    if (remap) {
      const double *hr = domain->h_rate;
      dv[0] = pbc[0] * hr[0] + pbc[5] * hr[5] + pbc[4] * hr[4];
      dv[1] = pbc[1] * hr[1] + pbc[3] * hr[3];
      dv[2] = pbc[2] * hr[2];
    }
    const int *mask = atom->mask;
    for (int k = 0; k < n; k++) {
      const int j = list[k];
      const int shift = remap && (mask[j] & domain->deform_groupbit);
      buf[m++] = src[j][0] + (shift ? dv[0] : 0.0);
      buf[m++] = src[j][1] + (shift ? dv[1] : 0.0);
      buf[m++] = src[j][2] + (shift ? dv[2] : 0.0);
    }
    return m;
  }
  const double *src = (comm_mode == COMM_VOL) ? vol : (comm_mode == COMM_VPHI) ? vphi : press;
  for (int k = 0; k < n; k++) buf[m++] = src[list[k]];
  return m;
}

void FixVCSPH::unpack_forward_comm(int n, int first, double *buf)
{
  const int last = first + n;
  int m = 0;
  if (comm_mode == COMM_STRESS) {
    for (int i = first; i < last; i++)
      for (int c = 0; c < 6; c++) sgr[i][c] = buf[m++];
    return;
  }
  if (comm_mode == COMM_VWALL) {
    for (int i = first; i < last; i++)
      for (int c = 0; c < 3; c++) vwall[i][c] = buf[m++];
    return;
  }
  if (comm_mode == COMM_VSTAR || comm_mode == COMM_VEL) {
    double **dst = (comm_mode == COMM_VSTAR) ? vstar : atom->v;
    for (int i = first; i < last; i++) {
      dst[i][0] = buf[m++];
      dst[i][1] = buf[m++];
      dst[i][2] = buf[m++];
    }
    return;
  }
  double *dst = (comm_mode == COMM_VOL) ? vol : (comm_mode == COMM_VPHI) ? vphi : press;
  for (int i = first; i < last; i++) dst[i] = buf[m++];
}

double FixVCSPH::memory_usage()
{
  double bytes = (double) atom->nmax * nperatom() * sizeof(double);
  bytes += (double) nmax_scratch *
          (23 + (granular && gmemory ? 6 : 0) + (surface_floor == SURFACE_RELATIVE ? 1 : 0)) *
          sizeof(double) +
      2.0 * nmax_ratio * sizeof(double);
  bytes += (double) ncache_max * (sizeof(int) + 3 * sizeof(double));
  bytes += (double) nmax_xwn * 3 * sizeof(double) + (double) maxxlist * 3 * sizeof(double);
  bytes += (double) nmax_vtens * 18 * sizeof(double);
  bytes += (double) nmax_vwall * 4 * sizeof(double);
  bytes += 2.0 * maxlocal_cache * sizeof(int);    // cache_first, cache_num
  if (kmax > 1)
    bytes +=
        (double) ncache_max * sizeof(int) + 2.0 * maxlocal_cache * sizeof(int);    // candidates
  bytes += rows->memory_usage();
  bytes += (double) active_scratch.capacity() * sizeof(int);
  return bytes;
}
