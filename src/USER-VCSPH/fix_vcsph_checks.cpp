/* ----------------------------------------------------------------------
   VCSPH: fix vcsph, its checks (see doc/fix_vcsph.rst). The checks of the
   inputs at init and setup, and the diagnostics of the start and the steps
   that name a cause (WARNING) or stop with the step and atom (ERROR). The
   state and the solver (ALGORITHM.md 2-9) are in fix_vcsph.cpp.
------------------------------------------------------------------------- */

#include "fix_vcsph.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "info.h"
#include "modify.h"
#include "neighbor.h"
#include "pair_vcsph.h"
#include "update.h"
#include "utils.h"

#include "vcsph_compat.h"
#include "vcsph_delta_table.h"
#include "vcsph_fluid_rows.h"
#include "vcsph_kernel.h"
#include "vcsph_pcisph.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace VCSPH;

// the lowest ID among the owned fluid atoms i with pred(i), on all ranks (collective)
tagint FixVCSPH::lowest_fluid_tag(const std::function<bool(int)> &pred) const
{
  tagint mine = NO_ATOM;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & groupbit) && pred(i)) mine = MIN(mine, atom->tag[i]);
  return lowest_tag(mine);
}

// neigh_modify exclude (like special_bonds) acts on LAMMPS lists only: say so when it names
// pairs that the SPH sums hold (fluid-fluid, fluid-boundary)
void FixVCSPH::check_exclusions()
{
  // the counts, not neighbor->exclude: Neighbor::init sets that after the fixes' init
  if (neighbor->nex_type + neighbor->nex_group + neighbor->nex_mol == 0) return;
  const int ntypes = atom->ntypes;
  const int *mask = atom->mask, *type = atom->type;
  std::vector<int> has(2 * (ntypes + 1), 0),
      all(2 * (ntypes + 1));    // [fluid | boundary] per type
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & groupbit) has[type[i]] = 1;
    if (mask[i] & bgroupbit) has[ntypes + 1 + type[i]] = 1;
  }
  MPI_Allreduce(has.data(), all.data(), 2 * (ntypes + 1), MPI_INT, MPI_MAX, world);
  auto sph = [&](int t) {
    return all[t] || all[ntypes + 1 + t];
  };
  int bad = 0;
  for (int k = 0; k < neighbor->nex_type; k++) {
    const int a = neighbor->ex1_type[k], b = neighbor->ex2_type[k];
    if ((all[a] && sph(b)) || (all[b] && sph(a))) bad = 1;
  }
  const int sphbit = groupbit | bgroupbit;
  for (int k = 0; k < neighbor->nex_group; k++) {
    // group bits from the group indices (Neighbor::init sets ex1_bit, ex2_bit later)
    const int b1 = group->bitmask[neighbor->ex1_group[k]],
              b2 = group->bitmask[neighbor->ex2_group[k]];
    int f1 = 0, f2 = 0, s1 = 0, s2 = 0;
    for (int i = 0; i < atom->nlocal; i++) {
      if ((mask[i] & b1) && (mask[i] & groupbit)) f1 = 1;
      if ((mask[i] & b2) && (mask[i] & groupbit)) f2 = 1;
      if ((mask[i] & b1) && (mask[i] & sphbit)) s1 = 1;
      if ((mask[i] & b2) && (mask[i] & sphbit)) s2 = 1;
    }
    int mine[4] = {f1, f2, s1, s2}, g[4];
    MPI_Allreduce(mine, g, 4, MPI_INT, MPI_MAX, world);
    if ((g[0] && g[3]) || (g[1] && g[2])) bad = 1;
  }
  for (int k = 0; k < neighbor->nex_mol; k++) {
    int f = 0, g = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((mask[i] & group->bitmask[neighbor->ex_mol_group[k]]) && (mask[i] & groupbit)) f = 1;
    MPI_Allreduce(&f, &g, 1, MPI_INT, MPI_MAX, world);
    if (g) bad = 1;
  }
  if (bad && comm->me == 0)
    error->warning(
        FLERR,
        "Fix vcsph: neigh_modify exclude names pairs of fluid and fluid or boundary "
        "atoms; it does not apply to the SPH sums, whose neighbour rows fix vcsph builds "
        "itself, only to the lists of other styles");
}

// the rows pair every fluid atom with every fluid and boundary atom, whatever a pair_style
// hybrid map says: a type pair of such atoms that the map gives to no vcsph (pair_coeff 1 2
// none, or only to another sub-style) would be summed all the same; collective
void FixVCSPH::check_hybrid_map()
{
  if (force->pair == pair) return;
  const int nt = atom->ntypes;
  std::vector<int> mine(2 * (nt + 1), 0), any(2 * (nt + 1), 0);
  for (int i = 0; i < atom->nlocal; i++) {
    if (atom->mask[i] & groupbit) mine[atom->type[i]] = 1;
    if (atom->mask[i] & (groupbit | bgroupbit)) mine[nt + 1 + atom->type[i]] = 1;
  }
  MPI_Allreduce(mine.data(), any.data(), 2 * (nt + 1), MPI_INT, MPI_MAX, world);
  for (int it = 1; it <= nt; it++)
    for (int jt = 1; jt <= nt; jt++)
      if (any[it] && any[nt + 1 + jt] && !pair->assigned(it, jt))
        error->all(FLERR,
                   "Fix vcsph: pair_style hybrid does not give type pair {} {} to vcsph, but its "
                   "atoms are fluid and fluid or boundary atoms, which the SPH sums pair "
                   "whatever the hybrid map says; give vcsph every such pair (pair_coeff * * "
                   "vcsph; pair_style hybrid/overlay adds other styles on top)",
                   MIN(it, jt), MAX(it, jt));
}

