// FormatChainStateFile (cradle/chain_state_file.h): any layout's state file.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/direct_estimator.h"
#include "cradle/state_file.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

// The paper's object's layout gives the two-link state file byte for byte:
// the direct estimate of the bundled log, written both ways.
TEST(ChainStateFile, TheTwoLinkLayoutWritesTheStateFile) {
  Model model;
  TactileLog log;
  std::string error;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &model, &error)) << error;
  ASSERT_TRUE(ReadTactileLog(testing::DataPath("sample_log.csv"), &log, &error)) << error;
  StateTrajectory estimate;
  ASSERT_TRUE(EstimateDirect(model, log, &estimate, &error)) << error;
  ChainStateTrajectory chain;
  chain.layout = StateLayout::TwoLink();
  chain.has_std = chain.has_flags = true;
  for (const StateRow& row : estimate.rows) {
    chain.t.push_back(row.t);
    chain.value.emplace_back(row.value.begin(), row.value.end());
    chain.std.emplace_back(row.std.begin(), row.std.end());
    chain.flags.push_back(row.flags);
  }
  EXPECT_EQ(FormatChainStateFile(chain), FormatStateFile(estimate));
  chain.has_std = chain.has_flags = false;
  estimate.has_std = estimate.has_flags = false;
  EXPECT_EQ(FormatChainStateFile(chain), FormatStateFile(estimate));
}

// Written whole or not at all: a directory that does not exist leaves no file.
TEST(ChainStateFile, AFailedWriteLeavesNothing) {
  ChainStateTrajectory chain;
  chain.layout = StateLayout::TwoLink();
  std::string error;
  const std::string path = testing::ScratchDir() + "/missing/estimate.csv";
  EXPECT_FALSE(WriteChainStateFile(path, chain, &error));
  EXPECT_FALSE(error.empty());
  EXPECT_FALSE(std::filesystem::exists(path));
}

// The person's layout: shank and head hanging, thigh and torso contacted.
StateLayout PersonLayout() {
  ObjectTopology topology;
  topology.links = 4;
  topology.contact_link = {1, 2};
  StateLayout layout;
  std::string error;
  EXPECT_TRUE(StateLayout::Create(topology, &layout, &error)) << error;
  return layout;
}

ChainStateTrajectory TwoRows(const StateLayout& layout, bool with_std) {
  ChainStateTrajectory chain;
  chain.layout = layout;
  chain.has_std = chain.has_flags = with_std;
  for (int row = 0; row < 2; ++row) {
    chain.t.push_back(0.01 * row);
    std::vector<double> value(layout.columns()), sd(layout.columns());
    for (int c = 0; c < layout.columns(); ++c) {
      value[c] = 0.1 * c + 1.0 / 3.0 + row;
      sd[c] = 1e-3 * (c + 1);
    }
    chain.value.push_back(value);
    if (with_std) chain.std.push_back(sd);
    if (with_std) chain.flags.push_back(static_cast<std::uint32_t>(row));
  }
  return chain;
}

// What FormatChainStateFile writes reads back exactly, truth and estimate.
TEST(ChainStateFile, ReadsBackWhatItWrites) {
  for (bool with_std : {false, true}) {
    const ChainStateTrajectory written = TwoRows(PersonLayout(), with_std);
    const std::string path = testing::ScratchDir() + "/state.csv";
    std::string error;
    ASSERT_TRUE(WriteChainStateFile(path, written, &error)) << error;
    ChainStateTrajectory read;
    ASSERT_TRUE(ReadChainStateFile(path, PersonLayout(), &read, &error)) << error;
    EXPECT_EQ(read.has_std, with_std);
    EXPECT_EQ(read.has_flags, with_std);
    EXPECT_EQ(read.t, written.t);
    EXPECT_EQ(read.value, written.value);
    EXPECT_EQ(read.std, written.std);
    EXPECT_EQ(read.flags, written.flags);
    EXPECT_EQ(FormatChainStateFile(read), FormatChainStateFile(written));
  }
}

// A file of another object, a partial set of stds, time that does not
// increase and a bad cell are refused, naming the file, line and column.
TEST(ChainStateFile, BadFilesAreRefusedNamingWhere) {
  const std::string path = testing::ScratchDir() + "/state.csv";
  const std::string good = FormatChainStateFile(TwoRows(PersonLayout(), true));
  const std::string header = good.substr(0, good.find('\n'));
  std::string error;
  ChainStateTrajectory read;
  auto refused = [&](const std::string& text, const std::string& message) {
    testing::WriteText(path, text);
    EXPECT_FALSE(ReadChainStateFile(path, PersonLayout(), &read, &error)) << message;
    EXPECT_NE(error.find(message), std::string::npos) << error;
  };
  // The paper's object's file lacks the joints beyond joint 1.
  refused(FormatChainStateFile(TwoRows(StateLayout::TwoLink(), false)),
          "missing required column 'joint1_x' in the header (the model's object has 4 links on "
          "2 arms)");
  std::string partial = good;
  partial.replace(partial.find(",phi4_std"), 9, ",phi4_sd");
  refused(partial, "the header has 19 of the 20 '_std' columns; give all or none");
  const std::string row1 = good.substr(header.size() + 1, good.find('\n', header.size() + 1) - header.size());
  refused(header + "\n" + row1 + row1, "state.csv:3: t must be strictly increasing");
  std::string bad_cell = good;
  bad_cell.replace(bad_cell.find(",", header.size() + 1), 1, ",x");
  refused(bad_cell, "state.csv:2: column 'theta1' (2): ");
  refused(header + "\n", "no data rows after the header");
}

}  // namespace
}  // namespace cradle
