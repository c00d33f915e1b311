/* ----------------------------------------------------------------------
   VCSPH: plugin registration (fix vcsph, pair_style vcsph, compute vcsph/atom)
------------------------------------------------------------------------- */

#include "vcsph_lammpsplugin.h"

#include "compute_vcsph_atom.h"
#include "fix_vcsph.h"
#include "lammps.h"
#include "pair_vcsph.h"

using namespace LAMMPS_NS;

static Pair *pair_vcsph_creator(LAMMPS *lmp)
{
  return new PairVCSPH(lmp);
}

static Fix *fix_vcsph_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixVCSPH(lmp, argc, argv);
}

static Compute *compute_vcsph_atom_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeVCSPHAtom(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  // the wheel ships no version.h: the running LAMMPS tells its version
  plugin.version = ((LAMMPS *) lmp)->version;
  plugin.author = "VCSPH developers";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "vcsph";
  plugin.info = "Volume-controllable PCISPH pair style (kernel, density, viscosity)";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_vcsph_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "vcsph";
  plugin.info = "Volume-controllable PCISPH integrator";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_vcsph_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "vcsph/atom";
  plugin.info = "Per-particle volume, density, pressure and density error of fix vcsph";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_vcsph_atom_creator;
  (*reg)(&plugin, lmp);
}
