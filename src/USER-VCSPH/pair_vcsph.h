/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: pair_style vcsph. Kernel, smoothing length, density pass and the
   non-pressure pairwise forces (viscosity). ALGORITHM.md 1, 3, 5.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(vcsph,PairVCSPH);
// clang-format on
#else

#ifndef LMP_PAIR_VCSPH_H
#define LMP_PAIR_VCSPH_H

#include "pair.h"

#include <algorithm>
#include <memory>
#include <vector>

namespace VCSPH {
struct Kernel;
}

namespace LAMMPS_NS {

class FixVCSPH;

class PairVCSPH : public Pair {
 public:
  PairVCSPH(class LAMMPS *);
  ~PairVCSPH() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void *extract(const char *, int &) override;

  std::unique_ptr<VCSPH::Kernel> kernel;    // shared with fix vcsph
  double h;
  static constexpr double DEFAULT_H_OVER_L =
      1.2;    // h without an h argument: 1.2 x lattice spacing
  int kernel_type;
  // LAMMPS set up type pair (i, j) for this style at the last init (init_one): all pairs, or
  // under pair_style hybrid those the map gives to vcsph
  bool assigned(int i, int j) const { return std::max(i, j) < ninited && inited[type_pair(i, j)]; }
  int visc_form;    // the form the pair_style command asked for (computed while mu > 0)
  double mu;
  int wall_noslip;    // wall noslip: viscosity against boundary particles too

 protected:
  FixVCSPH *fix;
  std::vector<char> inited;
  int ninited;
  int type_pair(int i, int j) const { return std::min(i, j) * ninited + std::max(i, j); }
  void allocate();
  static constexpr int WALL_NOSLIP_BIT = 256;    // in the restart file's viscosity form
  template <int VFLAG, int NOSLIP> void viscosity_standard(double **, double **);
  template <int VFLAG, int NOSLIP> void viscosity_laplacian(double **, double **);
  // half of x_ij (x) F_ij (the partner's row holds the other half), LAMMPS's order xx yy zz xy
  // xz yz; inline: once per pair on the steps that ask for the virial
  static void add_virial(double *vir, double dx, double dy, double dz, double fx, double fy,
                         double fz)
  {
    vir[0] += 0.5 * dx * fx;
    vir[1] += 0.5 * dy * fy;
    vir[2] += 0.5 * dz * fz;
    vir[3] += 0.5 * dx * fy;
    vir[4] += 0.5 * dx * fz;
    vir[5] += 0.5 * dy * fz;
  }
  // the Laplacian form's force is along v_j - v_i, not central: its pair sum x_ij (x) F_ij is
  // mu grad v (not symmetric: a shear vx(y) had no xy part), whose symmetric part is mu D, half
  // the Newtonian stress 2 mu D whose divergence the force approximates (div v = 0). It tallies
  // W + W^T, i.e. 2 mu D, so that both forms give the fluid's viscous stress
  static void add_virial_newtonian(double *vir, double dx, double dy, double dz, double fx,
                                   double fy, double fz)
  {
    vir[0] += dx * fx;
    vir[1] += dy * fy;
    vir[2] += dz * fz;
    vir[3] += 0.5 * (dx * fy + dy * fx);
    vir[4] += 0.5 * (dx * fz + dz * fx);
    vir[5] += 0.5 * (dy * fz + dz * fy);
  }
  void tally_row(int i, const double *vir);
};

}    // namespace LAMMPS_NS

#endif
#endif
