#include "cradle/model.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

const char* kGoodModel =
    "arm_radius: 0.1\n"
    "arm_offset: [-0.6, 0.0]\n"
    "link_lengths: [0.8, 0.7]\n"
    "sensor:\n"
    "  theta_std: 0.01\n";

std::string LoadError(const std::string& text) {
  const std::string path = testing::ScratchDir() + "/model.yaml";
  testing::WriteText(path, text);
  Model model;
  std::string error;
  EXPECT_FALSE(LoadModel(path, &model, &error)) << text;
  EXPECT_EQ(error.rfind(path, 0), 0u) << "error should start with the file name: " << error;
  return error;
}

TEST(Model, LoadsTheBundledFiles) {
  for (const char* name : {"sample.yaml", "paper_case1.yaml", "paper_velocity.yaml"}) {
    Model model;
    std::string error;
    ASSERT_TRUE(LoadModel(testing::DataPath(name), &model, &error)) << error;
    EXPECT_EQ(model.arm_radius, 0.10);
    EXPECT_EQ(model.arm_offset, Eigen::Vector2d(-0.60, 0.0));
    EXPECT_EQ(model.link_lengths, Eigen::Vector2d(0.80, 0.80));
  }
}

TEST(Model, YamlRoundTrip) {
  Model model;
  model.arm_radius = 0.0837;
  model.arm_offset = Eigen::Vector2d(-0.61234567890123, 0.0123);
  model.link_lengths = Eigen::Vector2d(0.9, 0.75);
  model.theta_std = 1.0 / 57.3;
  model.min_abs_sin = 0.05;
  // Every estimator setting away from its default, so a dropped key shows.
  EstimatorOptions o;
  o.window.size = 37;
  o.prior.motion_psd = 0.123456789;
  o.prior.initial_motion_psd = 2.5;
  o.prior.link_motion_psd = 7.25;
  o.residuals.huber_width = 2.75;
  o.stuck_seconds = 1.5;
  o.residuals.position_constraint_std = 3e-4;
  o.residuals.velocity_constraint_std = 2e-3;
  o.residuals.slip_increment_std = 5e-7;
  o.prior.initial_rate_std = 4.0;
  o.prior.initial_angle_std = 0.75;
  o.solver.max_iterations = 7;
  o.window.max_iterations_per_update = 3;
  o.solver.function_tolerance = 1e-7;
  o.solver.step_tolerance = 1e-10;
  o.window.incremental = false;
  o.window.relinearize_threshold = 0.125;
  o.window.relinearize_skip = 4;
  model.taxel_pitch = 0.0125;
  o.prior.motion_model = MotionModelChoice::kLeaveOneOut;
  o.prior.estimate_theta_std = false;
  o.prior.theta_std_warning_factor = 3.5;
  o.prior.initial_acceleration_std = 12.5;
  o.batch.segment_samples = 4321;
  o.batch.threads = 3;
  model.slip_speed_threshold_mps = 0.0125;
  model.arm_radius_std = 0.0015;
  model.arm_offset_std = Eigen::Vector2d(0.004, 0.0025);
  model.theta_bias_std = 0.0075;
  model.has_object = true;
  model.object.link_masses_kg = Eigen::Vector2d(1.25, 0.875);
  model.object.centers_of_mass_m = Eigen::Vector2d(0.4125, 0.3);
  model.object.gravity_mps2 = Eigen::Vector2d(0.5, -9.80665);
  model.object.friction_coefficients = Eigen::Vector2d(0.6, 0.75);
  model.object.link_masses_std_kg = Eigen::Vector2d(0.01, 0.02);
  model.object.centers_of_mass_std_m = Eigen::Vector2d(0.003, 0.004);
  const std::string path = testing::ScratchDir() + "/model.yaml";
  testing::WriteText(path, FormatModel(model, o));
  Model loaded;
  EstimatorOptions l;
  std::string error;
  ASSERT_TRUE(LoadModel(path, &loaded, &l, &error)) << error;
  EXPECT_EQ(loaded.arm_radius, model.arm_radius);
  EXPECT_EQ(loaded.arm_offset, model.arm_offset);
  EXPECT_EQ(loaded.link_lengths, model.link_lengths);
  EXPECT_EQ(loaded.theta_std, model.theta_std);
  EXPECT_EQ(loaded.min_abs_sin, model.min_abs_sin);
  EXPECT_EQ(loaded.taxel_pitch, model.taxel_pitch);
  EXPECT_EQ(l.window.size, o.window.size);
  EXPECT_EQ(l.prior.motion_psd, o.prior.motion_psd);
  EXPECT_EQ(l.prior.initial_motion_psd, o.prior.initial_motion_psd);
  EXPECT_EQ(l.prior.link_motion_psd, o.prior.link_motion_psd);
  EXPECT_EQ(l.residuals.huber_width, o.residuals.huber_width);
  EXPECT_EQ(l.stuck_seconds, o.stuck_seconds);
  EXPECT_EQ(l.residuals.position_constraint_std, o.residuals.position_constraint_std);
  EXPECT_EQ(l.residuals.velocity_constraint_std, o.residuals.velocity_constraint_std);
  EXPECT_EQ(l.residuals.slip_increment_std, o.residuals.slip_increment_std);
  EXPECT_EQ(l.prior.initial_rate_std, o.prior.initial_rate_std);
  EXPECT_EQ(l.prior.initial_angle_std, o.prior.initial_angle_std);
  EXPECT_EQ(l.solver.max_iterations, o.solver.max_iterations);
  EXPECT_EQ(l.window.max_iterations_per_update, o.window.max_iterations_per_update);
  EXPECT_EQ(l.solver.function_tolerance, o.solver.function_tolerance);
  EXPECT_EQ(l.solver.step_tolerance, o.solver.step_tolerance);
  EXPECT_EQ(l.window.incremental, o.window.incremental);
  EXPECT_EQ(l.window.relinearize_threshold, o.window.relinearize_threshold);
  EXPECT_EQ(l.window.relinearize_skip, o.window.relinearize_skip);
  EXPECT_EQ(l.prior.motion_model, o.prior.motion_model);
  EXPECT_EQ(l.prior.estimate_theta_std, o.prior.estimate_theta_std);
  EXPECT_EQ(l.prior.theta_std_warning_factor, o.prior.theta_std_warning_factor);
  EXPECT_EQ(l.prior.initial_acceleration_std, o.prior.initial_acceleration_std);
  EXPECT_EQ(l.batch.segment_samples, o.batch.segment_samples);
  EXPECT_EQ(l.batch.threads, o.batch.threads);
  EXPECT_EQ(loaded.slip_speed_threshold_mps, model.slip_speed_threshold_mps);
  EXPECT_EQ(loaded.arm_radius_std, model.arm_radius_std);
  EXPECT_EQ(loaded.arm_offset_std, model.arm_offset_std);
  EXPECT_EQ(loaded.theta_bias_std, model.theta_bias_std);
  EXPECT_TRUE(loaded.has_object);
  EXPECT_EQ(loaded.object.link_masses_kg, model.object.link_masses_kg);
  EXPECT_EQ(loaded.object.centers_of_mass_m, model.object.centers_of_mass_m);
  EXPECT_EQ(loaded.object.gravity_mps2, model.object.gravity_mps2);
  EXPECT_EQ(loaded.object.friction_coefficients, model.object.friction_coefficients);
  EXPECT_EQ(loaded.object.link_masses_std_kg, model.object.link_masses_std_kg);
  EXPECT_EQ(loaded.object.centers_of_mass_std_m, model.object.centers_of_mass_std_m);
  // And the text is a fixed point.
  EXPECT_EQ(FormatModel(loaded, l), FormatModel(model, o));
}

