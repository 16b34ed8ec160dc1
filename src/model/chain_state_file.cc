#include "cradle/chain_state_file.h"

#include "util/atomic_file.h"
#include "util/csv.h"

namespace cradle {

namespace {

void AppendRow(double t, const std::vector<double>& value, const std::vector<double>* std,
               const std::uint32_t* flags, std::string* out) {
  using internal::FormatNumber;
  *out += FormatNumber(t);
  for (double v : value) *out += "," + FormatNumber(v);
  if (std != nullptr) {
    for (double v : *std) *out += "," + FormatNumber(v);
  }
  if (flags != nullptr) *out += "," + std::to_string(*flags);
  *out += "\n";
}

}  // namespace

std::string FormatChainStateFile(const ChainStateTrajectory& trajectory) {
  std::string text = trajectory.layout.Header(trajectory.has_std, trajectory.has_flags) + "\n";
  for (std::size_t row = 0; row < trajectory.t.size(); ++row) {
    AppendRow(trajectory.t[row], trajectory.value[row],
              trajectory.has_std ? &trajectory.std[row] : nullptr,
              trajectory.has_flags ? &trajectory.flags[row] : nullptr, &text);
  }
  return text;
}

void AppendChainStateRow(const ChainStateRow& row, bool has_std, bool has_flags,
                         std::string* out) {
  AppendRow(row.t, row.value, has_std ? &row.std : nullptr, has_flags ? &row.flags : nullptr,
            out);
}

bool WriteChainStateFile(const std::string& path, const ChainStateTrajectory& trajectory,
                         std::string* error) {
  return internal::WriteFileAtomically(path, FormatChainStateFile(trajectory), error);
}

}  // namespace cradle
