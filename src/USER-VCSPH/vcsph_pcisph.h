/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: per-particle arithmetic of the PCISPH step (ALGORITHM.md 7) and
   the time step limits (ALGORITHM.md 9), header-only, shared by the CPU and
   Kokkos styles. The loops, reductions and communication stay in the styles.
------------------------------------------------------------------------- */

#ifndef VCSPH_PCISPH_H
#define VCSPH_PCISPH_H

#include <cmath>

#ifndef VCSPH_INLINE
#define VCSPH_INLINE inline
#endif

namespace VCSPH {

// MIN and MAX as LAMMPS's macros evaluate them (ties and NaN alike), so the CPU style's
// results do not change when its arithmetic moves here
VCSPH_INLINE double min_of(double a, double b)
{ return a < b ? a : b; }
VCSPH_INLINE double max_of(double a, double b)
{ return a > b ? a : b; }

// the pressure update divides by dt^2 (ALGORITHM.md 7): dt > 0 with 1/dt^2 finite (not only dt^2
// > 0: a subnormal dt^2 near 1e-320 has an infinite inverse)
VCSPH_INLINE bool usable_dt(double dt)
{ return dt > 0.0 && std::isfinite(dt) && std::isfinite(1.0 / (dt * dt)); }

// max that keeps a NaN as +inf, for values that go into an MPI_MAX steering control flow:
// MAX(a, NaN) keeps the NaN only as the last operand, and MPICH's MPI_MAX over a NaN on one
// rank can give the ranks different results (MPI audit), so they would take different branches
VCSPH_INLINE double nan_as_inf(double v)
{ return std::isnan(v) ? INFINITY : v; }
VCSPH_INLINE double max_keep_nan(double a, double b)
{
  const double c = nan_as_inf(b);
  return c > a ? c : a;
}

enum SurfaceMode { SURFACE_BILATERAL = 0, SURFACE_FLOOR = 1, SURFACE_RELATIVE = 2 };

// Free-surface floor, ALGORITHM.md 7: e >= min(0, V^(n+1)/V^n - 1); none when bilateral.
VCSPH_INLINE double error_floor(int mode, double v_new, double v_old)
{
  if (mode == SURFACE_BILATERAL) return -1e300;
  return min_of(0.0, v_new / v_old - 1.0);
}

// surface relative: a particle that already lacks neighbours at x^n (error below the floor)
// counts its error from that deficit, so approaching surface particles repel instead of
// pairing at zero pressure, and receding ones still feel no tension
VCSPH_INLINE double error_deficit(double vphi, double sigma_lat, double floor)
{ return min_of(0.0, vphi / sigma_lat - 1.0 - floor); }

// density error of a fluid particle at x*, ALGORITHM.md 7: e = varphi*/sigma_lat(V) - 1,
// less the deficit (surface relative) and floored
VCSPH_INLINE double fluid_error(double vphistar, double sigma_lat, int mode, double deficit,
                                double floor)
{
  double e = vphistar / sigma_lat - 1.0;
  if (mode == SURFACE_RELATIVE) e -= deficit;
  return e < floor ? floor : e;
}

// pressure increment of one iteration (paper Eq. 7, ALGORITHM.md 7 step 5):
// deltahat(V)/dt^2 * rho_rest * e
VCSPH_INLINE double pressure_increment(double dhat, double dtinv2, double rho_rest, double e)
{ return dhat * dtinv2 * rho_rest * e; }

// the pressure of a density error of 1e-12: round-off of the density sums (1e-16 a term, times
// the neighbours and 1/dt^2) stays below it, any tolerance far above; the granular return
// treats stresses below it as zero (dp_return)
VCSPH_INLINE double roundoff_stress(double dhat, double dtinv2, double rho_rest)
{ return pressure_increment(dhat, dtinv2, rho_rest, 1e-12); }

// unilateral (granular) update, projected form of ALGORITHM.md 8: p <- max(0, p + increment)
VCSPH_INLINE double unilateral_pressure(double p, double increment)
{ return max_of(0.0, p + increment); }

// stopping rule of ALGORITHM.md 7 step 5: at least kmin iterations, mean error below tol
// and, if tolmax > 0, the max error below tolmax
VCSPH_INLINE bool converged(int iter, int kmin, double eavg, double tol, double emax, double tolmax)
{ return iter >= kmin && eavg <= tol && (tolmax <= 0.0 || emax <= tolmax); }

// pressurememory: p without the increments that answered the density error already present at
// x^n (each of the iter iterations added deltahat/dt^2 rho_rest e(x^n) of it), within [0, p].
// Kept, that position-level part makes slow compression modes grow from step to step (x1.15
// per step at 3 iterations, linearised); the velocity-level rest damps them.
VCSPH_INLINE double kept_pressure(double p, int iter, double dhat, double dtinv2, double rho_rest,
                                  double e_n)
{ return max_of(0.0, min_of(p, p - iter * dhat * dtinv2 * rho_rest * e_n)); }

// cohesion intensity beta (ALGORITHM.md 8, the documented rule): rebuilds at rate grate while
// the particle holds, is lost at the same rate while it flows
VCSPH_INLINE double cohesion_intensity(double beta, bool yielded, double grate_dt)
{ return yielded ? max_of(0.0, beta - grate_dt) : min_of(1.0, beta + grate_dt); }

// Time step limits of ALGORITHM.md 9, from globally reduced values. Motion: the CFL number
// on the smallest spacing, and the acceleration. Scene: the cap, viscosity (nu = mu/rho_min)
// and depth (|g| H, which keeps the iteration count near 3; deltahat is per dt^2).
VCSPH_INLINE double dt_motion(double cfl, double lmin, double vmax, double h, double amax)
{
  double dt = 1e300;
  if (vmax > 0.0) dt = min_of(dt, cfl * lmin / vmax);
  if (amax > 0.0) dt = min_of(dt, 0.25 * std::sqrt(h / amax));
  return dt;
}

VCSPH_INLINE double dt_scene(double dtmax, double h, double rho_min, double mu, double tol,
                             double dhat_min, double gH)
{
  double dt = dtmax;
  if (mu > 0.0) dt = min_of(dt, 0.125 * h * h * rho_min / mu);
  if (gH > 0.0) dt = min_of(dt, std::sqrt(4.0 * tol * dhat_min / gH));
  return dt;
}

}    // namespace VCSPH

#endif
