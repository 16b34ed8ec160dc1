// The state of one sample in cradle's window estimators: its layout for any
// object (StateLayout), and the Eigen types that hold the paper's object's
// state and its covariance. Eigen only: a user of the estimators needs no
// solver headers.
//
// The paper's object's state of sample k (kStateSize = 12 entries):
//   x = [theta1, theta2, theta1_dot, theta2_dot, l1, l2, l1_dot, l2_dot, d1, d2,
//        theta1_ddot, theta2_ddot]
// rad, rad, rad/s, rad/s, m, m, m/s, m/s, m, m, rad/s^2, rad/s^2. d is the
// cumulative slip since the log's first sample (eq. 12), carried as a state
// so that its covariance stays correct after that sample has left the
// window. The angular accelerations belong to the white-noise-jerk
// (constant-acceleration) motion prior; under the white-noise-acceleration
// (constant-velocity) prior they are held at zero.
//
// The layout of any object's state is computed from how its contacts sit on
// its links: the solver's entries per sample, the state file's columns and
// the per-contact flag bits. One rule places every entry, so the paper's
// object (two links, arm 1 on link 1, arm 2 on link 2) gets exactly the
// layout above and the columns of cradle/state_file.h, and an object of N
// links on M arms (a person: shank, thigh on arm 1, torso on arm 2, head)
// gets its own.
//
// Solver state of one sample, 6 M entries, grouped by quantity:
//
//   x = [theta_1..M, theta_dot_1..M, l_1..M, l_dot_1..M, d_1..M, theta_ddot_1..M]
//
// Per contact k: its contact angle, the distance l_k along its link from
// the contact to a joint of that link (the paper's l_1 and l_2 both to its
// joint 3), the cumulative slip d_k (eq. 12) and their rates. Nothing else
// is a state: the links between two contacts all carry a contact
// (ValidateObjectTopology), so their angles follow from the contacts'
// tangency (phi = theta +- pi/2), and a hanging link's angle follows from
// statics.
//
// State file columns, grouped by quantity as today's:
//
//   theta1..M, l1..M, theta1_dot..M_dot, l1_dot..M_dot, d1..M, d1_dot..M_dot,
//   then per joint J_1..J_(N-1) its position (x, y; base frame), then per
//   hanging link its direction angle phi (rad).
//
// The paper's object names its one joint p3 (joint 3 of the paper: points
// 1 and 2 are the contacts) and has no hanging link: p3x, p3y. Any other
// object names joint j `joint{j}_x`, `joint{j}_y` and hanging link j
// `phi{j}`.
//
// Flag bits: the bits of StateFlag for contacts 1 and 2; contact k >= 3
// gets bit 8 + 2 (k - 3) for a missing reading and the next bit for an
// outlier.
#ifndef CRADLE_STATE_H_
#define CRADLE_STATE_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/export.h"

namespace cradle {

// The per-contact quantities of the solver state, in their order.
enum class StateQuantity : int {
  kTheta = 0,
  kThetaDot,
  kL,
  kLDot,
  kSlip,
  kThetaDdot,
  kCount
};

// Entries per sample of an object with `contacts` contacts.
constexpr int StateSizeFor(int contacts) {
  return static_cast<int>(StateQuantity::kCount) * contacts;
}
// The entry of quantity q of contact k (0-based) among `contacts`.
constexpr int StateEntryFor(StateQuantity q, int contact, int contacts) {
  return static_cast<int>(q) * contacts + contact;
}

// How the contacts sit on the links: what the layout depends on.
struct ObjectTopology {
  int links = 2;  // N, 2 to kMaxLinks
  // Per contact k, in the log's column order, the (0-based) link it
  // touches; M = contact_link.size(), 2 to kMaxContacts.
  std::vector<int> contact_link = {0, 1};

  static constexpr int kMaxLinks = 6;
  static constexpr int kMaxContacts = 4;

