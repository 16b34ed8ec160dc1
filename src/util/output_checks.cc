#include "util/output_checks.h"

#include <sys/stat.h>

#include <filesystem>
#include <system_error>

#include "util/atomic_file.h"

namespace cradle {
namespace internal {

bool CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs,
                              const std::vector<NamedPath>& outputs, std::string* error) {
  for (const NamedPath& out : outputs) {
    for (const NamedPath& in : inputs) {
      if (in.path.empty() || !SameFile(in.path, out.path)) continue;
      *error = out.option + " " + out.path + " and " + in.option + " " + in.path +
               " are the same file; the run would overwrite its input (nothing was written)";
      return false;
    }
  }
  return true;
}

bool CheckOutputsAreDistinct(const std::vector<NamedPath>& outputs, std::string* error) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (!SameFile(outputs[j].path, outputs[i].path)) continue;
      *error = outputs[j].option + " " + outputs[j].path + " and " + outputs[i].option + " " +
               outputs[i].path +
               " are the same file; give each output its own path (nothing was written)";
      return false;
    }
  }
  return true;
}

bool CheckOutputsAreWritable(const std::vector<NamedPath>& outputs, std::string* error) {
  for (const NamedPath& out : outputs) {
    OutputTarget target;
    std::string why;
    if (!ResolveOutput(out.path, &target, &why)) {
      *error = out.option + ": " + why;
      return false;
    }
    // A file is created in its directory, which must be there.
    if (target.kind != OutputTarget::Kind::kReplace) continue;
    const std::filesystem::path directory = std::filesystem::path(target.path).parent_path();
    std::error_code ec;
    if (!directory.empty() && !std::filesystem::is_directory(directory, ec)) {
      *error = out.option + ": " + out.path + ": the directory " + directory.string() +
               " does not exist";
      return false;
    }
  }
  return true;
}

bool CheckOutputsAreFiles(const std::vector<NamedPath>& outputs, std::string* error) {
  for (const NamedPath& out : outputs) {
    OutputTarget target;
    std::string why;
    if (!ResolveOutput(out.path, &target, &why)) {
      *error = out.option + ": " + why;
      return false;
    }
    if (target.kind == OutputTarget::Kind::kReplace) continue;
    struct stat st {};
    const bool fifo = target.kind == OutputTarget::Kind::kStream &&
                      ::stat(target.path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
    // A character device (/dev/null) is written through harmlessly.
    if (target.kind == OutputTarget::Kind::kStream && !fifo) continue;
    *error = out.option + ": " + out.path +
             (fifo ? " is a FIFO" : " is a standard stream or a descriptor") +
             "; give a regular file's path (nothing was written)";
    return false;
  }
  return true;
}

bool CheckOutputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                  std::string* error) {
  return CheckOutputsAreNotInputs(inputs, outputs, error) &&
         CheckOutputsAreDistinct(outputs, error) && CheckOutputsAreWritable(outputs, error);
}

}  // namespace internal
}  // namespace cradle
