// Test driver for the header-only pieces (vcsph_kernel.h, vcsph_delta_table.h).
// Built and run by tests/test_kernel_table.py; prints plain numbers.
//   table_probe kernel TYPE DIM H           -> normalisation, max |dW/dr - FD|, max |gradW_ij + gradW_ji|
//   table_probe sums TYPE DIM H V KGRID     -> S sigma_lat lambda_max deltahat neighbors
//   table_probe table TYPE DIM H VMIN VMAX SAMPLES KGRID
//        -> node lines "N V deltahat sigma_lat S" and midpoint lines "M V deltahat sigma_lat S"
#include "vcsph_delta_table.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

using namespace VCSPH;

static int ktype(const char *s)
{
  return strcmp(s, "cubic") == 0 ? KERNEL_CUBIC : KERNEL_WENDLAND;
}

int main(int argc, char **argv)
{
  if (argc < 5) return 2;
  const Kernel k(ktype(argv[2]), atoi(argv[3]), atof(argv[4]));
  if (strcmp(argv[1], "kernel") == 0) {
    // radial midpoint quadrature of W over the support
    const int n = 200000;
    const double dr = k.support / n;
    double integral = 0.0, fd_err = 0.0;
    for (int i = 0; i < n; i++) {
      const double r = (i + 0.5) * dr;
      const double shell = (k.dim == 3) ? 4.0 * VCSPH_PI * r * r : 2.0 * VCSPH_PI * r;
      integral += k.W(r) * shell * dr;
      if (i % 100 == 0 && r > 1e-3 * k.h && r < k.support - 1e-3 * k.h) {
        const double e = 1e-6 * k.h;
        const double fd = (k.W(r + e) - k.W(r - e)) / (2 * e);
        fd_err = fmax(fd_err, fabs(fd - k.dWdr(r)) * k.h / k.W(0.0));
      }
    }
    // gradW_ij = dW/dr (x_i - x_j)/r must be exactly -gradW_ji
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-k.support, k.support);
    double asym = 0.0;
    for (int t = 0; t < 10000; t++) {
      double xi[3] = {u(rng), u(rng), u(rng)}, xj[3] = {u(rng), u(rng), u(rng)};
      double dij[3], dji[3], rij = 0, rji = 0;
      for (int d = 0; d < 3; d++) {
        dij[d] = xi[d] - xj[d];
        dji[d] = xj[d] - xi[d];
        rij += dij[d] * dij[d];
        rji += dji[d] * dji[d];
      }
      rij = sqrt(rij), rji = sqrt(rji);
      for (int d = 0; d < 3; d++)
        asym = fmax(asym, fabs(k.dWdr(rij) / rij * dij[d] + k.dWdr(rji) / rji * dji[d]));
    }
    printf("%.15g %.6g %.6g\n", integral, fd_err, asym);
    return 0;
  }
  if (strcmp(argv[1], "sums") == 0 && argc >= 7) {
    const LatticeSums s = lattice_sums(k, atof(argv[5]), atoi(argv[6]));
    printf("%.15g %.15g %.15g %.15g %d\n", s.S, s.sigma_lat, s.lambda_max,
           deltahat_from_sums(s, atof(argv[5]), 1.0), s.neighbors);
    return 0;
  }
  if (strcmp(argv[1], "table") == 0 && argc >= 9) {
    DeltaTable t;
    t.build(k, atof(argv[5]), atof(argv[6]), atoi(argv[7]), 1.0, atoi(argv[8]));
    for (int i = 0; i < t.nsample; i++) {
      const double V = exp(t.lnv0 + i * t.dlnv);
      double dh, sl;
      t.lookup(V, dh, sl);
      printf("N %.15g %.15g %.15g %.15g\n", V, dh, sl, t.S(V));
    }
    for (int i = 0; i + 1 < t.nsample; i++) {
      const double V = exp(t.lnv0 + (i + 0.5) * t.dlnv);
      double dh, sl;
      t.lookup(V, dh, sl);
      printf("M %.15g %.15g %.15g %.15g\n", V, dh, sl, t.S(V));
    }
    return 0;
  }
  return 2;
}