// docs/configuration.md lists every key of the `estimator:` section: each key
// the model file writer emits must appear there as `key`, so a setting added
// without its documentation fails here.
TEST(Model, EveryEstimatorKeyIsDocumented) {
  const std::string text = FormatModel(Model(), EstimatorOptions());
  const std::string docs = testing::ReadText(testing::DataPath("../docs/configuration.md"));
  ASSERT_FALSE(docs.empty());
  const std::size_t section = text.find("estimator:\n");
  ASSERT_NE(section, std::string::npos);
  int keys = 0;
  std::size_t at = section + 11;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    at = end == std::string::npos ? text.size() : end + 1;
    if (line.rfind("  ", 0) != 0) break;  // the section's end
    const std::string key = line.substr(2, line.find(':') - 2);
    ++keys;
    EXPECT_NE(docs.find("`" + key + "`"), std::string::npos) << key << " is not in configuration.md";
  }
  EXPECT_GE(keys, 24);
}

TEST(Model, AnObjectWithoutOptionalKeysKeepsTheirDefaultsThroughARoundTrip) {
  const std::string path = testing::ScratchDir() + "/object.yaml";
  testing::WriteText(path, std::string(kGoodModel) + "object:\n  link_masses: [1.0, 2.0]\n");
  Model model;
  std::string error;
  ASSERT_TRUE(LoadModel(path, &model, &error)) << error;
  ASSERT_TRUE(model.has_object);
  EXPECT_EQ(model.object.link_masses_kg, Eigen::Vector2d(1.0, 2.0));
  EXPECT_TRUE(model.object.centers_of_mass_m.array().isNaN().all());  // a_i / 2
  EXPECT_TRUE(model.object.friction_coefficients.array().isNaN().all());  // not given
  EXPECT_EQ(model.object.gravity_mps2, Eigen::Vector2d(0.0, -9.81));
  EXPECT_EQ(model.object.link_masses_std_kg, Eigen::Vector2d::Zero());
  EXPECT_EQ(model.slip_speed_threshold_mps, 0.01);
  testing::WriteText(path, FormatModel(model));
  Model loaded;
  ASSERT_TRUE(LoadModel(path, &loaded, &error)) << error;
  EXPECT_EQ(FormatModel(loaded), FormatModel(model));
  EXPECT_TRUE(loaded.object.centers_of_mass_m.array().isNaN().all());
  EXPECT_TRUE(loaded.object.friction_coefficients.array().isNaN().all());
  // Without the section: no object, and none written.
  Model plain;
  ASSERT_TRUE(ParseModelText(kGoodModel, "plain.yaml", &plain, &error)) << error;
  EXPECT_FALSE(plain.has_object);
  EXPECT_EQ(FormatModel(plain).find("object:"), std::string::npos);
}

