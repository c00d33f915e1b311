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

  VCSPH::Kernel *kernel;    // shared with fix vcsph
  double h;
  static constexpr double DEFAULT_H_OVER_L =
      1.2;    // h without an h argument: 1.2 x lattice spacing
  int kernel_type;
  // LAMMPS set up type pair (i, j) for this style at the last init (init_one): all pairs, or
  // under pair_style hybrid those the map gives to vcsph
  bool assigned(int i, int j) const
  { return std::max(i, j) < ninited && inited[std::min(i, j) * ninited + std::max(i, j)]; }
  int visc_form;    // the form the pair_style command asked for (computed while mu > 0)
  double mu;

 protected:
  FixVCSPH *fix;
  std::vector<char> inited;
  int ninited;
  void allocate();
  template <int VFLAG> void viscosity_standard(double **, double **);
  template <int VFLAG> void viscosity_laplacian(double **, double **);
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
  // the same for a force that is not central (the Laplacian form's, along v_j - v_i): the
  // symmetric part of x_ij (x) F_ij, so that a shear vx(y) and a shear vy(x) tally alike; for a
  // central force it is the tensor above
  static void add_virial_sym(double *vir, double dx, double dy, double dz, double fx, double fy,
                             double fz)
  {
    vir[0] += 0.5 * dx * fx;
    vir[1] += 0.5 * dy * fy;
    vir[2] += 0.5 * dz * fz;
    vir[3] += 0.25 * (dx * fy + dy * fx);
    vir[4] += 0.25 * (dx * fz + dz * fx);
    vir[5] += 0.25 * (dy * fz + dz * fy);
  }
  void tally_row(int i, const double *vir);
};

}    // namespace LAMMPS_NS

#endif
#endif
