#include "util/output_stream.h"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

namespace cradle {
namespace internal {

OutputStream::~OutputStream() {
  if (own_fd_ && fd_ >= 0) ::close(fd_);
}

bool OutputStream::Open(const std::string& path, std::string* error) {
  path_ = path;
  if (!ResolveOutput(path, &target_, error)) return false;
  switch (target_.kind) {
    case OutputTarget::Kind::kReplace:
      pending_.reserve(kContentChunk + 4096);
      return file_.Open(path, target_.path, error);
    case OutputTarget::Kind::kDescriptor:
      fd_ = target_.fd;
      return true;
    case OutputTarget::Kind::kStream:
      fd_ = ::open(target_.path.c_str(), O_WRONLY | O_CLOEXEC);
      if (fd_ < 0) {
        *error = path + ": cannot open for writing: " + std::strerror(errno);
        return false;
      }
      own_fd_ = true;
      return true;
  }
  return false;
}

bool OutputStream::Write(const std::string& text, std::string* error) {
  if (target_.kind == OutputTarget::Kind::kReplace) {
    pending_ += text;
    if (pending_.size() < kContentChunk) return true;
    const bool ok = file_.Write(pending_, error);
    pending_.clear();
    return ok;
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      NoteOutputWriteFailed();
      *error = (path_ == "-" ? std::string("stdout") : path_) +
               ": write failed: " + std::strerror(errno);
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool OutputStream::Commit(std::string* error) {
  if (target_.kind == OutputTarget::Kind::kReplace) {
    // (After a failed piece both fail: the file is never put in place.)
    return file_.Write(pending_, error) && file_.Commit(error);
  }
  return true;
}

}  // namespace internal
}  // namespace cradle
