#include "cradle/model.h"

#include <cmath>
#include <sstream>

#include "model/estimator_options_internal.h"
#include "util/csv.h"
#include "util/yaml_util.h"

namespace cradle {

namespace {

// Bounds that catch a wrong unit (g for kg, mm/s for m/s) or a typo.
constexpr double kMaxSlipSpeedThresholdMps = 10.0;
constexpr double kMaxLinkMassKg = 1000.0;
constexpr double kMaxGravityMps2 = 100.0;
constexpr double kMaxFrictionCoefficient = 10.0;

}  // namespace

ContactGeometry Model::contact_geometry() const {
  ContactGeometry geometry;
  geometry.arm_radius_m = arm_radius;
  geometry.arm_offset_m = arm_offset;
  geometry.link_lengths_m = link_lengths;
  return geometry;
}

namespace internal {

namespace {

// The paper's arms and links (FindModelProblem's first checks).
bool FindTwoLinkProblem(const Model& model, std::string* key, std::ostringstream* out) {
  std::ostringstream& why = *out;
  const double arm_radius = model.arm_radius;
  const Eigen::Vector2d& arm_offset = model.arm_offset;
  const Eigen::Vector2d& link_lengths = model.link_lengths;
  if (!std::isfinite(arm_radius) || arm_radius <= 0.0) {
    *key = "arm_radius";
    why << "arm_radius must be a positive length in metres, got " << arm_radius;
  } else if (arm_radius > 2.0) {
    *key = "arm_radius";
    why << "arm_radius " << arm_radius
        << " m is implausibly large (lengths are in metres, not mm)";
  } else if (!arm_offset.allFinite() || arm_offset.norm() > 20.0) {
    *key = "arm_offset";
    why << "arm_offset must be finite and within 20 m (lengths are in metres)";
  } else if (arm_offset.norm() <= 2.0 * arm_radius) {
    *key = "arm_offset";
    why << "arm_offset (" << arm_offset(0) << ", " << arm_offset(1)
        << ") puts the arm centres " << arm_offset.norm()
        << " m apart, less than two arm radii: the arms overlap";
  } else if (!link_lengths.allFinite() || link_lengths.minCoeff() <= 0.0) {
    *key = "link_lengths";
    why << "link_lengths must be two positive lengths in metres";
  } else if (link_lengths.maxCoeff() > 20.0) {
    *key = "link_lengths";
    why << "link_lengths are implausibly large (lengths are in metres, not mm)";
  } else if (link_lengths.sum() < arm_offset.norm() - 2.0 * arm_radius) {
    *key = "link_lengths";
    why << "link_lengths " << link_lengths(0) << " + " << link_lengths(1) << " m cannot span the "
        << arm_offset.norm() - 2.0 * arm_radius << " m gap between the arms";
  } else {
    return false;
  }
  return true;
}

// The object section of an object of N links (FindChainProblem).
bool FindChainObjectProblem(const Model& model, std::string* key, std::ostringstream* out) {
  std::ostringstream& why = *out;
  const ModelChain& chain = model.chain;
  const int n = chain.links();
  const auto sized = [&](const std::vector<double>& v, int size, const char* name) {
    if (static_cast<int>(v.size()) == size) return true;
    *key = std::string("object.") + name;
    why << *key << " needs " << size << " entries (" << (size == n ? "one per link" : "one per joint")
        << "), got " << v.size();
    return false;
  };
  if (!sized(chain.joint_stiffness, n - 1, "joint_stiffness") ||
      !sized(chain.joint_rest_angle, n - 1, "joint_rest_angle")) {
    return true;
  }
  bool stiff = false;
  for (double k : chain.joint_stiffness) stiff = stiff || k > 0.0;
  // A stiff joint holds its link against the weight beyond it: the masses
  // are needed (in a file, joint_stiffness comes with them in `object:`).
  if ((model.has_object || stiff) && (!sized(chain.link_masses, n, "link_masses") ||
                                      !sized(chain.centers_of_mass, n, "centers_of_mass"))) {
    return true;
  }
  for (int j = 0; j < static_cast<int>(chain.link_masses.size()); ++j) {
    if (!(chain.link_masses[j] > 0.0 && chain.link_masses[j] <= kMaxLinkMassKg)) {
      *key = "object.link_masses";
      why << "object.link_masses: link " << j + 1 << "'s mass must be in (0, " << kMaxLinkMassKg
          << "] kg (masses are in kg, not g), got " << chain.link_masses[j];
      return true;
    }
    const double q = chain.centers_of_mass[j];
    if (!(q >= 0.0 && q <= chain.link_lengths[j])) {
      *key = "object.centers_of_mass";
      why << "object.centers_of_mass: link " << j + 1 << "'s " << q
          << " m must lie on the link, in [0, " << chain.link_lengths[j]
          << "] m from its proximal end";
      return true;
    }
  }
  if (!chain.gravity.allFinite() || chain.gravity.norm() > kMaxGravityMps2 ||
      chain.gravity.norm() == 0.0) {
    *key = "object.gravity";
    why << "object.gravity must be non-zero and at most " << kMaxGravityMps2
        << " m/s^2 (the hanging links hang along it)";
    return true;
  }
  if (!chain.friction.empty()) {
    const int m = chain.contact_count();
    if (static_cast<int>(chain.friction.size()) != m) {
      *key = "object.friction";
      why << "object.friction needs " << m << " entries (one per contact), got "
          << chain.friction.size();
      return true;
    }
    for (int k = 0; k < m; ++k) {
      if (!(chain.friction[k] >= 0.0 && chain.friction[k] <= kMaxFrictionCoefficient)) {
        *key = "object.friction";
        why << "object.friction: contact " << k + 1 << "'s must be in [0, "
            << kMaxFrictionCoefficient << "], got " << chain.friction[k];
        return true;
      }
    }
  }
  const ObjectTopology topology = model.topology();
  const int first = topology.contact_link.front(), last = topology.contact_link.back();
  for (int i = 0; i + 1 < n; ++i) {
    const double k = chain.joint_stiffness[i];
    if (!(k >= 0.0 && std::isfinite(k))) {
      *key = "object.joint_stiffness";
      why << "object.joint_stiffness: joint " << i + 1 << "'s must be >= 0 N m/rad, got " << k;
      return true;
    }
    // Joint i joins links i and i + 1; it carries a hanging link when one
    // of the two lies outside the contacted links.
    if (k > 0.0 && i >= first && i + 1 <= last) {
      *key = "object.joint_stiffness";
      why << "object.joint_stiffness: joint " << i + 1 << " joins contacted links " << i + 1
          << " and " << i + 2 << "; cradle models stiffness only at a hanging link's joint";
      return true;
    }
    if (!(std::abs(chain.joint_rest_angle[i]) <= 2.0 * 3.14159265358979323846)) {
      *key = "object.joint_rest_angle";
      why << "object.joint_rest_angle: joint " << i + 1 << "'s must be within [-2 pi, 2 pi] rad";
      return true;
    }
  }
  return false;
}

// An object of N links on M arms (model.chain): the topology by
// ValidateObjectTopology, the sizes, lengths that cannot close and the
// object section. Keys as FindModelProblem's, a list entry by its index.
bool FindChainProblem(const Model& model, std::string* key, std::ostringstream* out) {
  std::ostringstream& why = *out;
  const ModelChain& chain = model.chain;
  const int n = chain.links(), m = chain.contact_count();
  std::string topology_problem;
  const bool valid_topology = ValidateObjectTopology(model.topology(), &topology_problem);
  const auto contact_key = [](int k, const char* name) {
    return "contacts." + std::to_string(k) + "." + name;
  };
  if (n < 2 || n > ObjectTopology::kMaxLinks) {
    *key = "link_lengths";
    why << "link_lengths: " << topology_problem;
    return true;
  }
  for (int j = 0; j < n; ++j) {
    const double a = chain.link_lengths[j];
    if (!(std::isfinite(a) && a > 0.0 && a <= 20.0)) {
      *key = "link_lengths";
      why << "link_lengths: link " << j + 1 << " has length " << a
          << "; a link's length must be positive and at most 20 m (lengths are in metres)";
      return true;
    }
  }
  if (m < 2 || m > ObjectTopology::kMaxContacts) {
    *key = "contacts";
    why << "contacts: " << topology_problem;
    return true;
  }
  for (int k = 0; k < m; ++k) {
    const ModelContact& c = chain.contacts[k];
    if (c.link < 0 || c.link >= n) {
      *key = contact_key(k, "link");
      why << "contacts: arm " << k + 1 << " is on link " << c.link + 1
          << ", which the object does not have (link_lengths gives links 1 to " << n << ")";
    } else if (c.side != 1 && c.side != -1) {
      *key = contact_key(k, "side");
      why << "contacts: arm " << k + 1 << "'s side is " << c.side << "; a side is +1 or -1";
    } else if (!(std::isfinite(c.radius) && c.radius > 0.0 && c.radius <= 2.0)) {
      *key = contact_key(k, "radius");
      why << "contacts: arm " << k + 1 << "'s radius must be a positive length in metres, at "
          << "most 2 m, got " << c.radius;
    } else if (!c.offset.allFinite() || c.offset.norm() > 20.0 ||
               (k == 0 && c.offset.norm() != 0.0)) {
      *key = contact_key(k, "offset");
      why << "contacts: arm " << k + 1 << "'s offset "
          << (k == 0 ? "must be the origin (arm 1's frame is the base frame) or omitted"
                     : "must be finite and within 20 m (lengths are in metres)");
    } else if (!(c.radius_std >= 0.0 && c.radius_std <= 0.5 * c.radius)) {
      *key = contact_key(k, "radius_std");
      why << "contacts: arm " << k + 1 << "'s radius_std must be a length in metres in [0, "
          << "radius / 2], got " << c.radius_std;
    } else if (!c.offset_std.allFinite() ||
               !(c.offset_std.minCoeff() >= 0.0 && c.offset_std.maxCoeff() <= 0.1) ||
               (k == 0 && c.offset_std.maxCoeff() > 0.0)) {
      *key = contact_key(k, "offset_std");
      why << "contacts: arm " << k + 1 << "'s offset_std "
          << (k == 0 ? "must be 0 or omitted (arm 1's centre is the origin, exactly; the other "
                       "arms' offset_std is relative to it)"
                     : "must be lengths in metres in [0, 0.1] (not mm)")
          << ", got [" << c.offset_std(0) << ", " << c.offset_std(1) << "]";
    } else if (!(c.theta_bias_std >= 0.0 && c.theta_bias_std <= 0.2)) {
      *key = contact_key(k, "theta_bias_std");
      why << "contacts: arm " << k + 1 << "'s theta_bias_std must be an angle in radians in "
          << "[0, 0.2] (not degrees), got " << c.theta_bias_std;
    } else {
      continue;
    }
    return true;
  }
  if (!valid_topology) {
    *key = "contacts";
    why << "contacts: " << topology_problem;
    return true;
  }
  for (int k = 0; k < m; ++k) {
    for (int i = 0; i < k; ++i) {
      const ModelContact &a = chain.contacts[i], &b = chain.contacts[k];
      if ((b.offset - a.offset).norm() <= a.radius + b.radius) {
        *key = contact_key(k, "offset");
        why << "contacts: arms " << i + 1 << " and " << k + 1 << " overlap (centres "
            << (b.offset - a.offset).norm() << " m apart, radii " << a.radius << " + " << b.radius
            << " m)";
        return true;
      }
    }
  }
  for (int k = 0; k + 1 < m; ++k) {
    // The links from contact k's to contact k + 1's must reach across the
    // gap between the two arms' surfaces for the closure (eq. 11) to hold.
    const ModelContact &a = chain.contacts[k], &b = chain.contacts[k + 1];
    const double gap = (b.offset - a.offset).norm() - a.radius - b.radius;
    double span = 0.0;
    for (int j = a.link; j <= b.link; ++j) span += chain.link_lengths[j];
    if (span < gap) {
      *key = "link_lengths";
      why << "link_lengths: links " << a.link + 1 << " to " << b.link + 1 << " (" << span
          << " m) cannot span the " << gap << " m gap between arms " << k + 1 << " and " << k + 2;
      return true;
    }
  }
  if (model.arm_radius_std > 0.0 || model.arm_offset_std.maxCoeff() > 0.0 ||
      model.theta_bias_std > 0.0) {
    *key = model.arm_radius_std > 0.0         ? "arm_radius_std"
           : model.arm_offset_std.maxCoeff() > 0.0 ? "arm_offset_std"
                                                  : "sensor.theta_bias_std";
    why << *key << " is the paper's object's; an object of " << n << " links on " << m
        << " arms gives each arm's calibration tolerances in its contacts entry (radius_std, "
           "offset_std, theta_bias_std)";
    return true;
  }
  return FindChainObjectProblem(model, key, out);
}

// A stated reading std (sensor.theta_std, or one skin's own) out of range:
// true with its key and the problem, which calls it `name`.
bool FindReadingStdProblem(const std::string& key_name, const std::string& name, double theta_std,
                           std::string* key, std::ostringstream* why) {
  if (!std::isfinite(theta_std) || theta_std <= 0.0) {
    *why << name << " must be a positive angle in radians (the estimators weight each "
                    "reading by 1 / theta_std^2), got "
         << theta_std;
  } else if (theta_std > 0.5) {
    *why << name << " " << theta_std
         << " rad is implausibly large (angles are in radians, not degrees)";
  } else {
    return false;
  }
  *key = key_name;
  return true;
}

// A stated reading std below the quantization of a valid taxel pitch.
bool FindQuantizationProblem(const std::string& key_name, const std::string& name,
                             double theta_std, double taxel_pitch, std::string* key,
                             std::ostringstream* why) {
  if (theta_std >= 0.999 * taxel_pitch / std::sqrt(12.0)) return false;
  *key = key_name;
  *why << name << " " << theta_std
       << " rad is below the quantization of taxel_pitch alone (pitch / sqrt(12) = "
       << taxel_pitch / std::sqrt(12.0)
       << " rad): theta_std is the readings' whole std, quantization included";
  return true;
}

// The `sensor:` values and the skins' own stds (a contact's theta_std).
bool FindSensorProblem(const Model& model, std::string* key, std::ostringstream* why) {
  const double taxel_pitch = model.taxel_pitch;
  const std::string stated = "sensor.theta_std";
  if (FindReadingStdProblem(stated, stated, model.theta_std, key, why)) return true;
  if (!std::isfinite(taxel_pitch) || taxel_pitch < 0.0 || taxel_pitch > 0.5) {
    *key = "sensor.taxel_pitch";
    *why << "sensor.taxel_pitch must be an angle in radians in [0, 0.5] (0: readings not "
            "quantized), got "
         << taxel_pitch;
    return true;
  }
  if (FindQuantizationProblem(stated, stated, model.theta_std, taxel_pitch, key, why)) {
    return true;
  }
  if (model.is_chain() && model.arm_theta_std != Eigen::Vector2d::Zero()) {
    *key = "sensor.arm_theta_std";
    *why << "sensor.arm_theta_std is the paper's two skins'; an object with 'contacts:' gives "
            "each skin's std as its contact's theta_std";
    return true;
  }
  const int skins = model.is_chain() ? model.chain.contact_count() : 2;
  for (int k = 0; k < skins; ++k) {
    const double own = model.is_chain() ? model.chain.contacts[k].theta_std : model.arm_theta_std(k);
    if (own == 0.0) continue;  // the stated std
    const bool chain = model.is_chain();
    const std::string key_name =
        chain ? "contacts." + std::to_string(k) + ".theta_std" : "sensor.arm_theta_std";
    const std::string name = chain ? "contacts: arm " + std::to_string(k + 1) + "'s theta_std"
                                   : key_name + " (skin " + std::to_string(k + 1) + ")";
    if (FindReadingStdProblem(key_name, name, own, key, why) ||
        FindQuantizationProblem(key_name, name, own, taxel_pitch, key, why)) {
      return true;
    }
  }
  return false;
}

}  // namespace

// The first value out of range (Model::IsValid): true with the problem and
// the key it concerns, dotted as in the file ("sensor.theta_std"; a list
// entry by its index, "contacts.1.side"), so that the parser names the
// key's line; false when every value is in range.
bool FindModelProblem(const Model& model, std::string* key, std::string* problem) {
  std::ostringstream why;
  std::string object_problem;
  const double arm_radius = model.arm_radius;
  const Eigen::Vector2d& arm_offset_std = model.arm_offset_std;
  const auto pair = [](const Eigen::Vector2d& v) {
    return "[" + FormatNumber(v(0)) + ", " + FormatNumber(v(1)) + "]";
  };
  if ((model.is_chain() ? FindChainProblem(model, key, &why)
                        : FindTwoLinkProblem(model, key, &why)) ||
      FindSensorProblem(model, key, &why)) {
    *problem = why.str();
    return true;
  }
  if (!model.is_chain() &&
      !(model.arm_radius_std >= 0.0 && model.arm_radius_std <= 0.5 * arm_radius)) {
    *key = "arm_radius_std";
    why << "arm_radius_std must be a length in metres in [0, arm_radius / 2], got "
        << model.arm_radius_std;
  } else if (!(arm_offset_std.minCoeff() >= 0.0 && arm_offset_std.maxCoeff() <= 0.1)) {
    *key = "arm_offset_std";
    why << "arm_offset_std must be lengths in metres in [0, 0.1] (not mm), got "
        << pair(arm_offset_std);
  } else if (!(model.theta_bias_std >= 0.0 && model.theta_bias_std <= 0.2)) {
    *key = "sensor.theta_bias_std";
    why << "sensor.theta_bias_std must be an angle in radians in [0, 0.2] (not degrees), got "
        << model.theta_bias_std;
  } else if (!model.arm_own_radius_std.allFinite() ||
             !model.skin_own_theta_bias_std.allFinite() ||
             !(model.arm_own_radius_std.minCoeff() >= 0.0 &&
               (model.is_chain() ? model.arm_own_radius_std.maxCoeff() == 0.0
                                 : model.arm_own_radius_std.maxCoeff() <= 0.5 * arm_radius)) ||
             !(model.skin_own_theta_bias_std.minCoeff() >= 0.0 &&
               model.skin_own_theta_bias_std.maxCoeff() <= (model.is_chain() ? 0.0 : 0.2))) {
    *key = "contacts";
    why << "each arm's own radius_std (in [0, arm_radius / 2]) and theta_bias_std (in [0, 0.2] "
           "rad) of the paper's object, got "
        << pair(model.arm_own_radius_std) << " and " << pair(model.skin_own_theta_bias_std)
        << (model.is_chain() ? " (an object of N links gives them in its contacts entries)" : "");
  } else if (!std::isfinite(model.min_abs_sin) || model.min_abs_sin <= 0.0 ||
             model.min_abs_sin >= 1.0) {
    *key = "min_abs_sin";
    why << "min_abs_sin must be in (0, 1), got " << model.min_abs_sin;
  } else if (!(model.slip_speed_threshold_mps > 0.0 &&
               model.slip_speed_threshold_mps <= kMaxSlipSpeedThresholdMps)) {
    *key = "slip_speed_threshold";
    why << "slip_speed_threshold must be a speed in (0, " << kMaxSlipSpeedThresholdMps
        << "] m/s (not mm/s), got " << model.slip_speed_threshold_mps;
  } else if (model.has_object && !model.is_chain() &&
             !model.object.IsValid(model.contact_geometry(), &object_problem)) {
    *key = "object";
    why << "object: " << object_problem;
  } else {
    return false;
  }
  *problem = why.str();
  return true;
}

}  // namespace internal

bool Model::has_calibration_tolerance() const {
  bool any = arm_radius_std > 0.0 || arm_offset_std.maxCoeff() > 0.0 || theta_bias_std > 0.0 ||
             arm_own_radius_std.maxCoeff() > 0.0 || skin_own_theta_bias_std.maxCoeff() > 0.0;
  for (const ModelContact& c : chain.contacts) {
    any = any || c.radius_std > 0.0 || c.offset_std.maxCoeff() > 0.0 || c.theta_bias_std > 0.0;
  }
  return any;
}

double Model::skin_theta_bias_std(int k) const {
  const double own = skin_own_theta_bias_std(k);
  return own > 0.0 ? std::hypot(theta_bias_std, own) : theta_bias_std;
}

double Model::skin_theta_std(int k) const {
  // (A skin the model does not have: the stated std; IsValid refuses such a
  // model, but estimators ask before they check it.)
  double own = 0.0;
  if (is_chain() && k >= 0 && k < chain.contact_count()) own = chain.contacts[k].theta_std;
  if (!is_chain() && (k == 0 || k == 1)) own = arm_theta_std(k);
  return own > 0.0 ? own : theta_std;
}

ObjectTopology Model::topology() const {
  if (!is_chain()) return ObjectTopology::TwoLink();
  ObjectTopology topology;
  topology.links = chain.links();
  topology.contact_link.clear();
  for (const ModelContact& contact : chain.contacts) topology.contact_link.push_back(contact.link);
  return topology;
}

bool Model::IsEstimable(std::string* error) const {
  if (!is_chain()) return true;
  *error = chain.where + "objects of " + std::to_string(chain.links()) + " links on " +
           std::to_string(chain.contact_count()) +
           " arms are estimated by cradle estimate, EstimateChainLog, ChainWindowEstimator and "
           "cradle.estimate(); this estimator takes the paper's two-link object";
  return false;
}

bool Model::IsValid(std::string* error) const {
  return internal::HasNoProblem(*this, internal::FindModelProblem, error);
}

namespace internal {

// The `estimator:` section (flat keys, as EstimatorOptions documents them).
bool ParseEstimatorOptions(const YamlReader& reader, const YAML::Node& estimator,
                           EstimatorOptions* options, std::string* error) {
  EstimatorOptions& o = *options;
  double window_size = o.window.size, max_iterations = o.solver.max_iterations,
         per_update = o.window.max_iterations_per_update, segment = o.batch.segment_samples,
         threads = o.batch.threads;
  if (!reader.CheckKeys(estimator, "'estimator'",
                        {"window_size", "motion_psd", "initial_motion_psd", "link_motion_psd",
                         "huber_width", "stuck_seconds", "position_constraint_std", "velocity_constraint_std",
                         "slip_increment_std", "initial_rate_std", "initial_angle_std",
                         "max_iterations", "max_iterations_per_update", "function_tolerance",
                         "step_tolerance", "incremental", "relinearize_threshold",
                         "relinearize_skip", "max_relinearized_depth", "motion_model", "estimate_theta_std",
                         "theta_std_warning_factor", "initial_acceleration_std",
                         "batch_segment_samples", "batch_threads"},
                        error) ||
      !reader.GetDouble(estimator, "window_size", false, &window_size, error) ||
      !reader.GetDouble(estimator, "motion_psd", false, &o.prior.motion_psd, error) ||
      !reader.GetDouble(estimator, "initial_motion_psd", false, &o.prior.initial_motion_psd, error) ||
      !reader.GetDouble(estimator, "link_motion_psd", false, &o.prior.link_motion_psd, error) ||
      !reader.GetDouble(estimator, "huber_width", false, &o.residuals.huber_width, error) ||
      !reader.GetDouble(estimator, "stuck_seconds", false, &o.stuck_seconds, error) ||
      !reader.GetDouble(estimator, "position_constraint_std", false,
                        &o.residuals.position_constraint_std, error) ||
      !reader.GetDouble(estimator, "velocity_constraint_std", false,
                        &o.residuals.velocity_constraint_std, error) ||
      !reader.GetDouble(estimator, "slip_increment_std", false, &o.residuals.slip_increment_std, error) ||
      !reader.GetDouble(estimator, "initial_rate_std", false, &o.prior.initial_rate_std, error) ||
      !reader.GetDouble(estimator, "initial_angle_std", false, &o.prior.initial_angle_std, error) ||
      !reader.GetDouble(estimator, "max_iterations", false, &max_iterations, error) ||
      !reader.GetDouble(estimator, "max_iterations_per_update", false, &per_update, error) ||
      !reader.GetDouble(estimator, "function_tolerance", false, &o.solver.function_tolerance, error) ||
      !reader.GetDouble(estimator, "step_tolerance", false, &o.solver.step_tolerance, error) ||
      !reader.GetDouble(estimator, "relinearize_threshold", false, &o.window.relinearize_threshold,
                        error) ||
      !reader.GetDouble(estimator, "theta_std_warning_factor", false,
                        &o.prior.theta_std_warning_factor, error) ||
      !reader.GetDouble(estimator, "initial_acceleration_std", false,
                        &o.prior.initial_acceleration_std, error) ||
      !reader.GetDouble(estimator, "batch_segment_samples", false, &segment, error) ||
      !reader.GetDouble(estimator, "batch_threads", false, &threads, error)) {
    return false;
  }
  std::string motion_model = MotionModelChoiceName(o.prior.motion_model);
  std::string estimate_std = o.prior.estimate_theta_std ? "true" : "false";
  if (!reader.GetString(estimator, "motion_model", false, &motion_model, error) ||
      !reader.GetString(estimator, "estimate_theta_std", false, &estimate_std, error)) {
    return false;
  }
  if (!ParseMotionModelChoice(motion_model, &o.prior.motion_model)) {
    *error = reader.Where(estimator["motion_model"]) +
             "estimator.motion_model must be auto, constant-velocity, constant-acceleration "
             "or leave-one-out, got '" + motion_model + "'";
    return false;
  }
  if (estimate_std != "true" && estimate_std != "false") {
    *error = reader.Where(estimator["estimate_theta_std"]) +
             "estimator.estimate_theta_std must be true or false, got '" + estimate_std + "'";
    return false;
  }
  o.prior.estimate_theta_std = estimate_std == "true";
  std::string incremental = o.window.incremental ? "true" : "false";
  double skip = o.window.relinearize_skip;
  double depth = o.window.max_relinearized_depth;
  if (!reader.GetString(estimator, "incremental", false, &incremental, error) ||
      !reader.GetDouble(estimator, "relinearize_skip", false, &skip, error) ||
      !reader.GetDouble(estimator, "max_relinearized_depth", false, &depth, error)) {
    return false;
  }
  if (incremental != "true" && incremental != "false") {
    *error = reader.Where(estimator["incremental"]) +
             "estimator.incremental must be true or false, got '" + incremental + "'";
    return false;
  }
  o.window.incremental = incremental == "true";
  if (skip != std::floor(skip) || skip < 1 || skip > 1e6) {
    *error = reader.Where(estimator["relinearize_skip"]) +
             "estimator.relinearize_skip must be an integer >= 1";
    return false;
  }
  o.window.relinearize_skip = static_cast<int>(skip);
  if (depth != std::floor(depth) || depth < 0 || depth > 1e6) {
    *error = reader.Where(estimator["max_relinearized_depth"]) +
             "estimator.max_relinearized_depth must be an integer >= 0 (0: derived)";
    return false;
  }
  o.window.max_relinearized_depth = static_cast<int>(depth);
  for (const double v : {window_size, max_iterations, per_update}) {
    if (v != std::floor(v) || std::abs(v) > 1e6) {
      *error = reader.Where(estimator) +
               "estimator.window_size, max_iterations and max_iterations_per_update must be "
               "integers";
      return false;
    }
  }
  const std::pair<const char*, double> counts[] = {{"batch_segment_samples", segment},
                                                   {"batch_threads", threads}};
  for (const auto& [key, v] : counts) {
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      *error = reader.Where(estimator[key]) + "estimator." + key + " must be an integer, got " +
               internal::FormatNumber(v);
      return false;
    }
  }
  if (segment < 0 || (segment > 0 && segment < 1000)) {
    *error = reader.Where(estimator["batch_segment_samples"]) +
             "estimator.batch_segment_samples must be 0 (one solve over the whole log) or at "
             "least 1000, got " + internal::FormatNumber(segment);
    return false;
  }
  if (threads < 0 || threads > 1024) {
    *error = reader.Where(estimator["batch_threads"]) +
             "estimator.batch_threads must be in [0, 1024] (0: one per core), got " +
             internal::FormatNumber(threads);
    return false;
  }
  o.batch.segment_samples = static_cast<int>(segment);
  o.batch.threads = static_cast<int>(threads);
  o.window.size = static_cast<int>(window_size);
  o.solver.max_iterations = static_cast<int>(max_iterations);
  o.window.max_iterations_per_update = static_cast<int>(per_update);
  return true;
}

// The `object:` section (ObjectModel; the link lengths already parsed, for
// the centres of mass). Each range is checked here, where the line of the
// key is known; ObjectModel::IsValid checks the whole again.
bool ParseObject(const YamlReader& reader, const YAML::Node& section,
                 const Eigen::Vector2d& link_lengths, ObjectModel* object, std::string* error) {
  ObjectModel o;
  if (!reader.CheckKeys(section, "'object'",
                        {"link_masses", "centers_of_mass", "gravity", "friction",
                         "link_masses_std", "centers_of_mass_std"},
                        error) ||
      !reader.GetVector2(section, "link_masses", true, &o.link_masses_kg, error) ||
      !reader.GetVector2(section, "centers_of_mass", false, &o.centers_of_mass_m, error) ||
      !reader.GetVector2(section, "gravity", false, &o.gravity_mps2, error) ||
      !reader.GetVector2(section, "friction", false, &o.friction_coefficients, error) ||
      !reader.GetVector2(section, "link_masses_std", false, &o.link_masses_std_kg, error) ||
      !reader.GetVector2(section, "centers_of_mass_std", false, &o.centers_of_mass_std_m,
                         error)) {
    return false;
  }
  const auto fail = [&](const char* key, const std::string& problem) {
    *error = reader.Where(section[key]) + "object." + key + " " + problem;
    return false;
  };
  const auto pair = [](const Eigen::Vector2d& v) {
    return "[" + FormatNumber(v(0)) + ", " + FormatNumber(v(1)) + "]";
  };
  if (!(o.link_masses_kg.minCoeff() > 0.0)) {
    return fail("link_masses", "must be two positive masses in kg, got " + pair(o.link_masses_kg));
  }
  if (o.link_masses_kg.maxCoeff() > kMaxLinkMassKg) {
    return fail("link_masses", pair(o.link_masses_kg) + " is implausibly large (over " +
                                   FormatNumber(kMaxLinkMassKg) + " kg: masses are in kg, not g)");
  }
  if (section["centers_of_mass"]) {
    for (int i = 0; i < 2; ++i) {
      if (!(o.centers_of_mass_m(i) >= 0.0 && o.centers_of_mass_m(i) <= link_lengths(i))) {
        return fail("centers_of_mass",
                    pair(o.centers_of_mass_m) + " must lie on the links, in [0, a_i] m from "
                    "joint 3 (link_lengths " + pair(link_lengths) + "; lengths are in metres)");
      }
    }
  }
  if (o.gravity_mps2.norm() > kMaxGravityMps2) {
    return fail("gravity", pair(o.gravity_mps2) + " m/s^2 is implausibly large (over " +
                               FormatNumber(kMaxGravityMps2) + " m/s^2)");
  }
  if (section["friction"] &&
      !(o.friction_coefficients.minCoeff() >= 0.0 &&
        o.friction_coefficients.maxCoeff() <= kMaxFrictionCoefficient)) {
    return fail("friction", "must be two coefficients in [0, " +
                                FormatNumber(kMaxFrictionCoefficient) + "], got " +
                                pair(o.friction_coefficients));
  }
  if (!(o.link_masses_std_kg.minCoeff() >= 0.0)) {
    return fail("link_masses_std", "must be >= 0 kg, got " + pair(o.link_masses_std_kg));
  }
  if (!(o.centers_of_mass_std_m.minCoeff() >= 0.0)) {
    return fail("centers_of_mass_std", "must be >= 0 m, got " + pair(o.centers_of_mass_std_m));
  }
  *object = o;
  return true;
}

// The object of N links on M arms at `root` (link_lengths and contacts;
// Model::chain). The ranges are FindChainProblem's, after parsing.
bool ParseChain(const YamlReader& reader, const YAML::Node& root, ModelChain* chain,
                std::string* error) {
  ModelChain parsed;
  if (!reader.GetList(root, "link_lengths", true, &parsed.link_lengths, error)) return false;
  const YAML::Node contacts = root["contacts"];
  if (!contacts) {
    *error = reader.Where(root["link_lengths"]) + "link_lengths gives " +
             std::to_string(parsed.links()) +
             " links: an object other than the paper's two links needs a 'contacts:' list, "
             "one entry {link, side, radius, offset} per arm";
    return false;
  }
  for (const char* key : {"arm_radius", "arm_offset"}) {
    if (root[key]) {
      *error = reader.Where(root[key]) + "'" + key +
               "' does not apply with 'contacts:' (each arm gives its own radius and offset)";
      return false;
    }
  }
  if (!contacts.IsSequence()) {
    *error = reader.Where(contacts) +
             "'contacts' must be a list, one entry {link, side, radius, offset} per arm";
    return false;
  }
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const YAML::Node entry = contacts[k];
    const std::string name = "contacts entry " + std::to_string(k + 1);
    if (!entry.IsMap()) {
      *error = reader.Where(entry) + name + " must be {link, side, radius, offset}";
      return false;
    }
    ModelContact contact;
    double link = 0.0, side = 0.0;
    if (!reader.CheckKeys(entry, name,
                          {"link", "side", "radius", "offset", "theta_std", "radius_std",
                           "offset_std", "theta_bias_std"},
                          error) ||
        !reader.GetDouble(entry, "radius_std", false, &contact.radius_std, error) ||
        !reader.GetVector2(entry, "offset_std", false, &contact.offset_std, error) ||
        !reader.GetDouble(entry, "theta_bias_std", false, &contact.theta_bias_std, error) ||
        !reader.GetDouble(entry, "link", true, &link, error) ||
        !reader.GetDouble(entry, "side", true, &side, error) ||
        !reader.GetDouble(entry, "radius", true, &contact.radius, error) ||
        !reader.GetVector2(entry, "offset", k > 0, &contact.offset, error) ||
        !reader.GetDouble(entry, "theta_std", false, &contact.theta_std, error)) {
      return false;
    }
    for (const auto& [key, value] : {std::pair<const char*, double>{"link", link}, {"side", side}}) {
      if (value != std::floor(value) || std::abs(value) > 1000.0) {
        *error = reader.Where(entry[key]) + name + ": '" + key + "' must be an integer, got " +
                 FormatNumber(value);
        return false;
      }
    }
    contact.link = static_cast<int>(link) - 1;
    contact.side = static_cast<int>(side);
    parsed.contacts.push_back(contact);
  }
  parsed.joint_stiffness.assign(parsed.link_lengths.size() - 1, 0.0);
  parsed.joint_rest_angle.assign(parsed.link_lengths.size() - 1, 0.0);
  for (const auto& entry : root) {
    // The key's own line (a block list's node starts at its first entry).
    if (entry.first.Scalar() == "contacts") parsed.where = reader.Where(entry.first);
  }
  *chain = std::move(parsed);
  return true;
}