TEST(Model, BadObjectSectionsAreRejectedWithTheirLines) {
  const std::string object = std::string(kGoodModel) + "object:\n";  // line 6
  struct Case {
    std::string text, where, what;
  };
  const Case cases[] = {
      {object + "  centers_of_mass: [0.4, 0.3]\n", ":7:", "missing required key 'link_masses'"},
      {object + "  link_masses: [1, 1]\n  mass: 2\n", ":8: unknown key 'mass' in 'object'", ""},
      {object + "  link_masses: [1000, 1]\n", "", ""},  // 1000 kg is allowed
      {object + "  link_masses: [1500, 1]\n", ":7:", "not g"},
      {object + "  link_masses: [0, 1]\n", ":7:", "positive masses"},
      {object + "  link_masses: [1, 1]\n  centers_of_mass: [0.4, 0.75]\n", ":8:",
       "must lie on the links"},
      {object + "  link_masses: [1, 1]\n  gravity: [0, -981]\n", ":8:", "implausibly large"},
      {object + "  link_masses: [1, 1]\n  friction: [0.5, 12]\n", ":8:", "[0, 10]"},
      {object + "  link_masses: [1, 1]\n  friction: [-0.1, 0.5]\n", ":8:", "[0, 10]"},
      {object + "  link_masses: [1, 1]\n  link_masses_std: [-0.1, 0]\n", ":8:", ">= 0 kg"},
      {object + "  link_masses: [1, 1]\n  centers_of_mass_std: [0, -1e-3]\n", ":8:", ">= 0 m"},
      {std::string(kGoodModel) + "slip_speed_threshold: 10.5\n", ":6:", "not mm/s"},
      {std::string(kGoodModel) + "slip_speed_threshold: 0\n", ":6:", "slip_speed_threshold"},
      {std::string(kGoodModel) + "object: 3\n", ":6:", "object"},
  };
  for (const Case& c : cases) {
    if (c.where.empty()) {
      Model model;
      std::string error;
      EXPECT_TRUE(ParseModelText(c.text, "m.yaml", &model, &error)) << error;
      continue;
    }
    const std::string error = LoadError(c.text);
    EXPECT_NE(error.find(c.where), std::string::npos) << c.text << " -> " << error;
    EXPECT_NE(error.find(c.what), std::string::npos) << c.text << " -> " << error;
  }
  // Model::IsValid checks a section set in code too.
  Model model;
  std::string problem;
  ASSERT_TRUE(ParseModelText(kGoodModel, "m.yaml", &model, &problem)) << problem;
  model.has_object = true;
  EXPECT_FALSE(model.IsValid(&problem));  // no masses
  EXPECT_NE(problem.find("object"), std::string::npos) << problem;
  model.object.link_masses_kg = Eigen::Vector2d(1.0, 1.0);
  EXPECT_TRUE(model.IsValid(&problem)) << problem;
}

TEST(Model, BatchCountsMustBeIntegers) {
  const std::string error = LoadError(
      "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\n"
      "sensor:\n  theta_std: 0.01\nestimator:\n  batch_segment_samples: 2500.5\n");
  EXPECT_NE(error.find(":7:"), std::string::npos) << error;
  EXPECT_NE(error.find("batch_segment_samples must be an integer"), std::string::npos) << error;
}

TEST(Model, ZeroSensorNoiseIsRejectedWithItsLine) {
  const std::string error = LoadError(
      "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\n"
      "sensor:\n  theta_std: 0\n");
  EXPECT_NE(error.find(":5:"), std::string::npos) << error;
  EXPECT_NE(error.find("theta_std must be a positive"), std::string::npos) << error;
  Model model;
  std::string problem;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &model, &problem)) << problem;
  model.theta_std = 0.0;
  EXPECT_FALSE(model.IsValid(&problem));
}

TEST(Model, ConsiderCovariancesDefaultToExactAndBadOnesNameTheirLines) {
  Model model;
  std::string error;
  ASSERT_TRUE(ParseModelText(kGoodModel, "plain.yaml", &model, &error)) << error;
  EXPECT_FALSE(model.has_calibration_tolerance());
  EXPECT_EQ(FormatModel(model).find("_std: 0\n"), std::string::npos) << "zero tolerances are not written";
  ASSERT_TRUE(ParseModelText(std::string(kGoodModel) + "  theta_bias_std: 0.01\n", "bias.yaml",
                             &model, &error))
      << error;
  EXPECT_TRUE(model.has_calibration_tolerance());
  const std::string base = "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\n"
                           "sensor:\n  theta_std: 0.01\n";
  struct Case {
    std::string text, line, message;
  };
  const Case cases[] = {
      {base + "arm_radius_std: 2\n", ":6:", "arm_radius_std must be a length in metres"},
      {base + "arm_radius_std: -0.001\n", ":6:", "arm_radius_std"},
      {base + "arm_offset_std: [5, 5]\n", ":6:", "arm_offset_std must be lengths in metres"},
      {base + "arm_offset_std: [0.001]\n", ":6:", "arm_offset_std"},
      {base + "  theta_bias_std: 1.5\n", ":6:", "theta_bias_std must be an angle in radians"},
      {base + "  theta_bias: 0.01\n", ":6:", "theta_bias"},
  };
  for (const Case& c : cases) {
    const std::string message = LoadError(c.text);
    EXPECT_NE(message.find(c.line), std::string::npos) << message;
    EXPECT_NE(message.find(c.message), std::string::npos) << message;
  }
  model.theta_bias_std = std::nan("");
  EXPECT_FALSE(model.IsValid(&error));
}

