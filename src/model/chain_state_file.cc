#include "cradle/chain_state_file.h"

#include "util/atomic_file.h"
#include "util/csv.h"

namespace cradle {

std::string FormatChainStateFile(const ChainStateTrajectory& trajectory) {
  using internal::FormatNumber;
  std::string text = trajectory.layout.Header(trajectory.has_std, trajectory.has_flags) + "\n";
  for (std::size_t row = 0; row < trajectory.t.size(); ++row) {
    text += FormatNumber(trajectory.t[row]);
    for (double v : trajectory.value[row]) text += "," + FormatNumber(v);
    if (trajectory.has_std) {
      for (double v : trajectory.std[row]) text += "," + FormatNumber(v);
    }
    if (trajectory.has_flags) text += "," + std::to_string(trajectory.flags[row]);
    text += "\n";
  }
  return text;
}

bool WriteChainStateFile(const std::string& path, const ChainStateTrajectory& trajectory,
                         std::string* error) {
  return internal::WriteFileAtomically(path, FormatChainStateFile(trajectory), error);
}

}  // namespace cradle
