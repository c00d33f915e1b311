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
  int visc_form;    // the form the pair_style command asked for (computed while mu > 0)
  double mu;

 protected:
  FixVCSPH *fix;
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
  void tally_row(int i, const double *vir);
};

}    // namespace LAMMPS_NS

#endif
#endif
