#include "atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <unistd.h>

namespace cradle {
namespace internal {
namespace {

// A hidden name beside the final one (the same directory, so that the
// rename is atomic), unique per process.
std::string TemporaryName(const std::string& path) {
  const std::string::size_type slash = path.rfind('/');
  const std::string directory = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  return directory + "." + name + ".tmp." + std::to_string(static_cast<long>(::getpid()));
}

bool WriteTemporary(const std::string& path, const std::string& contents,
                    std::string* error) {
  const std::string temporary = TemporaryName(path);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      *error = path + ": cannot open for writing: " + std::strerror(errno);
      return false;
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      *error = path + ": write failed: " + std::strerror(errno);
      out.close();
      std::remove(temporary.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error) {
  return WriteFilesAtomically({path}, {contents}, error);
}

bool WriteFilesAtomically(const std::vector<std::string>& paths,
                          const std::vector<std::string>& contents,
                          std::string* error) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (!WriteTemporary(paths[i], contents[i], error)) {
      for (std::size_t j = 0; j < i; ++j) {
        std::remove(TemporaryName(paths[j]).c_str());
      }
      return false;
    }
  }
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (std::rename(TemporaryName(paths[i]).c_str(), paths[i].c_str()) != 0) {
      *error = paths[i] + ": cannot rename temporary file into place: " +
               std::strerror(errno);
      for (std::size_t j = i; j < paths.size(); ++j) {
        std::remove(TemporaryName(paths[j]).c_str());
      }
      return false;
    }
  }
  return true;
}

}  // namespace internal
}  // namespace cradle