// The `object:` section of an object of N links (ModelChain's masses,
// gravity and joints); the ranges are FindChainProblem's.
bool ParseChainObject(const YamlReader& reader, const YAML::Node& section, ModelChain* chain,
                      std::string* error) {
  if (!reader.CheckKeys(section, "'object' of an object of N links",
                        {"link_masses", "centers_of_mass", "gravity", "joint_stiffness",
                         "joint_rest_angle", "friction"},
                        error) ||
      !reader.GetList(section, "friction", false, &chain->friction, error) ||
      !reader.GetList(section, "link_masses", true, &chain->link_masses, error) ||
      !reader.GetVector2(section, "gravity", false, &chain->gravity, error) ||
      !reader.GetList(section, "joint_stiffness", false, &chain->joint_stiffness, error) ||
      !reader.GetList(section, "joint_rest_angle", false, &chain->joint_rest_angle, error)) {
    return false;
  }
  // Default: each centre of mass half way along its link.
  chain->centers_of_mass.clear();
  for (double a : chain->link_lengths) chain->centers_of_mass.push_back(0.5 * a);
  return reader.GetList(section, "centers_of_mass", false, &chain->centers_of_mass, error);
}

// The model at `root`, and its `estimator:` section into `options`.
bool ParseModel(const YamlReader& reader, const YAML::Node& root, Model* model,
                EstimatorOptions* options, std::string* error) {
  if (!reader.CheckKeys(root, "the model",
                        {"arm_radius", "arm_offset", "link_lengths", "sensor",
                         "arm_radius_std", "arm_offset_std", "min_abs_sin", "object", "slip_speed_threshold", "simulation",
                         "estimator", "contacts"},
                        error)) {
    return false;
  }
  Model parsed;
  YAML::Node sensor;
  // `contacts:`, or link lengths other than two, make an object of N links.
  const YAML::Node lengths = root["link_lengths"];
  const bool chain = root["contacts"] || (lengths && lengths.IsSequence() && lengths.size() != 2);
  if (!(chain ? ParseChain(reader, root, &parsed.chain, error)
              : reader.GetDouble(root, "arm_radius", true, &parsed.arm_radius, error) &&
                    reader.GetVector2(root, "arm_offset", true, &parsed.arm_offset, error) &&
                    reader.GetVector2(root, "link_lengths", true, &parsed.link_lengths, error)) ||
      !reader.GetDouble(root, "min_abs_sin", false, &parsed.min_abs_sin, error) ||
      !reader.GetDouble(root, "arm_radius_std", false, &parsed.arm_radius_std, error) ||
      !reader.GetVector2(root, "arm_offset_std", false, &parsed.arm_offset_std, error) ||
      !reader.GetMap(root, "sensor", true, &sensor, error) ||
      !reader.CheckKeys(sensor, "'sensor'",
                        {"theta_std", "arm_theta_std", "taxel_pitch", "theta_bias_std"}, error) ||
      !reader.GetDouble(sensor, "theta_std", true, &parsed.theta_std, error) ||
      !reader.GetVector2(sensor, "arm_theta_std", false, &parsed.arm_theta_std, error) ||
      !reader.GetDouble(sensor, "taxel_pitch", false, &parsed.taxel_pitch, error) ||
      !reader.GetDouble(sensor, "theta_bias_std", false, &parsed.theta_bias_std, error)) {
    return false;
  }
  YAML::Node object;
  if (!reader.GetMap(root, "object", false, &object, error) ||
      (object && !chain &&
       !ParseObject(reader, object, parsed.link_lengths, &parsed.object, error)) ||
      (object && chain && !ParseChainObject(reader, object, &parsed.chain, error)) ||
      !reader.GetDouble(root, "slip_speed_threshold", false, &parsed.slip_speed_threshold_mps,
                        error)) {
    return false;
  }
  parsed.has_object = static_cast<bool>(object);
  YAML::Node estimator;
  EstimatorOptions parsed_options;
  if (!reader.GetMap(root, "estimator", false, &estimator, error) ||
      (estimator && !ParseEstimatorOptions(reader, estimator, &parsed_options, error))) {
    return false;
  }
  std::string key, problem;
  if (FindModelProblem(parsed, &key, &problem) ||
      FindEstimatorOptionsProblem(parsed_options, &key, &problem)) {
    *error = (key == "contacts" ? parsed.chain.where : reader.WhereKey(root, key)) + problem;
    return false;
  }
  *model = parsed;
  *options = parsed_options;
  return true;
}

}  // namespace internal