TEST(Model, ATaxelPitchNeedsAStdThatIncludesItsQuantization) {
  Model model;
  std::string problem;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &model, &problem)) << problem;
  model.taxel_pitch = 0.0349;  // 2 degrees: quantization alone 0.0101 rad
  model.theta_std = 0.0105;
  EXPECT_TRUE(model.IsValid(&problem)) << problem;
  model.theta_std = 0.005;
  EXPECT_FALSE(model.IsValid(&problem));
  EXPECT_NE(problem.find("quantization"), std::string::npos) << problem;
  model.taxel_pitch = -0.01;
  EXPECT_FALSE(model.IsValid(&problem));
  EXPECT_NE(problem.find("taxel_pitch"), std::string::npos) << problem;
}

// Each of the paper's skins may state its own std (sensor.arm_theta_std):
// read, used by skin_theta_std, written back, and held to theta_std's rules
// at its line.
TEST(Model, EachSkinMayStateItsOwnStd) {
  Model model, back;
  std::string error;
  ASSERT_TRUE(ParseModelText(kGoodModel, "plain.yaml", &model, &error)) << error;
  EXPECT_EQ(model.skin_theta_std(0), 0.01);
  EXPECT_EQ(model.skin_theta_std(1), 0.01);
  EXPECT_EQ(FormatModel(model).find("arm_theta_std"), std::string::npos);
  ASSERT_TRUE(ParseModelText(std::string(kGoodModel) + "  arm_theta_std: [0, 0.03]\n", "own.yaml",
                             &model, &error))
      << error;
  EXPECT_EQ(model.skin_theta_std(0), 0.01);
  EXPECT_EQ(model.skin_theta_std(1), 0.03);
  ASSERT_TRUE(ParseModelText(FormatModel(model), "formatted", &back, &error)) << error;
  EXPECT_EQ(back.arm_theta_std, model.arm_theta_std);
  const std::string base = std::string(kGoodModel) + "  taxel_pitch: 0.02\n";
  const std::pair<std::string, std::string> cases[] = {
      {"  arm_theta_std: [0.01, -0.02]\n",
       "sensor.arm_theta_std (skin 2) must be a positive angle"},
      {"  arm_theta_std: [0.01, 1.2]\n", "sensor.arm_theta_std (skin 2) 1.2 rad is implausibly large"},
      {"  arm_theta_std: [0.005, 0.011]\n",
       "sensor.arm_theta_std (skin 1) 0.005 rad is below the quantization"},
      {"  arm_theta_std: [0.01]\n", "arm_theta_std"},
  };
  for (const auto& [line, why] : cases) {
    const std::string message = LoadError(base + line);
    EXPECT_NE(message.find(":7: "), std::string::npos) << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
  }
}

TEST(Model, AnUnknownMotionModelIsRejectedWithItsLine) {
  const std::string error =
      LoadError(std::string(kGoodModel) + "estimator:\n  window_size: 20\n  motion_model: jerk\n");
  EXPECT_NE(error.find(":8:"), std::string::npos) << error;
  EXPECT_NE(error.find("auto, constant-velocity, constant-acceleration or leave-one-out"),
            std::string::npos)
      << error;
  const std::string flag =
      LoadError(std::string(kGoodModel) + "estimator:\n  estimate_theta_std: maybe\n");
  EXPECT_NE(flag.find(":7:"), std::string::npos) << flag;
}

