// Internal: seeded random draws that are the same on every platform.
// std::mt19937_64's output sequence is fixed by the standard; the standard
// distributions are not, so uniform and Gaussian draws are made here.
#ifndef CRADLE_SRC_RANDOM_H_
#define CRADLE_SRC_RANDOM_H_

#include <cmath>
#include <cstdint>
#include <random>

namespace cradle {
namespace internal {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1), 53 random bits.
  double Uniform() {
    return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
  }

  // Standard normal by Box-Muller; consumes two uniforms per draw.
  double Gaussian() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.28318530717958647692 * u2);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_RANDOM_H_
