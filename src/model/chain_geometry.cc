#include "model/chain_geometry.h"

#include <cmath>
#include <string>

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

bool ValidateChainGeometry(const ChainGeometry& geometry, std::string* error) {
  if (!ValidateObjectTopology(geometry.topology(), error)) return false;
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

}  // namespace internal
}  // namespace cradle