// Every range-checked key of a model file, out of range on a line of its
// own: the error names the file, that line and the key.
TEST(Model, EveryOutOfRangeValueNamesItsKeysLine) {
  const std::string head = "arm_radius: 0.1\narm_offset: [-0.6, 0.0]\nlink_lengths: [0.8, 0.7]\n";
  const std::string sensor = "sensor:\n  theta_std: 0.01\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      // (the file, its bad value on its last line; the key named)
      {"arm_offset: [0, 0]\nlink_lengths: [0.8, 0.7]\n" + sensor + "arm_radius: -0.1\n",
       "arm_radius"},
      {"arm_offset: [0, 0]\nlink_lengths: [0.8, 0.7]\n" + sensor + "arm_radius: 3\n",
       "arm_radius"},
      {"arm_radius: 0.1\nlink_lengths: [0.8, 0.7]\n" + sensor + "arm_offset: [-0.1, 0]\n",
       "arm_offset"},
      {"arm_radius: 0.1\narm_offset: [-0.6, 0.0]\n" + sensor + "link_lengths: [0.8, -1]\n",
       "link_lengths"},
      {"arm_radius: 0.1\narm_offset: [-0.6, 0.0]\n" + sensor + "link_lengths: [0.1, 0.1]\n",
       "link_lengths"},
      {head + "sensor:\n  theta_std: -0.01\n", "sensor.theta_std"},
      {head + "sensor:\n  theta_std: 0.01\n  taxel_pitch: 0.9\n", "sensor.taxel_pitch"},
      {head + "sensor:\n  theta_std: 0.01\n  theta_bias_std: 0.3\n", "sensor.theta_bias_std"},
      {head + "sensor:\n  taxel_pitch: 0.2\n  theta_std: 0.01\n", "sensor.theta_std"},
      {head + sensor + "arm_radius_std: 0.2\n", "arm_radius_std"},
      {head + sensor + "arm_offset_std: [0, 0.2]\n", "arm_offset_std"},
      {head + sensor + "min_abs_sin: 1.5\n", "min_abs_sin"},
      {head + sensor + "slip_speed_threshold: 20\n", "slip_speed_threshold"},
  };
  std::vector<std::pair<std::string, std::string>> all = cases;
  for (const char* key :
       {"initial_motion_psd", "link_motion_psd", "stuck_seconds", "position_constraint_std",
        "velocity_constraint_std", "slip_increment_std", "initial_rate_std",
        "initial_angle_std", "initial_acceleration_std"}) {
    all.push_back({head + sensor + "estimator:\n  " + key + ": -1\n",
                   std::string("estimator.") + key});
  }
  for (const char* key :
       {"huber_width", "relinearize_threshold", "step_tolerance", "function_tolerance"}) {
    all.push_back({head + sensor + "estimator:\n  " + key + ": -0.5\n",
                   std::string("estimator.") + key});
  }
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"window_size", "1"},
                                                        {"theta_std_warning_factor", "1.2"},
                                                        {"max_iterations", "0"},
                                                        {"max_iterations_per_update", "0"}}) {
    all.push_back({head + sensor + "estimator:\n  " + key + ": " + value + "\n",
                   "estimator." + key});
  }
  for (const auto& [text, key] : all) {
    const std::string error = LoadError(text);
    const int last_line = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    const std::string expected = "model.yaml:" + std::to_string(last_line) + ": " + key;
    EXPECT_NE(error.find(expected), std::string::npos) << "want '" << expected << "' in: " << error;
  }
}

// A key given twice in one mapping is refused, naming both lines.
TEST(Model, ARepeatedKeyIsRefusedWithBothLines) {
  EXPECT_NE(LoadError(std::string(kGoodModel) + "arm_radius: 0.2\n")
                .find("model.yaml:6: key 'arm_radius' repeats the one on line 1"),
            std::string::npos);
  EXPECT_NE(LoadError(std::string(kGoodModel) + "  theta_std: 0.02\n")
                .find("model.yaml:6: key 'theta_std' repeats the one on line 5"),
            std::string::npos);
  // The same key in two different mappings is fine.
  Model model;
  std::string error;
  EXPECT_TRUE(ParseModelText(std::string(kGoodModel) + "object:\n  link_masses: [1, 1]\n"
                             "  gravity: [0, -9.81]\nestimator: {link_motion_psd: 1}\n",
                             "good.yaml", &model, &error))
      << error;
}

