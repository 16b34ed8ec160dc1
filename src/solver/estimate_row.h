// Internal: a solved sample as a state-file row: its columns with their std,
// and its flags.
#ifndef CRADLE_SRC_ESTIMATE_ROW_H_
#define CRADLE_SRC_ESTIMATE_ROW_H_

#include <cstdint>

#include "cradle/model.h"
#include "cradle/state.h"
#include "cradle/state_file.h"
#include "solver/chain_problem.h"

namespace cradle {
namespace internal {

// The flags of a solved sample: missing readings, down-weighted readings,
// singular configuration, a contact at a link end, a stuck sensor.
std::uint32_t SampleFlags(const ChainSample& sample, const Model& model);
// The same for an estimate x of the sample (its state plus a pending step).
std::uint32_t SampleFlags(const ChainSample& sample, const StateVector& x, const Model& model);

// The state entry (state.h) of each state-file column; -1: none (d_dot and p3
// follow from the state).
constexpr int kStateIndexOfColumn[kNumStateColumns] = {
    StateIndex::kTheta,    StateIndex::kTheta + 1, StateIndex::kL,
    StateIndex::kL + 1,    StateIndex::kThetaDot,  StateIndex::kThetaDot + 1,
    StateIndex::kLDot,     StateIndex::kLDot + 1,  StateIndex::kSlip,
    StateIndex::kSlip + 1, -1,                     -1,
    -1,                    -1};

using StateRowJacobian = Eigen::Matrix<double, kNumStateColumns, kStateSize>;

// d(columns)/d(state) at x: the identity for the state's own columns, eq. 18
// for d_dot, eq. 7 linearized for p3.
StateRowJacobian StateRowJacobianAt(const StateVector& x, double arm_radius);

// The state entries a state-file row holds (theta, l, their rates, d; the
// accelerations 0): MakeStateRow's own columns read back.
StateVector StateOfRow(const StateRow& row);

// The state-file row of a state and its covariance: theta, l and their
// rates and d directly, d_dot by eq. 18 and p3 by eq. 7, each std by
// first-order propagation of the covariance.
StateRow MakeStateRow(double t, const StateVector& x, const StateMatrix& covariance,
                      double arm_radius);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATE_ROW_H_
