// Internal: output files appear whole or not at all, and an output path that
// is not a regular file (a symlink, a FIFO, a terminal, /dev/stdout, "-") is
// written through, never replaced.
#ifndef CRADLE_SRC_ATOMIC_FILE_H_
#define CRADLE_SRC_ATOMIC_FILE_H_

#include <sys/types.h>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cradle {
namespace internal {

// How an output path is written.
struct OutputTarget {
  enum class Kind {
    // A regular file, or none yet: written to a temporary file in the same
    // directory, synced, renamed onto `path` and the directory synced.
    kReplace,
    // A FIFO or a character device: opened and written in place.
    kStream,
    // An open descriptor of this process: "-" (stdout) and
    // /proc/self/fd/N, /dev/fd/N, /dev/stdout, /dev/stderr.
    kDescriptor,
  };
  Kind kind = Kind::kReplace;
  // kReplace: the file that is replaced, which for a symbolic link is the
  // final target of the chain of links (relative targets resolved against
  // the directory of the link naming them), so the links stay links.
  // kStream: the path opened.
  std::string path;
  int fd = -1;  // kDescriptor
};

// Decides how `path` is written. Fails on a directory, a socket, a block
// device, a chain of more than 40 symbolic links or a path that cannot be
// examined.
bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error);

// True when writing `output` would write to the file `input` names: the same
// path after resolving symbolic links (whether or not it exists), or an
// existing file with the same st_dev and st_ino (a hard link, a link through
// another directory). A character device read and written through two
// different paths (a terminal as /dev/stdin and /dev/stdout) is not the same
// file: reading one does not overwrite the other.
bool SameFile(const std::string& input, const std::string& output);

// Writes `contents` to `path` as ResolveOutput says: a regular file is
// replaced atomically, so readers and an interrupted run see either the old
// file or the complete new one (a killed run may leave a hidden
// ".NAME.tmp.*" beside it); a replaced file keeps its permission bits.
bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error);

// Every temporary file of this process is registered from its creation
// until it is renamed into place or removed. RemoveTemporaryFiles removes
// those registered (async-signal-safe: for a signal handler, or a program
// about to die by a signal). A program calls RemoveTemporaryFilesOnSignals
// once to have SIGINT, SIGTERM and SIGHUP remove them and then end the
// process by the signal's default action (its exit status is the
// signal's); a signal the program was started ignoring stays ignored. The
// library installs no handler itself.
void RemoveTemporaryFiles();
void RemoveTemporaryFilesOnSignals();

// Whether a write to a pipe output (a FIFO, "-", a descriptor) failed
// because its reader had gone (EPIPE): a program ignoring SIGPIPE may then
// end as the signal would have ended it, quietly.
bool OutputReaderGone();
// For a writer of such an output, after a failed write (errno still its).
void NoteOutputWriteFailed();

// An output's contents produced piece by piece, so that a large file needs
// no copy of itself in memory: each call appends the next piece (about
// kContentChunk bytes, a few times that at most; *chunk is empty and has at
// least that capacity) and returns whether more pieces follow.
using ContentSource = std::function<bool(std::string* chunk)>;
inline constexpr std::size_t kContentChunk = std::size_t{1} << 20;
// WriteFileAtomically with the contents from `source`.
bool WriteFileAtomically(const std::string& path, const ContentSource& source,
                         std::string* error);

// The same for several files, which must be different files (SameFile):
// every regular file is written to its temporary name first, then the
// streams are written, and only when all succeeded are the temporary files
// renamed into place. On failure no regular file has been replaced.
bool WriteFilesAtomically(const std::vector<std::string>& paths,
                          const std::vector<std::string>& contents,
                          std::string* error);

// A regular file replaced atomically but written piece by piece, for an
// output produced over a long run: the pieces go to the hidden temporary
// file beside the target as they come (no copy of the whole in memory), and
// Commit syncs it, renames it into place and syncs the directory. Until
// Commit succeeds the target is as it was; a writer destroyed before then (a
// failed run) removes its temporary file. (A killed process may leave it,
// as WriteFileAtomically may, unless RemoveTemporaryFiles runs first.)
class AtomicFileWriter {
 public:
  AtomicFileWriter() = default;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  // `shown`: the path errors name; `target`: the file replaced (a kReplace
  // OutputTarget's path). Creates the temporary file.
  bool Open(const std::string& shown, const std::string& target, std::string* error);
  // After a failed Write, every later Write and Commit fails too.
  bool Write(const std::string& contents, std::string* error);
  bool Commit(std::string* error);

 private:
  bool Usable(std::string* error) const;  // open, and no Write has failed

  std::string shown_, target_;
  std::string temporary_;  // to remove unless committed
  int fd_ = -1;
  off_t offset_ = 0;
  bool failed_ = false;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ATOMIC_FILE_H_
