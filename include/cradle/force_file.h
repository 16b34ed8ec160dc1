// The contact forces and slip episodes of an estimate as files: what
// `cradle estimate --forces` and `--events` write, and what the Python
// module's force columns and slip_events hold (the same numbers).
//
// Force file (CSV, one row per estimate row):
//   t, N1, N1_std, N2, N2_std, F1, F1_std, F2, F2_std,
//   mu1_required, mu1_required_std, mu2_required, mu2_required_std,
//   [p_slip1, p_slip2,]  flags
// s, N (normal forces, > 0 while the contact holds), N (friction along the
// link towards joint 3), unitless; p_slip_i = P(|F_i| > mu_i N_i) only when
// the model's object gives `friction`. `inf`: a contact that would open
// (N_i <= 0: mu_i and its std are infinite); `nan`: no value (a singular
// row, flags bit 4). flags: ContactForceFlag bits (contact_forces.h).
//
// Slip-event file (CSV, one episode per row, in the order they closed):
//   contact, start, end, duration, peak_slip_rate, peak_slip_rate_std,
//   distance, distance_std, distance_std_is_bound, peak_probability,
//   open_at_end
// contact 1 or 2; s, s, s; m/s (signed d_i' of the row of largest |d_i'|);
// m (d_i(end) - d_i(start)); 0/1; unitless; 0/1 (the log ended inside the
// episode).
#ifndef CRADLE_FORCE_FILE_H_
#define CRADLE_FORCE_FILE_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/contact_forces.h"
#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/slip_events.h"
#include "cradle/state.h"

namespace cradle {

// The forces at one estimate row.
struct ForceRow {
  double t_s = 0.0;
  // false: no forces (singular configuration or a non-finite state):
  // estimate.forces.flags has kSingular and every value is NaN.
  bool solved = false;
  ContactForceEstimate estimate;
};

// ContactForcesWithCovariance at the state (theta, l and the covariance of
// their full block) with the model's geometry and object, and
// ContactForceOptions' defaults except min_abs_sin (the model's). The model
// must have an object (has_object). Never fails: a row it cannot solve is
// returned with solved = false.
CRADLE_EXPORT ForceRow ComputeForceRow(const Model& model, double t_s, const StateVector& x,
                                       const StateMatrix& covariance);

// The same for an object of N links whose contacted part is the paper's
// object (EstimateChainLog's window modes, the bundled person; `x` and
// `covariance` that part's state, as EstimateChainLog's observer gets
// them): the forces on the two contacted links (contacts 1 and 2; J at the
// joint they share) with the hanging links' weights as loads, each hanging
// chain's weight at its centre of mass where its joints' statics hold it
// (docs/contact_forces.md). No available friction yet (no p_slip). Every
// other model, or a row whose statics cannot be solved, gives solved =
// false.
CRADLE_EXPORT ForceRow ComputeChainForceRow(const Model& model, double t_s, const StateVector& x,
                                            const StateMatrix& covariance);
// Whether ComputeChainForceRow takes `model`: an object of N links with
// masses (`object:`) on two arms of one radius, contact 1 on the nearer of
// two adjacent links with side +1, contact 2 with side -1. False with why
// not.
CRADLE_EXPORT bool ChainForcesApply(const Model& model, std::string* why);

// --- Objects on three or four arms --------------------------------------
//
// Where the friction split is indeterminate (three links on three arms,
// two contacts on one link) the forces are a family; what holds the object
// is the least friction coefficient over every distribution in equilibrium
// with N_k >= 0, mu_least = min over the family of max_k |F_k| / N_k
// (docs/contact_forces.md, "Objects on three or four arms"). The force file
// of such an object (CSV, one row per estimate row):
//
//   t, N1, ..., NM, F1, ..., FM, mu1_required, ..., muM_required,
//   mu_least, mu_least_std, flags
//
// (N, N, unitless) the N_k, F_k and mu_k = |F_k| / N_k of the middle of the
// distributions that reach mu_least, without a std: where several reach
// it, which one the middle is changes with the angles (a reading's noise
// moves it by several times what a first-order std would say); mu_least
// with its first-order std from the reading noise; flags: kSingular (no forces:
// the closures' lengths or the hanging links' statics cannot be solved, or
// no forces hold the configuration), kChainCannotRest (no distribution has
// every N_k >= 0: mu_least inf), kContactOffLink (a contact past an end of
// its link, l_k outside [0, a]: the link taken as extended),
// kChainIndeterminate.
struct ChainForceFlag {
  enum : std::uint32_t {
    kChainCannotRest = 1u << 0,
    kSingular = ContactForceFlag::kSingular,
    kContactOffLink = ContactForceFlag::kContactOffLink,
    kChainIndeterminate = 1u << 7,
  };
};

struct ChainForceRow {
  double t_s = 0.0;
  bool solved = false;
  std::vector<double> normal_n, friction_n, required_friction;  // per contact
  double least_friction = 0.0, least_friction_std = 0.0;
  std::uint32_t flags = 0;
};

// The forces of an object of N links on M arms at contact angles `theta`
// (M, rad; the lengths, joints and hanging links follow from them as in
// EstimateChainDirect), mu_least's std by central differences over each
// angle with independent noise of std `theta_std` (rad, one per contact;
// all 0: std 0). Never fails: a row it cannot solve has solved = false and
// kSingular.
CRADLE_EXPORT ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                                           const std::vector<double>& theta,
                                                           const std::vector<double>& theta_std);
// Every angle with the same std.
CRADLE_EXPORT ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                                           const std::vector<double>& theta,
                                                           double theta_std);
