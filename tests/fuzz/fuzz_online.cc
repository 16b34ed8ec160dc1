// libFuzzer target: the online API fed arbitrary sample sequences (times
// that go back or repeat, missing, huge or non-finite readings, moving arms).
// It must never crash; every accepted update must give a finite estimate.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "cradle/window_estimator.h"

namespace {

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool Take(void* out, std::size_t n) {
    if (offset_ + n > size_) return false;
    std::memcpy(out, data_ + offset_, n);
    offset_ += n;
    return true;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
};

double Angle(std::uint16_t code, std::uint8_t op, Bytes* bytes) {
  if (op & 0x40) {  // a raw double: inf, NaN, huge, denormal
    double raw = 0.0;
    return bytes->Take(&raw, sizeof(raw)) ? raw : std::nan("");
  }
  return 0.2 + 2.8 * code / 65535.0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cradle::Model model;
  model.arm_radius = 0.10;
  model.arm_offset = Eigen::Vector2d(-0.60, 0.0);
  model.link_lengths = Eigen::Vector2d(0.80, 0.80);
  model.theta_std = 0.01;
  cradle::EstimatorOptions options;
  options.window_size = 5;
  options.max_iterations_per_update = 1;
  cradle::WindowEstimator estimator(model, options);
  estimator.set_report_leaving(true);
  Bytes bytes(data, size);
  double t = 0.0;
  for (int step = 0; step < 48; ++step) {
    std::uint8_t op = 0;
    std::uint16_t dt_code = 0, code1 = 0, code2 = 0;
    if (!bytes.Take(&op, 1) || !bytes.Take(&dt_code, 2) || !bytes.Take(&code1, 2) ||
        !bytes.Take(&code2, 2)) {
      break;
    }
    if (op == 0xFF) {
      estimator.Reset();
      continue;
    }
    t += (static_cast<double>(dt_code) - 2000.0) * 1e-5;  // may repeat or go back
    cradle::TactileSample sample;
    sample.t = t;
    sample.theta1 = (op & 0x01) ? std::nan("") : Angle(code1, op, &bytes);
    sample.theta2 = (op & 0x02) ? std::nan("") : Angle(code2, op & 0x7F, &bytes);
    if (op & 0x04) {
      sample.arm_offset = Eigen::Vector2d(-0.6 + 1e-4 * (code1 % 100), 1e-4 * (code2 % 100));
    }
    if (op & 0x08) sample.theta2 = sample.theta1 + 1e-4 * (code2 % 10);  // near singular
    std::string error;
    if (!estimator.Update(sample, &error)) {
      if (error.empty()) __builtin_trap();
      continue;
    }
    cradle::SampleEstimate newest;
    if (!estimator.CalculateEstimate(&newest)) __builtin_trap();
    for (int c = 0; c < cradle::kNumStateColumns; ++c) {
      if (!std::isfinite(newest.row.value[c]) || !std::isfinite(newest.row.std[c])) {
        __builtin_trap();
      }
    }
    for (const cradle::SampleEstimate& leaving : estimator.TakeLeavingEstimates()) {
      for (double v : leaving.row.value) {
        if (!std::isfinite(v)) __builtin_trap();
      }
    }
  }
  return 0;
}
