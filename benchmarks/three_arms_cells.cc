// Accuracy and consistency on the bundled objects on three arms, 20 runs a
// cell (the first 20 seeds whose motion simulates): data/three_arms.yaml (three links, one on each arm:
// two degrees of freedom) and data/draped.yaml (the torso across arms 1
// and 2, the thigh on arm 3, the shank hanging: one degree of freedom),
// rocking (the files' sines) and rest-and-move motion of the driven
// angles, at 100 Hz / 1 deg and 1 kHz / 0.5 deg, Gaussian noise. Per mode
// (direct; batch, the M-contact smoother; batch with the object's
// redundant skin ignored; online, its window smoother) the RMSE, mean NEES and share inside 2 sigma of
// l1, every l, d, the joints and theta_dot over every run's rows; the
// issue's consistency target (l and d NEES in [0.7, 1.33], at least 92 %
// inside 2 sigma; batch and online) and its redundancy target (l RMSE below the same
// object's with a skin ignored: l1 and the joints, defined alike in both
// layouts) per cell. Last, batch against a truth-tuned reference on the
// same readings: per angle an RTS smoother (truth_reference.h: CV or CA,
// its PSD on the grid) picked on that angle's truth (theta for positions,
// theta_dot for rates), mapped through the closures by least squares, both
// scored on the rows where the closures give the reference's lengths.
//
//   build/benchmarks/cradle_three_arms_benchmark > benchmarks/results/three_arms.md
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "benchmark_util.h"
#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "truth_reference.h"

