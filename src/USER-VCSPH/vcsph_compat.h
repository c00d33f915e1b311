/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: every LAMMPS API call that differs between the versions we build
   against (29Sep2021 and 22Jul2025+) lives here and nowhere else.
------------------------------------------------------------------------- */

#ifndef VCSPH_COMPAT_H
#define VCSPH_COMPAT_H

#include "comm.h"
#include "error.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"
#include "output.h"
#include "update.h"
#include "utils.h"

#include <string>

// LAMMPS 2Jun2022 and later have an overloaded forward_comm and utils::logical; 29Sep2021 has
// forward_comm_fix and no logical.

namespace VCSPH {

// the side of the 2Jun2022 API change that this build is for, and whether a running LAMMPS
// (its num_ver, at the same place in both class layouts) is on it
#if defined(VCSPH_LAMMPS_2021)
constexpr const char *API_BUILT = "before 2Jun2022";
inline bool api_matches(LAMMPS_NS::LAMMPS *lmp)
{ return lmp->num_ver < 20220602; }
#else
constexpr const char *API_BUILT = "2Jun2022 or later";
inline bool api_matches(LAMMPS_NS::LAMMPS *lmp)
{ return lmp->num_ver >= 20220602; }
#endif

inline void forward_comm(LAMMPS_NS::Comm *comm, LAMMPS_NS::Fix *fix, int size)
{
#if defined(VCSPH_LAMMPS_2021)
  comm->forward_comm_fix(fix, size);
#else
  comm->forward_comm(fix, size);
#endif
}

inline void reverse_comm(LAMMPS_NS::Comm *comm, LAMMPS_NS::Fix *fix, int size)
{
#if defined(VCSPH_LAMMPS_2021)
  comm->reverse_comm_fix(fix, size);
#else
  comm->reverse_comm(fix, size);
#endif
}

// the style itself or an accelerator variant of it (style/kk, as `-sf kk` names it)
inline bool is_style(const std::string &style, const char *name)
{
  const std::string s(name);
  return s == style ||
      (s.size() > style.size() && s.compare(0, style.size(), style) == 0 && s[style.size()] == '/');
}

// first fix of a given style (or a variant of it), or nullptr
inline LAMMPS_NS::Fix *find_fix_by_style(LAMMPS_NS::Modify *modify, const std::string &style)
{
  for (int i = 0; i < modify->nfix; i++)
    if (is_style(style, modify->fix[i]->style)) return modify->fix[i];
  return nullptr;
}

// yes/no keyword value; 29Sep2021 has no utils::logical, so the same rule is spelled out
// (lower case only, as 22Jul2025's utils::logical: YES is an error in both builds)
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
    if (is_style(style, modify->fix[i]->style)) n++;
  return n;
}

// true while LAMMPS still holds a restart file's step without its time folded to it, so that
// the next run would start from an earlier t (FixVCSPH::restore_time). 22Jul2025 keeps the
// time of the last dt change with its step (atimestep), and reset_timestep (with or without
// `time`) sets atimestep to the step; 29Sep2021 keeps no time (atime 0 after read_restart) and
// its reset_timestep sets no time, so there a zero time at the file's step is always the loss.
inline bool restart_time_unfolded(LAMMPS_NS::Update *update, LAMMPS_NS::bigint file_step)
{
  if (update->ntimestep != file_step) return false;
#if defined(VCSPH_LAMMPS_2021)
  return update->atime == 0.0;
#else
  return update->atimestep != update->ntimestep;
#endif
}

// a dt change: dumps of dump_modify every/time (2022 and later; none in 29Sep2021) take their
// next step from the time step again, as after fix dt/reset; one inside step n (inside = 1)
// applies from step n on, as if made at the end of step n-1 (whose step and time LAMMPS holds)
inline void reset_output_dt(LAMMPS_NS::Output *output, LAMMPS_NS::Update *update, int inside)
{
#if !defined(VCSPH_LAMMPS_2021)
  update->ntimestep -= inside;
  output->reset_dt();
  update->ntimestep += inside;
#else
  (void) output;
  (void) update;
  (void) inside;
#endif
}

}    // namespace VCSPH

#endif