// init: the styles, units, atom style, integrator, time step and skin that the solver needs
void FixVCSPH::check_run_setup()
{
  // in a KOKKOS run these styles (not kokkosable) run on the host: ModifyKokkos and VerletKokkos
  // sync the atoms to the host around their calls. With host backends (one memory) the run is
  // the plain one to the bit (tests/test_installed_lammps.py). On a GPU the forward comm of x
  // inside final_integrate (output_follows) and the ghosts the pair reads go through device
  // comm, where code reading finds hazards (29Sep2021: a host-to-device copy under auto_sync
  // racing a posted receive; newer: received ghosts not flagged modified) and no GPU was at
  // hand: an ERROR there
  if (lmp->kokkos)
    for (const char *api : {"cuda", "hip", "sycl"})
      if (Info::has_accelerator_feature("KOKKOS", "api", api))
        error->all(FLERR,
                   "Fix vcsph has no Kokkos variant yet, and this LAMMPS's KOKKOS runs on a GPU "
                   "({}), where the host styles were never tested: run without -k on, or with a "
                   "KOKKOS build for the host (OpenMP, Serial)",
                   api);
  if (count_fix_by_style(modify, "vcsph") > 1)
    error->all(FLERR, "Only one fix vcsph may be defined: unfix the other before a run");
  pair = dynamic_cast<PairVCSPH *>(force->pair_match("vcsph", 1));
  if (!pair && force->pair_match("vcsph", 1, 2))
    error->all(FLERR,
               "Fix vcsph: pair_style hybrid holds more than one vcsph sub-style; the fix "
               "takes the kernel and h of one: keep one vcsph sub-style");
  if (!pair) error->all(FLERR, "Fix vcsph requires pair_style vcsph (it defines the kernel and h)");
  // hybrid/scaled would scale only the pair's viscosity: the pressure force is this fix's, and
  // a scaled incompressibility has no meaning (LAMMPS review: scale 0 ran the full solve)
  if (utils::strmatch(force->pair_style, "^hybrid/scaled"))
    error->all(FLERR,
               "Fix vcsph does not support pair_style hybrid/scaled (its factor would scale the "
               "viscosity but not the pressure force, which this fix adds); use hybrid/overlay");
  // wall noslip's Shepard sums come back by reverse comm (pair vcsph's comm_reverse_off covers
  // newton off, where LAMMPS sizes no reverse buffers for fixes)
  comm_reverse = pair->wall_noslip ? 4 : 0;
  if (pair->wall_noslip && domain->deform_vremap)
    error->all(FLERR,
               "Pair style vcsph wall noslip does not support fix deform remap v: the wall "
               "velocities across a sheared periodic boundary would miss the box's velocity; use "
               "wall slip (or remap x, with the walls outside the deform group)");
  if (pair->wall_noslip && pair->mu > 0.0 && bgroup_id.empty() && comm->me == 0)
    error->warning(FLERR,
                   "Pair style vcsph wall noslip: fix vcsph has no boundary group, so there are no "
                   "walls to hold the fluid (give fix vcsph ... boundary GROUP)");
  // the pair's compute starts each step (volumes, density at x^n): skipping it left the delta
  // table unbuilt (a crash at setup) or the state stale
  if (!force->pair->compute_flag || !pair->compute_flag)
    error->all(FLERR,
               "Fix vcsph: pair vcsph must be computed every step (it begins each step of the "
               "solver); remove pair_modify compute no{}",
               force->pair != pair ? " (or its pair vcsph form)" : "");
  // the solver takes a = f/m and pressure = force/area: units where LAMMPS converts neither
  if (force->ftm2v != 1.0 || force->nktv2p != 1.0)
    error->all(FLERR,
               "Fix vcsph: units {} convert force/mass to acceleration or force/area to "
               "pressure, which the solver does not; use units si, cgs, lj, micro or nano",
               update->unit_style);
  // messages, reach checks and the restart of positions name atoms by their IDs
  if (!atom->tag_enable) error->all(FLERR, "Fix vcsph needs atom IDs: remove atom_modify id no");
  if (!atom->rmass_flag && !atom->mass)
    error->all(FLERR,
               "Fix vcsph needs particle masses: use an atom style with per-type or per-atom mass");
  if (atom->ellipsoid_flag || atom->line_flag || atom->tri_flag || atom->body_flag)
    error->all(
        FLERR,
        "Fix vcsph: atom style {} gives particles an orientation (ellipsoid, line, tri or "
        "body) that SPH particles do not have and fix vcsph would not integrate; use atom_style "
        "atomic, sph or sphere",
        atom->atom_style);
  if (dim != domain->dimension)
    error->all(FLERR,
               "Fix vcsph: the dimension changed since the fix was defined; define the fix "
               "again (unfix, fix) after the dimension command");
  warned_rate = warned_band_lo = warned_band_hi = 0;
  if (group->dynamic[igroup])
    error->all(FLERR,
               "Fix vcsph: fluid group {} is dynamic; fix vcsph needs a static fluid group (its "
               "per-atom volumes follow a fixed set of atoms)",
               group->names[igroup]);
  if (utils::strmatch(update->integrate_style, "^verlet/split"))
    error->all(
        FLERR,
        "Fix vcsph does not support run_style verlet/split (it skips the post-neighbor "
        "step, where fix vcsph builds its neighbour rows and records the positions its reach "
        "checks measure from); use run_style verlet");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR,
               "Fix vcsph does not support run_style respa (one force evaluation per step "
               "feeds its PCISPH loop); use run_style verlet");
  if (update->whichflag == 2)
    error->all(
        FLERR,
        "Fix vcsph does not support minimize: incompressibility is a constraint that its "
        "PCISPH time integration enforces, with no energy to minimize; to settle a scene, run it "
        "(e.g. with fix viscous)");
  if (!adaptive && !usable_dt(update->dt))
    error->all(FLERR,
               "Fix vcsph: the time step must be > 0 with 1/dt^2 finite (the pressure update "
               "divides by dt^2), got timestep {}",
               update->dt);
  // adapt: a timestep command between runs sets the step the ramp grows from; one that is not
  // usable (0, negative) cannot, so the next step takes the estimate as the fix's first did
  if (adaptive && !usable_dt(update->dt)) dt_chosen = 0;
  if (!(neighbor->skin > 0.0))
    error->all(FLERR,
               "Fix vcsph needs a neighbor skin > 0: its predictions x* = x + dt v* move atoms "
               "within a step (neighbor {} bin is a good choice)",
               spacing > 0.0 ? spacing : pair->h);
}

