#include "model/chain_statics.h"

namespace cradle {
namespace internal {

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
  const int n = geometry.links();
  auto residual = [&](const Eigen::VectorXd& z, Eigen::VectorXd* r) {
    const std::vector<double> phi = LinkAngles(geometry, theta.data(), z.data());
    const std::vector<Eigen::Vector2d> joints =
        JointsFromState(geometry, theta.data(), l.data(), z.data());
    std::vector<Eigen::Vector2d> com(n);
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
      (*r)(static_cast<Eigen::Index>(i)) = moment;
    }
  };
  Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(angles->data(),
                                                         static_cast<Eigen::Index>(angles->size()));
  if (!SolveNewton(residual, 1e-12, &z, problem)) {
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
