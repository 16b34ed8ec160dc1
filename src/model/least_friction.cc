#include "model/least_friction.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "Eigen/Dense"
#include "util/csv.h"

namespace cradle {
namespace internal {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Whether some s with |s_i| <= box meets every row of c s <= d (to `tol`):
// a nonempty bounded polytope has a vertex, where p of its constraints are
// active; every p-subset is tried. With `middle`, every vertex is found and
// `point` gets their mean (the middle of the polytope); else the first.
bool Feasible(const Eigen::MatrixXd& c, const Eigen::VectorXd& d, double box, double tol,
              Eigen::VectorXd* point, bool middle = false) {
  const int p = static_cast<int>(c.cols());
  // The box's faces join the constraints.
  Eigen::MatrixXd all(c.rows() + 2 * p, p);
  Eigen::VectorXd limit(c.rows() + 2 * p);
  all.topRows(c.rows()) = c;
  limit.head(c.rows()) = d;
  for (int i = 0; i < p; ++i) {
    all.row(c.rows() + 2 * i).setZero();
    all(c.rows() + 2 * i, i) = 1.0;
    limit(c.rows() + 2 * i) = box;
    all.row(c.rows() + 2 * i + 1).setZero();
    all(c.rows() + 2 * i + 1, i) = -1.0;
    limit(c.rows() + 2 * i + 1) = box;
  }
  const int rows = static_cast<int>(all.rows());
  std::vector<int> pick(p);
  for (int i = 0; i < p; ++i) pick[i] = i;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(p), first;
  int found = 0;
  while (true) {
    Eigen::MatrixXd m(p, p);
    Eigen::VectorXd r(p);
    for (int i = 0; i < p; ++i) {
      m.row(i) = all.row(pick[i]);
      r(i) = limit(pick[i]);
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(m);
    if (lu.isInvertible()) {
      const Eigen::VectorXd s = lu.solve(r);
      if (((all * s - limit).array() <= tol).all()) {
        if (!middle) {
          *point = s;
          return true;
        }
        if (first.size() == 0) first = s;
        // A vertex on the box belongs to no distribution (the face runs on
        // without bound): left out of the middle.
        if (s.lpNorm<Eigen::Infinity>() < 0.5 * box) {
          sum += s;
          ++found;
        }
      }
    }
    // The next p-subset in lexicographic order.
    int i = p - 1;
    while (i >= 0 && pick[i] == rows - p + i) --i;
    if (i < 0) {
      if (found > 0) *point = sum / found;
      if (found == 0 && first.size() > 0) *point = first;
      return first.size() > 0;
    }
    ++pick[i];
    for (int j = i + 1; j < p; ++j) pick[j] = pick[j - 1] + 1;
  }
}

}  // namespace

double ContactDemand(const LeastFriction& forces, int k) {
  const double normal = forces.normal_n[k], friction = forces.friction_n[k];
  if (normal > 0.0) return std::abs(friction) / normal;
  return normal == 0.0 && friction == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
}

bool EquilibriumFamilyAt(const Model& model, const ChainGeometry& geometry,
                         const std::vector<double>& theta,
                         const ChainConfiguration<double>& configuration,
                         EquilibriumFamily* family, std::string* problem) {
  const ModelChain& chain = model.chain;
  const int n = geometry.links(), m = geometry.contact_count();
  if (!model.has_object || static_cast<int>(chain.link_masses.size()) != n) {
    *problem = "the forces need the model's 'object:' section (link_masses)";
    return false;
  }
  const std::vector<double>& phi = configuration.link_angles;
  const std::vector<Eigen::Vector2d>& joints = configuration.joints;
  const int unknowns = 2 * m + 2 * (n - 1);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * n, unknowns);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(3 * n);
  const auto add = [&](int link, const Eigen::Vector2d& at, const Eigen::Vector2d& direction,
                       int column, double sign) {
    a(3 * link, column) += sign * direction.x();
    a(3 * link + 1, column) += sign * direction.y();
    a(3 * link + 2, column) += sign * Cross(at, direction);
  };
  double weight = 0.0;
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector2d e = Normal(phi[j]);
    const Eigen::Vector2d proximal =
        j > 0 ? joints[j - 1] : Eigen::Vector2d(joints[0] - chain.link_lengths[0] * e);
    const Eigen::Vector2d centre = proximal + chain.centers_of_mass[j] * e;
    const Eigen::Vector2d w = chain.link_masses[j] * chain.gravity;
    weight += w.norm();
    b(3 * j) -= w.x();
    b(3 * j + 1) -= w.y();
    b(3 * j + 2) -= Cross(centre, w);
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector2d e = axis == 0 ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
      add(j + 1, joints[j], e, 2 * m + 2 * j + axis, 1.0);
      add(j, joints[j], e, 2 * m + 2 * j + axis, -1.0);
    }
    const double bend = std::remainder(phi[j + 1] - phi[j] - chain.joint_rest_angle[j],
                                       4.0 * kHalfPi);
    const double torque = chain.joint_stiffness[j] * bend;
    b(3 * j + 2) -= torque;
    b(3 * (j + 1) + 2) += torque;
  }
  for (int k = 0; k < m; ++k) {
    const ChainContact& contact = geometry.contacts[k];
    const Eigen::Vector2d point = ChainContactPoint(contact, theta[k]);
    add(contact.link, point, Normal(theta[k]), 2 * k, 1.0);
    add(contact.link, point, ContactDirection(contact, theta[k]), 2 * k + 1, 1.0);
  }
  // One SVD, one rank, for the least-norm solution and the null space (the
  // right singular vectors past the rank).
  constexpr double kRankThreshold = 1e-10;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(kRankThreshold);
  EquilibriumFamily out;
  out.z0 = svd.solve(b);
  out.residual = (a * out.z0 - b).lpNorm<Eigen::Infinity>();
  const int rank = static_cast<int>(svd.rank());
  out.null = svd.matrixV().rightCols(unknowns - rank);
  out.a = std::move(a);
  out.b = std::move(b);
  if (!(out.residual <= 1e-9 * weight)) {
    *problem = "no forces hold this configuration in equilibrium (a joint would need a "
               "torque: residual " + FormatNumber(out.residual) + " N)";
    return false;
  }
  *family = std::move(out);
  return true;
}

