#pragma once
// The simulated rig's own random numbers, so that a seed gives the same samples with every
// compiler and standard library (std::normal_distribution's algorithm is implementation-defined).
//
//  - SplitMix64 (Steele, Lea, Flood 2014) expands the 64-bit seed into the generator state.
//  - xoshiro256** (Blackman, Vigna 2018) generates the stream.
//  - Gaussian numbers by Marsaglia's polar method: a rejection loop on two uniforms, then one log
//    and one sqrt; it yields pairs, the second is kept for the next call.
// Everything is inline, noexcept and allocation-free: it runs in SimRig::write().

#include <cmath>
#include <cstdint>

namespace jointrig {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) noexcept { reseed(seed); }

  void reseed(std::uint64_t seed) noexcept {
    std::uint64_t z = seed;
    for (auto& s : s_) s = splitmix64(z);
    has_spare_ = false;
  }

  /// A generator with the given xoshiro256** state (for the reference test vectors).
  static Rng from_state(std::uint64_t s0, std::uint64_t s1, std::uint64_t s2,
                        std::uint64_t s3) noexcept {
    Rng r;
    r.s_[0] = s0;
    r.s_[1] = s1;
    r.s_[2] = s2;
    r.s_[3] = s3;
    return r;
  }

  /// One SplitMix64 step: advances z and returns the next output.
  static std::uint64_t splitmix64(std::uint64_t& z) noexcept {
    std::uint64_t r = (z += 0x9e3779b97f4a7c15ULL);
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31);
  }

  /// Uniform 64-bit integer (xoshiro256**).
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  /// Standard normal N(0, 1), Marsaglia's polar method.
  double gaussian() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0;
    double v = 0.0;
    double s = 0.0;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

  std::uint64_t s_[4] = {};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace jointrig
