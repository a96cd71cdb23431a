#pragma once
// The simulated rig's own random numbers, so that a seed gives the same samples with every
// compiler and standard library (std::normal_distribution's algorithm is implementation-defined).
//
//  - SplitMix64 (Steele, Lea, Flood 2014) expands the 64-bit seed into the generator state.
//  - xoshiro256** (Blackman, Vigna 2018) generates the stream.
//  - Gaussian numbers by the ziggurat method (Marsaglia, Tsang 2000, "The ziggurat method for
//    generating random variables", J. Stat. Softw. 5(8)), 256 layers of area v under
//    f(x) = exp(-x^2 / 2): about 99 % of the samples cost one 64-bit draw, a table look-up, a
//    multiplication and a comparison; the rest test the wedge with one exp(), and the tail
//    beyond r is Marsaglia's (1964) exact method. The method is exact, not an approximation:
//    its rejections make the density f up to the rounding of the tables.
// Everything is inline, noexcept and allocation-free: it runs in SimRig::write(). The tables are
// built once, at the first construction of an Rng (never in the tick).

#include <cmath>
#include <cstdint>
#include <numbers>

namespace jointrig {

/// The 256-layer ziggurat of the standard normal's right half (Marsaglia, Tsang 2000).
struct ZigguratTables {
  static constexpr int kLayers = 256;
  static constexpr double kR = 3.6541528853610088;  ///< where the tail starts, x[1]

  /// Layer i (height f[i] to f[i+1]) is the box [0, x[i]]; x[0] = v / f(r) makes the base
  /// layer's box plus the tail beyond r of area v too. x[256] = 0, f = exp(-x^2 / 2).
  double x[kLayers + 1]{};
  double f[kLayers + 1]{};

  ZigguratTables() noexcept {
    auto density = [](double v) { return std::exp(-0.5 * v * v); };
    // v = r f(r) + the tail's area, int_r^inf f = sqrt(pi / 2) erfc(r / sqrt 2).
    const double v = kR * density(kR) +
                     std::sqrt(0.5 * std::numbers::pi) * std::erfc(kR * std::numbers::sqrt2 * 0.5);
    x[0] = v / density(kR);
    x[1] = kR;
    for (int i = 1; i < kLayers - 1; ++i) {
      x[i + 1] = std::sqrt(-2.0 * std::log(v / x[i] + density(x[i])));
    }
    x[kLayers] = 0.0;
    for (int i = 0; i <= kLayers; ++i) f[i] = density(x[i]);
  }

  static const ZigguratTables& get() noexcept {
    static const ZigguratTables tables;
    return tables;
  }
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) noexcept { reseed(seed); }

  void reseed(std::uint64_t seed) noexcept {
    std::uint64_t z = seed;
    for (auto& s : s_) s = splitmix64(z);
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

  /// Standard normal N(0, 1), by the ziggurat.
  double gaussian() noexcept {
    const ZigguratTables& t = *zig_;
    for (;;) {
      const std::uint64_t bits = next();
      const auto i = static_cast<int>(bits & 0xffU);                       // the layer
      const double u = static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1), other bits
      const double x = u * t.x[i];
      if (std::abs(x) < t.x[i + 1]) return x;  // under the curve for certain
      if (i == 0) return u < 0.0 ? -tail() : tail();
      // In the wedge between the box and the curve: accept below f(x).
      if (t.f[i] + uniform() * (t.f[i + 1] - t.f[i]) < std::exp(-0.5 * x * x)) return x;
    }
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

  // |x| beyond r (Marsaglia 1964): x = r + e1 / r, accepted when 2 e2 > (e1 / r)^2, with e1, e2
  // exponential. 1 - uniform() is in (0, 1], so the log is finite.
  double tail() noexcept {
    constexpr double r = ZigguratTables::kR;
    for (;;) {
      const double a = -std::log(1.0 - uniform()) / r;
      const double b = -std::log(1.0 - uniform());
      if (b + b > a * a) return r + a;
    }
  }

  std::uint64_t s_[4] = {};
  const ZigguratTables* zig_ = &ZigguratTables::get();
};

}  // namespace jointrig