bool SolveLeastFriction(const EquilibriumFamily& family, int contacts, LeastFriction* out,
                        std::string* problem) {
  const int p = static_cast<int>(family.null.cols());
  LeastFriction result;
  result.indeterminacy = p;
  result.normal_n.assign(contacts, 0.0);
  result.friction_n.assign(contacts, 0.0);
  const double scale = std::max(1.0, family.z0.lpNorm<Eigen::Infinity>());
  // Vertices on the box's faces are 1e3 times the forces: the tolerance
  // covers their rounding.
  const double box = 1e3 * scale, tol = 1e-9 * scale;
  // A contact the distribution unloads (N_k and F_k within the tolerance of
  // 0, as a vertex of the polytope gives it) is taken as unloaded, not as
  // one that would pull.
  const auto distribution = [&](const Eigen::VectorXd& s) {
    const Eigen::VectorXd z = p > 0 ? Eigen::VectorXd(family.z0 + family.null * s) : family.z0;
    for (int k = 0; k < contacts; ++k) {
      const bool unloaded = p > 0 && std::abs(z(2 * k)) <= tol && std::abs(z(2 * k + 1)) <= tol;
      result.normal_n[k] = unloaded ? 0.0 : z(2 * k);
      result.friction_n[k] = unloaded ? 0.0 : z(2 * k + 1);
    }
  };
  const auto demand = [&]() {
    double mu = 0.0;
    for (int k = 0; k < contacts; ++k) mu = std::max(mu, ContactDemand(result, k));
    return mu;
  };
  if (p == 0) {
    distribution(Eigen::VectorXd());
    result.coefficient = demand();
    *out = result;
    return true;
  }
  // Rows of the feasibility problem at mu: c(mu) s <= d(mu). For mu > 0
  // the two friction rows imply N_k >= 0 (their sum is -2 mu N_k <= 0):
  // the N_k rows only at mu = 0 (fewer rows, fewer vertices to try).
  const auto rows = [&](double mu, Eigen::MatrixXd* c, Eigen::VectorXd* d) {
    const int per = mu > 0.0 ? 2 : 3;
    c->resize(per * contacts, p);
    d->resize(per * contacts);
    for (int k = 0; k < contacts; ++k) {
      const Eigen::RowVectorXd vn = family.null.row(2 * k), vf = family.null.row(2 * k + 1);
      const double n0 = family.z0(2 * k), f0 = family.z0(2 * k + 1);
      c->row(per * k) = vf - mu * vn;
      (*d)(per * k) = -(f0 - mu * n0);
      c->row(per * k + 1) = -vf - mu * vn;
      (*d)(per * k + 1) = -(-f0 - mu * n0);
      if (per == 3) {
        c->row(per * k + 2) = -vn;
        (*d)(per * k + 2) = n0;
      }
    }
  };
  Eigen::MatrixXd c;
  Eigen::VectorXd d, s;
  double high = 1e6;
  rows(high, &c, &d);
  if (!Feasible(c, d, box, tol, &s)) {
    // No distribution with every N_k >= 0 within friction 1e6: the object
    // cannot rest on these contacts.
    result.coefficient = std::numeric_limits<double>::infinity();
    distribution(Eigen::VectorXd::Zero(p));
    *out = result;
    return true;
  }
  Eigen::VectorXd best = s;
  double low = 0.0;
  rows(0.0, &c, &d);
  if (Feasible(c, d, box, tol, &s)) {
    high = 0.0;
    best = s;
  }
  while (high - low > 1e-12 * std::max(1e-6, high)) {
    const double mid = 0.5 * (low + high);
    rows(mid, &c, &d);
    if (Feasible(c, d, box, tol, &s)) {
      high = mid;
      best = s;
    } else {
      low = mid;
    }
  }
  // Where several distributions reach it (a contact whose forces the
  // family does not change sets mu_least), the middle of them: continuous
  // in the angles, so that its std means something.
  rows(high, &c, &d);
  if (Feasible(c, d, box, tol, &s, /*middle=*/true)) best = s;
  distribution(best);
  // The coefficient the bisection certified (the distribution's own demand
  // can exceed it by the feasibility tolerance over a small N).
  result.coefficient = high;
  (void)problem;
  (void)demand;
  *out = result;
  return true;
}

}  // namespace internal
}  // namespace cradle
