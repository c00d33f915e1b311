/* -*- c++ -*- ----------------------------------------------------------
   VCSPH: per-pair arithmetic shared by the CPU and Kokkos styles.
------------------------------------------------------------------------- */

#ifndef VCSPH_PAIR_MATH_H
#define VCSPH_PAIR_MATH_H

#ifndef VCSPH_INLINE
#define VCSPH_INLINE inline
#endif

namespace VCSPH {

enum ViscosityType { VISC_NONE = 0, VISC_STANDARD = 1, VISC_LAPLACIAN = 2 };

// Pressure force on i, ALGORITHM.md 5 (paper Eq. 10), written with varphi = V phi:
// F_i = - sum_j V_i V_j (q_i + q_j) gradW_ij with the per-atom half q = p/varphi^2
// (pressure_half), taken once per atom. The bracket q_i + q_j is symmetric in i and j, so
// F_ij = -F_ji bit for bit: momentum is conserved.
VCSPH_INLINE double pressure_half(double p, double vphi)
{ return p / (vphi * vphi); }

// Unweighted form (Solenthaler & Pajarola 2008, keyword density unweighted): with
// phi = sum_j W_ij and varphi = V_i phi_i, F_i = - sum_j (q_i + q_j) gradW_ij with
// q = V^2 p/varphi^2; still symmetric in i and j.
VCSPH_INLINE double pressure_half_sp08(double V, double p, double vphi)
{ return V * V * p / (vphi * vphi); }

// Boundary term, ALGORITHM.md 6: one-term form F_i = -V_i V_b p_i/varphi_i^2 gradW_ib.
VCSPH_INLINE double pressure_bracket_boundary(double pi, double vphi_i)
{ return pressure_half(pi, vphi_i); }

// Standard SPH viscosity, ALGORITHM.md 5:
// F_i = 2(d+2) mu sum_j V_i V_j [(v_i - v_j).x_ij / (|x_ij|^2 + 0.01 h^2)] gradW_ij.
// Returns the scalar that multiplies V_i V_j gradW_ij (without the 2(d+2) mu factor).
VCSPH_INLINE double visc_standard_scalar(double vdotx, double rsq, double hsq)
{ return vdotx / (rsq + 0.01 * hsq); }

// Mueller 2003 Laplacian form on the Eq. 8 density, ALGORITHM.md 5:
// F_i = mu sum_j (v_j - v_i) lapW_ij / (phi_i phi_j), phi = varphi / V.
VCSPH_INLINE double visc_laplacian_scalar(double lapw, double phi_i, double phi_j)
{ return lapw / (phi_i * phi_j); }

}    // namespace VCSPH

#endif
