#include "cradle/state.h"

#include <string>

namespace cradle {
namespace {

std::string LinkName(int link) { return "link " + std::to_string(link + 1); }

}  // namespace

bool ValidateObjectTopology(const ObjectTopology& topology, std::string* error) {
  const int n = topology.links, m = topology.contacts();
  if (n < 2 || n > ObjectTopology::kMaxLinks) {
    *error = "the object has " + std::to_string(n) + " links; cradle takes 2 to " +
             std::to_string(ObjectTopology::kMaxLinks);
    return false;
  }
  if (m < 2 || m > ObjectTopology::kMaxContacts) {
    *error = "the object has " + std::to_string(m) + " contacts; cradle takes 2 to " +
             std::to_string(ObjectTopology::kMaxContacts) +
             " (one contact leaves the object's pose unobserved)";
    return false;
  }
  for (int k = 0; k < m; ++k) {
    const int link = topology.contact_link[k];
    if (link < 0 || link >= n) {
      *error = "contact " + std::to_string(k + 1) + " is on " + LinkName(link) +
               ", which the object does not have (links 1 to " + std::to_string(n) + ")";
      return false;
    }
    if (k == 0) continue;
    const int previous = topology.contact_link[k - 1];
    if (link < previous) {
      *error = "contact " + std::to_string(k + 1) + " is on " + LinkName(link) + ", before contact " +
               std::to_string(k) + "'s " + LinkName(previous) +
               ": give the contacts in chain order, from link 1 on";
      return false;
    }
    if (link > previous + 1) {
      // The closure between the two contacts gives 2 equations for the two
      // lengths; each link between them adds an unknown angle.
      *error = LinkName(previous + 1) + " has no contact but lies between contacted " +
               LinkName(previous) + " and " + LinkName(link) +
               ": its angle cannot be observed from contact angles";
      return false;
    }
  }
  if (topology.contact_link.front() == topology.contact_link.back()) {
    // Every contact on one link: the link can slide along its own line
    // without any contact angle changing (its pose is observed 2 of 3).
    *error = "every contact is on " + LinkName(topology.contact_link.front()) +
             ": the object could slide along that link unseen; give a contact on another link";
    return false;
  }
  return true;
}

bool StateLayout::Create(const ObjectTopology& topology, StateLayout* layout,
                         std::string* error) {
  if (!ValidateObjectTopology(topology, error)) return false;
  StateLayout out;
  out.links_ = topology.links;
  out.contact_link_ = topology.contact_link;
  const int m = topology.contacts();
  for (int link = 0; link < topology.contact_link.front(); ++link) out.hanging_links_.push_back(link);
  for (int link = topology.contact_link.back() + 1; link < topology.links; ++link) {
    out.hanging_links_.push_back(link);
  }
  const bool paper_object = topology.links == 2 && m == 2 && topology.contact_link[0] == 0 &&
                            topology.contact_link[1] == 1;
  auto per_contact = [&](const std::string& prefix, const std::string& suffix) {
    for (int k = 0; k < m; ++k) out.column_names_.push_back(prefix + std::to_string(k + 1) + suffix);
  };
  per_contact("theta", "");
  per_contact("l", "");
  per_contact("theta", "_dot");
  per_contact("l", "_dot");
  per_contact("d", "");
  per_contact("d", "_dot");
  for (int j = 0; j + 1 < topology.links; ++j) {
    if (paper_object) {
      out.column_names_.push_back("p3x");
      out.column_names_.push_back("p3y");
    } else {
      out.column_names_.push_back("joint" + std::to_string(j + 1) + "_x");
      out.column_names_.push_back("joint" + std::to_string(j + 1) + "_y");
    }
  }
  for (int link : out.hanging_links_) out.column_names_.push_back("phi" + std::to_string(link + 1));
  *layout = std::move(out);
  return true;
}

const StateLayout& StateLayout::TwoLink() {
  static const StateLayout layout = [] {
    StateLayout made;
    std::string error;
    Create(ObjectTopology::TwoLink(), &made, &error);
    return made;
  }();
  return layout;
}

std::string StateLayout::Header(bool has_std, bool has_flags) const {
  std::string header = "t";
  for (const std::string& name : column_names_) header += "," + name;
  if (has_std) {
    for (const std::string& name : column_names_) header += "," + name + "_std";
  }
  if (has_flags) header += ",flags";
  return header;
}

std::uint32_t StateLayout::MissingFlag(int k) {
  // Bits 0 and 1 for contacts 1 and 2 (StateFlag::kTheta1Missing, ...).
  return k < 2 ? 1u << k : 1u << (8 + 2 * (k - 2));
}

std::uint32_t StateLayout::OutlierFlag(int k) {
  // Bits 3 and 4 for contacts 1 and 2 (StateFlag::kOutlierTheta1, ...).
  return k < 2 ? 1u << (3 + k) : 1u << (9 + 2 * (k - 2));
}

}  // namespace cradle
