#include "limo/sim/world/tire_model.hpp"

#include <algorithm>
#include <cmath>

namespace limo::sim::world {

namespace {

/// B of the Magic Formula y = D sin(C atan(B x)) so that the peak lies at x = 1:
/// the peak is where C atan(B x) = pi/2, i.e. B = tan(pi / (2C)).
double stiffnessFactor(double c) {
  return std::tan(M_PI / (2.0 * c));
}

}  // namespace

double slipRatio(const TireKinematics& k, const TireParams& p) {
  return (k.omega_r - k.vx) / std::max(std::abs(k.vx), p.min_speed);
}

double slipAngle(const TireKinematics& k, const TireParams& p) {
  return std::atan2(k.vy, std::max(std::abs(k.vx), p.min_speed));
}

TireForce tireForceFromSlip(double kappa, double alpha, double fz, double mu, const TireParams& p) {
  TireForce out;
  out.kappa = kappa;
  out.alpha = alpha;
  if (fz <= 0.0 || mu <= 0.0) return out;
  // Normalised slips (Pacejka §4.3.2): 1 = the peak of each pure-slip curve.
  const double sx = kappa / p.kappa_peak;
  const double sy = std::tan(alpha) / std::tan(p.alpha_peak);
  const double rho = std::hypot(sx, sy);
  if (rho < 1e-12) return out;
  const double c = p.shape_c;
  const double f = mu * fz * std::sin(c * std::atan(stiffnessFactor(c) * rho));
  out.fx = p.mu_x_scale * f * sx / rho;
  out.fy = -p.mu_y_scale * f * sy / rho;  // the force opposes the sliding direction
  return out;
}

TireForce computeTireForce(const TireKinematics& k, double fz, double mu, const TireParams& p) {
  return tireForceFromSlip(slipRatio(k, p), slipAngle(k, p), fz, mu, p);
}

}  // namespace limo::sim::world