bool LoadModel(const std::string& path, Model* model, std::string* error) {
  EstimatorOptions ignored;
  return LoadModel(path, model, &ignored, error);
}

bool LoadModel(const std::string& path, Model* model, EstimatorOptions* options,
               std::string* error) {
  try {
    internal::YamlReader reader(path);
    YAML::Node root;
    return reader.Load(&root, error) &&
           internal::ParseModel(reader, root, model, options, error);
  } catch (const YAML::Exception& e) {
    *error = path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    return false;
  }
}

bool ParseModelText(const std::string& text, const std::string& name, Model* model,
                    std::string* error) {
  EstimatorOptions ignored;
  return ParseModelText(text, name, model, &ignored, error);
}

bool ParseModelText(const std::string& text, const std::string& name, Model* model,
                    EstimatorOptions* options, std::string* error) {
  try {
    internal::YamlReader reader(name);
    YAML::Node root;
    return reader.LoadText(text, &root, error) &&
           internal::ParseModel(reader, root, model, options, error);
  } catch (const YAML::Exception& e) {
    *error = name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    return false;
  }
}

namespace {

std::string FormatList(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    text += (i > 0 ? ", " : "") + internal::FormatNumber(values[i]);
  }
  return text + "]";
}

// The keys of an object of N links (Model::chain) that replace arm_radius,
// arm_offset and link_lengths, and its object section.
std::string FormatChain(const Model& model) {
  using internal::FormatNumber;
  const ModelChain& chain = model.chain;
  std::string text = "link_lengths: " + FormatList(chain.link_lengths) + "\ncontacts:\n";
  for (const ModelContact& c : chain.contacts) {
    text += "  - {link: " + std::to_string(c.link + 1) + ", side: " + std::to_string(c.side) +
            ", radius: " + FormatNumber(c.radius) + ", offset: [" + FormatNumber(c.offset(0)) +
            ", " + FormatNumber(c.offset(1)) + "]" +
            (c.theta_std > 0.0 ? ", theta_std: " + FormatNumber(c.theta_std) : std::string()) +
            (c.radius_std > 0.0 ? ", radius_std: " + FormatNumber(c.radius_std) : std::string()) +
            (c.offset_std.maxCoeff() > 0.0 ? ", offset_std: [" + FormatNumber(c.offset_std(0)) +
                                                 ", " + FormatNumber(c.offset_std(1)) + "]"
                                           : std::string()) +
            (c.theta_bias_std > 0.0 ? ", theta_bias_std: " + FormatNumber(c.theta_bias_std)
                                    : std::string()) +
            "}\n";
  }
  return text;
}

