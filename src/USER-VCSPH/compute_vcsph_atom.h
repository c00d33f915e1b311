/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: compute vcsph/atom. Per-particle values of fix vcsph for dumps: V,
   rest density, density, pressure, density error, effective pressure and the
   granular cohesion intensity, yielded flag and deviatoric stress (14 columns).
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(vcsph/atom,ComputeVCSPHAtom);
// clang-format on
#else

#ifndef LMP_COMPUTE_VCSPH_ATOM_H
#define LMP_COMPUTE_VCSPH_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeVCSPHAtom : public Compute {
 public:
  ComputeVCSPHAtom(class LAMMPS *, int, char **);
  ~ComputeVCSPHAtom() override;
  void init() override;
  void compute_peratom() override;
  double memory_usage() override;

 private:
  int nmax;
  double **values;
  class FixVCSPH *fix;
  void find_fix();
};

}    // namespace LAMMPS_NS

#endif
#endif
