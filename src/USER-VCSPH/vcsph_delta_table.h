/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: volume-controllable SPH for LAMMPS.
   Lattice sums and the delta(V) table (ALGORITHM.md 3 and 4).
   Header-only, no LAMMPS dependency: the Python tests and the Kokkos
   styles use the same code.
------------------------------------------------------------------------- */

#ifndef VCSPH_DELTA_TABLE_H
#define VCSPH_DELTA_TABLE_H

#include "vcsph_kernel.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace VCSPH {

// Sums over a prototype particle in a filled square/cubic lattice of spacing
// l = V^(1/d) (ALGORITHM.md 4).
struct LatticeSums {
  double S = 0.0;             // sum_j |gradW_0j|^2, j != 0
  double sigma_lat = 0.0;     // sum_j V W_0j, self included
  double lambda_max = 0.0;    // max_k |sum_j sin(k.r_j) gradW_0j|^2
  int neighbors = 0;          // lattice points inside the support, self excluded
};

// kgrid: points per axis of the Brillouin-zone grid (41 in 2D, 17 in 3D give < 1 %)
inline LatticeSums lattice_sums(const Kernel &k, double V, int kgrid)
{
  LatticeSums out;
  const int d = k.dim;
  const double l = std::pow(V, 1.0 / d);
  const int n = (int) std::ceil(k.support / l);
  std::vector<double> rx, ry, rz, gx, gy, gz;
  out.sigma_lat = V * k.W(0.0);
  for (int a = -n; a <= n; a++)
    for (int b = -n; b <= n; b++)
      for (int c = (d == 3 ? -n : 0); c <= (d == 3 ? n : 0); c++) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double x = a * l, y = b * l, z = c * l;
        const double r = std::sqrt(x * x + y * y + z * z);
        if (r >= k.support) continue;
        double w, dw;
        k.eval(r, w, dw);
        out.sigma_lat += V * w;
        out.S += dw * dw;
        out.neighbors++;
        // sin(k.r) gradW is even in r: of each pair r, -r the lexicographically positive one,
        // counted twice in the lambda sum below
        if (!(a > 0 || (a == 0 && (b > 0 || (b == 0 && c > 0))))) continue;
        // gradW_0j = dW/dr (x_0 - x_j)/r with x_0 = 0
        const double s = -dw / r;
        rx.push_back(x);
        ry.push_back(y);
        rz.push_back(z);
        gx.push_back(s * x);
        gy.push_back(s * y);
        gz.push_back(s * z);
      }
  // lambda_max over the grid of nk^d wave vectors in [-pi/l, pi/l]^d. The square/cubic
  // lattice is symmetric under sign changes and permutations of the axes, which map the grid
  // onto itself and |sum_j sin(k.r_j) gradW_0j|^2 onto its own value: the wedge
  // kx >= ky (>= kz) >= 0 of the grid has the same maximum for 1/8 (1/48 in 3D) of the cost
  const double kmax = VCSPH_PI / l;
  const int nk = std::max(kgrid, 2);
  const int half = nk / 2;    // index of the first k >= 0 (k = 0 itself where nk is odd)
  auto kof = [&](int a) {
    return kmax * (2.0 * a / (nk - 1) - 1.0);
  };
  for (int a = half; a < nk; a++)
    for (int b = half; b <= a; b++)
      for (int c = (d == 3 ? half : 0); c <= (d == 3 ? b : 0); c++) {
        const double kx = kof(a), ky = kof(b), kz = (d == 3) ? kof(c) : 0.0;
        double sx = 0.0, sy = 0.0, sz = 0.0;
        for (std::size_t j = 0; j < rx.size(); j++) {
          const double sn = std::sin(kx * rx[j] + ky * ry[j] + kz * rz[j]);
          sx += sn * gx[j];
          sy += sn * gy[j];
          sz += sn * gz[j];
        }
        out.lambda_max = std::max(out.lambda_max, 4.0 * (sx * sx + sy * sy + sz * sz));
      }
  return out;
}

// deltahat(V) = min(1/(2 V^2 S), omega/(V^2 lambda_max))  (ALGORITHM.md 4)
inline double deltahat_from_sums(const LatticeSums &s, double V, double omega)
{
  const double bare = 1.0 / (2.0 * V * V * s.S);
  if (s.lambda_max <= 0.0) return bare;
  return std::min(bare, omega / (V * V * s.lambda_max));
}

// Read-only view of a DeltaTable's nodes: plain pointers and VCSPH_INLINE lookups, so a device
// kernel (Kokkos: pointers into a View) runs the same interpolation as the CPU (ALGORITHM.md 4).
struct DeltaTableView {
  int nsample;
  double lnva, dlnv, kfirst;    // node i at ln V = lnva + (kfirst + i) dlnv
  const double *ln_delta, *ln_sigma, *ln_S;

  // interpolated deltahat and sigma_lat at V (V inside the table)
  VCSPH_INLINE void lookup(double V, double &deltahat, double &sigma_lat) const
  {
    int i;
    double f;
    locate(V, i, f);
    deltahat = std::exp(ln_delta[i] + f * (ln_delta[i + 1] - ln_delta[i]));
    sigma_lat = std::exp(ln_sigma[i] + f * (ln_sigma[i + 1] - ln_sigma[i]));
  }