// init: every fluid atom has a mass and (2D) no z velocity, none is a boundary atom, the group
// is not empty; returns the fluid's volume range and its count of atoms without a volume
void FixVCSPH::check_fluid_atoms(double &vmin, double &vmax, bigint &nnovol)
{
  give_joined_volumes();
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  bigint nover = 0, nfluid = 0;
  nnovol = 0;
  vmin = std::numeric_limits<double>::max(), vmax = 0.0;
  tagint badmass = NO_ATOM, badvz = NO_ATOM;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    nfluid++;
    if (mask[i] & bgroupbit) nover++;
    // no volume at all; a schedule's failed step may leave V <= 0, which setup resets from V_ref
    if (!(vol[i] > 0.0) && !(vref[i] > 0.0)) nnovol++;
    vmin = MIN(vmin, vol[i]);
    vmax = MAX(vmax, vol[i]);
    const double m = mass_of(i);
    if (!(m > 0.0) || !std::isfinite(m) || !std::isfinite(1.0 / m))
      badmass = MIN(badmass, atom->tag[i]);
    if (dim == 2 && atom->v[i][2] != 0.0) badvz = MIN(badvz, atom->tag[i]);
  }
  badmass = lowest_tag(badmass);
  if (badmass != NO_ATOM)
    error->all(FLERR,
               "Fix vcsph: fluid atom {} has a mass that is not positive and finite; SPH "
               "particles need one (mass or set ... mass)",
               badmass);
  badvz = lowest_tag(badvz);
  if (badvz != NO_ATOM)
    error->all(FLERR,
               "Fix vcsph: 2D run, but fluid atom {} has a z velocity; a 2D fluid moves in x and "
               "y only: set vz 0 (set group ... vz 0.0)",
               badvz);
  bigint all;
  MPI_Allreduce(&nover, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (all)
    error->all(FLERR,
               "Fix vcsph: {} atoms are in both the fluid group {} and the boundary group {}; "
               "the groups must not overlap",
               all, group->names[igroup], bgroup_id);
  MPI_Allreduce(&nfluid, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (all == 0)
    error->all(FLERR,
               "Fix vcsph: fluid group {} has no atoms; create the fluid atoms before the run, "
               "or give the fix the group that holds them",
               group->names[igroup]);
}

// init: the other fixes that integrate, constrain or re-time fluid or boundary atoms
void FixVCSPH::check_other_fixes()
{
  // other fixes: none may integrate fluid atoms or forbid adapt's dt changes; one that
  // integrates boundary atoms moves those walls (in its initial_integrate: they are at x^(n+1)
  // during the step, positions_n takes them back for the x^n pass; V_b stay the setup's)
  wall_movers = 0;
  warned_reach = warned_missed = 0;
  int zeroed = 0;    // groups whose forces fix setforce replaces (prescribed motion)
  for (int k = 0; k < modify->nfix; k++)
    if (utils::strmatch(modify->fix[k]->style, "^setforce")) zeroed |= modify->fix[k]->groupbit;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *other = modify->fix[k];
    if (other == this) continue;
    // these stop the run at the first dt change (their reset_dt): say why now
    if (adaptive &&
        (utils::strmatch(other->style, "^move$") || utils::strmatch(other->style, "^meso/move$") ||
         utils::strmatch(other->style, "^pour$") || utils::strmatch(other->style, "^plumed$")))
      error->all(FLERR,
                 "Fix vcsph: keyword adapt changes the time step, which fix {} ({}) does not "
                 "allow; drop adapt{}",
                 other->id, other->style,
                 utils::strmatch(other->style, "move$")
                     ? ", or for walls at constant velocity use velocity + fix nve + fix "
                       "setforce 0 0 0 instead of fix move"
                     : (utils::strmatch(other->style, "^pour$")
                            ? ", or insert the atoms with fix deposit, which adapt follows"
                            : ""));
    // these call the pair's compute outside the time step to measure energies; there it begins
    // a step of the solver (schedules, adapt's dt, the density at x^n), and the SPH has no energy
    // (utils::strmatch has no alternation: one pattern each)
    for (const char *e : {"^gcmc", "^widom", "^atom/swap", "^mol/swap", "^charge/regulation",
                          "^sgcmc", "^numdiff", "^polarize"})
      if (utils::strmatch(other->style, e))
        error->all(
            FLERR,
            "Fix vcsph: fix {} ({}) evaluates pair energies by calling the pair style outside the "
            "time step, which pair vcsph (the start of each solver step, no energy) does not "
            "support; remove it",
            other->id, other->style);
    if (adaptive && utils::strmatch(other->style, "^dt/reset"))
      error->all(FLERR,
                 "Fix vcsph: keyword adapt sets the time step, and so does fix {} ({}); use one "
                 "of them",
                 other->id, other->style);
    // fix deform takes the box along its path by step count with the run's first dt: under a
    // changing dt its rates (and remap v's box velocity) no longer match the elapsed time
    if (adaptive && utils::strmatch(other->style, "^deform"))
      error->all(
          FLERR,
          "Fix vcsph: keyword adapt changes the time step, but fix {} ({}) moves the box "
          "by step count with the time step of the run's start, so its rates would not match the "
          "time; drop adapt (a fixed timestep) for a deforming box",
          other->id, other->style);
    // remap x (fix deform's default) carries the walls of its group with the box, but wall
    // noslip gives walls that no integrating fix moves v_w = 0 (remap none keeps them at rest,
    // and which of the two a fix deform does its header alone tells: so a warning; remap v
    // with noslip stopped in check_run_setup)
    if (pair->wall_noslip && bgroupbit && utils::strmatch(other->style, "^deform")) {
      bigint nb = 0, all = 0;
      for (int i = 0; i < atom->nlocal; i++)
        if ((atom->mask[i] & bgroupbit) && (atom->mask[i] & other->groupbit)) nb++;
      MPI_Allreduce(&nb, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
      if (all && comm->me == 0)
        error->warning(FLERR,
                       "Pair style vcsph wall noslip: fix {} ({}) holds {} boundary atoms; if it "
                       "remaps them with the box (remap x, its default), wall noslip still takes "
                       "their velocity as zero: keep the walls out of its group, or use wall slip",
                       other->id, other->style, all);
    }
    // these replace or project the force that other fixes left (post_force), but fix vcsph
    // adds the pressure force in its own final_integrate, after them: on fluid atoms they
    // would constrain all but the pressure force, that is nothing that a user meant
    for (const char *c : {"^setforce", "^lineforce", "^planeforce", "^aveforce", "^freeze"})
      if (utils::strmatch(other->style, c)) {
        const bigint allfl = fluid_atoms_in(other->groupbit);
        if (allfl)
          error->all(FLERR,
                     "Fix vcsph: fix {} ({}) acts on {} atoms of the fluid group {}, but fix "
                     "vcsph adds the pressure force after it, so the constraint would not hold; "
                     "apply it to boundary atoms only (to hold fluid atoms in place, put them in "
                     "the boundary group; the check counts the fix's group, not its region "
                     "keyword: define it on a group of boundary atoms)",
                     other->id, other->style, allfl, group->names[igroup]);
      }
    if (!other->time_integrate) continue;
    bigint mine[3] = {0, 0, 0}, both[3];
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(atom->mask[i] & other->groupbit)) continue;
      if (atom->mask[i] & groupbit) mine[0]++;
      if (atom->mask[i] & bgroupbit) mine[1]++;
      if ((atom->mask[i] & bgroupbit) && !(atom->mask[i] & zeroed)) mine[2]++;
    }
    MPI_Allreduce(mine, both, 3, MPI_LMP_BIGINT, MPI_SUM, world);
    if (both[0])
      error->all(FLERR,
                 "Fix vcsph: fix {} ({}) also integrates {} atoms of the fluid group {}; fix vcsph "
                 "is their time integrator: apply the other fix to a group without fluid atoms",
                 other->id, other->style, both[0], group->names[igroup]);
    if (both[1]) wall_movers |= other->groupbit;
    // boundary atoms that move by their forces (fix rigid, fix nve alone): this build gives
    // frozen boundaries (ALGORITHM.md 6) no reaction, so they would not feel the fluid at all.
    // Any fix setforce on them counts as prescribing (it does not expose its components)
    const int prescribed = utils::strmatch(other->style, "^move$") ||
        utils::strmatch(other->style, "^meso/move$") ||
        utils::strmatch(other->style, "^nve/noforce$");
    if (both[2] && !prescribed && comm->me == 0)
      error->warning(
          FLERR,
          "Fix vcsph: fix {} ({}) moves {} boundary atoms by the forces on them, but the "
          "fluid's pressure acts on the fluid only (no reaction force on boundary particles), so "
          "they will not feel the fluid; prescribe their motion (fix move, or velocity + fix nve "
          "+ fix setforce 0 0 0) or leave them frozen",
          other->id, other->style, both[2]);
  }
}

