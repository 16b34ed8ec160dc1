#include "util/atomic_file.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <set>

namespace cradle {
namespace internal {
namespace {

constexpr int kMaxSymlinkHops = 40;

// When the disk writes of an output start: a temporary file, synced before
// it is renamed into place, starts them as each piece is written; a stream
// or a descriptor leaves them to the system.
enum class Writeback { kStartEarly, kAtClose };

std::string Errno() { return std::strerror(errno); }

// The registry of temporary files: fixed slots of fixed buffers, so that a
// signal handler can walk it without allocating or locking. A slot is free,
// being filled (by one thread) or holding a path.
constexpr int kTemporarySlots = 64;
enum SlotState : int { kFree = 0, kFilling = 1, kHolding = 2 };
struct TemporarySlot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
TemporarySlot temporary_slots[kTemporarySlots];
static_assert(std::atomic<int>::is_always_lock_free, "a handler needs lock-free atomics");

std::atomic<bool> output_reader_gone{false};

// Remembers `path` for RemoveTemporaryFiles. A path too long for a slot, or
// a 65th file at once, is not remembered (it is still removed on failure,
// only not on a signal).
void RegisterTemporary(const std::string& path) {
  if (path.size() >= PATH_MAX) return;
  for (TemporarySlot& slot : temporary_slots) {
    int expected = kFree;
    if (!slot.state.compare_exchange_strong(expected, kFilling)) continue;
    std::memcpy(slot.path, path.c_str(), path.size() + 1);
    slot.state.store(kHolding);
    return;
  }
}

void UnregisterTemporary(const std::string& path) {
  for (TemporarySlot& slot : temporary_slots) {
    if (slot.state.load() == kHolding && path == slot.path) {
      slot.state.store(kFree);
      return;
    }
  }
}

// A temporary file's end: removed and forgotten.
void RemoveTemporary(const std::string& path) {
  ::unlink(path.c_str());
  UnregisterTemporary(path);
}

void RemoveTemporariesAndEnd(int signal_number) {
  const int saved_errno = errno;
  RemoveTemporaryFiles();
  // The default action, taken as the handler returns (the signal is
  // blocked while it runs): the process ends as the signal ends it.
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
  errno = saved_errno;
}

// "dir/" of "dir/name" ("" for a bare name), and "name".
std::string DirectoryPart(const std::string& path) {
  const std::string::size_type slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}
std::string NamePart(const std::string& path) {
  const std::string::size_type slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

bool AllDigits(const std::string& text) {
  return !text.empty() && text.size() <= 9 &&
         std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// /proc/self/fd/N, /dev/fd/N and the like (the links behind /dev/stdout):
// their targets are not paths ("pipe:[123]") and re-opening them would not
// write to the stream the descriptor is, so the descriptor itself is used.
bool IsOwnDescriptorPath(const std::string& path, int* fd) {
  const std::string name = NamePart(path);
  if (!AllDigits(name)) return false;
  const std::string directory = DirectoryPart(path);
  char resolved[PATH_MAX];
  if (::realpath(directory.empty() ? "." : directory.c_str(), resolved) == nullptr) return false;
  const std::string real = resolved;
  const std::string own = "/proc/" + std::to_string(static_cast<long>(::getpid())) + "/";
  if (real.compare(0, own.size(), own) != 0) return false;
  const std::string rest = real.substr(own.size());  // "fd" or "task/<tid>/fd"
  const bool task = rest.compare(0, 5, "task/") == 0 && rest.size() > 8 &&
                    rest.compare(rest.size() - 3, 3, "/fd") == 0 &&
                    AllDigits(rest.substr(5, rest.size() - 8));
  if (rest != "fd" && !task) return false;
  *fd = std::stoi(name);
  return true;
}

std::string Normal(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  return (ec ? std::filesystem::path(path) : absolute).lexically_normal().string();
}

// A file that will be synced: the disk writes of what was just written
// start now, while the next piece is produced, rather than all at the
// final fsync. Only a hint; the fsync reports any failure.
void StartWriteback(int fd, Writeback writeback, off_t offset, std::size_t n) {
#ifdef SYNC_FILE_RANGE_WRITE
  if (writeback == Writeback::kStartEarly) {
    static_cast<void>(::sync_file_range(fd, offset, static_cast<off_t>(n), SYNC_FILE_RANGE_WRITE));
  }
#else
  static_cast<void>(fd);
  static_cast<void>(writeback);
  static_cast<void>(offset);
  static_cast<void>(n);
#endif
}

// Writes everything, in chunks, through interrupted and non-blocking writes;
// `offset`: where in the file the contents start.
bool WriteAll(int fd, const std::string& contents, Writeback writeback, off_t offset = 0) {
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  std::size_t done = 0;
  while (done < contents.size()) {
    const std::size_t n = std::min(kChunk, contents.size() - done);
    const ssize_t written = ::write(fd, contents.data() + done, n);
    if (written > 0) {
      StartWriteback(fd, writeback, offset + static_cast<off_t>(done),
                     static_cast<std::size_t>(written));
      done += static_cast<std::size_t>(written);
      continue;
    }
    if (written < 0 && errno == EINTR) continue;
    if (written < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd wait{fd, POLLOUT, 0};
      ::poll(&wait, 1, -1);
      continue;
    }
    if (written == 0) errno = EIO;
    return false;
  }
  return true;
}

// Writes a source's pieces, one reused buffer at a time.
bool WriteAll(int fd, const ContentSource& source, Writeback writeback) {
  std::string chunk;
  chunk.reserve(kContentChunk + 4096);
  off_t offset = 0;
  bool more = true;
  while (more) {
    chunk.clear();
    more = source(&chunk);
    if (!WriteAll(fd, chunk, writeback, offset)) return false;
    offset += static_cast<off_t>(chunk.size());
  }
  return true;
}

// An output's contents, written to a descriptor: a string or a source.
using ContentWriter = std::function<bool(int fd, Writeback writeback)>;

// Creates a new hidden file beside `target` (same directory, so the rename
// is atomic), with the permissions of the file it replaces. Fills *fd and
// *temporary with it and its name.
bool CreateTemporary(const std::string& shown, const std::string& target, int* fd,
                     std::string* temporary, std::string* error) {
  static std::atomic<unsigned> counter{0};  // several threads may write at once
  const std::string directory = DirectoryPart(target);
  std::string name = NamePart(target);
  if (name.size() > 200) name.resize(200);  // stay below NAME_MAX with the suffix
  struct stat existing {};
  const bool replaces = ::stat(target.c_str(), &existing) == 0 && S_ISREG(existing.st_mode);
  *fd = -1;
  for (int attempt = 0; attempt < 1000 && *fd < 0; ++attempt) {
    *temporary = directory + "." + name + ".tmp." + std::to_string(static_cast<long>(::getpid())) +
                 "." + std::to_string(counter++);
    *fd = ::open(temporary->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (*fd >= 0) RegisterTemporary(*temporary);
    if (*fd < 0 && errno != EEXIST) {
      *error = shown + ": cannot create a temporary file in " +
               (directory.empty() ? std::string("the current directory") : directory) + ": " +
               Errno();
      return false;
    }
  }
  if (*fd < 0) {
    *error = shown + ": cannot create a temporary file: " + Errno();
    return false;
  }
  if (replaces) {
    // Owner and mode of the file replaced, as far as this user may set
    // them (an unprivileged user cannot give a file away: no error).
    const bool owned = ::fchown(*fd, existing.st_uid, existing.st_gid) == 0;
    const bool moded = ::fchmod(*fd, existing.st_mode & 07777) == 0;
    static_cast<void>(owned);
    static_cast<void>(moded);
  }
  return true;
}

// Syncs and closes a written temporary file; on failure removes it.
bool FinishTemporary(const std::string& shown, int fd, const std::string& temporary,
                     std::string* error) {
  if (::fsync(fd) != 0) {
    *error = shown + ": write failed: " + Errno();
    ::close(fd);
    RemoveTemporary(temporary);
    return false;
  }
  if (::close(fd) != 0) {
    *error = shown + ": write failed: " + Errno();
    RemoveTemporary(temporary);
    return false;
  }
  return true;
}

// Writes `contents` to a new temporary file beside `target` and syncs it.
// Fills *temporary with its name.
bool WriteTemporary(const std::string& shown, const std::string& target,
                    const ContentWriter& contents, std::string* temporary, std::string* error) {
  int fd = -1;
  if (!CreateTemporary(shown, target, &fd, temporary, error)) return false;
  if (!contents(fd, Writeback::kStartEarly)) {
    *error = shown + ": write failed: " + Errno();
    ::close(fd);
    RemoveTemporary(*temporary);
    return false;
  }
  return FinishTemporary(shown, fd, *temporary, error);
}

bool WriteStream(const std::string& shown, const OutputTarget& target,
                 const ContentWriter& contents, std::string* error) {
  if (target.kind == OutputTarget::Kind::kDescriptor) {
    std::fflush(nullptr);  // anything this process printed comes first
    if (::fcntl(target.fd, F_GETFD) < 0) {
      *error = shown + ": descriptor " + std::to_string(target.fd) + " is not open";
      return false;
    }
    if (!contents(target.fd, Writeback::kAtClose)) {
      NoteOutputWriteFailed();
      *error = shown + ": write failed: " + Errno();
      return false;
    }
    return true;
  }
  // Opening a FIFO for writing waits for a reader.
  const int fd = ::open(target.path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    *error = shown + ": cannot open for writing: " + Errno();
    return false;
  }
  const bool ok = contents(fd, Writeback::kAtClose);
  if (!ok) NoteOutputWriteFailed();
  const std::string why = Errno();
  if (::close(fd) != 0 || !ok) {
    *error = shown + ": write failed: " + (ok ? Errno() : why);
    return false;
  }
  return true;
}

bool SyncDirectory(const std::string& directory, std::string* error) {
  const std::string name = directory.empty() ? "." : directory;
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    *error = name + ": cannot open the directory to sync it: " + Errno();
    return false;
  }
  // Some file systems cannot sync a directory (EINVAL); that is no error.
  const bool ok = ::fsync(fd) == 0 || errno == EINVAL;
  const std::string why = Errno();
  ::close(fd);
  if (!ok) *error = name + ": cannot sync the directory: " + why;
  return ok;
}

}  // namespace

void RemoveTemporaryFiles() {
  for (TemporarySlot& slot : temporary_slots) {
    if (slot.state.load() == kHolding) ::unlink(slot.path);
  }
}

void RemoveTemporaryFilesOnSignals() {
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action {};
    if (::sigaction(signal_number, nullptr, &action) != 0 || action.sa_handler == SIG_IGN) {
      continue;  // (nohup, a background job's SIGINT: left ignored)
    }
    action = {};
    action.sa_handler = RemoveTemporariesAndEnd;
    sigemptyset(&action.sa_mask);
    ::sigaction(signal_number, &action, nullptr);
  }
}

bool OutputReaderGone() { return output_reader_gone.load(); }

void NoteOutputWriteFailed() {
  if (errno == EPIPE) output_reader_gone.store(true);
}

bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error) {
  *target = OutputTarget();
  if (path.empty()) {
    *error = "an output path is empty";
    return false;
  }
  if (path == "-") {
    target->kind = OutputTarget::Kind::kDescriptor;
    target->fd = STDOUT_FILENO;
    target->path = path;
    return true;
  }
  std::string current = path;
  for (int hop = 0; hop <= kMaxSymlinkHops; ++hop) {
    target->path = current;
    if (IsOwnDescriptorPath(current, &target->fd)) {
      target->kind = OutputTarget::Kind::kDescriptor;
      return true;
    }
    struct stat st {};
    if (::lstat(current.c_str(), &st) != 0) {
      if (errno == ENOENT) {  // a new file (its directory is checked on creation)
        target->kind = OutputTarget::Kind::kReplace;
        return true;
      }
      *error = path + ": cannot examine" +
               (current == path ? std::string() : " its target " + current) + ": " + Errno();
      return false;
    }
    if (S_ISLNK(st.st_mode)) {
      std::string link(static_cast<std::size_t>(st.st_size > 0 ? st.st_size : 255) + 1, '\0');
      ssize_t n = 0;
      while ((n = ::readlink(current.c_str(), &link[0], link.size())) >= 0 &&
             static_cast<std::size_t>(n) == link.size()) {
        link.resize(2 * link.size());
      }
      if (n <= 0) {
        *error = path + ": cannot read the symbolic link " + current + ": " + Errno();
        return false;
      }
      link.resize(static_cast<std::size_t>(n));
      // A relative target is relative to the directory holding the link.
      current = link[0] == '/' ? link : DirectoryPart(current) + link;
      continue;
    }
    if (S_ISREG(st.st_mode)) {
      target->kind = OutputTarget::Kind::kReplace;
      return true;
    }
    if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) {
      target->kind = OutputTarget::Kind::kStream;
      return true;
    }
    const std::string what = S_ISDIR(st.st_mode)    ? "a directory"
                             : S_ISSOCK(st.st_mode) ? "a socket"
                             : S_ISBLK(st.st_mode)  ? "a block device"
                                                    : "not a file";
    *error = path + (current == path ? "" : " (-> " + current + ")") + " is " + what +
             "; an output must be a regular file, a FIFO or a character device";
    return false;
  }
  *error = path + ": more than " + std::to_string(kMaxSymlinkHops) +
           " levels of symbolic links";
  return false;
}

bool SameFile(const std::string& input, const std::string& output) {
  OutputTarget a, b;
  std::string ignored;
  if (!ResolveOutput(input, &a, &ignored)) a.path = input;
  if (!ResolveOutput(output, &b, &ignored)) b.path = output;
  const bool a_fd = a.kind == OutputTarget::Kind::kDescriptor;
  const bool b_fd = b.kind == OutputTarget::Kind::kDescriptor;
  if (a_fd && b_fd && a.fd == b.fd) return true;
  if (!a_fd && !b_fd && Normal(a.path) == Normal(b.path)) return true;
  struct stat sa {}, sb {};
  const bool have_a = a_fd ? ::fstat(a.fd, &sa) == 0 : ::stat(input.c_str(), &sa) == 0;
  const bool have_b = b_fd ? ::fstat(b.fd, &sb) == 0 : ::stat(output.c_str(), &sb) == 0;
  return have_a && have_b && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino &&
         !S_ISCHR(sa.st_mode);
}

namespace {

bool WriteAllAtomically(const std::vector<std::string>& paths,
                        const std::vector<ContentWriter>& contents, std::string* error) {
  std::vector<OutputTarget> targets(paths.size());
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (!ResolveOutput(paths[i], &targets[i], error)) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (SameFile(paths[j], paths[i])) {
        *error = paths[j] + " and " + paths[i] +
                 " are the same file; give each output its own path";
        return false;
      }
    }
  }
  std::vector<std::string> temporaries(paths.size());
  auto remove_temporaries = [&](std::size_t from) {
    for (std::size_t j = from; j < temporaries.size(); ++j) {
      if (!temporaries[j].empty()) RemoveTemporary(temporaries[j]);
    }
  };
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (targets[i].kind != OutputTarget::Kind::kReplace) continue;
    if (!WriteTemporary(paths[i], targets[i].path, contents[i], &temporaries[i], error)) {
      temporaries[i].clear();
      remove_temporaries(0);
      return false;
    }
  }
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (targets[i].kind == OutputTarget::Kind::kReplace) continue;
    if (!WriteStream(paths[i], targets[i], contents[i], error)) {
      remove_temporaries(0);
      return false;
    }
  }
  std::set<std::string> directories;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (targets[i].kind != OutputTarget::Kind::kReplace) continue;
    if (std::rename(temporaries[i].c_str(), targets[i].path.c_str()) != 0) {
      *error = paths[i] + ": cannot rename the temporary file into place: " + Errno();
      remove_temporaries(i);
      return false;
    }
    UnregisterTemporary(temporaries[i]);
    temporaries[i].clear();
    directories.insert(DirectoryPart(targets[i].path));
  }
  for (const std::string& directory : directories) {
    if (!SyncDirectory(directory, error)) return false;
  }
  return true;
}

}  // namespace

bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error) {
  return WriteAllAtomically({path}, {[&contents](int fd, Writeback writeback) { return WriteAll(fd, contents, writeback); }},
                            error);
}

bool WriteFileAtomically(const std::string& path, const ContentSource& source,
                         std::string* error) {
  return WriteAllAtomically({path}, {[&source](int fd, Writeback writeback) { return WriteAll(fd, source, writeback); }}, error);
}

bool WriteFilesAtomically(const std::vector<std::string>& paths,
                          const std::vector<std::string>& contents,
                          std::string* error) {
  if (paths.size() != contents.size()) {
    *error = "internal error: " + std::to_string(paths.size()) + " output paths for " +
             std::to_string(contents.size()) + " contents";
    return false;
  }
  std::vector<ContentWriter> writers;
  for (const std::string& text : contents) {
    writers.push_back([&text](int fd, Writeback writeback) { return WriteAll(fd, text, writeback); });
  }
  return WriteAllAtomically(paths, writers, error);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) ::close(fd_);
  if (!temporary_.empty()) RemoveTemporary(temporary_);
}

bool AtomicFileWriter::Open(const std::string& shown, const std::string& target,
                            std::string* error) {
  shown_ = shown;
  target_ = target;
  offset_ = 0;
  if (!CreateTemporary(shown_, target_, &fd_, &temporary_, error)) {
    temporary_.clear();
    return false;
  }
  return true;
}

