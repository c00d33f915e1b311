/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: every LAMMPS API call that differs between the versions we build
   against (29Sep2021 and 22Jul2025+) lives here and nowhere else.
------------------------------------------------------------------------- */

#ifndef VCSPH_COMPAT_H
#define VCSPH_COMPAT_H

#include "comm.h"
#include "error.h"
#include "lammps.h"
#include "modify.h"
#include "utils.h"

#include <string>

// LAMMPS 2Jun2022 and later have an overloaded forward_comm and utils::logical; 29Sep2021 has
// forward_comm_fix and no logical.

namespace VCSPH {

inline void forward_comm(LAMMPS_NS::Comm *comm, LAMMPS_NS::Fix *fix, int size)
{
#if defined(VCSPH_LAMMPS_2021)
  comm->forward_comm_fix(fix, size);
#else
  comm->forward_comm(fix, size);
#endif
}

// first fix of a given style, or nullptr
inline LAMMPS_NS::Fix *find_fix_by_style(LAMMPS_NS::Modify *modify, const std::string &style)
{
  for (int i = 0; i < modify->nfix; i++)
    if (style == modify->fix[i]->style) return modify->fix[i];
  return nullptr;
}

// yes/no keyword value; 29Sep2021 has no utils::logical, so the same rule is spelled out
inline int logical(const char *file, int line, const char *str, LAMMPS_NS::LAMMPS *lmp)
{
#if defined(VCSPH_LAMMPS_2021)
  const std::string s(str);
  if (s == "yes" || s == "on" || s == "true" || s == "1") return 1;
  if (s == "no" || s == "off" || s == "false" || s == "0") return 0;
  lmp->error->all(file, line, "Expected boolean parameter instead of '{}' in input script", s);
  return 0;
#else
  return LAMMPS_NS::utils::logical(file, line, str, false, lmp);
#endif
}

inline int count_fix_by_style(LAMMPS_NS::Modify *modify, const std::string &style)
{
  int n = 0;
  for (int i = 0; i < modify->nfix; i++)
    if (style == modify->fix[i]->style) n++;
  return n;
}

}    // namespace VCSPH

#endif
