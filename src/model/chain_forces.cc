// The contact forces of an object of N links whose contacted part is the
// paper's object (ComputeChainForceRow, force_file.h): that part's statics
// (contact_forces.h, eqs. 1-4) with the hanging links' weights as loads.
//
// In equilibrium a hanging chain passes its whole weight to the contacted
// link it hangs from, through their joint, with the moment of that weight
// about the joint (zero for a frictionless joint: the weight hangs below
// it; a stiff joint's torque otherwise). On contacted link i, with centre
// of mass C_i and the hanging links h beyond it of masses m_h and centres
// P_h, that is a load
//
//   f_i   = m_i g + sum_h m_h g                 through C_i
//   tau_i = sum_h cross(P_h - C_i, m_h g)       a couple
//
// which eqs. 1-4 take as they are. The hanging angles (chain_statics.h)
// depend on (theta, l): the forces' derivatives carry their derivatives
// (the implicit function theorem, HangingAngleDerivatives).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "cradle/chain_state_file.h"
#include "cradle/force_file.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "model/contact_forces_internal.h"
#include "model/least_friction.h"
#include "util/csv.h"

namespace cradle {
namespace {

using Jet = ceres::Jet<double, 4>;  // by theta1, theta2, l1, l2

// Contacted link i's load (f_i, tau_i) and q_i (its centre of mass from the
// joint the two share, along the link towards its contact), at `phi` and
// `joints` (every link's angle and every joint).
template <typename T>
void PairLoad(const ModelChain& chain, int pair_link, int link, int last_contacted,
              const std::vector<T>& phi, const std::vector<Vector2<T>>& joints, T* q,
              Vector2<T>* force, T* couple) {
  const int n = chain.links();
  const Vector2<T> g = chain.gravity.cast<T>();
  const auto com = [&](int j) -> Vector2<T> {
    const Vector2<T> e = internal::Normal(phi[j]);
    const Vector2<T> proximal = j > 0 ? joints[j - 1] : Vector2<T>(joints[0] - T(chain.link_lengths[0]) * e);
    return proximal + T(chain.centers_of_mass[j]) * e;
  };
  // Pair link 1 meets link 2 at its distal joint, link 2 at its proximal.
  *q = pair_link == 0 ? T(chain.link_lengths[link] - chain.centers_of_mass[link])
                      : T(chain.centers_of_mass[link]);
  *force = T(chain.link_masses[link]) * g;
  *couple = T(0.0);
  const Vector2<T> centre = com(link);
  const int first = pair_link == 0 ? 0 : last_contacted + 1;
  const int end = pair_link == 0 ? link : n;
  for (int h = first; h < end; ++h) {
    const Vector2<T> weight = T(chain.link_masses[h]) * g;
    *force += weight;
    *couple += internal::Cross<T>(com(h) - centre, weight);
  }
}

}  // namespace

bool ChainForcesApply(const Model& model, std::string* why) {
  const ModelChain& chain = model.chain;
  if (!model.is_chain()) {
    *why = "the paper's object's forces are ComputeForceRow's";
    return false;
  }
  if (!model.has_object) {
    *why = "the forces need the model's 'object:' section (link_masses, optionally "
           "centers_of_mass, gravity)";
    return false;
  }
  if (chain.contact_count() != 2 || chain.contacts[1].link != chain.contacts[0].link + 1 ||
      chain.contacts[0].side != 1 || chain.contacts[1].side != -1 ||
      chain.contacts[0].radius != chain.contacts[1].radius) {
    *why = "the forces of objects of N links are for a layout whose contacted part is the "
           "paper's object (two arms of one radius, contacts on two adjacent links with sides "
           "+1 and -1); this one has " + std::to_string(chain.links()) + " links on " +
           std::to_string(chain.contact_count()) + " arms";
    return false;
  }
  return true;
}

ForceRow ComputeChainForceRow(const Model& model, double t_s, const StateVector& x,
                              const StateMatrix& covariance) {
  ForceRow row;
  row.t_s = t_s;
  row.estimate.forces.flags = ContactForceFlag::kSingular;
  const ModelChain& chain = model.chain;
  StateLayout layout;
  std::string problem;
  // The paper's statics: contact 1 on the nearer of two adjacent links with
  // side +1, contact 2 with side -1 (both lengths to the joint they share).
  if (!ChainForcesApply(model, &problem) || !x.allFinite() || !covariance.allFinite() ||
      !StateLayout::Create(model.topology(), &layout, &problem)) {
    return row;
  }
  const internal::ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  const std::vector<double> theta = {x(StateIndex::kTheta), x(StateIndex::kTheta + 1)};
  const std::vector<double> l = {x(StateIndex::kL), x(StateIndex::kL + 1)};
  std::vector<double> hanging;
  Eigen::MatrixXd by_theta, by_l;
  if (!internal::HangingAngles(model, geometry, layout, theta, l, &hanging, &problem) ||
      !internal::HangingAngleDerivatives(model, geometry, layout, theta, l, hanging, &by_theta,
                                         &by_l, &problem)) {
    return row;
  }
  const Jet theta_jets[2] = {Jet(theta[0], 0), Jet(theta[1], 1)};
  const Jet l_jets[2] = {Jet(l[0], 2), Jet(l[1], 3)};
  std::vector<Jet> hanging_jets(hanging.size());
  for (std::size_t h = 0; h < hanging.size(); ++h) {
    const Eigen::Index r = static_cast<Eigen::Index>(h);
    hanging_jets[h].a = hanging[h];
    hanging_jets[h].v << by_theta(r, 0), by_theta(r, 1), by_l(r, 0), by_l(r, 1);
  }
  const std::vector<Jet> phi = internal::LinkAngles(geometry, theta_jets, hanging_jets.data());
  const std::vector<Vector2<Jet>> joints =
      internal::JointsFromState<Jet>(geometry, theta_jets, l_jets, hanging_jets.data());
  const int last = chain.contacts[1].link;
  Jet q[2], couple[2];
  Vector2<Jet> force[2];
  for (int i = 0; i < 2; ++i) {
    PairLoad(chain, i, chain.contacts[i].link, last, phi, joints, &q[i], &force[i], &couple[i]);
  }
  // The forces and their flags at the mean (the singularity checked there).
  ContactForceOptions options;
  options.min_abs_sin = model.min_abs_sin;
  LinkLoads loads;
  loads.force1_n = Eigen::Vector2d(force[0](0).a, force[0](1).a);
  loads.force2_n = Eigen::Vector2d(force[1](0).a, force[1](1).a);
  loads.couple_nm = Eigen::Vector2d(couple[0].a, couple[1].a);
  ContactForceEstimate estimate;
  if (!SolveContactForces(theta[0], theta[1], Eigen::Vector2d(l[0], l[1]),
                          Eigen::Vector2d(q[0].a, q[1].a), loads, options, &estimate.forces,
                          &problem)) {
    return row;
  }
  for (int i = 0; i < 2; ++i) {
    if (l[i] > chain.link_lengths[chain.contacts[i].link]) {
      estimate.forces.flags |= ContactForceFlag::kContactOffLink;
    }
  }
  Eigen::Matrix<Jet, 6, 1> y;
  internal::ForcesT<Jet>(theta_jets[0], theta_jets[1], l_jets[0], l_jets[1], q[0], q[1],
                         force[0], force[1], couple[0], couple[1], &y);
  Eigen::Matrix<double, 6, 4> jacobian;
  for (int r = 0; r < 6; ++r) jacobian.row(r) = y(r).v.transpose();
  const int index[4] = {StateIndex::kTheta, StateIndex::kTheta + 1, StateIndex::kL,
                        StateIndex::kL + 1};
  Eigen::Matrix4d block;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      block(r, c) = 0.5 * (covariance(index[r], index[c]) + covariance(index[c], index[r]));
    }
  }
  estimate.covariance = jacobian * block * jacobian.transpose();
  // The available friction per contact (NaN: none), for P(slip) and the
  // flags of a contact whose required friction exceeds it.
  Eigen::Vector2d available = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (!chain.friction.empty()) available = Eigen::Vector2d(chain.friction[0], chain.friction[1]);
  for (int i = 0; i < 2; ++i) {
    if (std::isfinite(available(i)) &&
        !(estimate.forces.required_friction(i) <= available(i))) {
      estimate.forces.flags |=
          i == 0 ? ContactForceFlag::kFriction1Exceeded : ContactForceFlag::kFriction2Exceeded;
    }
  }
  internal::FillForceUncertainty(available, &estimate);
  // The quasi-static check (kInertialNotNegligible) of the contacted links,
  // as the paper's object's: each one's centre of mass acceleration and
  // angular acceleration against gravity (ComputeInertialLoads; the
  // hanging links' own accelerations are not counted).
  ContactGeometry part_geometry;
  part_geometry.arm_radius_m = chain.contacts[0].radius;
  part_geometry.arm_offset_m = chain.contacts[1].offset;
  part_geometry.link_lengths_m = Eigen::Vector2d(chain.link_lengths[chain.contacts[0].link],
                                                 chain.link_lengths[last]);
  ObjectModel part;
  part.link_masses_kg = Eigen::Vector2d(chain.link_masses[chain.contacts[0].link],
                                        chain.link_masses[last]);
  part.centers_of_mass_m = Eigen::Vector2d(q[0].a, q[1].a);
  part.gravity_mps2 = chain.gravity;
  InertialLoads inertial;
  if (ComputeInertialLoads(x, part_geometry, part, Eigen::Vector2d::Zero(), options, &inertial,
                           nullptr)) {
    estimate.inertial_ratio = inertial.inertial_ratio;
    if (inertial.inertial_ratio.maxCoeff() > options.inertial_ratio_threshold) {
      estimate.forces.flags |= ContactForceFlag::kInertialNotNegligible;
    }
  }
  row.estimate = estimate;
  row.solved = true;
  return row;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The least-friction distribution at contact angles `theta`: the lengths
