/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: fix vcsph. Owns the per-particle state (V_ref, V, p, varphi, e),
   the delta(V) table, and integrates the fluid group with the PCISPH loop
   of ALGORITHM.md 7 (time step control of ALGORITHM.md 9).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(vcsph,FixVCSPH);
// clang-format on
#else

#ifndef LMP_FIX_VCSPH_H
#define LMP_FIX_VCSPH_H

#include "fix.h"

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace VCSPH {
class DeltaTable;
class FluidRows;
struct DruckerPrager;
}    // namespace VCSPH

namespace LAMMPS_NS {

class PairVCSPH;

class FixVCSPH : public Fix {
  friend class ComputeVCSPHAtom;
  friend class PairVCSPH;    // the viscosity reads the gradient cache

 public:
  FixVCSPH(class LAMMPS *, int, char **);
  ~FixVCSPH() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void reset_dt() override;
  void setup_post_neighbor() override;
  void post_run() override;
  void post_neighbor() override;
  void pre_exchange() override;
  void setup_pre_exchange() override;
  double compute_vector(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // called by pair vcsph at the start of its compute()
  void begin_step();
  const VCSPH::FluidRows &fluid_rows() const { return *rows; }
  // cand: CAND_NONE scans the neighbour list, CAND_RECORD also records the pairs within
  // (1 + CAND_MARGIN) 2h, CAND_USE sums over the recorded pairs only (see pcisph_loop)
  enum { CAND_NONE, CAND_RECORD, CAND_USE };
  static constexpr double CAND_MARGIN = 0.05;
  // largest h/l accepted: beyond it the sums and the delta table cost (2h/l)^d per particle
  static constexpr double HL_MAX = 4.0;
  // smallest h/l accepted: below it the support (2h) holds too few neighbours
  static constexpr double HL_MIN = 0.7;
  // adapt's largest growth of dt per step (a VCSPH addition to ALGORITHM.md 9's limits); the
  // list-reach bound assumes it
  static constexpr double DT_GROWTH = 1.2;
  void density(const VCSPH::FluidRows &, double **pos, double *out, double *gout,
               int cand = CAND_NONE);
  void density_gradients(const VCSPH::FluidRows &, double **pos, double *out, double *gout);
  void density_half(const VCSPH::FluidRows &, double **pos, double *out, int cand);
  template <int DIM, int VIR>
  void density_gradients_t(const VCSPH::FluidRows &, double **, double *, double *);
  int step_vflag() const;
  bool virial_wanted() const;
  template <int DIM> void density_half_t(const VCSPH::FluidRows &, double **, double *, int);
  void comm_varphi();
  void comm_velocity();
  // pair vcsph wall noslip: each boundary atom's velocity as the viscosity sees it (Adami 2012)
  void wall_velocities(double **x);
  double **vwall;    // nall x 4: the Shepard sums, then 2 v_w - v~ (owned and ghost atoms)
  double **positions_n();
  double mass_of(int i) const;

  // per-atom state (migrates with the atoms; vref and vol also go into restart files, the
  // others are recomputed by the next step): reference volume, volume, pressure, varphi, error
  double *vref, *vol, *press, *vphi, *err;
  double **sgr, *beta, *yld;    // granular: deviatoric stress, cohesion intensity, yielded
  double **fbnd;    // granular: pressure force from boundary particles (Coulomb wall friction)
  double *pkeep;    // granular, pressurememory: the kept (velocity-level) part of p
  double *gfac;     // gradient-consistency factor at x^n (scratch, for output)
  int bgroupbit;    // boundary group (0 if none)

 protected:
  PairVCSPH *pair;
  std::unique_ptr<VCSPH::DeltaTable> table;
  int dim;
  int comm_mode;

  // parameters
  double tol, tolmax, omega, spacing;
  int kmin, kmax, samples, kgrid, surface_floor,
      maxfail;    // surface_floor: 0 bilateral, 1 floor, 2 relative
  int adaptive;
  double dtmax, cfl;
  std::string bgroup_id;    // empty: no boundary keyword
  int weighted;    // 1: volume-weighted density (paper Eq. 8), 0: Solenthaler & Pajarola 2008

  // granular material (ALGORITHM.md 8): a subgroup of the fluid group, off unless asked for
  int granular;
  std::string ggroup_id;
  int ggroupbit;
  double gphi, gcoh, grate, gmu_wall, gstress;
  int gshear;      // dpfit shear (1) or bui (0)
  int gmemory;     // stressmemory: s carries over between steps (ALGORITHM.md 8 leaves it open)
  int gpmemory;    // pressurememory: the velocity-level part of p carries over too
  std::unique_ptr<VCSPH::DruckerPrager> dp;
  double vrange_lo, vrange_hi;

  // volume schedules (ALGORITHM.md 2): V = V_ref r, r from a variable, per group
  struct Schedule {
    std::string group, var;
    int groupbit, igroup, ivar, atomstyle;
  };
  std::vector<Schedule> schedules;
  std::string vref_var;
  int vref_ivar, vref_atomstyle, vref_done;
  int vref_from_file;    // a restart file gave the fluid atoms their V_ref (keyword vref ignored)
  int spacing_given;     // keyword spacing (not the lattice's)
  int lj_lattice;        // the spacing is an lj lattice's, whose scale is a reduced density
  int dt_chosen;         // adapt has chosen a dt once: later choices grow by at most 1.2x
  double dt_last_chosen;    // adapt's last choice (a timestep command since is chosen again)
  double dt_step;           // the dt of the last step, f_ID[4] (adapt sets the next one)
  std::string unstable;     // an instability adapt found at a step's end: the next step stops
  int warned_dt_given;      // a pre-no run began with a timestep command's dt
  double dt_grow_from;      // adapt's 1.2x cap: the last step's dt, or a timestep command's
  int created_dt;           // a fluid atom was created since adapt's last choice
  int warned_created;       // such atoms made a step shrink its dt
  int warned_rerun;
  double dt_at_setup[3];           // dt, dt_last_chosen, dt_grow_from before setup's choice
  bigint begun_step;               // the step whose solver step the pair's compute began
  double *ratio_atom, *vol_new;    // an atom-style schedule's r; the step's new V
  int nmax_ratio;
  int warned_rate, warned_band_lo, warned_band_hi;
  int warned_gshrink;    // a schedule shrank granular atoms (once per fix)
  int warned_empty;      // the fluid group lost its last atom (once per run)
  int warned_paired;     // the steps brought two atoms to one place (once per fix)
  double vrate_step;     // largest |ln(V'/V)| of this step's schedules (for the convergence hint)

  // scratch (local + ghost, not migrated)
  int nmax_scratch;
  double **vstar, **xstar, **anp, **ap;
  double *pq;    // pressure_accel: the per-atom half of the bracket
  // final_integrate: the atoms whose v*, x* change in the loop (fluid, walls another fix moves)
  std::vector<int> active_scratch;
  double *vphistar, *dhat, *siglat, *rhorest, *efloor, *vol_old;
  double *edef;       // surface relative: the error deficit at x^n beyond the volume change
  double **strial;    // granular, stressmemory: s^n plus this step's increments (the trial)
  int ncache_max;
  int *cache_j, *cache_first, *cache_num;    // gradW_ij at x^n, filled by density()
  double *cache_g;
  int maxlocal_cache;
  double **vstar0;    // v* of the step's first prediction (candidate pairs, final_integrate)
  int *cand_j, *cand_first, *cand_num;    // sized with the gradient cache

  // statistics (global, reduced)
  int niter_last, nfail_consec, warned_fail;
  int lost_ignore;    // keyword lost: 1 leaves atoms beyond an f face to LAMMPS's lost-atom rule
  double err_avg, err_max, vol_total, acc_max_last, gmean[3];
  bigint nsteps_run, niter_run, nfail_run;
  bigint steps_total;    // steps of this fix's life: any (a later run's setup keeps p, e), any
                         // since the last setup (the crowding and coincidence checks)
  bool stepped() const { return steps_total > 0; }
  bigint setup_steps_total, setup_nfluid;    // steps_total and the fluid count at the last setup
  int boundary_stale, table_ready;
  // the V_b of the boundary atoms were computed with this h and kernel (vb_valid), for walls
  // whose signature (boundary_signature) at the last V_b or the end of
  // the last run or in the restart file read is vb_sig (vb_sig_valid): a later run keeps them
  // while both still match, so that a split or restarted run is the uninterrupted one
  static constexpr int NSIG = 17;    // NSIG_V1 in files of earlier versions
  static constexpr int NSIG_V1 = 11;
  int vb_valid, vb_kernel, vb_sig_valid, vb_check;
  bigint vb_count;    // boundary atoms at the last V_b (-1: not known yet)
  double vb_h, vb_sig[NSIG];
  double vanchor;    // a node volume of the delta table (its grid ln(V/vanchor) = k ln2/samples)
  int vanchor_h;     // vanchor is h^d (no spacing known): chosen again at each setup
  double table_h;    // the h and kernel the delta table (and rows, V_b) were set up for
  int table_kernel;
  int wall_movers;    // group bits of other fixes that integrate boundary atoms (moving walls)
  int vel_sent;       // ghost v sent in this force computation (comm_velocity)
  double dt_moved;    // the dt with which they moved them in this step's initial_integrate
  double **xwn;       // positions at t^n with those walls taken back (local + ghost)
  int nmax_xwn;
  double **vtens;    // per owned fluid atom, the x^n pass's row sums for the virial (tally_virial)
  int nmax_vtens, virial_now;
  int nmax_vwall;
  int virial_at_init;    // thermo_virial at the last init (fix_modify virial then pre no)
  int static_walls;      // some boundary atom (on any rank) that nothing moves
  int boundary_new;      // a boundary atom was created on this rank since the last V_b
  int stepped_file;      // read from a restart file written after steps of the writing fix
  int warned_start;      // the start density check ran (once per fix)
  int start_far;         // that check warned: the state started far from rest density
  int start_warned;      // that check warned of anything (also the wall rows' few %)
  int warned_skin;       // adapt's skin term binds far below cfl (once per fix)
  int warned_inputs;     // the once-per-fix checks of inputs that have no effect ran
  int warned_others;     // atoms of non-fluid types in neither group were named (once per fix)
  int created_since;     // a fluid atom was created since the last volume update
  int fluid_new;         // this step: some fluid atom is new (created, or joined the group)
  int step_open;         // a step began and did not reach its end (an error stopped it)
  double **xlist;        // owned positions at the last neighbour build (the list's reach)
  int maxxlist, nxlist, warned_reach, warned_missed;
  double boxlist[6];    // box at that build (ghost image shifts change with it)
  // neighbour rows of the owned fluid (2h + skin), built with the lists
  std::unique_ptr<VCSPH::FluidRows> rows;
  int rows_nlocal, rows_nall;    // atom counts and LAMMPS build step the rows were built for
  bigint rows_lastcall;
  void build_rows();

  void grow_scratch();
  void update_volumes(int setup);
  void check_resolution(double vmin, double vmax);
  std::string lj_lattice_hint() const;
  void ensure_table(double vmin, double vmax, int setup);
  double spacing_anchor() const;    // the table's anchor from the spacing; 0 without one
  double eval_ratio(Schedule &);
  int find_variable(const std::string &name, const char *what, int &atomstyle,
                    bool at_init = false);
  void find_schedule(Schedule &sc, bool at_init);
  void store_accel_stats(double amx, const double *asum);
  void boundary_volumes();
  void boundary_signature(double *sig);
  int boundary_reusable();
  void choose_dt(int when);
  void apply_dt(double dt);
  double state_stats(int fresh);    // err_avg, err_max, vol_total; the start deficit
  void rerun_snapshot();
  void apply_vref(int all);
  void grow_gradient_cache(const VCSPH::FluidRows &);
  // init's pieces
  void check_run_setup();
  void init_boundary_group();
  void check_hybrid_map();
  void give_joined_volumes();
  void check_fluid_atoms(double &vmin, double &vmax, bigint &nnovol);
  void check_other_fixes();
  void init_granular_group();
  void init_volume_inputs(double vmin, double vmax, bigint nnovol);
  // final_integrate's pieces (ALGORITHM.md 7 steps 4-6)
  struct Outcome {
    int iter, done;                  // iterations taken, criterion met
    double eavg, emax;               // last iteration's mean and max error
    double reach_max, reach_half;    // the predictions' list reach and its limit
    int xlist_ok;                    // the rows' build positions match on every rank
  };
  void prepare_step();
  Outcome pcisph_loop(double dt);
  void advance(double dt, const Outcome &out);
  void report_unconverged();
  void pressure_halves(int n);
  void pressure_accel();
  void tally_virial();
  void stress_update(double dt, int first_iter);
  void friction_accel();
  void wall_friction(int i, double *vel, double dt) const;
  int nperatom() const { return granular ? 17 : 5; }
  void check_stability();
  void check_coincident(bool by_steps);
  void check_later_forces();
  void check_fixed_faces(int setup);
  std::string overfull_hint() const;
  std::string schedule_jump_hint() const;
  void check_list_reach(double dt, double half, int xlist_ok);
  // a boundary atom that another fix moves (predicted at x + dt v)
  bool moved_wall(int i) const;    // out of line in fix_vcsph.cpp, which inlines it in its loops
  // a boundary atom's V_b is its own: set (> 0) by boundary_volumes, which leaves V_ref 0 (a
  // new atom has V 0, one from the fluid V_ref > 0)
  bool has_boundary_volume(int i) const { return vol[i] > 0.0 && vref[i] == 0.0; }
  bool output_follows() const;
  void check_orphans();
  void check_velocities();
  double nearest_spacing_ratio() const;
  bool next_to_wall(int i) const;
  void wall_errors(double &emax, double &off_avg) const;
  void check_inputs_once();
  void check_crowding();
  void check_setup_state(double deficit, bigint nfluid);
  void check_shorter_step();
  void restore_time(double file_time, bigint file_step);    // of a restart file
  void check_exclusions();
  void box_shape(double *b) const;
  double box_moved() const;
  bool outside_fixed_face(const double *xi) const;
  // no atom flagged (see lowest_tag)
  static constexpr tagint NO_ATOM = std::numeric_limits<tagint>::max();
  tagint lowest_tag(tagint mine) const;
  tagint max_error_atom() const;
  tagint lowest_fluid_tag(const std::function<bool(int)> &pred) const;
  bigint fluid_atoms_in(int bit) const;
  void comm_ghosts(int mode);
};

}    // namespace LAMMPS_NS

#endif
#endif