std::string FormatChainObject(const ModelChain& chain) {
  using internal::FormatNumber;
  return "object:\n  link_masses: " + FormatList(chain.link_masses) +
         "\n  centers_of_mass: " + FormatList(chain.centers_of_mass) + "\n  gravity: [" +
         FormatNumber(chain.gravity(0)) + ", " + FormatNumber(chain.gravity(1)) +
         "]\n  joint_stiffness: " + FormatList(chain.joint_stiffness) +
         "\n  joint_rest_angle: " + FormatList(chain.joint_rest_angle) + "\n" +
         (chain.friction.empty() ? "" : "  friction: " + FormatList(chain.friction) + "\n");
}

}  // namespace

std::string FormatModel(const Model& model, const EstimatorOptions& o) {
  using internal::FormatNumber;
  const std::string geometry =
      model.is_chain() ? FormatChain(model)
                       : "arm_radius: " + FormatNumber(model.arm_radius) + "\n" +
                             "arm_offset: [" + FormatNumber(model.arm_offset(0)) + ", " +
                             FormatNumber(model.arm_offset(1)) + "]\n" +
                             "link_lengths: [" + FormatNumber(model.link_lengths(0)) + ", " +
                             FormatNumber(model.link_lengths(1)) + "]\n";
  std::string text = geometry +
                     "sensor:\n  theta_std: " + FormatNumber(model.theta_std) + "\n" +
                     (model.arm_theta_std != Eigen::Vector2d::Zero()
                          ? "  arm_theta_std: [" + FormatNumber(model.arm_theta_std(0)) + ", " +
                                FormatNumber(model.arm_theta_std(1)) + "]\n"
                          : std::string()) +
                     "  taxel_pitch: " + FormatNumber(model.taxel_pitch) + "\n" +
                     (model.theta_bias_std > 0.0
                          ? "  theta_bias_std: " + FormatNumber(model.theta_bias_std) + "\n"
                          : std::string()) +
                     (model.arm_radius_std > 0.0
                          ? "arm_radius_std: " + FormatNumber(model.arm_radius_std) + "\n"
                          : std::string()) +
                     (model.arm_offset_std.maxCoeff() > 0.0
                          ? "arm_offset_std: [" + FormatNumber(model.arm_offset_std(0)) + ", " +
                                FormatNumber(model.arm_offset_std(1)) + "]\n"
                          : std::string()) +
                     "min_abs_sin: " + FormatNumber(model.min_abs_sin) + "\n" +
                     "slip_speed_threshold: " + FormatNumber(model.slip_speed_threshold_mps) +
                     "\n";
  if (model.has_object && model.is_chain()) {
    text += FormatChainObject(model.chain);
  } else if (model.has_object) {
    const ObjectModel& b = model.object;
    const auto pair = [](const Eigen::Vector2d& v) {
      return "[" + FormatNumber(v(0)) + ", " + FormatNumber(v(1)) + "]\n";
    };
    // Centres of mass and friction: NaN is the default (a_i / 2; not
    // given), written by leaving the key out.
    text += "object:\n  link_masses: " + pair(b.link_masses_kg);
    if (b.centers_of_mass_m.allFinite()) text += "  centers_of_mass: " + pair(b.centers_of_mass_m);
    text += "  gravity: " + pair(b.gravity_mps2);
    if (b.friction_coefficients.allFinite()) text += "  friction: " + pair(b.friction_coefficients);
    text += "  link_masses_std: " + pair(b.link_masses_std_kg) +
            "  centers_of_mass_std: " + pair(b.centers_of_mass_std_m);
  }
  text += "estimator:\n";
  const std::pair<const char*, double> settings[] = {
      {"window_size", o.window.size},
      {"motion_psd", o.prior.motion_psd},
      {"initial_motion_psd", o.prior.initial_motion_psd},
      {"link_motion_psd", o.prior.link_motion_psd},
      {"huber_width", o.residuals.huber_width},
      {"stuck_seconds", o.stuck_seconds},
      {"position_constraint_std", o.residuals.position_constraint_std},
      {"velocity_constraint_std", o.residuals.velocity_constraint_std},
      {"slip_increment_std", o.residuals.slip_increment_std},
      {"initial_rate_std", o.prior.initial_rate_std},
      {"initial_angle_std", o.prior.initial_angle_std},
      {"max_iterations", o.solver.max_iterations},
      {"max_iterations_per_update", o.window.max_iterations_per_update},
      {"function_tolerance", o.solver.function_tolerance},
      {"step_tolerance", o.solver.step_tolerance},
      {"relinearize_threshold", o.window.relinearize_threshold},
      {"relinearize_skip", o.window.relinearize_skip},
      {"max_relinearized_depth", o.window.max_relinearized_depth},
      {"theta_std_warning_factor", o.prior.theta_std_warning_factor},
      {"initial_acceleration_std", o.prior.initial_acceleration_std},
      {"batch_segment_samples", o.batch.segment_samples},
      {"batch_threads", o.batch.threads},
  };
  for (const auto& [key, value] : settings) {
    text += std::string("  ") + key + ": " + FormatNumber(value) + "\n";
  }
  text += std::string("  incremental: ") + (o.window.incremental ? "true" : "false") + "\n";
  text += std::string("  motion_model: ") + MotionModelChoiceName(o.prior.motion_model) + "\n";
  text += std::string("  estimate_theta_std: ") + (o.prior.estimate_theta_std ? "true" : "false") + "\n";
  return text;
}

}  // namespace cradle