bool AtomicFileWriter::Usable(std::string* error) const {
  if (failed_) {
    *error = shown_ + ": write failed earlier; the output is incomplete";
  } else if (fd_ < 0) {
    *error = shown_ + ": write failed: the file is not open";
  }
  return !failed_ && fd_ >= 0;
}

bool AtomicFileWriter::Write(const std::string& contents, std::string* error) {
  if (!Usable(error)) return false;
  if (!WriteAll(fd_, contents, Writeback::kStartEarly, offset_)) {
    *error = shown_ + ": write failed: " + Errno();
    failed_ = true;  // a file missing this piece is never put in place
    return false;
  }
  offset_ += static_cast<off_t>(contents.size());
  return true;
}

bool AtomicFileWriter::Commit(std::string* error) {
  if (!Usable(error)) return false;
  const int fd = fd_;
  fd_ = -1;
  if (!FinishTemporary(shown_, fd, temporary_, error)) {
    temporary_.clear();  // removed
    return false;
  }
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0) {
    *error = shown_ + ": cannot rename the temporary file into place: " + Errno();
    return false;  // the destructor removes it
  }
  UnregisterTemporary(temporary_);
  temporary_.clear();
  return SyncDirectory(DirectoryPart(target_), error);
}

}  // namespace internal
}  // namespace cradle