// atoms in neither the fluid nor the boundary group take no part in the SPH: the fluid passes
// through them. Of a fluid type (created after the group commands, e.g. create_atoms between
// runs without a new `group`): said once per run; of other types (an obstacle left out of the
// boundary group): once per fix, since a deck may mean them to interact only by other pair styles
void FixVCSPH::check_orphans()
{
  const int ntypes = atom->ntypes, nlocal = atom->nlocal;
  const int *mask = atom->mask, *type = atom->type;
  std::vector<int> mine(ntypes + 1, 0), fluid(ntypes + 1, 0);
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) mine[type[i]] = 1;
  MPI_Allreduce(mine.data(), fluid.data(), ntypes + 1, MPI_INT, MPI_MAX, world);
  bigint n[2] = {0, 0}, all[2];    // of a fluid type, of another type
  tagint first[2] = {NO_ATOM, NO_ATOM};
  for (int i = 0; i < nlocal; i++)
    if (!(mask[i] & (groupbit | bgroupbit))) {
      const int k = fluid[type[i]] ? 0 : 1;
      n[k]++, first[k] = MIN(first[k], atom->tag[i]);
    }
  MPI_Allreduce(n, all, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  const tagint who[2] = {all[0] ? lowest_tag(first[0]) : NO_ATOM,
                         (all[1] && !warned_others) ? lowest_tag(first[1]) : NO_ATOM};
  if (all[1]) warned_others = 1;
  if (comm->me) return;
  if (all[0])
    error->warning(
        FLERR,
        "Fix vcsph: {} atoms (the first: atom {}) have a type of the fluid group {} but are in "
        "neither it nor the boundary group, so they take no part in the SPH; atoms created after "
        "the group commands join a group only by another group command",
        all[0], who[0], group->names[igroup]);
  if (who[1] != NO_ATOM)
    error->warning(FLERR,
                   "Fix vcsph: {} atoms (the first: atom {}) are in neither the fluid group {} "
                   "nor {}, so the fluid passes through them: put walls and obstacles in the "
                   "boundary group (keyword boundary)",
                   all[1], who[1], group->names[igroup],
                   bgroupbit ? fmt::format("the boundary group {}", bgroup_id)
                             : std::string("a boundary group (none is given)"));
}

// once per fix, at its first setup: inputs that would otherwise change nothing without a word
void FixVCSPH::check_inputs_once()
{
  if (warned_inputs) return;
  warned_inputs = 1;
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  // a volume schedule whose group holds no fluid atom (a misspelt or empty group)
  const int ns = (int) schedules.size();
  // (entries ns + 1 .. 2 ns: the atoms whose volume schedule k sets, the later keyword winning)
  std::vector<bigint> mine(2 * ns + 1, 0), all(2 * ns + 1, 0);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    mine[ns]++;
    int last = -1;
    // (a dynamic later group overrides only while an atom is in it: not counted; review)
    for (int k = 0; k < ns; k++)
      if (mask[i] & schedules[k].groupbit) {
        mine[k]++;
        if (!group->dynamic[schedules[k].igroup]) last = k;
      }
    if (last >= 0) mine[ns + 1 + last]++;
  }
  MPI_Allreduce(mine.data(), all.data(), 2 * ns + 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (comm->me) return;
  // (a fluid that fix deposit or pour fills later, or a dynamic group, may get atoms later)
  for (int k = 0; k < ns; k++) {
    if (all[ns] == 0 || group->dynamic[schedules[k].igroup]) continue;
    if (all[k] == 0)
      error->warning(FLERR,
                     "Fix vcsph: at the start volume group {} holds no atom of the fluid group "
                     "{}, so its schedule v_{} changes no volume",
                     schedules[k].group, group->names[igroup], schedules[k].var);
    else if (all[ns + 1 + k] == 0)
      error->warning(FLERR,
                     "Fix vcsph: at the start every fluid atom of volume group {} is also in a "
                     "later volume group, whose schedule overrides v_{}: it changes no volume "
                     "(give the whole-fluid schedule first)",
                     schedules[k].group, schedules[k].var);
  }
  // after read_restart the file's V_ref stand (the Per-particle state of doc/fix_vcsph.rst)
  if (vref_from_file && !vref_var.empty())
    error->warning(FLERR,
                   "Fix vcsph: keyword vref is not applied: the restart file gave the fluid "
                   "atoms their V_ref; only fluid atoms without one take v_{} (to change the "
                   "volumes of a restarted run, use a volume schedule)",
                   vref_var);
  const double va = pow(spacing, dim);
  if (vref_from_file && spacing_given && vanchor > 0.0 && !vanchor_h &&
      fabs(va - vanchor) > 1e-6 * vanchor)    // a spacing typed from 6 printed digits
    error->warning(FLERR,
                   "Fix vcsph: keyword spacing {} gives l^{} = {:.6g} only to fluid atoms without "
                   "a volume; the {} fluid atoms keep the V_ref of the restart file (its l^{} "
                   "is {:.6g}); use a volume schedule to change them",
                   spacing, dim, va, all[ns], dim, vanchor);
}

// at a later run's setup: atoms put much closer than their volumes allow since the last run
// (create_atoms into the fluid, displace_atoms, set x), which the first step pushes apart.
// The steps keep every atom near its rest density (the examples' steps stay below a few %),
// while err holds the last step's e for output, so the error at x^n is taken here afresh
void FixVCSPH::check_crowding()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  auto e_of = [&](int i) {
    double dh, sl;
    table->lookup(vol[i], dh, sl);
    return vphi[i] / sl - 1.0;
  };
  double emx = -1.0, gmx;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) emx = max_keep_nan(emx, e_of(i));
  MPI_Allreduce(&emx, &gmx, 1, MPI_DOUBLE, MPI_MAX, world);
  if (!(gmx > 0.15)) return;
  const tagint who = lowest_fluid_tag([&](int i) {
    return nan_as_inf(e_of(i)) == gmx;
  });
  if (comm->me == 0)
    error->warning(FLERR,
                   "Fix vcsph: at the start of this run atom {} is {:.3g} % above its rest "
                   "density: atoms placed since the last run much closer than their volumes "
                   "allow (create_atoms into the fluid, displace_atoms?), which the first step "
                   "pushes apart; remove them (delete_atoms overlap) or place them in free space",
                   who, 100.0 * gmx);
}