// by the closures' least squares, the hanging links by their statics (from
// `start`, the previous solve's angles, or straight down when empty).
bool LeastFrictionAt(const Model& model, const internal::ChainGeometry& geometry,
                     const StateLayout& layout, const std::vector<double>& theta,
                     std::vector<double>* start, internal::LeastFriction* least,
                     std::string* problem, std::vector<double>* lengths = nullptr) {
  const int m = geometry.contact_count();
  std::vector<double> l(m);
  if (lengths != nullptr) lengths->clear();
  if (!internal::SolveContactLengths(geometry, theta.data(), model.min_abs_sin, l.data(),
                                     problem) ||
      !internal::HangingAngles(model, geometry, layout, theta, l, start, problem)) {
    return false;
  }
  internal::ChainConfiguration<double> configuration;
  configuration.link_angles = internal::LinkAngles(geometry, theta.data(), start->data());
  configuration.joints = internal::JointsFromState(geometry, theta.data(), l.data(), start->data());
  internal::EquilibriumFamily family;
  if (lengths != nullptr) *lengths = l;
  return internal::EquilibriumFamilyAt(model, geometry, theta, configuration, &family, problem) &&
         internal::SolveLeastFriction(family, m, least, problem);
}

}  // namespace

ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                             const std::vector<double>& theta, double theta_std) {
  return ComputeChainForceRowFromAngles(model, t_s, theta,
                                        std::vector<double>(theta.size(), theta_std));
}

