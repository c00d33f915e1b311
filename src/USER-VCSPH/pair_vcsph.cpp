/* ----------------------------------------------------------------------
   VCSPH: pair_style vcsph (see doc/pair_vcsph.rst)
------------------------------------------------------------------------- */

#include "pair_vcsph.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_vcsph.h"
#include "force.h"
#include "lattice.h"
#include "memory.h"
#include "update.h"
#include "utils.h"

#include "vcsph_compat.h"
#include "vcsph_fluid_rows.h"
#include "vcsph_kernel.h"
#include "vcsph_lattice.h"
#include "vcsph_pair_math.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace VCSPH;

PairVCSPH::PairVCSPH(LAMMPS *lmp) : Pair(lmp), fix(nullptr), ninited(0)
{
  kernel = std::make_unique<VCSPH::Kernel>();
  single_enable = 0;
  restartinfo = 1;
  one_coeff = 1;
  // full rows of owned fluid atoms, forces on the row's atom only: f.r over the atoms would
  // miss the ghosts' share, so the viscosity's virial is summed per row (tally_row)
  no_virial_fdotr_compute = 1;
  h = 0.0;
  kernel_type = KERNEL_WENDLAND;
  visc_form = VISC_NONE;
  mu = 0.0;
  wall_noslip = 0;
}

PairVCSPH::~PairVCSPH()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
}

void PairVCSPH::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
}

/* pair_style vcsph [h] [kernel wendland|cubic] [viscosity standard|laplacian|none mu]
   [wall slip|noslip] */

void PairVCSPH::settings(int narg, char **arg)
{
  // a repeated pair_style vcsph command starts from the defaults (LAMMPS reuses the instance)
  kernel_type = KERNEL_WENDLAND;
  visc_form = VISC_NONE;
  mu = 0.0;
  wall_noslip = 0;
  int iarg = 0;
  if (narg > 0 && utils::is_double(arg[0])) {
    h = utils::numeric(FLERR, arg[0], false, lmp);
    if (!(h > 0.0))
      error->all(FLERR, "Pair style vcsph: smoothing length h must be > 0, got {}", arg[0]);
    iarg = 1;
  } else {
    if (narg > 0 && strcmp(arg[0], "kernel") != 0 && strcmp(arg[0], "viscosity") != 0 &&
        strcmp(arg[0], "wall") != 0)
      error->all(FLERR,
                 "Pair style vcsph: expected the smoothing length h (a number) or a keyword, got "
                 "{}; pass a variable's value as ${{name}} or $(v_name)",
                 arg[0]);
    // default h/l = 1.2, inside both kernels' safe band (ALGORITHM.md 1)
    if (!domain->lattice || domain->lattice->style == Lattice::NONE)
      error->all(FLERR,
                 "Pair style vcsph: no smoothing length h given and no lattice defined to take "
                 "the default h = 1.2 x spacing from; give h (distance units) or define the "
                 "lattice first");
    h = DEFAULT_H_OVER_L * VCSPH::lattice_spacing(domain->lattice, domain->dimension);
  }
  while (iarg < narg) {
    if (strcmp(arg[iarg], "kernel") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Illegal pair_style vcsph command: keyword kernel needs a value");
      if (strcmp(arg[iarg + 1], "wendland") == 0)
        kernel_type = KERNEL_WENDLAND;
      else if (strcmp(arg[iarg + 1], "cubic") == 0)
        kernel_type = KERNEL_CUBIC;
      else
        error->all(FLERR, "Pair style vcsph: unknown kernel {}; use wendland or cubic",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "viscosity") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Illegal pair_style vcsph command: keyword viscosity needs a form");
      if (strcmp(arg[iarg + 1], "none") == 0) {
        if (iarg + 2 < narg && utils::is_double(arg[iarg + 2]))
          error->all(FLERR,
                     "Pair style vcsph: viscosity none takes no mu (got {}); for a viscous "
                     "fluid use viscosity standard {} (or laplacian)",
                     arg[iarg + 2], arg[iarg + 2]);
        visc_form = VISC_NONE;
        mu = 0.0;
        iarg += 2;
        continue;
      }
      if (strcmp(arg[iarg + 1], "standard") == 0)
        visc_form = VISC_STANDARD;
      else if (strcmp(arg[iarg + 1], "laplacian") == 0)
        visc_form = VISC_LAPLACIAN;
      else
        error->all(FLERR,
                   "Pair style vcsph: unknown viscosity form {}; use standard, laplacian or none",
                   arg[iarg + 1]);
      if (iarg + 3 > narg)
        error->all(FLERR, "Pair style vcsph: viscosity {} needs the dynamic viscosity mu",
                   arg[iarg + 1]);
      mu = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(mu >= 0.0) || !std::isfinite(mu))
        error->all(FLERR, "Pair style vcsph: viscosity mu must be >= 0 and finite, got {}",
                   arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "wall") == 0) {
      if (iarg + 2 > narg)
        error->all(FLERR, "Illegal pair_style vcsph command: keyword wall needs slip or noslip");
      if (strcmp(arg[iarg + 1], "slip") == 0)
        wall_noslip = 0;
      else if (strcmp(arg[iarg + 1], "noslip") == 0)
        wall_noslip = 1;
      else
        error->all(FLERR, "Pair style vcsph: unknown wall condition {}; use slip or noslip",
                   arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR,
                 "Unknown pair_style vcsph keyword: {} (the keywords: kernel viscosity wall)",
                 arg[iarg]);
  }
  // fix vcsph's reverse comm of the wall noslip sums, also under newton off (Comm::init sizes
  // reverse buffers by the pair's comm_reverse_off then, not by the fixes'; pair_style hybrid
  // takes it from its sub-styles after their settings); read_restart_settings sets it too
  comm_reverse_off = wall_noslip ? 4 : 0;
  if (wall_noslip && visc_form == VISC_NONE && comm->me == 0)
    error->warning(FLERR,
                   "Pair style vcsph: wall noslip acts through the viscosity, which is off: the "
                   "walls stay free-slip until a viscosity form and mu are given");
}

