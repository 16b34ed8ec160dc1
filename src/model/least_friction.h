// Internal: the forces on an object of N links on M arms over every
// distribution in equilibrium, and the least friction that holds it (the
// multi-link design note's rule).
//
// Every link's force and moment balance (3 N equations; moments about the
// base frame's origin) in the unknowns z = (N_1, F_1, ..., N_M, F_M, J_1,
// ..., J_(N-1)): at contact k the arm pushes along n(theta_k) with N_k and
// friction acts along the link, towards the joint l_k measures to (u_k of
// chain_geometry.h), with F_k; J_j is the force of link j on link j + 1 at
// joint j (x, y; -J_j on link j); gravity at every link's centre of mass; a
// stiff joint's torque k (phi_(j+1) - phi_j - rest) on link j and its
// opposite on link j + 1:
//
//   A z = b
//
// Its solutions are z = z_0 + V s (V the null space, s in R^p, p the
// indeterminacy: 0 on two arms, 1 for three links on three arms, 2 with a
// third contact on one of two links). The least friction coefficient that
// holds the object over the family with every N_k >= 0 is
//
//   mu_req = min over s of max_k |F_k(s)| / N_k(s)
//
// found by bisection on mu over the linear feasibility problems
//   F_k(s) - mu N_k(s) <= 0,  -F_k(s) - mu N_k(s) <= 0,  -N_k(s) <= 0
// (each solved by enumerating the vertices of its polytope in s, boxed).
// A configuration whose balances have no solution (a mechanism: a joint
// that cannot be held without torque) fails with a message.
#ifndef CRADLE_SRC_MODEL_LEAST_FRICTION_H_
#define CRADLE_SRC_MODEL_LEAST_FRICTION_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"
#include "model/chain_geometry.h"

namespace cradle {
namespace internal {

struct EquilibriumFamily {
  Eigen::MatrixXd a;        // 3 N x (2 M + 2 (N - 1))
  Eigen::VectorXd b;
  Eigen::VectorXd z0;       // a particular solution (least norm)
  Eigen::MatrixXd null;     // V: columns span the solutions' differences
  double residual = 0.0;    // |A z0 - b|_inf
};

// The balances at a configuration (every link's angle and every joint) with
// contact angles `theta`. False with a message where they have no solution
// (residual above 1e-9 of the weight) or the model has no masses.
bool EquilibriumFamilyAt(const Model& model, const ChainGeometry& geometry,
                         const std::vector<double>& theta,
                         const ChainConfiguration<double>& configuration,
                         EquilibriumFamily* family, std::string* problem);

// The least friction and the distribution that reaches it.
struct LeastFriction {
  double coefficient = 0.0;              // mu_req; +infinity: no distribution has N >= 0
  int indeterminacy = 0;                 // p
  std::vector<double> normal_n, friction_n;  // per contact, at that distribution
};

// mu_req of `family` (M contacts), to the feasibility tolerance (1e-9 of
// the largest force) over the smallest normal force.
bool SolveLeastFriction(const EquilibriumFamily& family, int contacts, LeastFriction* out,
                        std::string* problem);

// |F_k| / N_k of a distribution: 0 for a contact it unloads (N_k = F_k =
// 0), +infinity for one that would pull.
double ContactDemand(const LeastFriction& forces, int k);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_LEAST_FRICTION_H_
