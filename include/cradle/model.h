// The model file: geometry of the arms and the object, and the sensor noise.
#ifndef CRADLE_MODEL_H_
#define CRADLE_MODEL_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/contact_forces.h"
#include "cradle/estimator_options.h"
#include "cradle/export.h"
#include "cradle/kinematics.h"
#include "cradle/state.h"

namespace cradle {

// YAML keys (all lengths in metres, angles in radians):
//   arm_radius: 0.10              # r_a, both arms
//   arm_offset: [-0.60, 0.0]      # [x_rl, y_rl], left-arm centre minus
//                                 # right-arm centre, right-arm frame
//   link_lengths: [0.80, 0.80]    # [a1, a2]
//   sensor: {theta_std: 0.0087}   # 1-sigma contact-angle noise
//   sensor: {theta_std: ..., taxel_pitch: 0.0349}  # optional: readings
//                                 # quantized to this pitch (theta_std then
//                                 # includes the quantization, >= pitch/sqrt(12))
//   sensor: {theta_std: ..., arm_theta_std: [0.0087, 0.0175]}  # optional:
//                                 # each skin's own std where they differ
//                                 # (0: theta_std); the same rules apply
//   arm_radius_std: 0.002         # optional calibration tolerances (1 sigma,
//   arm_offset_std: [0.005, 0.005] # default 0: exact): r_a (m), x_rl and
//   sensor: {theta_bias_std: 0.01} # y_rl (m), a constant offset of each
//                                 # skin's angle (rad). Not observable from
//                                 # the angles; every reported std includes
//                                 # their effect (consider_covariance.h)
//   min_abs_sin: 0.01             # optional; |sin(theta2 - theta1)| below
//                                 # which eq. 11 counts as singular
//   object:                       # optional: mass properties, for the contact
//     link_masses: [1.0, 1.0]     # forces (contact_forces.h); kg, required
//     centers_of_mass: [0.4, 0.4] # in the section. q_i, m from joint 3 along
//                                 # link i (default a_i / 2)
//     gravity: [0.0, -9.81]       # m/s^2, base frame (the default)
//     friction: [0.8, 0.8]        # available mu_i, optional
//     link_masses_std: [0, 0]     # 1-sigma tolerances, optional (default 0)
//     centers_of_mass_std: [0, 0]
//   slip_speed_threshold: 0.01    # optional, m/s: a contact slides when
//                                 # |d_i'| exceeds it (slip_events.h)
//   estimator: {window_size: 50}  # optional: the estimators' settings
//                                 # (EstimatorOptions), kept apart from the
//                                 # model (LoadModel's `options`)
// An object of N links on M arms (2 to 6 links, 2 to 4 arms; the
// multi-link design note) replaces arm_radius and arm_offset by one entry
// per arm, in the log's column order (links counted from 1, as in errors):
//   link_lengths: [0.45, 0.45, 0.60, 0.25]   # [a_1 .. a_N]
//   contacts:
//     - {link: 2, side: 1, radius: 0.06}     # arm 1: its centre is the origin
//     - {link: 3, side: -1, radius: 0.06, offset: [-0.55, 0.0], theta_std: 0.0175}
//   object:                       # optional, as above with N entries, plus
//     joint_stiffness: [0, 0, 0]  # N m/rad per joint (default 0: frictionless)
//     joint_rest_angle: [0, 0, 0] # rad, joint j: phi_(j+1) - phi_j at rest
//     friction: [0.5, 0.5]        # available mu per contact (M entries), optional
// A contact's optional theta_std is its skin's reading std (default
// sensor.theta_std), as arm_theta_std is for the paper's two skins. Its
// optional calibration tolerances (1 sigma, default 0, independent per
// arm): radius_std (m), offset_std ([x, y], m, of its centre relative to
// arm 1's: arm 1's is exact) and theta_bias_std (rad, its skin's zero);
// the model-wide arm_radius_std, arm_offset_std and sensor.theta_bias_std
// are the paper's object's only. The window estimators take them on the
// layouts they take; direct mode refuses them for now.
// `side` is which way along the contact's tangent the link runs to the
// joint l measures to (chain_geometry.h; the paper's link 1: +1, link 2:
// -1). Such a model is simulated (scenario.h) and estimated by
// EstimateChainLog (log_estimator.h); the paper's object's estimators refuse
// it (Model::IsEstimable), even for two links: the paper's object is the one
// given by arm_radius and arm_offset.
// A scenario file (cradle simulate) is also a model file: the loader accepts
// and ignores its `simulation` section.

// One arm of an object of N links: the contact it makes (`contacts:`).
struct CRADLE_EXPORT ModelContact {
  int link = 0;                                    // 0-based (1-based in the file)
  int side = 1;                                    // +1 or -1
  double radius = 0.0;                             // m, this arm's radius
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // m, its centre in arm 1's frame
  double theta_std = 0.0;  // rad, this skin's reading std (0: sensor.theta_std)
  // Calibration tolerances, 1 sigma (0: exact), independent of other arms'.
  double radius_std = 0.0;                                 // m
  Eigen::Vector2d offset_std = Eigen::Vector2d::Zero();    // m, of `offset`
  double theta_bias_std = 0.0;                             // rad, the skin's zero
};

// An object of N links on M arms, other than the paper's (Model::chain).
struct CRADLE_EXPORT ModelChain {
  std::vector<double> link_lengths;    // m, a_1 .. a_N
  std::vector<ModelContact> contacts;  // M entries, the log's column order
  // The `object:` section (Model::has_object): per link its mass (kg) and
  // the distance of its centre of mass from the link's proximal end (m;
  // link 1's proximal end is its free end), gravity (m/s^2, base frame).
  std::vector<double> link_masses;
  std::vector<double> centers_of_mass;
  Eigen::Vector2d gravity = Eigen::Vector2d(0.0, -9.81);
  // Per joint (N - 1): its rotational stiffness (N m/rad; 0: frictionless)
  // and rest angle (rad). Only joints that carry a hanging link may be stiff.
  std::vector<double> joint_stiffness;
  std::vector<double> joint_rest_angle;
  // Per contact (M, or none): the available friction coefficient, whose
  // P(slip) the force file of an object on two arms reports.
  std::vector<double> friction;
  // "file:line: " of the model's `contacts:` key (empty when built in code),
  // so that a refusal elsewhere can name it.
  std::string where;