TEST(Model, BadFilesGiveTheirDocumentedErrors) {
  EXPECT_NE(LoadError("").find("empty file"), std::string::npos);
  EXPECT_NE(LoadError("arm_radius: [0.1\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(LoadError("- a\n- b\n").find("mapping"), std::string::npos);
  const std::string missing = LoadError("arm_radius: 0.1\narm_offset: [-0.6, 0]\n");
  EXPECT_NE(missing.find("missing required key 'link_lengths'"), std::string::npos) << missing;
  const std::string typo = LoadError(std::string(kGoodModel) + "arm_radious: 0.1\n");
  EXPECT_NE(typo.find(":6: unknown key 'arm_radious'"), std::string::npos) << typo;
  const std::string text = LoadError(
      "arm_radius: abc\narm_offset: [-0.6, 0]\nlink_lengths: [1, 1]\nsensor: {theta_std: 0.01}\n");
  EXPECT_NE(text.find(":1: 'arm_radius': 'abc' is not a number"), std::string::npos) << text;
  EXPECT_NE(LoadError("arm_radius: 0.1\narm_offset: [-0.6]\nlink_lengths: [1, 1]\n"
                      "sensor: {theta_std: 0.01}\n")
                .find(":2: 'arm_offset' must be a list of two numbers"),
            std::string::npos);
  EXPECT_NE(LoadError("arm_radius: -0.1\narm_offset: [-0.6, 0]\nlink_lengths: [1, 1]\n"
                      "sensor: {theta_std: 0.01}\n")
                .find("arm_radius must be a positive length"),
            std::string::npos);
  EXPECT_NE(LoadError("arm_radius: 100\narm_offset: [-600, 0]\nlink_lengths: [800, 800]\n"
                      "sensor: {theta_std: 0.01}\n")
                .find("not mm"),
            std::string::npos);
  EXPECT_NE(LoadError("arm_radius: 0.4\narm_offset: [-0.6, 0]\nlink_lengths: [1, 1]\n"
                      "sensor: {theta_std: 0.01}\n")
                .find("arms overlap"),
            std::string::npos);
  EXPECT_NE(LoadError("arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [1, 1]\n"
                      "sensor: {theta_std: 1.0}\n")
                .find("not degrees"),
            std::string::npos);
  EXPECT_NE(LoadError("arm_radius: .nan\narm_offset: [-0.6, 0]\nlink_lengths: [1, 1]\n"
                      "sensor: {theta_std: 0.01}\n")
                .find("arm_radius"),
            std::string::npos);
  EXPECT_NE(LoadError(std::string("\x01\x02\0garbage", 10)).find("binary data"), std::string::npos);
  Model model;
  std::string error;
  EXPECT_FALSE(LoadModel(testing::ScratchDir() + "/nonexistent.yaml", &model, &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos);
}


// An object of N links on M arms (the multi-link design note). Line 1 is
// link_lengths, 2 contacts:, 3 and 4 its entries.
const char* kPerson =
    "link_lengths: [0.45, 0.45, 0.60, 0.25]\n"
    "contacts:\n"
    "  - {link: 2, side: 1, radius: 0.05}\n"
    "  - {link: 3, side: -1, radius: 0.05, offset: [-0.55, 0.0]}\n"
    "sensor:\n"
    "  theta_std: 0.01\n";

// kPerson with `from` replaced by `to` (the first occurrence).
std::string Person(const std::string& from, const std::string& to) {
  std::string text = kPerson;
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// The refusal names the file's line and the key, and says why.
void ExpectRefused(const std::string& text, int line, const std::string& key,
                   const std::string& why) {
  const std::string error = LoadError(text);
  EXPECT_NE(error.find("model.yaml:" + std::to_string(line) + ": "), std::string::npos)
      << text << " -> " << error;
  EXPECT_NE(error.find(key), std::string::npos) << text << " -> " << error;
  EXPECT_NE(error.find(why), std::string::npos) << text << " -> " << error;
}

TEST(ModelChain, LoadsTheBundledObjectsOfNLinks) {
  Model person, three;
  std::string error;
  ASSERT_TRUE(LoadModel(testing::DataPath("person.yaml"), &person, &error)) << error;
  ASSERT_TRUE(LoadModel(testing::DataPath("three_arms.yaml"), &three, &error)) << error;
  ASSERT_TRUE(person.is_chain());
  EXPECT_EQ(person.chain.link_lengths, (std::vector<double>{0.45, 0.45, 0.60, 0.25}));
  ASSERT_EQ(person.chain.contact_count(), 2);
  EXPECT_EQ(person.chain.contacts[0].link, 1);  // the thigh, 0-based
  EXPECT_EQ(person.chain.contacts[1].side, -1);
  EXPECT_EQ(person.chain.contacts[1].offset, Eigen::Vector2d(-0.55, 0.0));
  EXPECT_EQ(person.chain.joint_stiffness, (std::vector<double>{0.0, 0.0, 20.0}));
  EXPECT_TRUE(person.has_object);
  EXPECT_EQ(three.topology().contact_link, (std::vector<int>{0, 1, 2}));
  // The paper's model is not one.
  Model sample;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &sample, &error)) << error;
  EXPECT_FALSE(sample.is_chain());
  EXPECT_TRUE(sample.IsEstimable(&error));
}

TEST(ModelChain, DefaultsToFrictionlessJointsAndRoundTrips) {
  Model model;
  std::string error;
  ASSERT_TRUE(ParseModelText(kPerson, "person", &model, &error)) << error;
  EXPECT_EQ(model.chain.joint_stiffness, std::vector<double>(3, 0.0));
  EXPECT_EQ(model.chain.joint_rest_angle, std::vector<double>(3, 0.0));
  EXPECT_FALSE(model.has_object);
  Model person, back;
  ASSERT_TRUE(LoadModel(testing::DataPath("person.yaml"), &person, &error)) << error;
  ASSERT_TRUE(ParseModelText(FormatModel(person), "formatted", &back, &error)) << error;
  EXPECT_EQ(FormatModel(back), FormatModel(person));
  EXPECT_EQ(back.chain.centers_of_mass, person.chain.centers_of_mass);
  EXPECT_EQ(back.chain.contacts[1].offset, person.chain.contacts[1].offset);
}

TEST(ModelChain, TheEstimatorsRefuseItNamingTheFileAndLine) {
  Model model;
  std::string error;
  ASSERT_TRUE(ParseModelText(kPerson, "person.yaml", &model, &error)) << error;
  EXPECT_TRUE(model.IsValid(&error)) << error;
  EXPECT_FALSE(model.IsEstimable(&error));
  EXPECT_EQ(error, "person.yaml:2: objects of 4 links on 2 arms are estimated by cradle "
                   "estimate, EstimateChainLog, ChainWindowEstimator and cradle.estimate(); this "
                   "estimator takes the paper's two-link object");
}

TEST(ModelChain, RefusesOneLink) {
  ExpectRefused(Person("[0.45, 0.45, 0.60, 0.25]", "[0.45]"), 1, "link_lengths",
                "1 links; cradle takes 2 to 6");
}

TEST(ModelChain, RefusesMoreThanSixLinks) {
  ExpectRefused(Person("[0.45, 0.45, 0.60, 0.25]", "[0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4]"), 1,
                "link_lengths", "7 links; cradle takes 2 to 6");
}

TEST(ModelChain, RefusesOneArm) {
  ExpectRefused(Person("  - {link: 3, side: -1, radius: 0.05, offset: [-0.55, 0.0]}\n", ""), 2,
                "contacts", "1 contacts; cradle takes 2 to 4");
}

TEST(ModelChain, RefusesMoreThanFourArms) {
  std::string more;
  for (int k = 2; k <= 5; ++k) {
    more += "  - {link: 3, side: -1, radius: 0.05, offset: [" + std::to_string(-0.55 * k) +
            ", 0.0]}\n";
  }
  ExpectRefused(Person("  - {link: 3, side: -1, radius: 0.05, offset: [-0.55, 0.0]}\n", more), 2,
                "contacts", "5 contacts; cradle takes 2 to 4");
}

TEST(ModelChain, RefusesAContactOnALinkThatDoesNotExist) {
  ExpectRefused(Person("link: 3", "link: 5"), 4, "contacts",
                "arm 2 is on link 5, which the object does not have");
}

TEST(ModelChain, RefusesAnUnobservableLayoutNamingTheLink) {
  ExpectRefused(Person("link: 2", "link: 1"), 2, "contacts",
                "link 2 has no contact but lies between contacted link 1 and link 3");
}

TEST(ModelChain, RefusesContactsOutOfChainOrder) {
  ExpectRefused(Person("link: 2", "link: 4"), 2, "contacts",
                "contact 2 is on link 3, before contact 1's link 4: give the contacts in chain "
                "order");
}

TEST(ModelChain, RefusesASideOtherThanPlusOrMinusOne) {
  ExpectRefused(Person("side: 1", "side: 0"), 3, "contacts", "arm 1's side is 0; a side is +1 or -1");
  ExpectRefused(Person("side: 1", "side: 0.5"), 3, "'side' must be an integer", "0.5");
}

TEST(ModelChain, RefusesANonPositiveRadius) {
  ExpectRefused(Person("radius: 0.05, offset", "radius: -0.05, offset"), 4, "contacts",
                "arm 2's radius must be a positive length");
}

TEST(ModelChain, RefusesAnArmOneOffsetOtherThanTheOrigin) {
  ExpectRefused(Person("radius: 0.05}", "radius: 0.05, offset: [0.1, 0]}"), 3, "contacts",
                "arm 1's offset must be the origin");
}

TEST(ModelChain, RefusesLengthsThatCannotClose) {
  ExpectRefused(Person("[-0.55, 0.0]", "[-2.5, 0.0]"), 1, "link_lengths",
                "links 2 to 3 (1.05 m) cannot span the 2.4 m gap between arms 1 and 2");
}

TEST(ModelChain, RefusesNLinksWithoutContacts) {
  ExpectRefused("link_lengths: [0.4, 0.4, 0.4]\narm_radius: 0.1\narm_offset: [-0.6, 0]\n"
                "sensor: {theta_std: 0.01}\n",
                1, "link_lengths gives 3 links", "needs a 'contacts:' list");
}

TEST(ModelChain, RefusesTheTwoLinkArmKeysBesideContacts) {
  ExpectRefused(std::string(kPerson) + "arm_radius: 0.1\n", 7, "'arm_radius'",
                "does not apply with 'contacts:'");
}

TEST(ModelChain, RefusesStiffnessBetweenContactedLinks) {
  ExpectRefused(std::string(kPerson) + "object:\n  link_masses: [8, 20, 34, 5]\n"
                                       "  joint_stiffness: [0, 5, 0]\n",
                9, "object.joint_stiffness", "joint 2 joins contacted links 2 and 3");
}

// The calibration tolerances are the paper's object's for now: refused at
// their own key, so that every estimator's refusal names the model file.
// Each arm's calibration tolerances are its contacts entry's: read, written
// back, refused out of range at the entry's line; the paper's model-wide
// keys are refused beside contacts, pointing to them.
TEST(ModelChain, TakesEachArmsCalibrationTolerances) {
  Model model, back;
  std::string error;
  ASSERT_TRUE(ParseModelText(Person("offset: [-0.55, 0.0]}",
                                    "offset: [-0.55, 0.0], radius_std: 0.002, "
                                    "offset_std: [0.005, 0.004], theta_bias_std: 0.01}"),
                             "person.yaml", &model, &error))
      << error;
  EXPECT_TRUE(model.has_calibration_tolerance());
  EXPECT_EQ(model.chain.contacts[1].radius_std, 0.002);
  EXPECT_EQ(model.chain.contacts[1].offset_std, Eigen::Vector2d(0.005, 0.004));
  EXPECT_EQ(model.chain.contacts[1].theta_bias_std, 0.01);
  ASSERT_TRUE(ParseModelText(FormatModel(model), "formatted", &back, &error)) << error;
  EXPECT_EQ(FormatModel(back), FormatModel(model));
  EXPECT_EQ(back.chain.contacts[1].offset_std, model.chain.contacts[1].offset_std);
  ParseModelText(kPerson, "person.yaml", &model, &error);
  EXPECT_FALSE(model.has_calibration_tolerance());
  ExpectRefused(Person("radius: 0.05}", "radius: 0.05, offset_std: [0.001, 0]}"), 3,
                "arm 1's offset_std", "arm 1's centre is the origin, exactly");
  ExpectRefused(Person("offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], radius_std: 0.03}"), 4,
                "arm 2's radius_std", "in [0, radius / 2], got 0.03");
  ExpectRefused(Person("offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], offset_std: [5, 5]}"), 4,
                "arm 2's offset_std", "must be lengths in metres in [0, 0.1] (not mm)");
  ExpectRefused(Person("offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], theta_bias_std: 1}"), 4,
                "arm 2's theta_bias_std", "[0, 0.2] (not degrees), got 1");
  ExpectRefused(Person("  theta_std: 0.01\n", "  theta_std: 0.01\n  theta_bias_std: 0.01\n"), 7,
                "sensor.theta_bias_std", "gives each arm's calibration tolerances in its contacts "
                                         "entry (radius_std, offset_std, theta_bias_std)");
  ExpectRefused(std::string(kPerson) + "arm_radius_std: 0.001\n", 7, "arm_radius_std",
                "is the paper's object's; an object of 4 links on 2 arms gives each arm's");
}

// A stiff joint needs the masses it holds up (a model built in code).
TEST(ModelChain, AStiffJointNeedsTheMasses) {
  Model model;
  std::string error;
  ASSERT_TRUE(ParseModelText(kPerson, "person.yaml", &model, &error)) << error;
  model.chain.joint_stiffness = {0.0, 0.0, 20.0};
  EXPECT_FALSE(model.IsValid(&error));
  EXPECT_NE(error.find("object.link_masses needs 4 entries"), std::string::npos) << error;
}

// The available friction per contact: read, written back, and refused
// with the wrong count or out of range at its key's line.
TEST(ModelChain, TakesTheAvailableFrictionPerContact) {
  Model model, back;
  std::string error;
  ASSERT_TRUE(ParseModelText(std::string(kPerson) + "object:\n  link_masses: [8, 20, 34, 5]\n"
                                                    "  friction: [0.6, 0.3]\n",
                             "person.yaml", &model, &error))
      << error;
  EXPECT_EQ(model.chain.friction, (std::vector<double>{0.6, 0.3}));
  ASSERT_TRUE(ParseModelText(FormatModel(model), "formatted", &back, &error)) << error;
  EXPECT_EQ(back.chain.friction, model.chain.friction);
  ExpectRefused(std::string(kPerson) + "object:\n  link_masses: [8, 20, 34, 5]\n"
                                       "  friction: [0.6]\n",
                9, "object.friction", "needs 2 entries (one per contact), got 1");
  ExpectRefused(std::string(kPerson) + "object:\n  link_masses: [8, 20, 34, 5]\n"
                                       "  friction: [0.6, -0.1]\n",
                9, "object.friction", "contact 2's must be in [0, 10], got -0.1");
}

// Each arm's skin may state its own std (contacts[k].theta_std, default
// sensor.theta_std): read, written back, refused out of range at its line;
// sensor.arm_theta_std is the paper's object's and refused beside contacts.
TEST(ModelChain, EachArmsSkinMayStateItsOwnStd) {
  Model model, back;
  std::string error;
  ASSERT_TRUE(ParseModelText(Person("offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], "
                                                            "theta_std: 0.03}"),
                             "person.yaml", &model, &error))
      << error;
  EXPECT_EQ(model.skin_theta_std(0), 0.01);
  EXPECT_EQ(model.skin_theta_std(1), 0.03);
  ASSERT_TRUE(ParseModelText(FormatModel(model), "formatted", &back, &error)) << error;
  EXPECT_EQ(back.chain.contacts[1].theta_std, 0.03);
  EXPECT_EQ(back.chain.contacts[0].theta_std, 0.0);
  ExpectRefused(Person("radius: 0.05}", "radius: 0.05, theta_std: 0.9}"), 3, "arm 1's theta_std",
                "contacts: arm 1's theta_std 0.9 rad is implausibly large");
  ExpectRefused(Person("offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], theta_std: -1}"), 4,
                "arm 2's theta_std", "contacts: arm 2's theta_std must be a positive angle");
  ExpectRefused(std::string(kPerson) + "  arm_theta_std: [0.01, 0.02]\n", 7,
                "sensor.arm_theta_std", "gives each skin's std as its contact's theta_std");
}

TEST(ModelChain, RefusesJointListsOfTheWrongSize) {
  ExpectRefused(std::string(kPerson) + "object:\n  link_masses: [8, 20, 34, 5]\n"
                                       "  joint_rest_angle: [0, 0]\n",
                9, "object.joint_rest_angle", "needs 3 entries (one per joint), got 2");
}

}  // namespace
}  // namespace cradle