namespace {

// The row at `theta` with mu_least's std NaN, and d mu_least / d theta_i by
// central differences for each angle i with `wanted[i]` (each solve anew,
// from this row's hanging angles; 0 for the others). False where the row
// is not solved (kSingular) or a difference is not (`gradient` then
// incomplete).
bool ForceRowWithGradient(const Model& model, double t_s, const std::vector<double>& theta,
                          const std::vector<bool>& wanted, ChainForceRow* out,
                          std::vector<double>* gradient) {
  ChainForceRow& row = *out;
  row = ChainForceRow();
  row.t_s = t_s;
  const int m = model.chain.contact_count();
  row.normal_n.assign(m, kNaN);
  row.friction_n.assign(m, kNaN);
  row.required_friction.assign(m, kNaN);
  row.least_friction = row.least_friction_std = kNaN;
  row.flags = ChainForceFlag::kSingular;
  gradient->assign(theta.size(), 0.0);
  StateLayout layout;
  std::string problem;
  bool finite = static_cast<int>(theta.size()) == m && wanted.size() == theta.size();
  for (double v : theta) finite = finite && std::isfinite(v);
  if (!model.is_chain() || !model.has_object || !finite ||
      !StateLayout::Create(model.topology(), &layout, &problem)) {
    return false;
  }
  const internal::ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  std::vector<double> start, l;
  internal::LeastFriction least;
  if (!LeastFrictionAt(model, geometry, layout, theta, &start, &least, &problem, &l)) {
    return false;
  }
  const std::vector<double> solved_hanging = start;
  row.flags = least.indeterminacy > 0 ? ChainForceFlag::kChainIndeterminate : 0u;
  if (!std::isfinite(least.coefficient)) row.flags |= ChainForceFlag::kChainCannotRest;
  // A contact off its link: the link taken as extended past its end.
  for (int k = 0; k < m; ++k) {
    if (l[k] < 0.0 || l[k] > geometry.link_lengths_m[geometry.contacts[k].link]) {
      row.flags |= ChainForceFlag::kContactOffLink;
    }
  }
  for (int k = 0; k < m; ++k) {
    row.normal_n[k] = least.normal_n[k];
    row.friction_n[k] = least.friction_n[k];
    row.required_friction[k] = internal::ContactDemand(least, k);
  }
  row.least_friction = least.coefficient;
  row.solved = true;
  for (int i = 0; i < m; ++i) {
    if (!wanted[i]) continue;
    internal::LeastFriction plus, minus;
    std::vector<double> t_plus = theta, t_minus = theta;
    constexpr double kStep = 1e-6;
    t_plus[i] += kStep;
    t_minus[i] -= kStep;
    std::vector<double> s_plus = solved_hanging, s_minus = solved_hanging;
    if (!LeastFrictionAt(model, geometry, layout, t_plus, &s_plus, &plus, &problem) ||
        !LeastFrictionAt(model, geometry, layout, t_minus, &s_minus, &minus, &problem)) {
      return false;
    }
    (*gradient)[i] = (plus.coefficient - minus.coefficient) / (2.0 * kStep);
  }
  return true;
}

}  // namespace

ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                             const std::vector<double>& theta,
                                             const std::vector<double>& theta_std) {
  // mu_least's std: first-order propagation of independent reading noise.
  std::vector<bool> wanted(theta_std.size());
  for (std::size_t i = 0; i < wanted.size(); ++i) wanted[i] = theta_std[i] > 0.0;
  const bool exact = std::none_of(wanted.begin(), wanted.end(), [](bool w) { return w; });
  ChainForceRow row;
  std::vector<double> gradient;
  const bool differentiable = ForceRowWithGradient(model, t_s, theta, wanted, &row, &gradient);
  if (!row.solved) return row;
  double var_least = 0.0;
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    if (wanted[i]) var_least += gradient[i] * gradient[i] * theta_std[i] * theta_std[i];
  }
  // Angles known exactly (a truth): std 0.
  if (exact) row.least_friction_std = 0.0;
  if (!exact && differentiable) row.least_friction_std = std::sqrt(var_least);
  return row;
}

