#include "util/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

namespace fs = std::filesystem;

int CountEntries(const std::string& dir) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  return files;
}

TEST(AtomicFile, ReplacesWholeAndLeavesNoTemporary) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/out.csv";
  std::string error;
  testing::WriteText(path, "old\n");
  ASSERT_TRUE(WriteFileAtomically(path, "new contents\n", &error)) << error;
  EXPECT_EQ(testing::ReadText(path), "new contents\n");
  EXPECT_EQ(CountEntries(dir), 1);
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
  EXPECT_EQ(CountEntries(dir), 1);
}

TEST(AtomicFile, KeepsThePermissionsOfTheFileReplaced) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/out.csv";
  testing::WriteText(path, "old\n");
  ASSERT_EQ(::chmod(path.c_str(), 0604), 0);
  std::string error;
  ASSERT_TRUE(WriteFileAtomically(path, "new\n", &error)) << error;
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0604u);
}

// The one entry of `dir` other than `except`, or "" when there is none or
// more than one.
std::string OtherEntry(const std::string& dir, const std::string& except) {
  std::string other;
  int count = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name == except) continue;
    other = name;
    ++count;
  }
  return count == 1 ? other : "";
}

TEST(AtomicFileWriter, PiecesReachTheFileOnlyAtCommit) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/out.csv";
  testing::WriteText(path, "old\n");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  std::string error;
  AtomicFileWriter writer;
  ASSERT_TRUE(writer.Open(path, path, &error)) << error;
  const std::string big(3 << 20, 'x');  // several of WriteAll's chunks
  ASSERT_TRUE(writer.Write("head\n", &error)) << error;
  ASSERT_TRUE(writer.Write(big, &error)) << error;
  ASSERT_TRUE(writer.Write("tail\n", &error)) << error;
  // Written so far: in a hidden file beside the output, which is untouched.
  EXPECT_EQ(testing::ReadText(path), "old\n");
  const std::string temporary = OtherEntry(dir, "out.csv");
  ASSERT_FALSE(temporary.empty());
  EXPECT_EQ(temporary[0], '.');
  EXPECT_EQ(fs::file_size(dir + "/" + temporary), 5 + big.size() + 5);
  ASSERT_TRUE(writer.Commit(&error)) << error;
  EXPECT_EQ(testing::ReadText(path), "head\n" + big + "tail\n");
  EXPECT_EQ(CountEntries(dir), 1) << "the temporary file became the output";
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u) << "the permissions of the file replaced";
}

TEST(AtomicFileWriter, AWriterDroppedBeforeCommitLeavesTheOldFileAndNoTemporary) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/out.csv";
  testing::WriteText(path, "old\n");
  std::string error;
  {
    AtomicFileWriter writer;
    ASSERT_TRUE(writer.Open(path, path, &error)) << error;
    ASSERT_TRUE(writer.Write("partial", &error)) << error;
    EXPECT_EQ(CountEntries(dir), 2);
  }
  EXPECT_EQ(testing::ReadText(path), "old\n");
  EXPECT_EQ(CountEntries(dir), 1);
  // A directory it cannot create its temporary file in: the error names the output.
  AtomicFileWriter writer;
  EXPECT_FALSE(writer.Open("shown.csv", dir + "/missing/out.csv", &error));
  EXPECT_NE(error.find("shown.csv"), std::string::npos) << error;
  EXPECT_FALSE(writer.Write("x", &error));
  EXPECT_FALSE(writer.Commit(&error));
}

// RemoveTemporaryFiles (what a signal handler calls) removes the temporary
// files of writers still open, and nothing a writer has committed.
TEST(AtomicFileWriter, RemoveTemporaryFilesRemovesOnlyTheOpenWritersFiles) {
  const std::string dir = testing::ScratchDir();
  std::string error;
  AtomicFileWriter committed, open;
  ASSERT_TRUE(committed.Open(dir + "/done.csv", dir + "/done.csv", &error)) << error;
  ASSERT_TRUE(committed.Write("done\n", &error) && committed.Commit(&error)) << error;
  testing::WriteText(dir + "/old.csv", "old\n");
  ASSERT_TRUE(open.Open(dir + "/old.csv", dir + "/old.csv", &error)) << error;
  ASSERT_TRUE(open.Write("new\n", &error)) << error;
  EXPECT_EQ(CountEntries(dir), 3);  // done.csv, old.csv and the temporary file
  RemoveTemporaryFiles();
  EXPECT_EQ(CountEntries(dir), 2);
  EXPECT_EQ(testing::ReadText(dir + "/done.csv"), "done\n");
  EXPECT_EQ(testing::ReadText(dir + "/old.csv"), "old\n");
}

