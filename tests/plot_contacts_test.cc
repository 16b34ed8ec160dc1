// The contacts figure of cradle plot: what it is drawn from and that it
// appears with the other figures or not at all.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/plot.h"
#include "cradle/slip_events.h"
#include "gtest/gtest.h"
#include "plot_test_util.h"
#include "test_util.h"
#include "tools/plot_util.h"

namespace cradle {
namespace {

struct Slipping {
  Scenario scenario;
  SimulationResult sim;
  StateTrajectory batch;
  ForceFile forces, forces_truth;
  std::vector<SlipEpisode> events, events_truth;
};

Slipping EstimatedSlipping() {
  Slipping s;
  s.sim = testing::SimulateBundled("slipping.yaml", &s.scenario);
  const Model& model = s.scenario.model;
  std::string error;
  LogEstimationReport report;
  std::vector<ForceRow> rows(s.sim.log.samples.size());
  const RowStateObserver observer = [&](std::size_t k, double t, const StateVector& x,
                                        const StateMatrix& covariance) {
    rows[k] = ComputeForceRow(model, t, x, covariance);
  };
  EXPECT_TRUE(EstimateLog(model, s.sim.log, EstimationMode::kBatch, EstimatorOptions(), &s.batch,
                          &report, &error, ProgressCallback(), observer))
      << error;
  s.forces.rows = rows;
  s.forces.has_slip_probability = true;
  s.forces_truth.rows = TrueForceRows(model, s.sim.truth);
  s.forces_truth.has_slip_probability = true;
  EXPECT_TRUE(DetectSlipEpisodes(SlipSamplesFromStateRows(s.batch.rows, true),
                                 SlipEventOptionsFor(model), SlipCrossCovariance(), &s.events,
                                 &error))
      << error;
  s.events_truth = TrueSlipEpisodes(model, s.sim.truth);
  return s;
}

TEST(PlotContacts, DrawsForcesFrictionProbabilityAndEpisodes) {
  const Slipping s = EstimatedSlipping();
  ContactPlotInputs contacts;
  contacts.forces = &s.forces;
  contacts.forces_truth = &s.forces_truth;
  contacts.events = &s.events;
  contacts.events_truth = &s.events_truth;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/script";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.scenario.model, &s.sim.truth, {{"batch", s.batch}}, contacts,
                           dir + "/figures", options, &written, &error))
      << error;
  EXPECT_EQ(written.size(), 12u);
  EXPECT_TRUE(testing::FileExists(dir + "/figures/contacts.png"));
  EXPECT_TRUE(testing::FileExists(dir + "/figures/contacts.svg"));
  for (const std::string& path : PlotOutputPaths(dir + "/figures", options, true, 1, contacts)) {
    EXPECT_TRUE(testing::FileExists(path)) << path;
  }
  // Each panel one quantity: the force file's P(|F_i| > mu_i N_i), and
  // P(|d_i'| > v) of the batch estimate's rows beside it, in columns of
  // their own.
  const double v = s.scenario.model.slip_speed_threshold_mps;
  const std::vector<std::vector<double>> data = testing::DataRows(dir + "/script/contacts.dat");
  ASSERT_EQ(data.size(), s.batch.rows.size());
  for (std::size_t k = 0; k < data.size(); k += 50) {
    const StateRow& row = s.batch.rows[k];
    EXPECT_NEAR(data[k][15],
                SlipProbability(row.value[StateColumn::kD1Dot], row.std[StateColumn::kD1Dot], v),
                1e-5);
    EXPECT_NEAR(data[k][16],
                SlipProbability(row.value[StateColumn::kD2Dot], row.std[StateColumn::kD2Dot], v),
                1e-5);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(data[k][13 + i], s.forces.rows[k].estimate.slip_probability(i), 1e-5);
    }
    EXPECT_NEAR(data[k][1], s.forces.rows[k].estimate.forces.normal_force_n(0), 1e-5 * data[k][1]);
  }
  // The truth's [|d_i'| > v] beside it.
  const std::vector<std::vector<double>> truth = testing::DataRows(dir + "/script/contacts_truth.dat");
  ASSERT_EQ(truth.size(), s.sim.truth.rows.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EXPECT_EQ(truth[k][15], std::abs(s.sim.truth.rows[k].value[StateColumn::kD1Dot]) > v ? 1 : 0);
    EXPECT_EQ(truth[k][13], s.forces_truth.rows[k].estimate.slip_probability(0));
  }
  // Every episode is drawn in its contact's four panels; the available
  // friction is a line in each mu panel.
  const std::string script = testing::ReadText(dir + "/script/figures.gp");
  std::size_t rectangles = 0;
  for (std::size_t at = script.find(" rect from "); at != std::string::npos;
       at = script.find(" rect from ", at + 1)) {
    ++rectangles;
  }
  EXPECT_EQ(rectangles, 2 * 4 * (s.events.size() + s.events_truth.size()));  // PNG and SVG
  EXPECT_NE(script.find(internal::Num(s.scenario.model.object.friction_coefficients(0)) +
                        " with lines"),
            std::string::npos);
  for (const char* title : {"P(|F| > μ N), contact 1", "P(|dd/dt| > 0.01 m/s) of batch, contact 1"}) {
    EXPECT_NE(script.find(title), std::string::npos) << title;
  }
}

