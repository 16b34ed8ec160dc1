// Internal: the batch estimate of an object of N links on M arms whose
// contacted part is not the paper's object (three arms, two contacts on one
// link, arms of different radii): the layouts the window solver (12 entries
// per sample, chain.h) does not hold yet.
//
// The same least-squares problem as the paper's object's batch, written
// for M contacts over the state of cradle/state.h (6 M entries a sample),
// each term once below as a templated functor with its Jacobian by Ceres'
// autodiff:
//
//   readings         (theta_k - z_k) / sigma_k, Huber, per skin
//   held accel.      theta_ddot_k / sigma_hold (constant-velocity angles)
//   closures         chain_geometry.h (5) and its same-link rows, and their
//                    rates (eqs. 11, 17 generalized), per consecutive pair
//   first sample     the paper's initial prior, per contact
//   motion prior     per angle (CV or CA, its q) and per length (CV), as
//                    MotionPriorResidual
//   eq. 12           d_b - d_a - (Delta l + side r Delta theta), per contact
//
// solved by Ceres (sparse normal Cholesky, one thread: deterministic; its
// own step limit and tolerances, to convergence) from the direct estimate
// with its rates zero, each length
// bounded to its link. The first sample's angle guess is each skin's first
// reading (the paper's: the row's readings; the same where every skin reads
// on the first row). The marginal
// covariances come from the Gauss-Newton information at the solution
// (block tridiagonal over the samples; Huber weights as the paper's batch
// takes them), an entry at a bound with zero variance.
//
// Each angle's motion prior is chosen over the whole log as the paper's
// batch chooses it (ChooseMotionPrior), the skins taken two at a time; the
// two-model mixture of the paper's batch is not carried (one model per
// angle). The arms are fixed at the model's centres; calibration
// tolerances are refused (no consider covariance for these layouts yet).
// Flags: each skin's missing reading and outlier, a length at its link's
// end, kSingular where the closures cannot give the lengths at the
// estimated angles (or the hanging links' statics fail: their columns held
// from the row before), kMotionPsdAtLimit on every row where a skin's q is
// at its grid's edge; not yet kSensorStuck. The report's motion_prior is
// skins 1 and 2's.
#ifndef CRADLE_SRC_ESTIMATORS_CHAIN_BATCH_ESTIMATOR_H_
#define CRADLE_SRC_ESTIMATORS_CHAIN_BATCH_ESTIMATOR_H_

#include <cstddef>
#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/estimation_report.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/tactile_log.h"

namespace cradle {
namespace internal {

// Each angle's motion model, q (rad^2/s^3 or rad^2/s^5) and reading std,
// whether q is at the edge of its search grid, and the warnings on a
// reading std far from the model's (ThetaStdWarnings).
struct ChainMotionPrior {
  std::vector<MotionModel> model;
  std::vector<double> psd, reading_std;
  std::vector<bool> psd_at_limit;
  std::vector<std::string> theta_std_warnings;
};

// The prior ChooseMotionPrior gives each skin of `model` on `log` within
// `options` (skins 1, 2 together, then 3 and 4; each weighed on its own
// readings).
ChainMotionPrior ChooseChainMotionPrior(const Model& model, const TactileLog& log,
                                        const EstimatorOptions& options);

// One skin's prior in the report's words: "theta3 constant-velocity q =
// 0.0034 rad^2/s^3, reading std 0.0175 rad" (skin 0-based).
std::string DescribeSkinPrior(std::size_t skin, MotionModel model, double psd,
                              double reading_std);

// The report's words on `chosen`: skins 1 and 2's prior in motion_prior,
// the others' in further_skins_prior, the warnings.
void ReportChainMotionPrior(const ChainMotionPrior& chosen, LogEstimationReport* report);

// What the M-contact smoothers (batch, fixed-lag) refuse, `mode` naming
// the one asked: a model that is not a chain, invalid options, calibration
// tolerances, a log with arm offset columns, times that are not finite and
// increasing.
bool CheckChainSmootherInput(const Model& model, const TactileLog& log,
                             const EstimatorOptions& options, const std::string& mode,
                             std::string* error);

// Rows of a log the M-contact smoother takes (it solves a log whole: about
// 40 kB a row on three arms).
inline constexpr std::size_t kMaxChainBatchRows = 100000;
// Its Levenberg-Marquardt steps at most: it starts from the direct estimate,
// farther from the solution than the window solver's starts, so
// options.solver (the window solver's Gauss-Newton steps and tolerances) is
// not taken. 4-6 steps on the bundled logs.
inline constexpr int kMaxChainBatchIterations = 100;

// The batch estimate of any valid layout (Model::is_chain()) on a log with
// the readings of its M arms, with the given motion prior (`prior`; the
// chosen one when null). False with why: a model with calibration
// tolerances, a log with arm offset columns or more than kMaxChainBatchRows
// rows, times that are not finite and increasing, no row to start from, a
// solve that fails.
bool EstimateChainBatch(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                        const ChainMotionPrior* prior, ChainStateTrajectory* estimate,
                        LogEstimationReport* report, std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATORS_CHAIN_BATCH_ESTIMATOR_H_
