/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: volume-controllable SPH for LAMMPS.
   Header-only SPH kernels, shared by the CPU and Kokkos styles.
   ALGORITHM.md 1 (kernels, support 2h) and 5 (viscosity Laplacian).
------------------------------------------------------------------------- */

#ifndef VCSPH_KERNEL_H
#define VCSPH_KERNEL_H

#include <cmath>

#ifndef VCSPH_INLINE
#define VCSPH_INLINE inline
#endif

namespace VCSPH {

enum KernelType { KERNEL_CUBIC = 0, KERNEL_WENDLAND = 1 };

static constexpr double VCSPH_PI = 3.14159265358979323846;

// One kernel of support 2h in dimension dim. All members are plain data so the
// struct can be copied into a Kokkos functor as it is.
struct Kernel {
  int type = KERNEL_WENDLAND;
  int dim = 3;
  double h = 1.0;
  double inv_h = 1.0;
  double sigma = 1.0;         // normalisation of W
  double support = 2.0;       // 2h
  double support_sq = 4.0;    // (2h)^2
  double lap_coeff = 1.0;     // Mueller 2003 viscosity-Laplacian prefactor

  Kernel() = default;
  Kernel(int type_, int dim_, double h_) { setup(type_, dim_, h_); }

  void setup(int type_, int dim_, double h_)
  {
    type = type_;
    dim = dim_;
    h = h_;
    inv_h = 1.0 / h;
    support = 2.0 * h;
    support_sq = support * support;
    const double hd = (dim == 3) ? h * h * h : h * h;
    if (type == KERNEL_CUBIC)
      sigma = (dim == 3) ? 1.0 / (VCSPH_PI * hd) : 10.0 / (7.0 * VCSPH_PI * hd);
    else
      sigma = (dim == 3) ? 21.0 / (16.0 * VCSPH_PI * hd) : 7.0 / (4.0 * VCSPH_PI * hd);
    // viscosity kernel Laplacian with support R = 2h: 45/(pi R^6) (R-r) in 3D,
    // 40/(pi R^5) (R-r) in 2D (Mueller et al. 2003; integral of r^2 lapW over the support is 2d).
    const double R = support;
    lap_coeff = (dim == 3) ? 45.0 / (VCSPH_PI * std::pow(R, 6))
                           : 40.0 / (VCSPH_PI * std::pow(R, 5));
  }

  // W(r) for r >= 0
  VCSPH_INLINE double W(double r) const
  {
    const double q = r * inv_h;
    if (q >= 2.0) return 0.0;
    if (type == KERNEL_CUBIC) {
      if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
      const double t = 2.0 - q;
      return sigma * 0.25 * t * t * t;
    }
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return sigma * t2 * t2 * (2.0 * q + 1.0);
  }

  // dW/dr for r >= 0 (non-positive)
  VCSPH_INLINE double dWdr(double r) const
  {
    const double q = r * inv_h;
    if (q >= 2.0) return 0.0;
    if (type == KERNEL_CUBIC) {
      if (q < 1.0) return sigma * inv_h * (-3.0 * q + 2.25 * q * q);
      const double t = 2.0 - q;
      return -0.75 * sigma * inv_h * t * t;
    }
    const double t = 1.0 - 0.5 * q;
    return -5.0 * sigma * inv_h * q * t * t * t;
  }

  // W and dW/dr together (one evaluation of q per pair)
  VCSPH_INLINE void eval(double r, double &w, double &dw) const
  {
    const double q = r * inv_h;
    if (q >= 2.0) {
      w = dw = 0.0;
      return;
    }
    if (type == KERNEL_CUBIC) {
      if (q < 1.0) {
        w = sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
        dw = sigma * inv_h * (-3.0 * q + 2.25 * q * q);
      } else {
        const double t = 2.0 - q;
        w = sigma * 0.25 * t * t * t;
        dw = -0.75 * sigma * inv_h * t * t;
      }
      return;
    }
    const double t = 1.0 - 0.5 * q;
    const double t3 = t * t * t;
    w = sigma * t3 * t * (2.0 * q + 1.0);
    dw = -5.0 * sigma * inv_h * q * t3;
  }

  // Mueller 2003 viscosity-kernel Laplacian (ALGORITHM.md 5), support 2h
  VCSPH_INLINE double lapW(double r) const
  { return (r < support) ? lap_coeff * (support - r) : 0.0; }
};

}    // namespace VCSPH

#endif