// a velocity that is not finite (a velocity command, a data file) reads at the first step as
// a bad force or an instability (fuzz pass): name the atom at the setup. Fluid and the walls
// another fix moves; static walls are taken at rest whatever v they hold
void FixVCSPH::check_velocities()
{
  double **v = atom->v;
  tagint mine = NO_ATOM;
  for (int i = 0; i < atom->nlocal; i++)
    if (((atom->mask[i] & groupbit) || moved_wall(i)) &&
        !(std::isfinite(v[i][0]) && std::isfinite(v[i][1]) && std::isfinite(v[i][2])))
      mine = MIN(mine, atom->tag[i]);
  const tagint who = lowest_tag(mine);
  if (who != NO_ATOM)
    error->all(FLERR,
               "Fix vcsph: atom {} has a velocity that is not finite at the setup of step {}: "
               "check the velocity command, the data file or the fix that set it",
               who, update->ntimestep);
}

// min over the fluid atoms with a neighbour inside 2h of |x_i - x_j| / V_i^(1/d), j the
// nearest (fluid or boundary), from the x^n pass's pairs; inf without such atoms (collective)
double FixVCSPH::nearest_spacing_ratio() const
{
  double **x = atom->x;
  double mine = std::numeric_limits<double>::infinity(), all;
  for (int i = 0; cache_num && i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    double best = std::numeric_limits<double>::infinity();
    for (int c = cache_first[i]; c < cache_first[i] + cache_num[i]; c++) {
      const int j = cache_j[c];
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      best = MIN(best, dx * dx + dy * dy + dz * dz);
    }
    if (std::isfinite(best)) mine = MIN(mine, sqrt(best) / pow(vol[i], 1.0 / dim));
  }
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_MIN, world);
  return all;
}

// does fluid atom i have a boundary atom among the x^n pass's pairs (within 2h), and no fluid
// atom closer than 0.75 V_i^(1/d)? (one that close is the crowding that check_crowding names)
bool FixVCSPH::next_to_wall(int i) const
{
  double **x = atom->x;
  const double lim = 0.75 * pow(vol[i], 1.0 / dim);
  bool wall = false;
  for (int c = cache_first[i]; c < cache_first[i] + cache_num[i]; c++) {
    const int j = cache_j[c];
    if (atom->mask[j] & bgroupbit) {
      wall = true;
      continue;
    }
    const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
    if (dx * dx + dy * dy + dz * dz < lim * lim) return false;
  }
  return wall;
}

// the largest density error at x^n over the fluid atoms next to a wall (-1 without) and the
// mean of max(e, 0) over the other fluid atoms (collective)
void FixVCSPH::wall_errors(double &emax, double &off_avg) const
{
  double mx = -1.0, sum[2] = {0.0, 0.0}, gsum[2];
  for (int i = 0; cache_num && i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    if (next_to_wall(i))
      mx = max_keep_nan(mx, err[i]);
    else {
      sum[0] += MAX(err[i], 0.0);
      sum[1] += 1.0;
    }
  }
  MPI_Allreduce(&mx, &emax, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(sum, gsum, 2, MPI_DOUBLE, MPI_SUM, world);
  off_avg = gsum[0] / MAX(gsum[1], 1.0);
}

// Modify::setup calls the fixes' setup in the order of the fix commands: a force fix defined
// after this one (gravity, addforce) has not yet added its force to f when setup reads it for
// adapt's first step, which then misses the acceleration and depth limits (ALGORITHM.md 9:
// a dam break's first dt came out 12.8x too long, 7.3 % max error at step 1). Said, not mended:
// no hook follows every fix's setup
void FixVCSPH::check_later_forces()
{
  int me_index = -1;
  for (int k = 0; k < modify->nfix; k++)
    if (modify->fix[k] == this) me_index = k;
  for (int k = me_index + 1; k < modify->nfix; k++) {
    Fix *other = modify->fix[k];
    if (!(modify->fmask[k] & POST_FORCE) || !fluid_atoms_in(other->groupbit)) continue;
    // enforce2d only zeroes the z components, which a 2D run's forces lack (user review: the
    // thermo is the same bit for bit in either order)
    if (utils::strmatch(other->style, "^enforce2d")) continue;
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: fix {} ({}) acts on the fluid but comes after fix vcsph, so its "
                     "force is not in the setup forces from which adapt chooses the first time "
                     "step (which may come out too long): define such fixes before fix vcsph",
                     other->id, other->style);
    return;    // said once
  }
}

// how many atoms of the fluid group are also in the group of bit `bit` (collective)
bigint FixVCSPH::fluid_atoms_in(int bit) const
{
  bigint mine = 0, all;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & bit) && (atom->mask[i] & groupbit)) mine++;
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return all;
}

// the lowest ID among the fluid atoms whose density error is err_max (collective)
tagint FixVCSPH::max_error_atom() const
{
  return lowest_fluid_tag([&](int i) {
    return nan_as_inf(err[i]) == err_max;
  });
}

// two atoms at one place (a create_atoms command run twice, overlapping regions): the kernel
// gradient vanishes there, so no pressure ever parts them (measured: 1.4e-10 m apart after
// 200 steps); checked at each run's setup, one pass over the rows
void FixVCSPH::check_coincident(bool by_steps)
{
  double **x = atom->x;
  const tagint *tag = atom->tag;
  tagint mine[2] = {NO_ATOM, NO_ATOM};
  double rmine = 0.0;
  const double frac2 = 1e-6;    // (1e-3 of the spacing)^2
  for (int ii = 0; ii < rows->inum; ii++) {
    const int i = rows->ilist[ii];
    const double lim2 = frac2 * pow(vol[i], 2.0 / dim);
    const int *jl = rows->firstneigh[i];
    for (int jj = 0; jj < rows->numneigh[i]; jj++) {
      const int j = jl[jj];
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 < lim2 && tag[i] < mine[0]) mine[0] = tag[i], mine[1] = tag[j], rmine = sqrt(r2);
    }
  }
  const tagint who = lowest_tag(mine[0]);
  if (who == NO_ATOM) return;
  // the partner and distance from the rank that owns the lowest ID (one rank: its row)
  // (the ID as a tagint: a double holds IDs only up to 2^53, and bigbig builds go beyond)
  const tagint partner = lowest_tag(mine[0] == who ? mine[1] : NO_ATOM);
  const double rown = (mine[0] == who) ? rmine : 0.0;
  double dist;
  MPI_Allreduce(&rown, &dist, 1, MPI_DOUBLE, MPI_SUM, world);
  if (by_steps) {
    // the last run went on with them (they move as one); said once per fix
    if (!warned_paired && comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: atoms {} and {} are {:.3g} apart at step {}, closer than 1e-3 of "
                     "the spacing: the steps brought them together, as zero-pressure particles at "
                     "a free surface can pair (more of them at large h/l); they move as one. "
                     "surface relative makes approaching surface particles repel",
                     who, partner, dist, update->ntimestep);
    warned_paired = 1;
    return;
  }
  error->all(FLERR,
             "Fix vcsph: atoms {} and {} are {:.3g} apart at step {}, closer than 1e-3 of the "
             "spacing: no pressure parts two atoms at one place (a create_atoms command run "
             "twice, or overlapping regions?); remove one with delete_atoms overlap",
             who, partner, dist, update->ntimestep);
}

