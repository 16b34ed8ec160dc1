// Internal: an output written piece by piece. A regular file (or a symbolic
// link to one) still appears whole or not at all: the pieces go to a hidden
// temporary file (AtomicFileWriter, about a megabyte at a time), which
// Commit renames into place. A pipe, a FIFO, a terminal or "-"
// (standard output) gets each piece as soon as it is written, so a process
// reading it sees rows while they are computed.
#ifndef CRADLE_SRC_OUTPUT_STREAM_H_
#define CRADLE_SRC_OUTPUT_STREAM_H_

#include <string>

#include "util/atomic_file.h"

namespace cradle {
namespace internal {

class OutputStream {
 public:
  OutputStream() = default;
  OutputStream(const OutputStream&) = delete;
  OutputStream& operator=(const OutputStream&) = delete;
  ~OutputStream();

  bool Open(const std::string& path, std::string* error);
  bool Write(const std::string& text, std::string* error);
  // Completes the output (a regular file is written and renamed into place).
  bool Commit(std::string* error);
  // Whether pieces reach the reader as they are written.
  bool streaming() const { return target_.kind != OutputTarget::Kind::kReplace; }

 private:
  std::string path_;
  OutputTarget target_;
  AtomicFileWriter file_;  // kReplace
  std::string pending_;    // kReplace: not written to file_ yet
  int fd_ = -1;          // kStream: opened here; kDescriptor: the process's
  bool own_fd_ = false;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_OUTPUT_STREAM_H_