namespace {

using cradle::internal::ChainGeometry;

constexpr int kRuns = 20;
constexpr int kMaxSeeds = 400;
// Online at 1 kHz: the first runs only (an update of the M-contact window
// smoother costs about 4 ms on three arms: 20 s a 5 s log).
constexpr int kOnlineRuns1kHz = 5;

struct Object {
  std::string file;
  int redundant_skin;  // 0-based: the skin ignored in the comparison
};

struct Cell {
  std::string name;
  bool rest_and_move;
  double rate_hz, noise_deg, duration_s;
};

cradle::Scenario CellScenario(const Object& object, const Cell& cell) {
  return cradle::benchmarks::ChainCellScenario(object.file, cell.duration_s, cell.rate_hz,
                                               cell.noise_deg, cell.rest_and_move);
}

// The model without skin `skin`: a contact whose reference joint changes
// (chain_geometry.h's rule) keeps its link's direction with its side flipped.
cradle::Model WithoutSkin(const cradle::Model& model, int skin) {
  const ChainGeometry before = cradle::internal::ChainGeometryOfModel(model);
  cradle::Model out = model;
  out.chain.contacts.erase(out.chain.contacts.begin() + skin);
  const ChainGeometry after = cradle::internal::ChainGeometryOfModel(out);
  for (int k = 0; k < after.contact_count(); ++k) {
    const int was = k < skin ? k : k + 1;
    if (cradle::internal::ReferenceEnd(after, k) != cradle::internal::ReferenceEnd(before, was)) {
      out.chain.contacts[k].side = -out.chain.contacts[k].side;
    }
  }
  std::string error;
  if (!out.IsValid(&error)) {
    std::fprintf(stderr, "%s without skin %d: %s\n", model.chain.where.c_str(), skin + 1,
                 error.c_str());
    std::exit(1);
  }
  return out;
}

using Sums = cradle::benchmarks::ErrorSums;

enum Group { kL1, kL, kD, kJoints, kThetaDot, kGroups };
const char* const kGroupNames = "l1 / l / d / joints (mm) / θ̇ (mrad/s)";

// The reference's groups (RMSE sums): l, l_dot, d, d_dot, theta_dot, joints.
enum ReferenceGroup { kRefL, kRefLDot, kRefD, kRefDDot, kRefThetaDot, kRefJoints, kRefGroups };

// l_dot from the closures' rates, affine in l_dot at given theta,
// theta_dot and l: their least-squares solution.
std::vector<double> LengthRates(const ChainGeometry& g, const std::vector<double>& theta,
                                const std::vector<double>& theta_dot,
                                const std::vector<double>& l) {
  const int m = g.contact_count();
  const auto rows_at = [&](const std::vector<double>& l_dot) {
    std::vector<double> rows;
    for (int k = 0; k + 1 < m; ++k) {
      cradle::internal::ContactMotion<double> here, next;
      here.theta = theta[k];
      here.theta_dot = theta_dot[k];
      here.l = l[k];
      here.l_dot = l_dot[k];
      next.theta = theta[k + 1];
      next.theta_dot = theta_dot[k + 1];
      next.l = l[k + 1];
      next.l_dot = l_dot[k + 1];
      double r[cradle::internal::kMaxClosureRows];
      const int n = cradle::internal::ClosureRateResidual(g, k, here, next, r);
      rows.insert(rows.end(), r, r + n);
    }
    return rows;
  };
  const std::vector<double> b = rows_at(std::vector<double>(m, 0.0));
  Eigen::MatrixXd a(b.size(), m);
  for (int j = 0; j < m; ++j) {
    std::vector<double> unit(m, 0.0);
    unit[j] = 1.0;
    const std::vector<double> r = rows_at(unit);
    for (std::size_t i = 0; i < b.size(); ++i) a(static_cast<Eigen::Index>(i), j) = r[i] - b[i];
  }
  const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(b.data(), b.size());
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(rhs);
  return std::vector<double>(x.data(), x.data() + m);
}

// The reference's squared errors of one run, per group (summed over rows);
// the rows it estimates (where the closures give the lengths at its
// angles) in `used`.
void ReferenceErrors(const cradle::Scenario& scenario, const cradle::ChainSimulationResult& run,
                     double* squared, long* count, std::vector<bool>* used) {
  const cradle::Model& model = scenario.model;
  const ChainGeometry g = cradle::internal::ChainGeometryOfModel(model);
  const cradle::StateLayout& layout = run.layout;
  const int m = layout.contacts();
  const std::size_t n = run.t.size();
  std::vector<cradle::benchmarks::AngleSmoothed> by_theta(m), by_rate(m);
  for (int c = 0; c < m; ++c) {
    std::vector<double> z(n), truth(n), truth_rate(n);
    for (std::size_t k = 0; k < n; ++k) {
      z[k] = run.theta[k][c];
      truth[k] = run.truth[k][layout.theta_column(c)];
      truth_rate[k] = run.truth[k][layout.theta_dot_column(c)];
    }
    // The std the simulation drew skin c's readings at (Scenario::Chain).
    const std::vector<double>& own = scenario.chain.theta_std;
    const double std = static_cast<std::size_t>(c) < own.size() && own[c] > 0.0
                           ? own[c]
                           : scenario.noise.theta_std;
    cradle::benchmarks::TruthTunedAngleSmoothers(run.t, z, std * std, truth, truth_rate,
                                                 &by_theta[c], &by_rate[c]);
  }
  std::vector<double> theta(m), theta_dot(m), l(m), l_rate(m), theta0(m), l0(m), start;
  bool origin = false;  // the slip's origin: the first row estimated
  used->assign(n, false);
  std::string problem;
  for (std::size_t k = 0; k < n; ++k) {
    for (int c = 0; c < m; ++c) {
      theta[c] = by_theta[c].theta[k];
      theta_dot[c] = by_rate[c].theta_dot[k];
    }
    if (!cradle::internal::SolveContactLengths(g, theta.data(), model.min_abs_sin, l.data(),
                                               &problem)) {
      continue;
    }
    std::vector<double> rate_theta(m);
    for (int c = 0; c < m; ++c) rate_theta[c] = by_rate[c].theta[k];
    if (!cradle::internal::SolveContactLengths(g, rate_theta.data(), model.min_abs_sin,
                                               l_rate.data(), &problem) ||
        !cradle::internal::HangingAngles(model, g, layout, theta, l, &start, &problem)) {
      continue;
    }
    if (!origin) {
      theta0 = theta;
      l0 = l;
      origin = true;
    }
    (*used)[k] = true;
    const std::vector<double> l_dot = LengthRates(g, rate_theta, theta_dot, l_rate);
    const std::vector<double>& truth = run.truth[k];
    const auto add = [&](ReferenceGroup group, double error) {
      squared[group] += error * error;
      ++count[group];
    };
    for (int c = 0; c < m; ++c) {
      const cradle::internal::ChainContact& contact = g.contacts[c];
      add(kRefL, l[c] - truth[layout.l_column(c)]);
      add(kRefLDot, l_dot[c] - truth[layout.l_dot_column(c)]);
      add(kRefD, cradle::internal::ContactSlip(contact, l[c] - l0[c], theta[c] - theta0[c]) -
                     truth[layout.d_column(c)]);
      add(kRefDDot, cradle::internal::ContactSlip(contact, l_dot[c], theta_dot[c]) -
                        truth[layout.d_dot_column(c)]);
      add(kRefThetaDot, theta_dot[c] - truth[layout.theta_dot_column(c)]);
    }
    const std::vector<Eigen::Vector2d> joints =
        cradle::internal::JointsFromState<double>(g, theta.data(), l.data(), start.data());
    for (int j = 0; j + 1 < layout.links(); ++j) {
      add(kRefJoints, joints[j](0) - truth[layout.joint_x_column(j)]);
      add(kRefJoints, joints[j](1) - truth[layout.joint_y_column(j)]);
    }
  }
}

std::string Joined(const Sums* sums, int groups, double (Sums::*value)() const,
                   const double* scale, const char* format, const bool* shown) {
  std::string out;
  for (int g = 0; g < groups; ++g) {
    char buffer[64];
    if (shown[g] && sums[g].consistency > 0) {
      std::snprintf(buffer, sizeof(buffer), format, (sums[g].*value)() * scale[g]);
    } else {
      std::snprintf(buffer, sizeof(buffer), "-");
    }
    out += (g ? " / " : "") + std::string(buffer);
  }
  return out;
}

}  // namespace