// lowest ID over the ranks of the atoms each rank flags (NO_ATOM where a rank flags none):
// the atom an error message names, the same whatever the rank count
tagint FixVCSPH::lowest_tag(tagint mine) const
{
  tagint all;
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  return all;
}

// a bound on h rounded outward at the 4 digits that the messages print (h >= 0.0120027 read
// "h >= 0.012", the h of the deck that warned)
static double outward4(double x, bool up)
{
  if (!(x > 0.0) || !std::isfinite(x)) return x;
  const double u = pow(10.0, floor(log10(x)) - 3.0);
  // a bound that has 4 digits (0.85 x 0.01) prints as itself, not one unit beyond
  return (up ? ceil(x / u - 1e-9) : floor(x / u + 1e-9)) * u;
}

// resolution limits of ALGORITHM.md 1, at the largest and the smallest volume
// the h/l errors' addition when the volumes are an lj lattice's sites (no vref, none from a file)
std::string FixVCSPH::lj_lattice_hint() const
{
  if (!lj_lattice || !vref_var.empty() || vref_from_file) return "";
  return fmt::format("; under units lj the lattice command's scale is a reduced density, not a "
                     "spacing (its sites give l = {:.4g} here): give the fix the spacing l with "
                     "keyword spacing",
                     spacing);
}

void FixVCSPH::check_resolution(double vmin, double vmax)
{
  const double lmax = pow(vmax, 1.0 / dim), lmin = pow(vmin, 1.0 / dim);
  const double hl_min = pair->h / lmax, hl_max = pair->h / lmin;
  if (hl_min < HL_MIN)
    error->all(FLERR,
               "Fix vcsph: h too small for the spacing at step {}: h/l = {:.6g} < {} (V = {:.4g}) "
               "leaves too few neighbours in the support (2h); use h >= 0.85 l = {:.4g} "
               "(1.2 l is a good default), or volumes V <= (h/0.85)^{} = {:.4g} (l = V^(1/d) "
               "comes from keyword spacing or vref, or the lattice, times a volume schedule's "
               "ratio; not from the positions){}",
               update->ntimestep, hl_min, HL_MIN, vmax, outward4(0.85 * lmax, true), dim,
               outward4(pow(pair->h / 0.85, dim), false), lj_lattice_hint());
  if (hl_max > HL_MAX)
    error->all(
        FLERR,
        "Fix vcsph: h too large for the spacing at step {}: h/l = {:.6g} > {} (V = {:.4g}) puts "
        "about {:.3g} particles in the support (2h) of each; use h <= {} l = {:.4g} (1.2 l is a "
        "good default), or volumes V >= (h/{})^{} = {:.4g} (l = V^(1/d) comes from keyword "
        "spacing or vref, or the lattice, times a volume schedule's ratio: keep a shrinking "
        "schedule's ratio above that; not from the positions){}",
        update->ntimestep, hl_max, HL_MAX, vmin,
        (dim == 3 ? 4.0 / 3.0 * VCSPH_PI * 8.0 : VCSPH_PI * 4.0) * pow(hl_max, dim), HL_MAX,
        outward4(HL_MAX * lmin, false), HL_MAX, dim, outward4(pow(pair->h / HL_MAX, dim), true),
        lj_lattice_hint());
  // the flags on every rank (like the other warned_* state), the words on rank 0
  if (hl_min < 0.85 && !warned_band_lo) {
    warned_band_lo = 1;
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: h/l = {:.4g} at step {} is below the safe band (>= 0.85): the "
                     "lattice sum departs from 1 and the fluid may not reach its volume; h >= "
                     "{:.4g} is needed for V = {:.4g}",
                     hl_min, update->ntimestep, outward4(0.85 * lmax, true), vmax);
  }
  if (pair->kernel_type == KERNEL_CUBIC && hl_max > 1.3 && !warned_band_hi) {
    warned_band_hi = 1;
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: h/l = {:.4g} > 1.3 at step {} with the cubic spline: particles "
                     "will pair up; use kernel wendland or h <= {:.4g}",
                     hl_max, update->ntimestep, outward4(1.3 * lmin, false));
  }
}

// a step that did not converge: warn once per run, stop after maxfail in a row
void FixVCSPH::report_unconverged()
{
  nfail_consec++;
  nfail_run++;
  const int stop = nfail_consec >= maxfail;
  if (!warned_fail || stop) {
    const tagint who = max_error_atom();
    // an under-relaxed update (omega < 1) removes only a fraction omega of the error per iteration
    // a schedule that changes V in this step: growing particles that must set a deep or heavy
    // fluid in motion need a pressure over the whole layer, which the iterations build slowly
    const std::string jump = schedule_jump_hint();
    const std::string sched = !jump.empty() ? "; " + jump
        : (!schedules.empty() && vrate_step > 0.0)
        ? fmt::format(
              "; the volume schedule changes V by up to {:.3g} % (|ln(V'/V)|) in this step, "
              "below the rate warning, but particles that must move a deep or heavy fluid need "
              "a pressure over the whole layer that the iterations build slowly: ramp the "
              "schedule more slowly",
              100.0 * vrate_step)
        : "";
    const std::string under =
        (omega < 1.0 ? fmt::format(" (or raise omega {:.3g} toward 1)", omega) : "") +
        overfull_hint() + sched;
    // which criterion failed: the mean against tol, or only the max against tolmax
    const std::string crit = (err_avg <= tol && tolmax > 0.0 && err_max > tolmax)
        ? fmt::format("; only the max is above tolmax {:.3g} (the average meets tol {:.3g})",
                      tolmax, tol)
        : "";
    // an error no larger than a healthy run's at the default tol (mean 1 %, max 10 %) is not an
    // instability but a tol (or tolmax) below what the iterations reach (tol 1e-12 stalls near
    // 1e-7; tol 1e-9 with iter 3 4 near 6e-3)
    const bool small = err_avg < 1e-2 && err_max < 1e-1;
    if (stop)
      error->all(FLERR,
                 "Fix vcsph: PCISPH did not converge for {} consecutive steps (step {}, average "
                 "error {:.3g}, max {:.3g} at atom {}{}); {}{}",
                 nfail_consec, update->ntimestep, err_avg, err_max, who, crit,
                 small ? fmt::format("the error stays this small, so this is no instability: "
                                     "raise iter max (now {}) or tol (or tolmax), or reduce the "
                                     "time step",
                                     kmax)
                       : std::string("the solver is unstable: reduce the time step"),
                 under);
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: PCISPH not converged in {} iterations at step {} (average error "
                     "{:.3g}, max {:.3g} at atom {}, tol {:.3g}{}); reduce the time step or "
                     "raise iter max{}{}",
                     kmax, update->ntimestep, err_avg, err_max, who, tol, crit,
                     small ? " (or raise tol: the error stays this small)" : "", under);
    warned_fail = 1;
  }
}