TEST(AtomicFile, ResolvesEachKindOfOutput) {
  const std::string dir = testing::ScratchDir();
  OutputTarget target;
  std::string error;
  // A new file, and an existing one: replaced.
  ASSERT_TRUE(ResolveOutput(dir + "/new.csv", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kReplace);
  EXPECT_EQ(target.path, dir + "/new.csv");
  testing::WriteText(dir + "/file.csv", "x");
  ASSERT_TRUE(ResolveOutput(dir + "/file.csv", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kReplace);
  // Links: relative targets against the link's own directory, to the end of
  // the chain; a dangling link names the file to create.
  fs::create_directories(dir + "/a/b");
  fs::create_symlink("../../file.csv", dir + "/a/b/up.csv");
  fs::create_symlink("b/up.csv", dir + "/a/link.csv");
  ASSERT_TRUE(ResolveOutput(dir + "/a/link.csv", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kReplace);
  EXPECT_EQ(fs::path(target.path).lexically_normal(), fs::path(dir + "/file.csv"));
  fs::create_symlink("nowhere.csv", dir + "/a/dangling.csv");
  ASSERT_TRUE(ResolveOutput(dir + "/a/dangling.csv", &target, &error)) << error;
  EXPECT_EQ(target.path, dir + "/a/nowhere.csv");
  // Streams: a FIFO, a character device (directly or through a link).
  ASSERT_EQ(::mkfifo((dir + "/fifo").c_str(), 0600), 0);
  ASSERT_TRUE(ResolveOutput(dir + "/fifo", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kStream);
  fs::create_symlink("/dev/null", dir + "/null");
  ASSERT_TRUE(ResolveOutput(dir + "/null", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kStream);
  EXPECT_EQ(target.path, "/dev/null");
  // This process's descriptors: "-", /proc/self/fd/N, /dev/fd/N, and links to them.
  for (const std::string& path : {std::string("-"), std::string("/proc/self/fd/1"),
                                  std::string("/dev/fd/1")}) {
    ASSERT_TRUE(ResolveOutput(path, &target, &error)) << path << ": " << error;
    EXPECT_EQ(target.kind, OutputTarget::Kind::kDescriptor) << path;
    EXPECT_EQ(target.fd, 1) << path;
  }
  fs::create_symlink("/proc/self/fd/2", dir + "/err");
  ASSERT_TRUE(ResolveOutput(dir + "/err", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputTarget::Kind::kDescriptor);
  EXPECT_EQ(target.fd, 2);
  // Refused: a directory, a loop of links.
  EXPECT_FALSE(ResolveOutput(dir + "/a", &target, &error));
  EXPECT_NE(error.find("is a directory"), std::string::npos) << error;
  fs::create_symlink("loop2", dir + "/loop1");
  fs::create_symlink("loop1", dir + "/loop2");
  EXPECT_FALSE(ResolveOutput(dir + "/loop1", &target, &error));
  EXPECT_NE(error.find("levels of symbolic links"), std::string::npos) << error;
  EXPECT_FALSE(ResolveOutput("", &target, &error));
}

TEST(AtomicFile, WritesThroughLinksAndStreams) {
  const std::string dir = testing::ScratchDir();
  std::string error;
  testing::WriteText(dir + "/target.csv", "old\n");
  fs::create_symlink("target.csv", dir + "/link.csv");
  fs::create_symlink("/dev/null", dir + "/null");
  ASSERT_TRUE(WriteFilesAtomically({dir + "/link.csv", dir + "/null"}, {"new\n", "gone\n"}, &error))
      << error;
  EXPECT_TRUE(fs::is_symlink(dir + "/link.csv"));
  EXPECT_EQ(fs::read_symlink(dir + "/link.csv"), fs::path("target.csv"));
  EXPECT_EQ(testing::ReadText(dir + "/target.csv"), "new\n");
  EXPECT_EQ(fs::read_symlink(dir + "/null"), fs::path("/dev/null"));
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_EQ(CountEntries(dir), 3);
}

TEST(AtomicFile, SameFileSeesThroughPathsAndLinks) {
  const std::string dir = testing::ScratchDir();
  testing::WriteText(dir + "/a.csv", "a");
  testing::WriteText(dir + "/b.csv", "b");
  ASSERT_EQ(::link((dir + "/a.csv").c_str(), (dir + "/hard.csv").c_str()), 0);
  fs::create_symlink("a.csv", dir + "/soft.csv");
  fs::create_directories(dir + "/sub");
  EXPECT_TRUE(SameFile(dir + "/a.csv", dir + "/a.csv"));
  EXPECT_TRUE(SameFile(dir + "/a.csv", dir + "/sub/../a.csv"));
  EXPECT_TRUE(SameFile(dir + "/a.csv", dir + "/./a.csv"));
  EXPECT_TRUE(SameFile(dir + "/a.csv", dir + "/hard.csv"));
  EXPECT_TRUE(SameFile(dir + "/a.csv", dir + "/soft.csv"));
  EXPECT_FALSE(SameFile(dir + "/a.csv", dir + "/b.csv"));
  // Not there yet: the same path is the same file, another is not.
  EXPECT_TRUE(SameFile(dir + "/new.csv", dir + "/./new.csv"));
  EXPECT_FALSE(SameFile(dir + "/new.csv", dir + "/other.csv"));
  EXPECT_TRUE(SameFile("-", "-"));
  // A terminal read as /dev/stdin and written as /dev/stdout is two streams:
  // here, two descriptors open on one character device.
  const int in = ::open("/dev/null", O_RDONLY), out = ::open("/dev/null", O_WRONLY);
  ASSERT_GE(in, 0);
  ASSERT_GE(out, 0);
  EXPECT_FALSE(SameFile("/proc/self/fd/" + std::to_string(in), "/dev/fd/" + std::to_string(out)));
  EXPECT_TRUE(SameFile("/dev/fd/" + std::to_string(in), "/proc/self/fd/" + std::to_string(in)));
  ::close(in);
  ::close(out);
  std::string error;
  EXPECT_FALSE(WriteFilesAtomically({dir + "/b.csv", dir + "/./b.csv"}, {"1", "2"}, &error));
  EXPECT_NE(error.find("are the same file"), std::string::npos) << error;
  EXPECT_EQ(testing::ReadText(dir + "/b.csv"), "b");
  EXPECT_FALSE(WriteFilesAtomically({dir + "/new.csv", dir + "/new.csv"}, {"1", "2"}, &error));
  EXPECT_FALSE(testing::FileExists(dir + "/new.csv"));
  EXPECT_EQ(CountEntries(dir), 5);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