int main() {
  const std::vector<Object> objects = {{"three_arms.yaml", 2}, {"draped.yaml", 1}};
  const std::vector<Cell> cells = {
      {"rocking 100 Hz, 1°, 5 s", false, 100.0, 1.0, 5.0},
      {"rocking 1 kHz, 0.5°, 5 s", false, 1000.0, 0.5, 5.0},
      {"rest-and-move 100 Hz, 1°, 20 s", true, 100.0, 1.0, 20.0},
      {"rest-and-move 1 kHz, 0.5°, 8 s", true, 1000.0, 0.5, 8.0},
  };
  std::printf("# Objects on three arms\n\n");
  std::printf("Commit: %s\n\n", cradle::benchmarks::SourceCommit().c_str());
  std::printf(
      "Command: `build/benchmarks/cradle_three_arms_benchmark > "
      "benchmarks/results/three_arms.md`\n\n");
  std::printf(
      "data/three_arms.yaml (three links, one on each arm: two degrees of freedom, three skins) "
      "and data/draped.yaml (the torso across arms 1 and 2, the thigh on arm 3, the shank "
      "hanging: one degree of freedom, three skins), %d runs a cell (the first %d seeds from 1 "
      "whose motion the object can make: the runs column says how many were tried), Gaussian "
      "noise only, the model's theta_std the noise's, default estimator settings. Rocking: the "
      "files' sines; rest-and-move: the driven angles rest 0.4-1.2 s, then move 3-12 deg "
      "(minimum jerk, 0.6-1.4 s). Batch is the M-contact smoother, online its window "
      "smoother (50 samples, the prior chosen causally; at 1 kHz on the first %d runs only, "
      "for time); \"skin N ignored\" the same "
      "logs without that skin (three_arms: skin 3, the pair of links 1 and 2 with link 3 "
      "hanging; draped: skin 2, torso and thigh on one arm each), through the paper's batch "
      "(with its two-model mixture, which the M-contact smoother does not carry). "
      "Its l and d are of another layout, so only l1 and the joints (defined alike in both) "
      "are shown. RMSE, NEES (mean of (error / sigma)^2) and the share inside 2 sigma over every "
      "run's rows. On three_arms.yaml two driven angles resting and moving independently often "
      "reach the symmetric U, where the middle link's tilt is not fixed (a singular "
      "configuration the simulator refuses).\n\n",
      kRuns, kRuns, kOnlineRuns1kHz);
  std::printf("| object | cell | mode | runs | RMSE %s | NEES %s | in 2σ (%%) %s |\n",
              kGroupNames, kGroupNames, kGroupNames);
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  const double scale[kGroups] = {1e3, 1e3, 1e3, 1e3, 1e3};
  const double unit[kGroups] = {1, 1, 1, 1, 1};
  std::vector<std::string> targets, redundancy, references;
  for (const Object& object : objects) {
    for (const Cell& cell : cells) {
      const cradle::Scenario scenario = CellScenario(object, cell);
      const cradle::Model reduced = WithoutSkin(scenario.model, object.redundant_skin);
      // The first kRuns seeds whose motion the object can make (a motion
      // that reaches a singular configuration or runs a contact off its
      // link fails to simulate).
      int seeds = 0;
      const std::vector<cradle::ChainSimulationResult> runs =
          cradle::benchmarks::SimulatingRuns(scenario, kRuns, kMaxSeeds, &seeds);
      double batch_squared[kRefGroups] = {};
      long batch_count[kRefGroups] = {};
      double reference_squared[kRefGroups] = {};
      long reference_count[kRefGroups] = {};
      Sums batch_l1, batch_joints;
      for (int variant = 0; variant < 4; ++variant) {
        const bool ignored = variant == 2;
        const cradle::EstimationMode mode =
            variant == 0   ? cradle::EstimationMode::kDirect
            : variant == 3 ? cradle::EstimationMode::kOnline
                           : cradle::EstimationMode::kBatch;
        const std::size_t used =
            variant == 3 && cell.rate_hz > 500.0
                ? std::min(runs.size(), static_cast<std::size_t>(kOnlineRuns1kHz))
                : runs.size();
        Sums sums[kGroups];
        for (std::size_t r = 0; r < used; ++r) {
          const cradle::ChainSimulationResult& run = runs[r];
          const cradle::TactileLog log =
              cradle::benchmarks::ChainLogOf(run, ignored ? object.redundant_skin : -1);
          cradle::ChainStateTrajectory estimate;
          cradle::LogEstimationReport report;
          std::string error;
          if (!cradle::EstimateChainLog(ignored ? reduced : scenario.model, log, mode,
                                        cradle::EstimatorOptions(), &estimate, &report, &error)) {
            std::fprintf(stderr, "%s %s: %s\n", object.file.c_str(), cell.name.c_str(),
                         error.c_str());
            return 1;
          }
          const cradle::StateLayout& truth_layout = run.layout;
          const cradle::StateLayout& layout = estimate.layout;
          // Batch against the reference over the rows the reference estimates.
          std::vector<bool> reference_rows;
          if (variant == 1) {
            ReferenceErrors(scenario, run, reference_squared, reference_count, &reference_rows);
          }
          for (std::size_t k = 0; k < run.t.size(); ++k) {
            const std::vector<double>& truth = run.truth[k];
            const auto add = [&](Group g, int column, int truth_column) {
              sums[g].Add(estimate.value[k][column] - truth[truth_column], estimate.std[k][column]);
            };
            add(kL1, layout.l_column(0), truth_layout.l_column(0));
            for (int j = 0; j + 1 < layout.links(); ++j) {
              add(kJoints, layout.joint_x_column(j), truth_layout.joint_x_column(j));
              add(kJoints, layout.joint_y_column(j), truth_layout.joint_y_column(j));
            }
            if (ignored) continue;
            for (int c = 0; c < layout.contacts(); ++c) {
              add(kL, layout.l_column(c), truth_layout.l_column(c));
              add(kD, layout.d_column(c), truth_layout.d_column(c));
              add(kThetaDot, layout.theta_dot_column(c), truth_layout.theta_dot_column(c));
              if (variant != 1 || !reference_rows[k]) continue;
              const auto err = [&](ReferenceGroup g, int column) {
                const double e = estimate.value[k][column] - truth[column];
                batch_squared[g] += e * e;
                ++batch_count[g];
              };
              err(kRefL, layout.l_column(c));
              err(kRefLDot, layout.l_dot_column(c));
              err(kRefD, layout.d_column(c));
              err(kRefDDot, layout.d_dot_column(c));
              err(kRefThetaDot, layout.theta_dot_column(c));
            }
            if (variant != 1 || !reference_rows[k]) continue;
            for (int j = 0; j + 1 < layout.links(); ++j) {
              for (int column : {layout.joint_x_column(j), layout.joint_y_column(j)}) {
                const double e = estimate.value[k][column] - truth[column];
                batch_squared[kRefJoints] += e * e;
                ++batch_count[kRefJoints];
              }
            }
          }
        }
        const std::string mode_name =
            ignored ? "batch, skin " + std::to_string(object.redundant_skin + 1) + " ignored"
                    : cradle::EstimationModeName(mode);
        const bool shown[kGroups] = {true, !ignored, !ignored, true, !ignored};
        std::printf("| %s | %s | %s | %zu of %d | %s | %s | %s |\n", object.file.c_str(),
                    cell.name.c_str(), mode_name.c_str(), used, seeds,
                    Joined(sums, kGroups, &Sums::Rmse, scale, "%.3g", shown).c_str(),
                    Joined(sums, kGroups, &Sums::Nees, unit, "%.2f", shown).c_str(),
                    Joined(sums, kGroups, &Sums::Inside, unit, "%.1f", shown).c_str());
        if (variant == 1 || variant == 3) {
          const bool hit = sums[kL].Nees() >= 0.7 && sums[kL].Nees() <= 1.33 &&
                           sums[kD].Nees() >= 0.7 && sums[kD].Nees() <= 1.33 &&
                           sums[kL].Inside() >= 92.0 && sums[kD].Inside() >= 92.0;
          char line[256];
          std::snprintf(line, sizeof(line), "| %s | %s | %s | %.2f / %.2f | %.1f / %.1f | %s |",
                        object.file.c_str(), cell.name.c_str(), mode_name.c_str(),
                        sums[kL].Nees(), sums[kD].Nees(), sums[kL].Inside(), sums[kD].Inside(),
                        hit ? "hit" : "**miss**");
          targets.push_back(line);
        }
        if (variant == 1) {
          batch_l1 = sums[kL1];
          batch_joints = sums[kJoints];
          std::string ratios;
          for (int g = 0; g < kRefGroups; ++g) {
            char buffer[32];
            if (batch_count[g] > 0 && reference_count[g] > 0) {
              std::snprintf(buffer, sizeof(buffer), "%s%.2f", g ? ", " : "",
                            std::sqrt((batch_squared[g] / static_cast<double>(batch_count[g])) /
                                      (reference_squared[g] /
                                       static_cast<double>(reference_count[g]))));
            } else {
              std::snprintf(buffer, sizeof(buffer), "%s-", g ? ", " : "");
            }
            ratios += buffer;
          }
          references.push_back("| " + object.file + " | " + cell.name + " | " + ratios + " |");
        }
        if (ignored) {
          const bool hit = batch_l1.Rmse() < sums[kL1].Rmse() &&
                           batch_joints.Rmse() < sums[kJoints].Rmse();
          char line[256];
          std::snprintf(line, sizeof(line), "| %s | %s | %.3g / %.3g | %.3g / %.3g | %s |",
                        object.file.c_str(), cell.name.c_str(), 1e3 * batch_l1.Rmse(),
                        1e3 * sums[kL1].Rmse(), 1e3 * batch_joints.Rmse(),
                        1e3 * sums[kJoints].Rmse(), hit ? "hit" : "**miss**");
          redundancy.push_back(line);
        }
      }
    }
  }
  std::printf(
      "\nTarget: l and d NEES in [0.7, 1.33] and at least 92 %% inside 2σ, batch and online.\n\n");
  std::printf(
      "| object | cell | mode | NEES l / d | in 2σ (%%) l / d | |\n"
      "| --- | --- | --- | --- | --- | --- |\n");
  for (const std::string& line : targets) std::printf("%s\n", line.c_str());
  std::printf(
      "\nTarget: the redundancy pays: batch's RMSE of l1 and of the joints below the same "
      "logs' with the redundant skin ignored.\n\n");
  std::printf(
      "| object | cell | RMSE l1 (mm) all skins / one ignored | RMSE joints (mm) all / one "
      "ignored | |\n| --- | --- | --- | --- | --- |\n");
  for (const std::string& line : redundancy) std::printf("%s\n", line.c_str());
  std::printf(
      "\nBatch against the truth-tuned reference on the same readings: per angle an RTS "
      "smoother (CV or CA, its PSD on the accuracy benchmark's grid) picked on that angle's "
      "truth (theta for l, d and the joints; theta_dot for the rates), l by least squares over "
      "the closures, l_dot over their rates, d and d_dot by eqs. 12 and 18 (from its first "
      "row). RMSE ratio over every run's rows where the closures give the reference's lengths "
      "(below 1: batch better). The reference smooths each angle alone; batch also uses the "
      "closures between the angles.\n\n");
  std::printf("| object | cell | ÷ reference l, l̇, d, ḋ, θ̇, joints |\n| --- | --- | --- |\n");
  for (const std::string& line : references) std::printf("%s\n", line.c_str());
  return 0;
}
