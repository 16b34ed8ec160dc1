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

}  // namespace
}  // namespace cradle
