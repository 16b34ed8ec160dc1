// libFuzzer target: the tactile-log parser. Any input must give a log or an
// error, never a crash; a log that parses must survive a write/read round trip.
#include <cstddef>
#include <cstdint>
#include <string>

#include "cradle/tactile_log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cradle::TactileLog log;
  std::string error;
  if (!cradle::ParseTactileLog(text, "fuzz.csv", &log, &error)) {
    if (error.empty()) __builtin_trap();  // a failure must say why
    return 0;
  }
  cradle::TactileLog again;
  if (!cradle::ParseTactileLog(cradle::FormatTactileLog(log), "again.csv", &again, &error) ||
      cradle::FormatTactileLog(again) != cradle::FormatTactileLog(log)) {
    __builtin_trap();
  }
  return 0;
}
