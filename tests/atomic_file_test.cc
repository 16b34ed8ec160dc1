#include "atomic_file.h"

#include <filesystem>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

TEST(AtomicFile, ReplacesWholeAndLeavesNoTemporary) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/out.csv";
  std::string error;
  testing::WriteText(path, "old\n");
  ASSERT_TRUE(WriteFileAtomically(path, "new contents\n", &error)) << error;
  EXPECT_EQ(testing::ReadText(path), "new contents\n");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, FailureLeavesEveryOldFileInPlace) {
  const std::string dir = testing::ScratchDir();
  const std::string first = dir + "/first.csv";
  testing::WriteText(first, "old\n");
  std::string error;
  // The second path's directory does not exist, so nothing may be replaced.
  EXPECT_FALSE(WriteFilesAtomically({first, dir + "/missing/second.csv"}, {"a", "b"}, &error));
  EXPECT_NE(error.find("second.csv"), std::string::npos) << error;
  EXPECT_EQ(testing::ReadText(first), "old\n");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
