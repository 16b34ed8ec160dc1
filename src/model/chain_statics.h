// Internal: the statics an object of N links needs beyond its contacts'
// kinematics (chain_geometry.h): where its hanging links hang, and the
// small Newton solver that finds it (and the simulator's closures).
#ifndef CRADLE_SRC_MODEL_CHAIN_STATICS_H_
#define CRADLE_SRC_MODEL_CHAIN_STATICS_H_

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "cradle/model.h"
#include "cradle/state.h"
#include "model/chain_geometry.h"
#include "util/csv.h"

namespace cradle {
namespace internal {

// Newton's method on a square system r(z) = 0 with a central-difference
// Jacobian: the closures are smooth and the previous row's solution is
// close. False with the reason when the Jacobian's smallest singular value
// falls below min_singular_value or it does not converge; `system` and
// `bound` name the equations and the bound in the message.
template <typename Residual>
bool SolveNewton(const Residual& residual, double min_singular_value, Eigen::VectorXd* z,
                 std::string* problem, const char* system = "closures' Jacobian",
                 const char* bound = "min_abs_sin") {
  const Eigen::Index n = z->size();
  Eigen::VectorXd r(n), plus(n), minus(n);
  for (int iteration = 0; iteration < 50; ++iteration) {
    residual(*z, &r);
    Eigen::MatrixXd jacobian(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double h = 1e-7 * std::max(1.0, std::abs((*z)(i)));
      Eigen::VectorXd probe = *z;
      probe(i) += h;
      residual(probe, &plus);
      probe(i) -= 2.0 * h;
      residual(probe, &minus);
      jacobian.col(i) = (plus - minus) / (2.0 * h);
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian,
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double smallest = svd.singularValues()(n - 1);
    if (!(smallest >= min_singular_value)) {
      std::ostringstream why;
      why << "a singular configuration (smallest singular value " << smallest
          << " of the " << system << ", below " << bound << " " << min_singular_value << ")";
      *problem = why.str();
      return false;
    }
    const Eigen::VectorXd step = svd.solve(-r);
    *z += step;
    if (step.lpNorm<Eigen::Infinity>() < 1e-14 * std::max(1.0, z->lpNorm<Eigen::Infinity>())) {
      residual(*z, &r);
      if (r.lpNorm<Eigen::Infinity>() < 1e-11) return true;
    }
  }
  residual(*z, &r);
  if (r.lpNorm<Eigen::Infinity>() < 1e-11) return true;
  *problem = "closures that Newton's method does not close (residual " +
             FormatNumber(r.lpNorm<Eigen::Infinity>()) + ")";
  return false;
}

// An angle in [-pi, pi].
inline double WrapAngle(double angle) { return std::remainder(angle, 4.0 * kHalfPi); }

// The hanging links' angles (StateLayout::hanging_links() order) of the
// configuration with contact angles `theta` and lengths `l`. A
// frictionless joint leaves its link hanging along gravity from it (a link
// before the contacted ones points from its free end to its joint, so
// against gravity); stiff joints hold their links where, for each joint,
// the stiffness moment k (phi_(j+1) - phi_j - rest) balances the moment of
// the weight beyond it (solved by Newton's method from `angles`, or from
// hanging straight down when `angles` is empty). False with the reason
// when that does not converge.
bool HangingAngles(const Model& model, const ChainGeometry& geometry, const StateLayout& layout,
                   const std::vector<double>& theta, const std::vector<double>& l,
                   std::vector<double>* angles, std::string* problem);

// The balance HangingAngles solves, one moment per hanging link (N m, about
// its joint: the stiffness moment plus that of the weight beyond it; zero
// at the solution) at contact angles `theta`, lengths `l` and hanging
// angles `angles` (StateLayout::hanging_links() order).
void HangingMoments(const Model& model, const ChainGeometry& geometry, const StateLayout& layout,
                    const double* theta, const double* l, const double* angles, double* moments);

// The derivatives of HangingAngles' solution `angles` by the contact angles
// and by the lengths (rows: hanging links; columns: contacts), by the
// implicit function theorem on the balance, dz/dq = -(dr/dz)^-1 dr/dq, its
// derivatives by central differences: no solve is repeated. Zero where
// every joint that carries a hanging link is frictionless.
bool HangingAngleDerivatives(const Model& model, const ChainGeometry& geometry,
                             const StateLayout& layout, const std::vector<double>& theta,
                             const std::vector<double>& l, const std::vector<double>& angles,
                             Eigen::MatrixXd* by_theta, Eigen::MatrixXd* by_l,
                             std::string* problem);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_CHAIN_STATICS_H_
