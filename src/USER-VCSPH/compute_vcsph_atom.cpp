/* ----------------------------------------------------------------------
   VCSPH: compute vcsph/atom (see doc/compute_vcsph_atom.rst)
------------------------------------------------------------------------- */

#include "compute_vcsph_atom.h"

#include "atom.h"
#include "error.h"
#include "fix_vcsph.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

#include "vcsph_compat.h"

using namespace LAMMPS_NS;

static constexpr int NCOL = 14;    // V, rho_rest, rho, p, e, p G/varphi^2, beta, yielded, s(6)

ComputeVCSPHAtom::ComputeVCSPHAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), values(nullptr), fix(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "Illegal compute vcsph/atom command: it takes no arguments beyond the group");
  peratom_flag = 1;
  size_peratom_cols = NCOL;
}

ComputeVCSPHAtom::~ComputeVCSPHAtom()
{ memory->destroy(values); }

void ComputeVCSPHAtom::find_fix()
{
  fix = dynamic_cast<FixVCSPH *>(VCSPH::find_fix_by_style(modify, "vcsph"));
  if (!fix) error->all(FLERR, "Compute vcsph/atom requires fix vcsph");
}

void ComputeVCSPHAtom::init()
{ find_fix(); }

void ComputeVCSPHAtom::compute_peratom()
{
  find_fix();    // again: the fix may have been deleted (unfix) or redefined since init
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    memory->destroy(values);
    nmax = atom->nmax;
    memory->create(values, nmax, NCOL, "vcsph/atom:values");
    array_atom = values;
  }
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int c = 0; c < NCOL; c++) values[i][c] = 0.0;
    if (!(mask[i] & groupbit)) continue;
    const double V = fix->vol[i];
    values[i][0] = V;
    if (!(mask[i] & fix->groupbit)) continue;    // boundary: V only
    // granular state: kept whatever V reads (after a schedule's failed step V may be <= 0
    // until the next setup takes it anew; beta, the flag and the stress are intact)
    if (fix->granular && (mask[i] & fix->ggroupbit)) {
      values[i][6] = fix->beta[i];
      values[i][7] = fix->yld[i];
      for (int c = 0; c < 6; c++) values[i][8 + c] = fix->sgr[i][c];
    }
    if (V <= 0.0) continue;
    const double m = fix->mass_of(i);
    values[i][1] = m / V;
    values[i][2] = m * fix->vphi[i] / V;
    values[i][3] = fix->press[i];
    values[i][4] = fix->err[i];
    // the pressure the pressure force acts with: raw p times the neighbourhood's
    // gradient-consistency factor (1 on an exact SPH gradient)
    // G is scratch of the last force computation (pair vcsph fills it at x^n, setup included):
    // 0 before a new fix's first; between runs LAMMPS serves this array from its cache anyway
    if (fix->gfac && i < fix->nmax_scratch)
      values[i][5] = fix->press[i] * fix->gfac[i] / (fix->vphi[i] * fix->vphi[i]);
  }
}

double ComputeVCSPHAtom::memory_usage()
{ return (double) nmax * NCOL * sizeof(double); }