ChainForceRow ComputeChainForceRowFromAngles(const Model& model, double t_s,
                                             const std::vector<double>& theta,
                                             const Eigen::MatrixXd& theta_covariance) {
  const Eigen::Index m = static_cast<Eigen::Index>(theta.size());
  const bool valid = theta_covariance.rows() == m && theta_covariance.cols() == m &&
                     theta_covariance.allFinite();
  // An angle whose variance and covariances are all zero needs no difference.
  std::vector<bool> wanted(theta.size(), false);
  for (Eigen::Index i = 0; valid && i < m; ++i) {
    wanted[i] = (theta_covariance.row(i).array() != 0.0).any();
  }
  const bool exact = std::none_of(wanted.begin(), wanted.end(), [](bool w) { return w; });
  ChainForceRow row;
  std::vector<double> gradient;
  // A covariance of the wrong size or not finite: as a non-finite angle.
  const bool differentiable =
      ForceRowWithGradient(model, t_s, valid ? theta : std::vector<double>(theta.size(), kNaN),
                           wanted, &row, &gradient);
  if (!row.solved) return row;
  if (exact) {
    row.least_friction_std = 0.0;
  } else if (differentiable) {
    const Eigen::Map<const Eigen::VectorXd> g(gradient.data(), m);
    // NaN (an infinite mu_least's differences) stays NaN, as with the stds.
    const double variance = g.dot(theta_covariance * g);
    row.least_friction_std = std::isnan(variance) ? kNaN : std::sqrt(std::max(0.0, variance));
  }
  return row;
}

