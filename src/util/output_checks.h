// Internal: the checks every writer of cradle runs on its outputs before any
// work, shared by the `cradle` tool and the Python module so that both
// refuse the same cases with the same messages.
#ifndef CRADLE_SRC_OUTPUT_CHECKS_H_
#define CRADLE_SRC_OUTPUT_CHECKS_H_

#include <string>
#include <vector>

namespace cradle {
namespace internal {

// A path and what named it (a command-line option such as "--out", a
// Python argument such as "out"), for the messages.
struct NamedPath {
  std::string option, path;
};

// Fails when an output is one of the inputs, which the run would
// overwrite: the same path, or the same file through a hard or symbolic
// link (SameFile). An input with an empty path (standard input) is skipped.
bool CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs,
                              const std::vector<NamedPath>& outputs, std::string* error);

// Fails when two outputs of one run are the same file (the second would
// replace the first).
bool CheckOutputsAreDistinct(const std::vector<NamedPath>& outputs, std::string* error);

// Fails on an output that could never be written (ResolveOutput refuses it:
// a directory, a socket) or a new file whose directory does not exist.
bool CheckOutputsAreWritable(const std::vector<NamedPath>& outputs, std::string* error);

// Fails on an output that is written through rather than replaced: a FIFO,
// "-" or a descriptor of this process. A caller without a console (the
// Python module) writes files only: a FIFO would block it until a reader
// opens the other end, and "-" is the tool's name for its stdout.
bool CheckOutputsAreFiles(const std::vector<NamedPath>& outputs, std::string* error);

// The tool's checks in its order: CheckOutputsAreNotInputs,
// CheckOutputsAreDistinct, CheckOutputsAreWritable.
bool CheckOutputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                  std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_OUTPUT_CHECKS_H_
