// Internal: an object of N links on two arms seen as the paper's object,
// for what is defined on two contacts (the force and slip-episode files,
// the contacts figure): its contacts' twelve columns, which the layout puts
// in the paper's order for two contacts, and p3 the joint contact 1
// measures to (chain_geometry.h's R_1).
#ifndef CRADLE_SRC_TOOLS_CHAIN_PAIR_H_
#define CRADLE_SRC_TOOLS_CHAIN_PAIR_H_

#include "cradle/chain_state_file.h"
#include "cradle/model.h"
#include "cradle/state_file.h"
#include "model/chain_geometry.h"

namespace cradle {
namespace internal {

// One row of `chain` (two contacts) as the paper's state row, flags kept.
inline StateRow PairRow(const StateLayout& layout, int p3_joint, double t,
                        const std::vector<double>& value, const std::vector<double>* std,
                        std::uint32_t flags) {
  StateRow row;
  row.t = t;
  for (int c = 0; c < StateColumn::kP3x; ++c) {
    row.value[c] = value[c];
    row.std[c] = std != nullptr ? (*std)[c] : 0.0;
  }
  const int x = layout.joint_x_column(p3_joint), y = layout.joint_y_column(p3_joint);
  row.value[StateColumn::kP3x] = value[x];
  row.value[StateColumn::kP3y] = value[y];
  row.std[StateColumn::kP3x] = std != nullptr ? (*std)[x] : 0.0;
  row.std[StateColumn::kP3y] = std != nullptr ? (*std)[y] : 0.0;
  row.flags = flags;
  return row;
}

// The joint contact 1 measures to.
inline int PairJoint(const Model& model) {
  return ReferenceJoint(ChainGeometryOfModel(model), 0);
}

// `chain` (of an object on two arms) as the paper's trajectory.
inline StateTrajectory PairTrajectory(const Model& model, const ChainStateTrajectory& chain) {
  const int joint = PairJoint(model);
  StateTrajectory out;
  out.has_std = chain.has_std;
  out.has_flags = chain.has_flags;
  for (std::size_t k = 0; k < chain.t.size(); ++k) {
    out.rows.push_back(PairRow(chain.layout, joint, chain.t[k], chain.value[k],
                               chain.has_std ? &chain.std[k] : nullptr,
                               chain.has_flags ? chain.flags[k] : 0u));
  }
  return out;
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_TOOLS_CHAIN_PAIR_H_