TEST(PlotContacts, WithoutAnEstimateTheForceFilesProbabilitiesAreDrawn) {
  const Slipping s = EstimatedSlipping();
  ContactPlotInputs contacts;
  contacts.forces = &s.forces;
  contacts.forces_truth = &s.forces_truth;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/script";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.scenario.model, &s.sim.truth, {}, contacts, dir + "/figures",
                           options, &written, &error))
      << error;
  const std::vector<std::vector<double>> data = testing::DataRows(dir + "/script/contacts.dat");
  const std::vector<std::vector<double>> truth = testing::DataRows(dir + "/script/contacts_truth.dat");
  ASSERT_EQ(data.size(), s.forces.rows.size());
  ASSERT_EQ(truth.size(), s.forces_truth.rows.size());
  for (std::size_t k = 0; k < data.size(); k += 25) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(data[k][13 + i], s.forces.rows[k].estimate.slip_probability(i), 1e-5);
      // Not the true [|d'| > v]: the true forces' p_slip, the same quantity.
      EXPECT_EQ(truth[k][13 + i], s.forces_truth.rows[k].estimate.slip_probability(i));
    }
  }
  EXPECT_NE(testing::ReadText(dir + "/script/figures.gp").find("P(|F| > μ N)"),
            std::string::npos);
}

// The key of the contacts figure in `script` (its last plot command).
std::string ContactKey(const std::string& script) {
  const std::size_t figure = script.find("set output \"contacts.png\"");
  const std::size_t end = script.find("unset multiplot", figure);
  const std::size_t key = script.rfind("\nplot ", end);
  return script.substr(key, end - key);
}

// The key lists what the figure draws: no truth where no true quantity is
// drawn (a truth without true forces or an estimate's rates), no episodes
// where there are none, and no data file for a truth not drawn.
TEST(PlotContacts, TheKeyListsWhatIsDrawn) {
  const Slipping s = EstimatedSlipping();
  ContactPlotInputs contacts;
  contacts.forces = &s.forces;
  const std::vector<SlipEpisode> none;
  contacts.events = &none;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/script";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.scenario.model, &s.sim.truth, {}, contacts, dir + "/figures",
                           options, &written, &error))
      << error;
  std::string key = ContactKey(testing::ReadText(options.script_dir + "/figures.gp"));
  EXPECT_EQ(key.find("truth"), std::string::npos) << key;
  EXPECT_EQ(key.find("slip episode"), std::string::npos) << key;
  EXPECT_NE(key.find("available μ"), std::string::npos) << key;
  EXPECT_FALSE(testing::FileExists(options.script_dir + "/contacts_truth.dat"));
  for (const std::string& path :
       PlotOutputPaths(dir + "/figures", options, true, 0, contacts)) {
    EXPECT_TRUE(testing::FileExists(path)) << path;
  }
  // With the estimate's rates the truth's [|d'| > v] is drawn, and listed.
  options.script_dir = dir + "/with_rates";
  contacts.events = &s.events;
  ASSERT_TRUE(WriteFigures(s.scenario.model, &s.sim.truth, {{"batch", s.batch}}, contacts,
                           dir + "/figures", options, &written, &error))
      << error;
  key = ContactKey(testing::ReadText(options.script_dir + "/figures.gp"));
  EXPECT_NE(key.find("title \"truth\""), std::string::npos) << key;
  EXPECT_NE(key.find("estimated slip episode"), std::string::npos) << key;
  EXPECT_TRUE(testing::FileExists(options.script_dir + "/contacts_truth.dat"));
}

// A force file alone draws the contacts figure, and only it.
TEST(PlotContacts, AForceFileAloneIsDrawn) {
  const Slipping s = EstimatedSlipping();
  ContactPlotInputs contacts;
  contacts.forces = &s.forces;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/script";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.scenario.model, nullptr, {}, contacts, dir + "/figures", options,
                           &written, &error))
      << error;
  EXPECT_EQ(written, std::vector<std::string>({dir + "/figures/contacts.png",
                                               dir + "/figures/contacts.svg"}));
  const std::vector<std::string> paths =
      PlotOutputPaths(dir + "/figures", options, false, 0, contacts);
  EXPECT_EQ(paths.size(), 4u);  // the figure twice, the script, contacts.dat
  for (const std::string& path : paths) EXPECT_TRUE(testing::FileExists(path)) << path;
  EXPECT_FALSE(testing::FileExists(dir + "/figures/links.png"));
  // Nothing at all is still refused.
  EXPECT_FALSE(WriteFigures(s.scenario.model, nullptr, {}, ContactPlotInputs(), dir + "/none",
                            options, &written, &error));
  EXPECT_NE(error.find("nothing to plot"), std::string::npos) << error;
}

TEST(PlotContacts, NoFiguresAtAllWhenOneCannotBeDrawn) {
  const Slipping s = EstimatedSlipping();
  ContactPlotInputs contacts;
  ForceFile one_row;
  one_row.rows = {s.forces.rows.front()};
  contacts.forces = &one_row;
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  EXPECT_FALSE(WriteFigures(s.scenario.model, &s.sim.truth, {{"batch", s.batch}}, contacts, dir,
                            PlotOptions(), &written, &error));
  EXPECT_NE(error.find("two force rows"), std::string::npos) << error;
  EXPECT_FALSE(testing::FileExists(dir + "/links.png"));
  // A gnuplot that fails leaves no figure either, the contacts one included.
  contacts.forces = &s.forces;
  PlotOptions broken;
  broken.gnuplot = "false";
  EXPECT_FALSE(WriteFigures(s.scenario.model, &s.sim.truth, {{"batch", s.batch}}, contacts, dir,
                            broken, &written, &error));
  EXPECT_FALSE(testing::FileExists(dir + "/contacts.png"));
  EXPECT_FALSE(testing::FileExists(dir + "/links.png"));
}

}  // namespace
}  // namespace cradle