ChainForceRow ComputeChainForceRowOfEstimate(const Model& model, const StateLayout& layout,
                                             double t_s, const std::vector<double>& value,
                                             const std::vector<double>& theta_covariance) {
  std::vector<double> theta(layout.contacts(), kNaN);
  for (int c = 0; c < layout.contacts(); ++c) {
    const std::size_t column = static_cast<std::size_t>(layout.theta_column(c));
    if (column < value.size()) theta[c] = value[column];
  }
  if (!theta_covariance.empty()) {
    return ComputeChainForceRowFromAngles(model, t_s, theta, ThetaCovarianceOf(theta_covariance));
  }
  std::vector<double> theta_std(layout.contacts());
  for (int c = 0; c < layout.contacts(); ++c) theta_std[c] = model.skin_theta_std(c);
  return ComputeChainForceRowFromAngles(model, t_s, theta, theta_std);
}

std::vector<ChainForceRow> ComputeChainForceRowsOfEstimate(const Model& model,
                                                           const ChainStateTrajectory& estimate) {
  std::vector<ChainForceRow> rows;
  const std::vector<double> none;
  const bool has_covariance = estimate.theta_covariance.size() == estimate.t.size();
  for (std::size_t k = 0; k < estimate.t.size() && k < estimate.value.size(); ++k) {
    rows.push_back(ComputeChainForceRowOfEstimate(
        model, estimate.layout, estimate.t[k], estimate.value[k],
        has_covariance ? estimate.theta_covariance[k] : none));
  }
  return rows;
}

std::vector<std::string> ChainForceColumnNames(int contacts) {
  std::vector<std::string> names = {"t"};
  for (const char* name : {"N", "F", "mu"}) {
    for (int k = 1; k <= contacts; ++k) {
      names.push_back(std::string(name) + std::to_string(k) + (name[0] == 'm' ? "_required" : ""));
    }
  }
  names.push_back("mu_least");
  names.push_back("mu_least_std");
  return names;
}

std::vector<double> ChainForceRowValues(const ChainForceRow& row) {
  std::vector<double> values = {row.t_s};
  for (const std::vector<double>* v : {&row.normal_n, &row.friction_n, &row.required_friction}) {
    values.insert(values.end(), v->begin(), v->end());
  }
  values.push_back(row.least_friction);
  values.push_back(row.least_friction_std);
  return values;
}

std::string FormatChainForceHeader(int contacts) {
  std::string header;
  for (const std::string& name : ChainForceColumnNames(contacts)) {
    header += (header.empty() ? "" : ",") + name;
  }
  return header + ",flags\n";
}

void AppendChainForceRow(const ChainForceRow& row, std::string* out) {
  using internal::FormatNumber;
  *out += FormatNumber(row.t_s);
  for (const std::vector<double>* values : {&row.normal_n, &row.friction_n, &row.required_friction}) {
    for (double v : *values) *out += "," + FormatNumber(v);
  }
  *out += "," + FormatNumber(row.least_friction) + "," + FormatNumber(row.least_friction_std) +
          "," + std::to_string(row.flags) + "\n";
}

}  // namespace cradle