/* pair_coeff * * : every type pair interacts through the one kernel (one_coeff: LAMMPS
   refuses other type ranges before this is called) */

void PairVCSPH::coeff(int narg, char **)
{
  if (narg != 2)
    error->all(FLERR, "Pair style vcsph: pair_coeff takes only the two type ranges * *");
  if (!allocated) allocate();
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) setflag[i][j] = 1;
}

void PairVCSPH::init_style()
{
  const int nfix = count_fix_by_style(modify, "vcsph");
  // also outside a run (write_data, write_restart, balance: whichflag 0). After read_restart
  // those move or sort the atoms, and LAMMPS then drops the per-atom state it holds for a fix
  // not yet defined again (measured: the volumes were gone at the later fix command, on 1 and 2
  // ranks), so stopping here keeps them
  if (nfix == 0)
    error->all(
        FLERR,
        "Pair style vcsph requires fix vcsph (it owns the particle volumes and integrates){}",
        update->whichflag == 0
            ? "; define it before commands that initialise the force field outside a run "
              "(delete_atoms overlap, write_data, write_restart, balance; after read_restart "
              "these would lose the volumes LAMMPS keeps for the fix)"
            : "");
  fix = dynamic_cast<FixVCSPH *>(find_fix_by_style(modify, "vcsph"));
  kernel->setup(kernel_type, domain->dimension, h);
  ninited = atom->ntypes + 1;
  inited.assign((size_t) ninited * ninited, 0);
  // no LAMMPS neighbour list: fix vcsph builds the rows of the fluid atoms (vcsph_fluid_rows.h)
}

double PairVCSPH::init_one(int i, int j)
{
  if (std::max(i, j) < ninited) inited[type_pair(i, j)] = 1;    // after init_style
  return 2.0 * h;
}

/* ----------------------------------------------------------------------
   density at x^n (ALGORITHM.md 3, step 1 of 7), ghosts get varphi,
   then viscosity (ALGORITHM.md 5)
------------------------------------------------------------------------- */

