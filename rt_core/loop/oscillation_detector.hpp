#pragma once
// Growing-oscillation detector for the torsion torque (the supervisor's "instability" trip).
//
// The signal is high-passed against a slow baseline b (first-order low pass with cutoff w_b):
//     b_k = b_{k-1} + alpha (x_k - b_{k-1}),  alpha = 1 - exp(-w_b Ts),   d_k = x_k - b_k,
// so that steps, ramps and the reference's operating point are not oscillations. d is cut into
// half-cycles by a Schmitt trigger with hysteresis h: a positive half-cycle starts when d > +h
// and ends when d < -h (and the other way round), so noise below h forms no half-cycles at all.
// Each half-cycle's peak |d| is compared with the peak of the previous half-cycle of the SAME
// sign, one full cycle earlier (so an offset left by the baseline cannot make alternate
// half-cycles look like growth). When `growing_half_cycles` half-cycles in a row have grown by
// at least `growth_ratio` over a cycle, the oscillation is declared unstable (latched until
// reset()). A half-cycle that lasts longer than `max_half_cycle_s` ends the count.
//
// Why it trips before the limit: it needs 2 half-cycles above h to have something to compare and
// then `growing_half_cycles` growing ones. An oscillation growing by g per half-cycle is declared
// unstable at an amplitude of about h g^(2 + growing_half_cycles): with the defaults (h = 2 % of
// the torque limit, 4 half-cycles) that is below the limit for any g < 50^(1/6) = 1.9 per
// half-cycle (3.7 per cycle); faster growth is caught by the limit itself.
// Why a damped response does not trip: its same-sign peaks shrink from cycle to cycle.
// Limits: an oscillation slower than about w_b is attenuated by the baseline; a sweep whose
// amplitude grows by more than growth_ratio per cycle (a fast chirp through a resonance) looks
// like instability, so such experiments may disable the detector.
//
// step() is noexcept, allocation-free and costs a handful of flops.

#include <cstdint>

namespace jointrig {

class OscillationDetector {
 public:
  struct Params {
    double period_s = 125e-6;               ///< sample period Ts [s]
    double hysteresis = 0.6;                ///< Schmitt-trigger half-width h [signal units]
    double growth_ratio = 1.1;              ///< minimum growth of a same-sign peak per cycle
    std::uint32_t growing_half_cycles = 4;  ///< consecutive growing half-cycles to trip
    double baseline_cutoff_rad_s = 6.283185307179586;  ///< w_b of the baseline low pass [rad/s]
    double max_half_cycle_s = 0.5;  ///< a longer half-cycle is not an oscillation [s]
    bool enabled = true;

    /// Throws std::invalid_argument naming the field ("instability.hysteresis", ...).
    void validate() const;
  };

  explicit OscillationDetector(const Params& params);

  /// Feeds one sample; returns true once the oscillation is declared unstable (latched).
  bool step(double x) noexcept;
  void reset() noexcept;
  /// Turns detection on or off (Params::enabled); the history is kept.
  void set_enabled(bool enabled) noexcept { params_.enabled = enabled; }

  [[nodiscard]] bool unstable() const noexcept { return unstable_; }
  /// Peak |d| of the half-cycle that tripped the detector (0 before).
  [[nodiscard]] double trip_peak() const noexcept { return trip_peak_; }
  [[nodiscard]] std::uint32_t growing_count() const noexcept { return growing_; }

 private:
  void finish_half_cycle(int sign, double peak) noexcept;

  Params params_;
  double alpha_ = 0.0;
  std::uint32_t max_half_ticks_ = 0;

  bool started_ = false;
  double baseline_ = 0.0;
  int sign_ = 0;                      // current half-cycle: +1, -1, or 0 before the first one
  double peak_ = 0.0;                 // peak |d| of the current half-cycle
  std::uint32_t age_ = 0;             // ticks in the current half-cycle
  double last_peak_[2] = {0.0, 0.0};  // last finished peak of each sign: [0] positive, [1] negative
  std::uint32_t growing_ = 0;
  bool unstable_ = false;
  double trip_peak_ = 0.0;
};

}  // namespace jointrig
