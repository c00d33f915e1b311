/* ----------------------------------------------------------------------
   VCSPH: plugin registration (fix vcsph, pair_style vcsph, compute vcsph/atom)
------------------------------------------------------------------------- */

#include "vcsph_lammpsplugin.h"

#include "compute_vcsph_atom.h"
#include "error.h"
#include "fix_vcsph.h"
#include "lammps.h"
#include "pair_vcsph.h"
#include "vcsph_compat.h"

using namespace LAMMPS_NS;

static Pair *pair_vcsph_creator(LAMMPS *lmp)
{ return new PairVCSPH(lmp); }

static Fix *fix_vcsph_creator(LAMMPS *lmp, int argc, char **argv)
{ return new FixVCSPH(lmp, argc, argv); }

static Compute *compute_vcsph_atom_creator(LAMMPS *lmp, int argc, char **argv)
{ return new ComputeVCSPHAtom(lmp, argc, argv); }

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  auto lammps = (LAMMPS *) lmp;
  // the plugin is built for one side of the 2Jun2022 API change (vcsph_compat.h). Loading it
  // into the other side's wheel or 29Sep2021 build already fails in dlopen (symbols, libmpi);
  // a LAMMPS whose symbols do resolve, e.g. another source build, gets no styles and a
  // WARNING here (LAMMPS's own version check is off: the wheel ships no version.h, so
  // plugin.version is the running LAMMPS's). The class layout up to num_ver is the same in both
  if (!VCSPH::api_matches(lammps)) {
    lammps->error->warning(FLERR,
                           std::string("vcsphplugin.so was built for LAMMPS ") + VCSPH::API_BUILT +
                               ", not for this LAMMPS (" + lammps->version +
                               "): its styles are not loaded; rebuild it against this LAMMPS");
    return;
  }
  lammpsplugin_t plugin;
  plugin.version = lammps->version;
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
