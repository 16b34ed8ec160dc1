// libFuzzer target: the online API fed arbitrary sample sequences (times
// that go back or repeat, gaps, missing, stuck, huge or non-finite readings,
// outliers, the singular configuration, moving arms, resets) under varied
// settings. It must never crash; every accepted update must give a finite
// estimate. Each input is kept cheap (a window of 2-4 samples, one or two
// iterations per update, at most 16 samples: an update costs about 1.5 ms
// under the sanitizers and the fuzzer's instrumentation, and the cost grows
// with the window), so that a minute of fuzzing runs thousands of inputs
// through the estimator's states instead of a few hundred long ones.
//
// Input layout (tests/fuzz/online_seeds.py writes the seed corpus):
//   byte 0: settings
//     bits 0-1  window size 2 + (bits % 3)
//     bit 2     links of 0.4 m (else 0.8 m): contacts reach the link ends
//     bit 3     2 iterations per update (else 1)
//     bit 4     report the samples leaving the window (fixed-lag output)
//     bit 5     fixed motion PSD (else chosen from the readings)
//     bit 6     no robust loss
//     bit 7     stuck_seconds = 0.05 s (else 2 s), so short inputs reach it
//   then per sample 7 bytes: op, dt code (u16), code1, code2 (u16, angle
//   0.2 + 2.8 code / 65535 rad), and with op bit 6 one raw double per
//   reading present. op == 0xFF resets the estimator. Otherwise op bits:
//     0: no theta1   1: no theta2   2: arm offset from code1, code2
//     3: theta2 = theta1 + 1e-4 (code2 % 10): the singular configuration
//     4: repeat the previous readings exactly (a stuck sensor)
//     5: an outlier of +-(0.1 + code2 / 65535) rad on theta1
//     6: raw doubles (inf, NaN, huge, denormal) for the readings
//   t advances by (dt - 2000) * 1e-5 s: it may repeat (dt = 2000), go back,
//   or jump by up to 0.63 s (a gap).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "cradle/window_estimator.h"

namespace {

constexpr int kMaxSamples = 16;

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

double Angle(std::uint16_t code) { return 0.2 + 2.8 * code / 65535.0; }

double Raw(Bytes* bytes) {
  double raw = 0.0;
  return bytes->Take(&raw, sizeof(raw)) ? raw : std::nan("");
}

void CheckFinite(const cradle::SampleEstimate& estimate) {
  for (int c = 0; c < cradle::kNumStateColumns; ++c) {
    if (!std::isfinite(estimate.row.value[c]) || !std::isfinite(estimate.row.std[c])) {
      __builtin_trap();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes bytes(data, size);
  std::uint8_t settings = 0;
  if (!bytes.Take(&settings, 1)) return 0;
  cradle::Model model;
  model.arm_radius = 0.10;
  model.arm_offset = Eigen::Vector2d(-0.60, 0.0);
  model.link_lengths = (settings & 0x04) ? Eigen::Vector2d(0.40, 0.40) : Eigen::Vector2d(0.80, 0.80);
  model.theta_std = 0.01;
  cradle::EstimatorOptions options;
  options.window.size = 2 + (settings & 0x03) % 3;
  options.window.max_iterations_per_update = (settings & 0x08) ? 2 : 1;
  if (settings & 0x20) options.prior.motion_psd = 1.0;
  if (settings & 0x40) options.residuals.huber_width = 0.0;
  options.stuck_seconds = (settings & 0x80) ? 0.05 : 2.0;
  cradle::WindowEstimator estimator(model, options);
  estimator.set_report_leaving((settings & 0x10) != 0);

  double t = 0.0;
  double last1 = 2.356, last2 = 0.785;
  for (int step = 0; step < kMaxSamples; ++step) {
    std::uint8_t op = 0;
    std::uint16_t dt_code = 0, code1 = 0, code2 = 0;
    if (!bytes.Take(&op, 1) || !bytes.Take(&dt_code, 2) || !bytes.Take(&code1, 2) ||
        !bytes.Take(&code2, 2)) {
      break;
    }
    if (op == 0xFF) {
      estimator.Reset();
      if (estimator.initialized()) __builtin_trap();
      continue;
    }
    t += (static_cast<double>(dt_code) - 2000.0) * 1e-5;
    cradle::TactileSample sample;
    sample.t = t;
    double theta1 = (op & 0x40) ? Raw(&bytes) : Angle(code1);
    double theta2 = (op & 0x40) ? Raw(&bytes) : Angle(code2);
    if (op & 0x08) theta2 = theta1 + 1e-4 * (code2 % 10);
    if (op & 0x10) {
      theta1 = last1;
      theta2 = last2;
    }
    if (op & 0x20) theta1 += ((code2 & 1) ? 1.0 : -1.0) * (0.1 + code2 / 65535.0);
    sample.theta1 = (op & 0x01) ? std::nan("") : theta1;
    sample.theta2 = (op & 0x02) ? std::nan("") : theta2;
    if (op & 0x04) {
      sample.arm_offset = Eigen::Vector2d(-0.6 + 1e-4 * (code1 % 100), 1e-4 * (code2 % 100));
    }
    last1 = theta1;
    last2 = theta2;
    std::string error;
    if (!estimator.Update(sample, &error)) {
      if (error.empty()) __builtin_trap();
      continue;
    }
    if (!estimator.initialized()) __builtin_trap();
    cradle::SampleEstimate newest;
    if (!estimator.CalculateEstimate(&newest)) __builtin_trap();
    CheckFinite(newest);
    for (const cradle::SampleEstimate& leaving : estimator.TakeLeavingEstimates()) {
      CheckFinite(leaving);
    }
  }
  // The oldest sample still in the window, smoothed by the rest.
  if (estimator.initialized() && estimator.window_samples() > 0) {
    cradle::SampleEstimate oldest;
    if (!estimator.CalculateEstimate(0, &oldest)) __builtin_trap();
    CheckFinite(oldest);
  }
  return 0;
}