// NaN or a particle moving more than h in one step: report step and atom ID
void FixVCSPH::check_stability()
{
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  const double lim = pair->h / update->dt;
  tagint bad = NO_ATOM;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double vv = v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2];
    const bool finite = std::isfinite(vv) && std::isfinite(x[i][0] + x[i][1] + x[i][2]);
    if (!finite || vv > lim * lim) bad = MIN(bad, tag[i]);
  }
  const tagint gbad = lowest_tag(bad);
  if (gbad == NO_ATOM) return;
  // the likeliest cause first: a schedule jump in this step, then a start the setup warned of
  // (a user review: both used to read "reduce the time step", which does not cure them)
  std::string why = schedule_jump_hint();
  if (why.empty())
    why = (start_far && steps_total < 2)
        ? "the run started far from rest density (the WARNING at its start): mend what it names "
          "(the initial positions, volumes or surface mode), which no time step cures"
        : adaptive ? "the adaptive step did not hold it: lower the adapt cfl or dtmax, and check "
                     "the scene (masses, volumes, viscosity, surface mode) for the cause"
                   : "reduce the time step (or use keyword adapt)";
  error->all(FLERR,
             "Fix vcsph: instability at step {}: atom {} has a non-finite state or moved more "
             "than h in one step; {}{}",
             update->ntimestep, gbad, why, overfull_hint());
}

// a volume schedule that changed V by more than tol in this step (the rate WARNING's case),
// for the solver's failure messages; empty otherwise
std::string FixVCSPH::schedule_jump_hint() const
{
  if (schedules.empty() || !(vrate_step > tol)) return "";
  return fmt::format("the volume schedule changed V by {:.3g} % (|ln(V'/V)|) in this step, more "
                     "than tol (the rate WARNING): ramp it more slowly",
                     100.0 * vrate_step);
}

// no time step helps a fluid whose rest volume exceeds the box (fix deform, a volume schedule):
// said with the solver's failures; vol_total is this step's sum of V over the fluid group
std::string FixVCSPH::overfull_hint() const
{
  // a shrink-wrapped box is only the atoms' extent, less than their volume (no hint there);
  // 1e-8: the sum of N equal V at rest density in a full periodic box exceeds it by round-off
  if (domain->nonperiodic == 2) return "";
  const double box = domain->xprd * domain->yprd * (domain->dimension == 3 ? domain->zprd : 1.0);
  if (!(vol_total > box * (1.0 + 1e-8))) return "";
  return fmt::format(
      "; the fluid's volume {:.4g} is more than the box's {:.4g}, so it cannot fit at its "
      "rest density: give it a larger box or smaller volumes",
      vol_total, box);
}

void FixVCSPH::check_fixed_faces(int setup)
{
  if (lost_ignore) return;
  int fixed_face = 0;
  for (int d = 0; d < dim; d++)
    fixed_face |= domain->boundary[d][0] == 1 || domain->boundary[d][1] == 1;
  if (!fixed_face) return;
  double **x = atom->x;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  tagint out = NO_ATOM;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && outside_fixed_face(x[i])) out = MIN(out, tag[i]);
  const tagint gout = lowest_tag(out);
  if (gout == NO_ATOM) return;
  double where[3] = {0.0, 0.0, 0.0}, all[3];
  for (int i = 0; i < atom->nlocal; i++)
    if (tag[i] == gout && (mask[i] & groupbit))
      where[0] = x[i][0], where[1] = x[i][1], where[2] = x[i][2];
  MPI_Allreduce(where, all, 3, MPI_DOUBLE, MPI_SUM, world);
  if (setup)
    error->all(FLERR,
               "Fix vcsph: at the setup of the run from step {} atom {} lies beyond a fixed (f) "
               "boundary, at ({:.6g}, {:.6g}, {:.6g}), and LAMMPS would lose it now: a command "
               "since the last run (set, displace_atoms) put it there, or a step that an ERROR "
               "stopped, which leaves the atoms as it moved them (read a restart or data file "
               "before running on)",
               update->ntimestep, gout, all[0], all[1], all[2]);
  error->all(FLERR,
             "Fix vcsph: atom {} left the box through a fixed (f) boundary by step {}, at ({:.6g}, "
             "{:.6g}, {:.6g}), and LAMMPS would lose it now; close the container with boundary "
             "particles or a wall fix, or enlarge the box (to let particles leave: fix vcsph lost "
             "ignore and thermo_modify lost ignore)",
             gout, update->ntimestep, all[0], all[1], all[2]);
}

// x beyond a face of the box whose boundary style is f (periodic, s and m faces never lose atoms)
bool FixVCSPH::outside_fixed_face(const double *xi) const
{
  double lamda[3];
  const double *pos = xi, *lo = domain->boxlo, *hi = domain->boxhi;
  static const double unit_lo[3] = {0.0, 0.0, 0.0}, unit_hi[3] = {1.0, 1.0, 1.0};
  if (domain->triclinic) {
    domain->x2lamda(const_cast<double *>(xi), lamda);
    pos = lamda, lo = unit_lo, hi = unit_hi;
  }
  for (int d = 0; d < dim; d++) {
    if (domain->boundary[d][0] == 1 && pos[d] < lo[d]) return true;
    if (domain->boundary[d][1] == 1 && pos[d] >= hi[d]) return true;
  }
  return false;
}