  // The paper's object: two links, contact k on link k.
  static ObjectTopology TwoLink() { return ObjectTopology(); }
  int contacts() const { return static_cast<int>(contact_link.size()); }
};

// Whether the skins can observe `topology` (multi-link design note): N and
// M in range, every contact on a link that exists, contacts in chain order
// (link indices non-decreasing), and consecutive contacts on the same or
// adjacent links, and not all on one link (it could slide along itself
// unseen). A link without a contact between two contacted links is
// refused with a message naming it (1-based, as in model files): its angle
// would be one unknown more than the closure equations give.
CRADLE_EXPORT bool ValidateObjectTopology(const ObjectTopology& topology, std::string* error);

class CRADLE_EXPORT StateLayout {
 public:
  // The layout of a valid topology (ValidateObjectTopology); false with
  // its message otherwise.
  static bool Create(const ObjectTopology& topology, StateLayout* layout, std::string* error);
  // The paper's object: the layout of cradle/state.h and cradle/state_file.h.
  static const StateLayout& TwoLink();

  int links() const { return links_; }
  int contacts() const { return static_cast<int>(contact_link_.size()); }
  int contact_link(int k) const { return contact_link_[k]; }
  // Links outside the outermost contacts, 0-based, in chain order.
  const std::vector<int>& hanging_links() const { return hanging_links_; }

  // Solver entries per sample, and where each quantity of contact k is.
  int size() const { return StateSizeFor(contacts()); }
  int entry(StateQuantity q, int k) const { return StateEntryFor(q, k, contacts()); }

  // State file columns (t not counted), their names, and where each sits.
  int columns() const { return static_cast<int>(column_names_.size()); }
  const std::string& column_name(int column) const { return column_names_[column]; }
  int theta_column(int k) const { return k; }
  int l_column(int k) const { return contacts() + k; }
  int theta_dot_column(int k) const { return 2 * contacts() + k; }
  int l_dot_column(int k) const { return 3 * contacts() + k; }
  int d_column(int k) const { return 4 * contacts() + k; }
  int d_dot_column(int k) const { return 5 * contacts() + k; }
  // Joint j (0-based: J_(j+1), between links j and j + 1): x, then y.
  int joint_x_column(int j) const { return 6 * contacts() + 2 * j; }
  int joint_y_column(int j) const { return joint_x_column(j) + 1; }
  // Hanging link i (index into hanging_links()): its direction angle.
  int hanging_angle_column(int i) const { return 6 * contacts() + 2 * (links_ - 1) + i; }

  // The state file's header line: t, the columns, with `_std` for each and
  // `flags` when asked (as FormatStateHeader writes for the paper's object).
  std::string Header(bool has_std, bool has_flags) const;

  // Flag bits of contact k's missing reading and of its outlier.
  static std::uint32_t MissingFlag(int k);
  static std::uint32_t OutlierFlag(int k);

 private:
  int links_ = 0;
  std::vector<int> contact_link_;
  std::vector<int> hanging_links_;
  std::vector<std::string> column_names_;
};


// The paper's object (two contacts): StateLayout's rule at compile time.
inline constexpr int kStateSize = StateSizeFor(2);

// Offsets of the two-entry groups in the state: x[StateIndex::kL + i] is l_(i+1).
struct StateIndex {
  static constexpr int kTheta = StateEntryFor(StateQuantity::kTheta, 0, 2);
  static constexpr int kThetaDot = StateEntryFor(StateQuantity::kThetaDot, 0, 2);
  static constexpr int kL = StateEntryFor(StateQuantity::kL, 0, 2);
  static constexpr int kLDot = StateEntryFor(StateQuantity::kLDot, 0, 2);
  static constexpr int kSlip = StateEntryFor(StateQuantity::kSlip, 0, 2);
  static constexpr int kThetaDdot = StateEntryFor(StateQuantity::kThetaDdot, 0, 2);
};
static_assert(kStateSize == 12 && StateIndex::kThetaDdot == 10, "the paper's object's state");

using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;

// Receives an estimate's rows as states with their full covariance, for what
// needs more than the state file's per-column std (the contact forces' std
// needs the theta-l correlation: contact_forces.h). `row` is the row's index
// in the log, t its time (s). Called once per row, in any order and, where
// an estimator solves rows on several threads, from those threads at once
// (each row from one thread, so writes to a slot per row need no lock).
using RowStateObserver = std::function<void(std::size_t row, double t, const StateVector& x,
                                            const StateMatrix& covariance)>;

}  // namespace cradle

#endif  // CRADLE_STATE_H_