void PairVCSPH::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  // `run ... pre no` skips init: after unfix or a redefined fix vcsph the fix of init_style is
  // gone, or the new one was never set up (a pointer compare only, once per force computation)
  Fix *now = VCSPH::find_fix_by_style(modify, "vcsph");
  if (!now || now != fix || fix->pair != this)
    error->all(FLERR,
               "Pair style vcsph: {} since the last setup; run with `pre yes` (the default) "
               "after unfix, a new fix vcsph or a new pair style",
               now ? "fix vcsph or the pair style was redefined" : "fix vcsph was deleted");
  fix->begin_step();
  // x^n: with walls that other fixes move, a copy with those walls taken back (positions_n)
  double **xn = fix->positions_n();
  fix->density(fix->fluid_rows(), xn, fix->vphi, fix->gfac);
  fix->comm_varphi();

  // fix adapt may change mu between steps (under pair hybrid only the hybrid's reinit runs,
  // not ours), so the form to compute is decided here, each step
  if (!(mu >= 0.0) || !std::isfinite(mu))
    error->all(FLERR,
               "Pair style vcsph: fix adapt set the viscosity mu to {}; it must be >= 0 and finite",
               mu);
  const int visc_type = (mu > 0.0) ? visc_form : VISC_NONE;
  double **f = atom->f;
  if (visc_type != VISC_NONE) fix->comm_velocity();
  // fluid pairs see x itself; wall pairs (noslip) the walls where the density pass had them,
  // at x^n: walls another fix moves are at x^(n+1) by now (FixVCSPH::positions_n)
  const int noslip = visc_type != VISC_NONE && wall_noslip;
  double **x = noslip ? xn : atom->x;
  if (noslip) fix->wall_velocities(x);
  // the SPH virial is all or nothing: with the fix's (fix_modify virial yes, default no)
  const int vir = vflag_either && fix->thermo_virial;
  if (visc_type == VISC_STANDARD) {
    if (noslip)
      vir ? viscosity_standard<1, 1>(x, f) : viscosity_standard<0, 1>(x, f);
    else
      vir ? viscosity_standard<1, 0>(x, f) : viscosity_standard<0, 0>(x, f);
  } else if (visc_type == VISC_LAPLACIAN) {
    if (noslip)
      vir ? viscosity_laplacian<1, 1>(x, f) : viscosity_laplacian<0, 1>(x, f);
    else
      vir ? viscosity_laplacian<1, 0>(x, f) : viscosity_laplacian<0, 0>(x, f);
  }

  // LAMMPS's SPH computes and dumps read atom->rho when it exists
  if (atom->rho) {
    const int nlocal = atom->nlocal;
    for (int i = 0; i < nlocal; i++)
      if (atom->mask[i] & fix->groupbit)
        atom->rho[i] = fix->mass_of(i) * fix->vphi[i] / fix->vol[i];
  }
}

// over the pairs of the fix's gradient cache (gradW_ij at x^n, filled by the density pass);
// VFLAG: tally the virial, half of each pair in each of its two rows (a wall pair, which has
// one row, whole in it); NOSLIP: boundary neighbours too (wall noslip), with V_b and their v
template <int VFLAG, int NOSLIP> void PairVCSPH::viscosity_standard(double **x, double **f)
{
  double **v = atom->v;
  double **vwall = fix->vwall;    // wall noslip: the boundary atoms' velocities
  const int *mask = atom->mask;
  const int fbit = fix->groupbit;
  const double *vol = fix->vol;
  const int *cj = fix->cache_j;
  const double *cg = fix->cache_g;
  const int dim = domain->dimension;
  const double pref = 2.0 * (dim + 2) * mu;
  const double hsq = h * h;
  const VCSPH::FluidRows &list = fix->fluid_rows();
  const int inum = list.inum;
  for (int ii = 0; ii < inum; ii++) {
    const int i = list.ilist[ii];    // a fluid atom (the rows are the fluid's)
    double fx = 0.0, fy = 0.0, fz = 0.0, vir[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const int first = fix->cache_first[i], last = first + fix->cache_num[i];
    for (int c = first; c < last; c++) {
      const int j = cj[c];
      const int wall = !(mask[j] & fbit);
      if (!NOSLIP && wall) continue;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
      const double dz = (dim == 3) ? x[i][2] - x[j][2] : 0.0;
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double *vj = (NOSLIP && wall) ? vwall[j] : v[j];
      const double vdotx = (v[i][0] - vj[0]) * dx + (v[i][1] - vj[1]) * dy +
          ((dim == 3) ? (v[i][2] - vj[2]) * dz : 0.0);
      const double s = pref * vol[i] * vol[j] * visc_standard_scalar(vdotx, rsq, hsq);
      fx += s * cg[3 * c];
      fy += s * cg[3 * c + 1];
      fz += s * cg[3 * c + 2];
      if (VFLAG) {
        const double w = (NOSLIP && wall) ? 2.0 : 1.0;
        add_virial(vir, dx, dy, dz, w * s * cg[3 * c], w * s * cg[3 * c + 1],
                   w * s * cg[3 * c + 2]);
      }
    }
    f[i][0] += fx;
    f[i][1] += fy;
    if (dim == 3) f[i][2] += fz;
    if (VFLAG) tally_row(i, vir);
  }
}

// NOSLIP: a wall neighbour b enters as a fluid one would with phi_b = 1/V_b (its volume)
template <int VFLAG, int NOSLIP> void PairVCSPH::viscosity_laplacian(double **x, double **f)
{
  double **v = atom->v;
  double **vwall = fix->vwall;
  const int *mask = atom->mask;
  const int fbit = fix->groupbit;
  const double *vol = fix->vol;
  const double *vphi = fix->vphi;
  const int dim = domain->dimension;
  const VCSPH::FluidRows &list = fix->fluid_rows();
  const int inum = list.inum;
  for (int ii = 0; ii < inum; ii++) {
    const int i = list.ilist[ii];    // a fluid atom (the rows are the fluid's)
    const int *jlist = list.firstneigh[i];
    const int jnum = list.numneigh[i];
    const double phi_i = vphi[i] / vol[i];
    double fx = 0.0, fy = 0.0, fz = 0.0, vir[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj];
      const int wall = !(mask[j] & fbit);
      if (!NOSLIP && wall) continue;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1];
      const double dz = (dim == 3) ? x[i][2] - x[j][2] : 0.0;
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= kernel->support_sq) continue;
      const double phi_j = (NOSLIP && wall) ? 1.0 / vol[j] : vphi[j] / vol[j];
      const double s = mu * visc_laplacian_scalar(kernel->lapW(sqrt(rsq)), phi_i, phi_j);
      const double *vj = (NOSLIP && wall) ? vwall[j] : v[j];
      fx += s * (vj[0] - v[i][0]);
      fy += s * (vj[1] - v[i][1]);
      fz += s * (vj[2] - v[i][2]);
      if (VFLAG) {
        const double w = (NOSLIP && wall) ? 2.0 : 1.0;
        add_virial_newtonian(vir, dx, dy, dz, w * s * (vj[0] - v[i][0]), w * s * (vj[1] - v[i][1]),
                             dim == 3 ? w * s * (vj[2] - v[i][2]) : 0.0);
      }
    }
    f[i][0] += fx;
    f[i][1] += fy;
    if (dim == 3) f[i][2] += fz;
    if (VFLAG) tally_row(i, vir);
  }
}