  int links() const { return static_cast<int>(link_lengths.size()); }
  int contact_count() const { return static_cast<int>(contacts.size()); }
};

struct CRADLE_EXPORT Model {
  double arm_radius = 0.0;
  Eigen::Vector2d arm_offset = Eigen::Vector2d::Zero();
  Eigen::Vector2d link_lengths = Eigen::Vector2d::Zero();
  double theta_std = 0.0;
  // The paper's two skins' own reading std (rad; an entry 0: theta_std).
  // An object of N links gives its skins' in `chain.contacts`.
  Eigen::Vector2d arm_theta_std = Eigen::Vector2d::Zero();
  // The stated reading std of skin k (contact k's; 0 or 1 for the paper's
  // object): its own where given, else theta_std. What every estimator
  // weights that skin's readings by.
  double skin_theta_std(int k) const;
  // The taxel pitch the readings are quantized to (rad); 0: not quantized.
  // Quantization errors are correlated in time, which a white-noise
  // likelihood reads as less noise: the estimated reading std stays at or
  // above pitch / sqrt(12).
  double taxel_pitch = 0.0;
  double min_abs_sin = kDefaultMinAbsSin;
  // Calibration tolerances, 1 sigma, independent Gaussians (0: exact). The
  // estimators take the nominal values above as the truth; these add the
  // first-order effect of the true values being off by that much to every
  // reported covariance and std (consider_covariance.h).
  double arm_radius_std = 0.0;                                // m
  Eigen::Vector2d arm_offset_std = Eigen::Vector2d::Zero();   // m, (x_rl, y_rl)
  double theta_bias_std = 0.0;                                // rad, each skin
  // Per arm of the paper's object, independent of each other and of the
  // above: arm i's own radius tolerance (m) and skin i's own zero's (rad).
  // No model file key: an object of N links on two arms gives them per
  // contact (contacts[k].radius_std, theta_bias_std), and the window
  // estimators of its contacted part read them here.
  Eigen::Vector2d arm_own_radius_std = Eigen::Vector2d::Zero();
  Eigen::Vector2d skin_own_theta_bias_std = Eigen::Vector2d::Zero();
  // Skin k's (0 or 1) zero tolerance: theta_bias_std and its own, independent.
  double skin_theta_bias_std(int k) const;
  // Whether any tolerance above, or a contact's, is nonzero.
  bool has_calibration_tolerance() const;
  // The `object:` section, when has_object (else `object` keeps its
  // defaults, which have no masses).
  bool has_object = false;
  ObjectModel object;
  // v of slip_events.h (m/s): the slip speed an episode needs.
  double slip_speed_threshold_mps = 0.01;

  // An object other than the paper's two links on two arms, when
  // is_chain(); arm_radius, arm_offset, link_lengths and `object` are then
  // unused (zero).
  ModelChain chain;
  bool is_chain() const { return !chain.link_lengths.empty(); }
  // How the contacts sit on the links (the paper's object when !is_chain()).
  ObjectTopology topology() const;
  // Whether the paper's object's estimators (EstimateLog, WindowEstimator,
  // EstimateDirect) take this model: false for an object of N links on M
  // arms (EstimateChainLog's), with a message naming the file and line of
  // `contacts:`.
  bool IsEstimable(std::string* error) const;

  // The arms and links as contact_forces.h takes them.
  ContactGeometry contact_geometry() const;

  // Rejects non-finite or non-positive sizes, overlapping arms, and values
  // whose magnitude suggests the wrong unit (mm for m, degrees for rad).
  bool IsValid(std::string* error) const;
};

// Loads and validates a model file: the model, and its `estimator:` section
// into `options` (the defaults for keys it does not give). Errors name the
// file, the line and the key.
CRADLE_EXPORT bool LoadModel(const std::string& path, Model* model, EstimatorOptions* options,
                             std::string* error);
// The same where only the model is wanted (the `estimator:` section is
// still checked).
CRADLE_EXPORT bool LoadModel(const std::string& path, Model* model, std::string* error);
// The same for a model file's text; `name` stands for the path in errors.
CRADLE_EXPORT bool ParseModelText(const std::string& text, const std::string& name, Model* model,
                                  EstimatorOptions* options, std::string* error);
CRADLE_EXPORT bool ParseModelText(const std::string& text, const std::string& name, Model* model,
                                  std::string* error);

// The model and the estimator's settings as a YAML model file that
// LoadModel reads back exactly.
CRADLE_EXPORT std::string FormatModel(const Model& model,
                                      const EstimatorOptions& options = EstimatorOptions());

}  // namespace cradle

#endif  // CRADLE_MODEL_H_
