/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: granular arithmetic (ALGORITHM.md 8), header-only, shared by the CPU
   and Kokkos styles. Stress s: symmetric, deviatoric, positive in tension,
   stored as xx yy zz xy xz yz.
------------------------------------------------------------------------- */

#ifndef VCSPH_GRANULAR_H
#define VCSPH_GRANULAR_H

#include <cmath>

#ifndef VCSPH_INLINE
#define VCSPH_INLINE inline
#endif

namespace VCSPH {

struct DruckerPrager {
  double alpha = 0.0;    // bui: tan(phi) / sqrt(9 + 12 tan^2 phi); shear: tan(phi) / 3
  double kfac = 0.0;     // bui: 3 / sqrt(9 + 12 tan^2 phi); shear: 1 (k_c = kfac * c)
  // bui: the plane-strain match of Bui et al. 2008 (ALGORITHM.md 8); shear: the cone that
  // gives Mohr-Coulomb tau = c + sigma_n tan(phi) in simple shear with p = sigma_n, so that
  // an infinite slope fails at phi instead of atan(3 alpha)
  void setup(double phi_rad, bool shear = false)
  {
    const double t = std::tan(phi_rad);
    const double q = std::sqrt(9.0 + 12.0 * t * t);
    alpha = shear ? t / 3.0 : t / q;
    kfac = shear ? 1.0 : 3.0 / q;
  }
};

// remove the trace: the volumetric part belongs to the pressure
VCSPH_INLINE void deviator(double *s, int dim)
{
  const double m = (s[0] + s[1] + (dim == 3 ? s[2] : 0.0)) / 3.0;
  s[0] -= m;
  s[1] -= m;
  s[2] = (dim == 3) ? s[2] - m : -m;    // plane strain: s_zz carries -trace/3 in 2D
}

// one pair's part of the velocity gradient, ALGORITHM.md 8: L_i += V_j (v*_j - v*_i) (x) gradW_ij
VCSPH_INLINE void velocity_gradient_pair(double L[3][3], double Vj, const double *vi,
                                         const double *vj, const double *g)
{
  for (int a = 0; a < 3; a++) {
    const double dv = Vj * (vj[a] - vi[a]);
    for (int b = 0; b < 3; b++) L[a][b] += dv * g[b];
  }
}

// the deviatoric strain rate dev((L + L^T)/2), ALGORITHM.md 8 (plane strain in 2D)
VCSPH_INLINE void deviatoric_strain_rate(const double L[3][3], int dim, double *ds)
{
  ds[0] = L[0][0];
  ds[1] = L[1][1];
  ds[2] = L[2][2];
  ds[3] = 0.5 * (L[0][1] + L[1][0]);
  ds[4] = 0.5 * (L[0][2] + L[2][0]);
  ds[5] = 0.5 * (L[1][2] + L[2][1]);
  if (dim == 2) ds[2] = ds[4] = ds[5] = 0.0;
  deviator(ds, dim);
}

// stress correction factor Dinv(V) = 2 d rho_rest dt delta(V), delta = deltahat / dt^2
// (ALGORITHM.md 8), times the deck's scale factor
VCSPH_INLINE double stress_factor(double scale, int dim, double rho_rest, double dhat, double dt)
{ return scale * 2.0 * dim * rho_rest * dhat / dt; }

// Jaumann rotation of a kept stress over one step (objective rate, Bui et al. 2008):
// s += dt (W s - s W), W = (L - L^T)/2 the spin of L_ab = dv_a/dx_b. Without it a stress that
// carries over between steps stays fixed in space while the material turns.
VCSPH_INLINE void jaumann_rotate(double *s, const double L[3][3], double dt)
{
  const double S[3][3] = {{s[0], s[3], s[4]}, {s[3], s[1], s[5]}, {s[4], s[5], s[2]}};
  double W[3][3];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) W[a][b] = 0.5 * (L[a][b] - L[b][a]);
  double R[3][3];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) {
      double r = 0.0;
      for (int c = 0; c < 3; c++) r += W[a][c] * S[c][b] - S[a][c] * W[c][b];
      R[a][b] = r;
    }
  s[0] += dt * R[0][0];
  s[1] += dt * R[1][1];
  s[2] += dt * R[2][2];
  s[3] += dt * R[0][1];
  s[4] += dt * R[0][2];
  s[5] += dt * R[1][2];
}

// radial return onto the Drucker-Prager cone with cohesion c (Bui et al. 2008):
// sqrt(J2) <= k_c - alpha I1, I1 = -3 p. Returns 1 if the stress was scaled (yielded).
// tiny: a stress at the round-off of the pressure solve (roundoff_stress); a cone no wider
// counts as its apex and a shear no larger as none, so that neither the cut-off nor the
// yielded flag follows round-off in p or s (p = 0 exactly or 1e-10 Pa in a mirrored run)
VCSPH_INLINE int dp_return(double *s, double p, double c, const DruckerPrager &dp, double tiny)
{
  const double J2 =
      0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) + s[3] * s[3] + s[4] * s[4] + s[5] * s[5];
  const double lim = dp.kfac * c + dp.alpha * 3.0 * p;
  const double r = std::sqrt(J2);
  if (lim <= tiny) {    // tension cut-off: nothing to carry shear
    for (int k = 0; k < 6; k++) s[k] = 0.0;
    return r > tiny;
  }
  if (r <= lim) return 0;
  const double f = lim / r;
  for (int k = 0; k < 6; k++) s[k] *= f;
  return 1;
}

// friction force of ALGORITHM.md 5 (paper Eq. 11):
// F_i += V_i V_j (s_i/varphi_i^2 + s_j/varphi_j^2) . gradW_ij
VCSPH_INLINE void friction_pair(const double *si, double vi2inv, const double *sj, double vj2inv,
                                double vv, const double *g, double *f)
{
  double b[6];
  for (int k = 0; k < 6; k++) b[k] = vv * (si[k] * vi2inv + sj[k] * vj2inv);
  f[0] += b[0] * g[0] + b[3] * g[1] + b[4] * g[2];
  f[1] += b[3] * g[0] + b[1] * g[1] + b[5] * g[2];
  f[2] += b[4] * g[0] + b[5] * g[1] + b[2] * g[2];
}

// Coulomb friction against boundary particles (ALGORITHM.md 6): the wall's normal impulse
// dt|F_b|/m removes at most mu times as much tangential velocity (Zhu & Bridson 2005 style);
// fb: the boundary part of the pressure force on the particle
VCSPH_INLINE void coulomb_wall(double *vel, const double *fb, double mu, double dt, double m,
                               int dim)
{
  const double fn = std::sqrt(fb[0] * fb[0] + fb[1] * fb[1] + fb[2] * fb[2]);
  if (fn <= 0.0) return;
  const double n[3] = {fb[0] / fn, fb[1] / fn, fb[2] / fn};
  const double vn = vel[0] * n[0] + vel[1] * n[1] + vel[2] * n[2];
  double vt[3];
  for (int d = 0; d < 3; d++) vt[d] = vel[d] - vn * n[d];
  const double vtn = std::sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
  if (vtn <= 0.0) return;
  const double r = mu * dt * fn / m / vtn;
  const double red = 1.0 < r ? 1.0 : r;
  for (int d = 0; d < dim; d++) vel[d] -= red * vt[d];
}

}    // namespace VCSPH

#endif