  VCSPH_INLINE double S(double V) const
  {
    int i;
    double f;
    locate(V, i, f);
    return std::exp(ln_S[i] + f * (ln_S[i + 1] - ln_S[i]));
  }

  VCSPH_INLINE void locate(double V, int &i, double &f) const
  {
    // grid position from the anchor, not from the table's first node: every table that holds V
    // finds the same node and fraction, bit for bit (extended or rebuilt tables agree exactly)
    const double u = (std::log(V) - lnva) / dlnv;
    const double k = std::floor(u) - kfirst;
    i = !(k >= 0.0) ? 0 : (k > nsample - 2 ? nsample - 2 : (int) k);    // NaN: node 0, no UB
    f = u - (kfirst + i);
  }
};

// Table of ln deltahat, ln sigma_lat and ln S against ln V, linear in log-log; built on the
// host, read through view().
class DeltaTable {
 public:
  int nsample = 0;
  double lnva = 0.0, dlnv = 1.0, kfirst = 0.0;    // node i at ln V = lnv(i)
  std::vector<double> ln_delta, ln_sigma, ln_S;

  // samples_per_doubling: 16 (ALGORITHM.md 4: 8 give 0.35 % in 2D, "use 16").
  // Nodes on the fixed grid ln(V / vanchor) = k dlnv, vanchor a volume of the scene (fix vcsph:
  // its l^d): any table that covers V interpolates it the same way, so extending the table or
  // rebuilding it after a restart changes nothing; the grid does not depend on the unit system
  // (a grid anchored at V = 1 did); and vanchor itself is a node, looked up exactly.
  // about how many sin() terms build() evaluates for these arguments: per sample, the wave
  // vectors of the grid's wedge times half the lattice points in the support (setup time is
  // about 20 ns per term on a 2026 Xeon core), so that a long build can be announced; with
  // nparts, the largest share of build(..., part, nparts)
  static double cost(const Kernel &k, double vmin, double vmax, int samples_per_doubling, int kgrid,
                     int nparts = 1)
  {
    const double n = std::max(samples_per_doubling * std::log2(vmax / vmin), 0.0) + 3.0;
    const double share = std::ceil(n / nparts) / n;
    const double g = (double) std::max(kgrid, 2);
    const double ball = (k.dim == 3) ? 4.0 / 3.0 * VCSPH_PI * std::pow(k.support, 3)
                                     : VCSPH_PI * k.support * k.support;
    const double wedge = (k.dim == 3) ? g * g * g / 48.0 : g * g / 8.0;
    // half the lattice points, ball / (2 V), averaged over the log-spaced samples
    const double ln = std::log(vmax / vmin);
    const double inv_v = ln > 1e-12 ? (1.0 / vmin - 1.0 / vmax) / ln : 1.0 / vmin;
    return share * n * wedge * 0.5 * ball * inv_v;
  }

  // part/nparts: fill only the samples i with i % nparts == part, the others 0, so that MPI
  // ranks can share the work and sum the tables (x + 0 = x: the same bits as one build)
  void build(const Kernel &k, double vmin, double vmax, int samples_per_doubling, double omega,
             int kgrid, double vanchor = 1.0, int part = 0, int nparts = 1)
  {
    dlnv = std::log(2.0) / samples_per_doubling;
    lnva = std::log(vanchor);
    const long k0 = (long) std::floor((std::log(vmin) - lnva) / dlnv) - 1;
    const long k1 = (long) std::ceil((std::log(vmax) - lnva) / dlnv) + 1;
    kfirst = (double) k0;
    nsample = (int) std::max(2L, k1 - k0 + 1);
    ln_delta.assign(nsample, 0.0);
    ln_sigma.assign(nsample, 0.0);
    ln_S.assign(nsample, 0.0);
    for (int i = part; i < nsample; i += nparts) {
      const double V = std::exp(lnv(i));
      const LatticeSums s = lattice_sums(k, V, kgrid);
      ln_delta[i] = std::log(deltahat_from_sums(s, V, omega));
      ln_sigma[i] = std::log(s.sigma_lat);
      ln_S[i] = std::log(s.S);
    }
  }

  DeltaTableView view() const
  {
    return DeltaTableView{nsample,         lnva,       dlnv, kfirst, ln_delta.data(),
                          ln_sigma.data(), ln_S.data()};
  }

  double lnv(int i) const { return lnva + (kfirst + i) * dlnv; }
  double vmin() const { return std::exp(lnv(0)); }
  double vmax() const { return std::exp(lnv(nsample - 1)); }
  bool covers(double V) const { return V >= vmin() * (1.0 - 1e-12) && V <= vmax() * (1.0 + 1e-12); }
  void lookup(double V, double &deltahat, double &sigma_lat) const
  { view().lookup(V, deltahat, sigma_lat); }
  double S(double V) const { return view().S(V); }
};

}    // namespace VCSPH

#endif
