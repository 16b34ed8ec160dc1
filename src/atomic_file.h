// Internal: output files appear whole or not at all.
#ifndef CRADLE_SRC_ATOMIC_FILE_H_
#define CRADLE_SRC_ATOMIC_FILE_H_

#include <string>
#include <vector>

namespace cradle {
namespace internal {

// Writes `contents` to a temporary file beside `path`, flushes it and renames
// it onto `path`, so that readers and an interrupted run see either the old
// file or the complete new one.
bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error);

// The same for several files: every file is written to its temporary name
// first, and only when all succeeded are they renamed into place.
bool WriteFilesAtomically(const std::vector<std::string>& paths,
                          const std::vector<std::string>& contents,
                          std::string* error);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ATOMIC_FILE_H_