// the density at a setup against rest density (ALGORITHM.md 3): at the fix's first, a start far
// from it is an input mistake that the first step turns into a kick; at later ones, atoms that
// came too close (nfluid: the fluid atoms now)
void FixVCSPH::check_setup_state(double deficit, bigint nfluid)
{
  // a start far from rest density (the examples start below 0.5 %): volumes that do not match
  // the spacing of the positions; the first step removes that error at once and throws the
  // particles apart, which then reads as an instability
  // checked once per fix, at its first setup (a second run 0 is silent); a fix defined after
  // read_restart checks the file's state, which its steps converged to within tol
  const double far = MAX(0.02, 2.0 * tol);
  const int first_check = !stepped() && !warned_start;
  // under the floor, too small volumes (no atom near its rest density) show also in the
  // spacing: the nearest neighbours lie further apart than V^(1/d). A film, a jet or a lone
  // atom at the right volumes lacks neighbours too, but its nearest one sits at V^(1/d)
  // (review: a row on a floor, 14 % below rest, warned). 1.08 lets a hex packing (1.075) pass;
  // it catches a square lattice of volumes 14 % too small, a cubic one of 21 %
  const double under = MAX(0.1, 2.0 * tol);
  // (err_max < 0 puts err_avg at 0, so only the bilateral deficit warning can come first)
  const double apart =
      (first_check && !(deficit > far) && err_max < -under) ? nearest_spacing_ratio() : 0.0;
  // fluid placed one spacing from the walls (one lattice for both, the usual create_atoms deck)
  // or walls thinner than 2h: the Akinci V_b of a wall's face row exceeds l^d, so the first
  // fluid row starts over-dense (user review: 4-5.4 % in 2D and 3D, 12-16 % for one layer; the
  // examples start below 1.6 %) and the first step throws it off at about e l/dt, far below h.
  // Atoms crowded by a fluid atom are left out (check_crowding's cause), and the check is
  // skipped when the largest error is such an atom's, which also lifts its neighbours beside
  // a wall (a test's atom 0.3 l from another: 22 %, and 14.6 % at a wall atom two rows away).
  // When the rows at the walls alone put the mean above far (a narrow channel between walls of
  // the fluid's lattice: 2.06 %, review), the wall warning replaces the mean's
  // The wall rows' check judges how the deck placed the fluid: not a state that steps evolved (a
  // restart file's, or one that a fix defined again at a step above 0 takes over), whose steady
  // errors beside the walls are the solver's own few % (API review: a hydrostatic column
  // restarted at step 50 was named 3.87 % over beside the floor). A crowded atom (15 %) is named
  // in any state, as the later setups' check_crowding does (diff review)
  const bool placed = !stepped_file && update->ntimestep == 0;
  double wall_emax = -1.0, off_wall_avg = 0.0;
  if (first_check && placed && bgroupbit) wall_errors(wall_emax, off_wall_avg);
  const double wall_thresh = MAX(0.03, 2.0 * tol);
  const bool wall_mean = err_avg > far && wall_emax > wall_thresh && off_wall_avg <= far;
  const bool mean_far = err_avg > far && !wall_mean;
  const bool crowded = first_check && !mean_far && err_max > 0.15 && wall_emax != err_max;
  const bool at_wall = first_check && placed && !mean_far && !crowded && wall_emax > wall_thresh;
  if (first_check && comm->me == 0) {
    if (mean_far)
      error->warning(
          FLERR,
          "Fix vcsph: at the start the mean density error is {:.3g} % (max {:.3g} %), far "
          "above tol: the particle volumes (vref, spacing or the lattice) do not match how closely "
          "the particles are placed; the first step will push them apart",
          100.0 * err_avg, 100.0 * err_max);
    else if (deficit > far)
      error->warning(
          FLERR,
          "Fix vcsph: at the start the mean density deficit is {:.3g} %, far above tol, and "
          "surface bilateral removes it by pulling the particles together: use surface floor for a "
          "free surface, or volumes that match how closely the particles are placed",
          100.0 * deficit);
    // the other side, under the floor: no atom even near its rest density (at the matching
    // volumes the examples' interior is within 1 %; 5 % too small volumes settle harmlessly),
    // so the pressure stays 0 and the fluid falls together until it is that dense (fuzz pass:
    // spacing 20 % short, 64 % of rest density, free fall for 100 steps without a word)
    else if (apart > 1.08 && std::isfinite(apart))
      error->warning(FLERR,
                     "Fix vcsph: at the start no fluid atom is within {:.3g} % of its rest density "
                     "(the densest is {:.3g} % below it) and no two lie as close as their volumes' "
                     "spacing V^(1/d) (the closest at {:.3g} of it): the particles are placed "
                     "further apart than their volumes (vref, spacing or the lattice) say, so the "
                     "fluid falls together without pressure until it is that dense (if that is "
                     "meant, e.g. a loose granular packing, ignore this)",
                     100.0 * under, -100.0 * err_max, apart);
  }
  if (at_wall) {
    const tagint who = lowest_fluid_tag([&](int i) {
      return nan_as_inf(err[i]) == wall_emax && next_to_wall(i);
    });
    // that atom's spacing V^(1/d), for the command that prints the standoff
    double lme = 0.0, latom;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->tag[i] == who) lme = pow(vol[i], 1.0 / dim);
    MPI_Allreduce(&lme, &latom, 1, MPI_DOUBLE, MPI_MAX, world);
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: at the start atom {}, next to the boundary group, is {:.3g} % "
                     "above its rest density (mean error {:.3g} %): the fluid lies closer to the "
                     "walls than their rest standoff, or the walls are thinner than 2h = {:.4g}, "
                     "and the first step throws it off; inset the fluid from each wall by the "
                     "standoff: python -m vcsph.lattice standoff {} {} {:.6g} {:.6g} LAYERS, with "
                     "the walls' rows as LAYERS and, for walls on a finer spacing LW than the "
                     "fluid's, --wall-spacing LW (LAYERS default ceil(2h/LW), LW default l; doc "
                     "fix vcsph, 'Setting up a scene')",
                     who, 100.0 * wall_emax, 100.0 * err_avg, 2.0 * pair->h,
                     pair->kernel_type == VCSPH::KERNEL_CUBIC ? "cubic" : "wendland", dim, pair->h,
                     latom);
  }
  // a few atoms much closer than their volumes allow (overlapping regions, atoms set by hand):
  // a low mean hides them (an extra atom in a lattice: 22 % at 0.3 l from another; the
  // examples start below 7 % at every atom); not for an atom beside the walls, named above
  if (crowded) {
    const tagint who = max_error_atom();
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix vcsph: at the start atom {} is {:.3g} % above its rest density (the mean "
                     "error is {:.3g} %): atoms placed much closer than their volumes allow "
                     "(overlapping regions?), which the first step pushes apart",
                     who, 100.0 * err_max, 100.0 * err_avg);
  }
  // the instability ERROR of the first steps names these causes instead of the time step (not
  // the wall rows' few %, which move atoms by about e l per step, far below h: review)
  if (first_check) {
    start_far = mean_far || deficit > far || crowded || (apart > 1.08 && std::isfinite(apart));
    start_warned = start_far || at_wall;
  }
  if (!stepped()) warned_start = 1;
  // later setups (also after a first `run 0`), from the density at x^n, where the fluid moved
  // (steps) or gained atoms since the last setup: not a second `run 0` or a rerun snapshot,
  // which would repeat the first setup's word, nor a volume jump, which the rate check names
  if (!first_check && (steps_total != setup_steps_total || nfluid != setup_nfluid) &&
      !(vrate_step > tol))
    check_crowding();
}

void FixVCSPH::check_shorter_step()
{
  // a step far below the last one's: the fluid is still compressed as the longer steps' solves
  // left it (the steady error grows like dt^2, ALGORITHM.md 9), and the first short steps remove
  // the excess at once, with velocities that grow like 1/dt (examples/hydrostatic, dt cut 10x:
  // ke 0.36 -> 48 J; 2x: 0.36 -> 1.3 J; by 0.7x per 50 steps it stays below 0.46 J)
  if ((stepped() || stepped_file) && dt_step > 0.0 && update->dt < 0.5 * dt_step &&
      err_avg > 0.1 * tol && comm->me == 0)
    error->warning(FLERR,
                   "Fix vcsph: this run's time step {:.4g} is {:.3g} times below the last step's "
                   "{:.4g}, but the fluid is still compressed as the longer steps left it (mean "
                   "density error {:.3g} %; the steady error grows like dt^2): the first steps "
                   "remove that at once and can set the fluid moving fast; lower the step by at "
                   "most 1.5x per run of a few dozen steps, or settle the scene at the new step "
                   "from its start",
                   update->dt, dt_step / update->dt, dt_step, 100.0 * err_avg);
}
