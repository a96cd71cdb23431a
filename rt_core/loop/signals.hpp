#pragma once
// Reference and disturbance profiles of the experiments: functions of time built outside the
// tick (they may allocate there) and evaluated in it, allocation-free, by operator()(t).
//
// Every signal is offset + shape(t), the shape zero before its start_s:
//   step       shape = A                                         t >= t0
//   pulse      shape = A                                         t0 <= t < t0 + w
//   square     shape = high for the first duty * T of each period T, else low     t >= t0
//   ramp       shape = r * min(t - t0, d)  (d = 0: no end)       t >= t0
//   chirp      shape = A sin(phi(tau)), tau = t - t0 in [0, d), swept from f0 to f1:
//                linear  phi = 2 pi (f0 tau + (f1 - f0) tau^2 / (2 d))
//                log     phi = 2 pi f0 d / ln(f1/f0) ((f1/f0)^(tau/d) - 1)
//   multisine  shape = sum_k a_k sin(2 pi f_k tau + phi_k), tau in [0, d) (d = 0: no end);
//              multisine_schroeder() takes every harmonic of 1/T in [f_min, f_max] with equal
//              amplitudes and Schroeder's phases phi_k = -pi k (k - 1) / K, scaled to a peak.
//   sequence   segments one after another, each evaluated in its own time (t minus its start);
//              the last one goes on after its duration.
//   sum        the sum of its terms.
// Units are those of the input driven: the controller's reference or the disturbance torque.

#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

namespace jointrig {

class Signal {
 public:
  enum class Kind : std::uint8_t {
    constant,
    step,
    pulse,
    square,
    ramp,
    chirp,
    multisine,
    sequence,
    sum
  };
  struct Tone {
    double frequency_hz = 0.0;
    double amplitude = 0.0;
    double phase_rad = 0.0;
  };

  Signal() = default;  ///< zero

  /// The factories throw std::invalid_argument naming the parameter ("signal.width_s").
  static Signal constant(double value);
  static Signal step(double amplitude, double start_s, double offset = 0.0);
  static Signal pulse(double amplitude, double start_s, double width_s, double offset = 0.0);
  static Signal square(double high, double low, double period_s, double duty, double start_s,
                       double offset = 0.0);
  static Signal ramp(double slope_per_s, double start_s, double duration_s, double offset = 0.0);
  static Signal chirp(double amplitude, double f0_hz, double f1_hz, double start_s,
                      double duration_s, bool logarithmic, double offset = 0.0);
  static Signal multisine(std::vector<Tone> tones, double start_s, double duration_s,
                          double offset = 0.0);
  static Signal multisine_schroeder(double peak, double f_min_hz, double f_max_hz, double period_s,
                                    double start_s, double duration_s, double offset = 0.0);
  /// Segments as (duration_s, signal); every duration but the last must be positive.
  static Signal sequence(std::vector<std::pair<double, Signal>> segments);
  static Signal sum(std::vector<Signal> terms);

  /// The value at time t [s]. Real-time safe.
  [[nodiscard]] double operator()(double t) const noexcept;

  /// A copy for a loop sampling at `sample_period_s` (built before the tick; it allocates): a
  /// Schroeder multisine whose period is a whole number of samples (rigs/plans/frf.json's 1.024 s
  /// at 8 kHz: 8192) gets one period's samples as a table, so that a tick on the sample grid
  /// (t - start_s = k sample_period_s) reads a value instead of summing a sine per tone; any other
  /// t is computed as before. Sequences and sums tabulate their parts; other signals are copied.
  /// The table's sample k of a later period is sample k mod N of the first: equal to the sum of
  /// sines there up to their rounding (~1e-16 relative), not bit for bit.
  [[nodiscard]] Signal tabulated(double sample_period_s) const;

  [[nodiscard]] Kind kind() const { return kind_; }
  /// An upper bound of |value| over all t (exact for all but sums and sequences).
  [[nodiscard]] double peak_abs() const { return peak_abs_; }
  /// The time from which the value no longer changes (infinity for periodic signals).
  [[nodiscard]] double end_s() const { return end_s_; }
  /// The start of the shape (the first change), for metrics that look at a step.
  [[nodiscard]] double start_s() const { return start_s_; }
  /// Tones of a multisine (for frequency-response estimation at exactly those frequencies).
  [[nodiscard]] const std::vector<Tone>& tones() const { return tones_; }

 private:
  [[nodiscard]] double shape(double t) const noexcept;

  Kind kind_ = Kind::constant;
  double offset_ = 0.0;
  double start_s_ = 0.0;
  double a_ = 0.0;  // amplitude, high, slope
  double b_ = 0.0;  // width, low, duration
  double c_ = 0.0;  // period, f0
  double d_ = 0.0;  // duty, f1
  bool logarithmic_ = false;
  std::vector<Tone> tones_;
  std::vector<Signal> children_;
  std::vector<double> child_start_s_;
  double period_s_ = 0.0;  // a Schroeder multisine's period, 0: not known to be periodic
  std::shared_ptr<const std::vector<double>> table_;  // one period of samples (tabulated())
  double table_step_s_ = 0.0;                         // the sample period of table_
  double peak_abs_ = 0.0;
  double end_s_ = 0.0;
};

}  // namespace jointrig
