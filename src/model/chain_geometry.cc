#include "model/chain_geometry.h"

#include <cmath>
#include <string>
#include <vector>

#include "Eigen/Dense"

namespace cradle {
namespace internal {

ObjectTopology ChainGeometry::topology() const {
  ObjectTopology topology;
  topology.links = links();
  topology.contact_link.clear();
  for (const ChainContact& contact : contacts) topology.contact_link.push_back(contact.link);
  return topology;
}

ChainGeometry ChainGeometry::TwoLink(double arm_radius, const Eigen::Vector2d& arm_offset,
                                     const Eigen::Vector2d& link_lengths) {
  ChainGeometry geometry;
  geometry.link_lengths_m = {link_lengths(0), link_lengths(1)};
  geometry.contacts = {{0, +1, arm_radius, Eigen::Vector2d::Zero()},
                       {1, -1, arm_radius, arm_offset}};
  return geometry;
}

ChainGeometry ChainGeometryOfModel(const Model& model) {
  if (!model.is_chain()) {
    return ChainGeometry::TwoLink(model.arm_radius, model.arm_offset, model.link_lengths);
  }
  ChainGeometry geometry;
  geometry.link_lengths_m = model.chain.link_lengths;
  for (const ModelContact& c : model.chain.contacts) {
    geometry.contacts.push_back({c.link, c.side, c.radius, c.offset});
  }
  return geometry;
}

bool ValidateChainGeometry(const ChainGeometry& geometry, std::string* error) {
  if (!ValidateObjectTopology(geometry.topology(), error)) return false;
  if (geometry.contacts.front().link == geometry.contacts.back().link) {
    // No closure reaches a joint: the link slides along its own line
    // without changing any contact angle.
    *error = "every contact is on link " + std::to_string(geometry.contacts.front().link + 1) +
             ": its position along itself cannot be observed from contact angles";
    return false;
  }
  for (int j = 0; j < geometry.links(); ++j) {
    const double a = geometry.link_lengths_m[j];
    if (!(std::isfinite(a) && a > 0)) {
      *error = "link " + std::to_string(j + 1) + " has length " + std::to_string(a) +
               " m; a link's length must be positive";
      return false;
    }
  }
  for (int k = 0; k < geometry.contact_count(); ++k) {
    const ChainContact& contact = geometry.contacts[k];
    const std::string name = "contact " + std::to_string(k + 1);
    if (contact.side != 1 && contact.side != -1) {
      *error = name + " has side " + std::to_string(contact.side) + "; a side is +1 or -1";
      return false;
    }
    if (!(std::isfinite(contact.radius_m) && contact.radius_m > 0)) {
      *error = name + "'s arm has radius " + std::to_string(contact.radius_m) +
               " m; an arm's radius must be positive";
      return false;
    }
    if (!contact.centre_m.allFinite()) {
      *error = name + "'s arm centre is not finite";
      return false;
    }
  }
  return true;
}

int ReferenceJoint(const ChainGeometry& geometry, int k) {
  const int link = geometry.contacts[k].link;
  return ReferenceEnd(geometry, k) > 0 ? link : link - 1;
}

int ReferenceEnd(const ChainGeometry& geometry, int k) {
  // The outermost contacted link measures back towards the other contacts,
  // so that the last two contacted links share their joint as in eqs. 7, 8;
  // link 0 has no proximal joint.
  const int link = geometry.contacts[k].link;
  const int outermost = geometry.contacts.back().link;
  return link == outermost && link > 0 ? -1 : +1;
}

ClosureKind ClosureKindOf(const ChainGeometry& geometry, int k) {
  const int gap = geometry.contacts[k + 1].link - geometry.contacts[k].link;
  if (gap == 0) return ClosureKind::kSameLink;
  return gap == 1 ? ClosureKind::kAdjacentLinks : ClosureKind::kLinksBetween;
}

int ClosureRows(const ChainGeometry& geometry, int k) {
  return ClosureKindOf(geometry, k) == ClosureKind::kSameLink ? 3 : 2;
}

bool SolveContactLengths(const ChainGeometry& geometry, const double* theta,
                         double min_singular_value, double* l, std::string* error) {
  const int m = geometry.contact_count();
  int rows = 0;
  for (int k = 0; k + 1 < m; ++k) rows += ClosureRows(geometry, k);
  // The closures at l = 0 give b, at each unit length a column of A + b.
  auto closures = [&](const std::vector<double>& lengths, Eigen::VectorXd* out) {
    int row = 0;
    for (int k = 0; k + 1 < m; ++k) {
      row += ClosureResidual<double>(geometry, k, theta, lengths.data(), nullptr, out->data() + row);
    }
  };
  Eigen::VectorXd b(rows), column(rows);
  Eigen::MatrixXd a(rows, m);
  std::vector<double> lengths(m, 0.0);
  closures(lengths, &b);
  for (int k = 0; k < m; ++k) {
    lengths[k] = 1.0;
    closures(lengths, &column);
    a.col(k) = column - b;
    lengths[k] = 0.0;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const double smallest = svd.singularValues()(m - 1);
  if (!(smallest >= min_singular_value)) {
    *error = "the contacts' lengths are undetermined by the angles (smallest singular value " +
             std::to_string(smallest) + " of the closures in the lengths, below " +
             std::to_string(min_singular_value) + "): links near parallel";
    return false;
  }
  const Eigen::VectorXd solution = svd.solve(-b);
  for (int k = 0; k < m; ++k) l[k] = solution(k);
  return true;
}

}  // namespace internal
}  // namespace cradle