// Angles of a joint covariance (M x M, rad^2: an estimate's,
// ChainStateRow::theta_covariance): mu_least's std is sqrt(g^T P g), g its
// gradient by central differences (an angle whose row of P is zero is not
// differenced; P all zero: std 0). A P of the wrong size or not finite: no
// forces (kSingular).
CRADLE_EXPORT ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                                           const std::vector<double>& theta,
                                                           const Eigen::MatrixXd& theta_covariance);
// The forces of M arms at an estimate's row (`value`: the row's
// layout.columns() values): at its angles, mu_least's std from their
// covariance where the row has it (`theta_covariance`, M x M row-major: the
// window modes' ChainStateTrajectory::theta_covariance), else from each
// skin's stated std (empty: direct mode, whose angles are the readings).
// What `cradle estimate --forces` writes for these layouts.
CRADLE_EXPORT ChainForceRow ComputeChainForceRowOfEstimate(
    const Model& model, const StateLayout& layout, double t_s, const std::vector<double>& value,
    const std::vector<double>& theta_covariance);
// Every row of `estimate` so (its theta_covariance where it has one per
// row, else each skin's stated std).
CRADLE_EXPORT std::vector<ChainForceRow> ComputeChainForceRowsOfEstimate(
    const Model& model, const ChainStateTrajectory& estimate);
// The header (with flags) and one row, each ending in a newline.
CRADLE_EXPORT std::string FormatChainForceHeader(int contacts);
// Its numeric columns (all but flags), in order, and a row's values in
// that order.
CRADLE_EXPORT std::vector<std::string> ChainForceColumnNames(int contacts);
CRADLE_EXPORT std::vector<double> ChainForceRowValues(const ChainForceRow& row);
CRADLE_EXPORT void AppendChainForceRow(const ChainForceRow& row, std::string* out);

// Whether the force file has the p_slip columns: the object gives friction
// (never yet for an object of N links).
CRADLE_EXPORT bool ForceFileHasSlipProbability(const Model& model);

// The numeric columns of the force file (all but flags), in order.
CRADLE_EXPORT std::vector<std::string> ForceColumnNames(bool has_slip_probability);
// A row's values in that order: NaN for a value the row does not have.
CRADLE_EXPORT std::vector<double> ForceRowValues(const ForceRow& row, bool has_slip_probability);

// What the file holds of a row: its values (ForceRowValues, `count` of
// them) and flags. A quarter of a ForceRow's size (no covariance), for
// keeping every row of a long log until it is written.
struct ForceFileRow {
  std::array<double, 15> values{};
  int count = 0;
  std::uint32_t flags = 0;
};
CRADLE_EXPORT ForceFileRow MakeForceFileRow(const ForceRow& row, bool has_slip_probability);
// The ForceRow a file row holds, as ReadForceFile reads it: has the p_slip
// columns when `count` is 15; solved unless the flags have kSingular; the
// joint force and the covariance (not in the file) zero.
CRADLE_EXPORT ForceRow ForceRowFromFileRow(const ForceFileRow& row);

// The header line (with flags) and one row, each ending in a newline.
CRADLE_EXPORT std::string FormatForceHeader(bool has_slip_probability);
CRADLE_EXPORT void AppendForceRow(const ForceRow& row, bool has_slip_probability, std::string* out);
CRADLE_EXPORT void AppendForceRow(const ForceFileRow& row, std::string* out);

// The slip-event file's header and one episode, each ending in a newline.
CRADLE_EXPORT std::string FormatSlipEpisodeHeader();
// The duration the slip-event file gives an episode: end - start rounded to
// 12 significant digits, so that it reads as the times' difference (1.87,
// not the 1.8699999999999999 that 2.07 - 0.2 is in doubles).
CRADLE_EXPORT double SlipEpisodeFileDuration(double duration_s);
CRADLE_EXPORT void AppendSlipEpisode(const SlipEpisode& episode, std::string* out);

// The whole force file of `rows` (header and rows).
CRADLE_EXPORT std::string FormatForceFile(const std::vector<ForceRow>& rows,
                                          bool has_slip_probability);
// The whole slip-event file of `episodes`.
CRADLE_EXPORT std::string FormatSlipEpisodeFile(const std::vector<SlipEpisode>& episodes);

// The model's slip-event options (its slip_speed_threshold, the default
// probabilities).
CRADLE_EXPORT SlipEventOptions SlipEventOptionsFor(const Model& model);

// A force file read back: its rows (time strictly increasing) and whether
// it has the p_slip columns.
struct ForceFile {
  bool has_slip_probability = false;
  std::vector<ForceRow> rows;
};

// Reads a force file (an estimate's or a simulation's true forces: the same
// columns; '#' comment lines skipped). Each row's solved is false when its
// flags have kSingular; the joint force and the covariance are not in the
// file and stay zero. `inf` is read where the file may have it (mu and its
// std of an opening contact), `nan` or an empty cell as NaN. Fails, naming
// the file and line, on a missing column, a number that does not parse,
// flags that are not a 32-bit unsigned integer, or a time that is missing
// or not after the previous row's.
CRADLE_EXPORT bool ReadForceFile(const std::string& path, ForceFile* file, std::string* error);

// Reads a slip-event file. start_row and end_row are not in the file: 0.
// Fails, naming the file and line, on a missing column, a contact other
// than 1 or 2, a start or end that is not finite, an end before the start,
// or a 0/1 column holding anything else. No rows is no episode (valid).
CRADLE_EXPORT bool ReadSlipEpisodeFile(const std::string& path, std::vector<SlipEpisode>* episodes,
                                       std::string* error);

}  // namespace cradle

#endif  // CRADLE_FORCE_FILE_H_