// a row's virial into the global and per-atom sums (as ev_tally_xyz_full, once per row)
void PairVCSPH::tally_row(int i, const double *vir)
{
  if (vflag_global)
    for (int k = 0; k < 6; k++) virial[k] += vir[k];
  if (vflag_atom)
    for (int k = 0; k < 6; k++) vatom[i][k] += vir[k];
}

void PairVCSPH::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fwrite(&setflag[i][j], sizeof(int), 1, fp);
}

void PairVCSPH::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
    }
}

void PairVCSPH::write_restart_settings(FILE *fp)
{
  fwrite(&h, sizeof(double), 1, fp);
  fwrite(&kernel_type, sizeof(int), 1, fp);
  // wall noslip rides in bit 8 of the form, so that files without it read as slip
  const int form = visc_form | (wall_noslip ? WALL_NOSLIP_BIT : 0);
  fwrite(&form, sizeof(int), 1, fp);
  fwrite(&mu, sizeof(double), 1, fp);
}

void PairVCSPH::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &h, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &kernel_type, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &visc_form, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &mu, sizeof(double), 1, fp, nullptr, error);
  }
  MPI_Bcast(&h, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&kernel_type, 1, MPI_INT, 0, world);
  MPI_Bcast(&visc_form, 1, MPI_INT, 0, world);
  MPI_Bcast(&mu, 1, MPI_DOUBLE, 0, world);
  wall_noslip = (visc_form & WALL_NOSLIP_BIT) ? 1 : 0;
  visc_form &= ~WALL_NOSLIP_BIT;
  if (kernel_type != VCSPH::KERNEL_CUBIC && kernel_type != VCSPH::KERNEL_WENDLAND)
    error->all(FLERR,
               "Pair style vcsph: the restart file holds kernel {}, which this plugin does not "
               "know (written by a newer VCSPH?): read it with that version",
               kernel_type);
  if (visc_form != VISC_NONE && visc_form != VISC_STANDARD && visc_form != VISC_LAPLACIAN)
    error->all(FLERR,
               "Pair style vcsph: the restart file holds viscosity form {}, which this plugin "
               "does not know (written by a newer VCSPH?): read it with that version",
               visc_form);
  comm_reverse_off = wall_noslip ? 4 : 0;
}

// fix adapt may change mu (checked in compute, each step), not h: the neighbour rows, the kernel
// and the delta table of fix vcsph are built for one h; a nullptr makes fix adapt stop with its
// "param not supported" error, after the warning says why
void *PairVCSPH::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "mu") == 0) {
    if (visc_form != VISC_NONE) return (void *) &mu;
    if (comm->me == 0)
      error->warning(
          FLERR,
          "Pair style vcsph: mu can change only with a viscosity form; give pair_style "
          "vcsph ... viscosity standard (or laplacian) and a starting mu, which may be 0");
    return nullptr;
  }
  if (strcmp(str, "h") == 0 && comm->me == 0)
    error->warning(
        FLERR,
        "Pair style vcsph: h cannot change during a run (the neighbour rows, kernel and "
        "delta table are built for it); give a new pair_style vcsph between runs instead");
  return nullptr;
}
