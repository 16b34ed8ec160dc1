#include "model/chain_statics.h"

namespace cradle {
namespace internal {

void HangingMoments(const Model& model, const ChainGeometry& geometry, const StateLayout& layout,
                    const double* theta, const double* l, const double* angles,
                    double* moments) {
  // Fixed arrays: called about twenty times a row by the estimators.
  constexpr int kMax = ObjectTopology::kMaxLinks;
  const std::vector<int>& hanging = layout.hanging_links();
  const ModelChain& chain = model.chain;
  const Eigen::Vector2d g = chain.gravity;
  const int last = layout.contact_link(layout.contacts() - 1);
  const int n = geometry.links();
  double phi[kMax];
  LinkAnglesInto(geometry, theta, angles, phi);
  Eigen::Vector2d joints[kMax - 1], com[kMax];
  JointsFromAnchorInto(geometry.link_lengths_m, phi, ReferenceJoint(geometry, 0),
                       ReferenceJointFromContact(geometry.contacts[0], theta[0], l[0]), joints);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector2d e = Normal(phi[j]);
    const Eigen::Vector2d proximal =
        j > 0 ? joints[j - 1] : Eigen::Vector2d(joints[0] - chain.link_lengths[0] * e);
    com[j] = proximal + chain.centers_of_mass[j] * e;
  }
  for (std::size_t i = 0; i < hanging.size(); ++i) {
    const int link = hanging[i];
    const bool after = link > last;
    const int joint = after ? link - 1 : link;
    const double bend = WrapAngle(phi[joint + 1] - phi[joint] - chain.joint_rest_angle[joint]);
    // The stiffness moment on the hanging side: -k bend on link joint + 1,
    // +k bend on link joint.
    double moment = (after ? -1.0 : 1.0) * chain.joint_stiffness[joint] * bend;
    for (int j = after ? link : 0; after ? j < n : j <= link; ++j) {
      moment += Cross<double>(com[j] - joints[joint], chain.link_masses[j] * g);
    }
    moments[i] = moment;
  }
}

bool HangingAngleDerivatives(const Model& model, const ChainGeometry& geometry,
                             const StateLayout& layout, const std::vector<double>& theta,
                             const std::vector<double>& l, const std::vector<double>& angles,
                             Eigen::MatrixXd* by_theta, Eigen::MatrixXd* by_l,
                             std::string* problem) {
  const Eigen::Index h = static_cast<Eigen::Index>(angles.size());
  const Eigen::Index m = static_cast<Eigen::Index>(theta.size());
  by_theta->setZero(h, m);
  by_l->setZero(h, m);
  bool stiff = false;
  for (double k : model.chain.joint_stiffness) stiff = stiff || k > 0.0;
  if (!stiff || h == 0) return true;  // every hanging link along gravity
  // Central differences of the moments (smooth in every argument), by the
  // angles z and by q = (theta, l): dz/dq = -(dr/dz)^-1 dr/dq.
  std::vector<double> z = angles, t = theta, length = l;
  Eigen::VectorXd plus(h), minus(h);
  const auto column = [&](std::vector<double>* argument, Eigen::Index i, double step) {
    const double kept = (*argument)[i];
    (*argument)[i] = kept + step;
    HangingMoments(model, geometry, layout, t.data(), length.data(), z.data(), plus.data());
    (*argument)[i] = kept - step;
    HangingMoments(model, geometry, layout, t.data(), length.data(), z.data(), minus.data());
    (*argument)[i] = kept;
    return Eigen::VectorXd((plus - minus) / (2.0 * step));
  };
  Eigen::MatrixXd by_angles(h, h), by_q(h, 2 * m);
  for (Eigen::Index i = 0; i < h; ++i) by_angles.col(i) = column(&z, i, 1e-6);
  for (Eigen::Index i = 0; i < m; ++i) {
    by_q.col(i) = column(&t, i, 1e-6);
    by_q.col(m + i) = column(&length, i, 1e-7);
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(by_angles);
  if (!lu.isInvertible()) {
    *problem = "the hanging links' statics: a singular balance (its moments do not change "
               "with the hanging angles)";
    return false;
  }
  const Eigen::MatrixXd dz = -lu.solve(by_q);
  *by_theta = dz.leftCols(m);
  *by_l = dz.rightCols(m);
  return true;
}

bool HangingAngles(const Model& model, const ChainGeometry& geometry, const StateLayout& layout,
                   const std::vector<double>& theta, const std::vector<double>& l,
                   std::vector<double>* angles, std::string* problem) {
  const std::vector<int>& hanging = layout.hanging_links();
  if (hanging.empty()) return true;
  const ModelChain& chain = model.chain;
  const Eigen::Vector2d g = chain.gravity;
  const int last = layout.contact_link(layout.contacts() - 1);
  bool stiff = false;
  const bool frictionless_start = angles->empty();
  if (frictionless_start) angles->resize(hanging.size());
  for (std::size_t i = 0; i < hanging.size(); ++i) {
    const int link = hanging[i];
    // Joint link - 1 carries a link after the contacted ones, joint `link`
    // one before them.
    const int joint = link > last ? link - 1 : link;
    stiff = stiff || chain.joint_stiffness[joint] > 0.0;
    if (frictionless_start) {
      (*angles)[i] = link > last ? std::atan2(g(1), g(0)) : std::atan2(-g(1), -g(0));
    }
  }
  if (!stiff) return true;
  auto residual = [&](const Eigen::VectorXd& z, Eigen::VectorXd* r) {
    HangingMoments(model, geometry, layout, theta.data(), l.data(), z.data(), r->data());
  };
  Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(angles->data(),
                                                         static_cast<Eigen::Index>(angles->size()));
  if (!SolveNewton(residual, 1e-12, &z, problem, "moment balance's Jacobian in the hanging angles",
                   "its floor")) {
    *problem = "the hanging links' statics: " + *problem;
    return false;
  }
  for (std::size_t i = 0; i < hanging.size(); ++i) {
    (*angles)[i] = WrapAngle(z(static_cast<Eigen::Index>(i)));
  }
  return true;
}

}  // namespace internal
}  // namespace cradle
