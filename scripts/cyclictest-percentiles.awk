# Reads cyclictest's histogram (--histfile: "<us> <count>" per 1 us bin, "# Max Latencies: N"
# and "# Histogram Overflows: N" among the comments) and prints "samples p50 p99 p99.9 max" [us],
# percentiles as jointrig computes them: the bin holding the sample of rank ceil(q n).
# Used by scripts/bench-latency and scripts/bench-daemon.
/^#/ { if ($0 ~ /Max Latencies/) max = $4 + 0; if ($0 ~ /Histogram Overflows/) over = $4 + 0; next }
NF >= 2 { bin[n_bins] = $1 + 0; cnt[n_bins] = $2 + 0; total += $2; n_bins++ }
function pct(q,   r, c, i) {
  r = q * (total + over); r = (r == int(r)) ? r : int(r) + 1; if (r < 1) r = 1
  for (i = 0; i < n_bins; i++) { c += cnt[i]; if (c >= r) return bin[i] }
  return max
}
END { printf "%d %d %d %d %d\n", total + over, pct(0.5), pct(0.99), pct(0.999), max }
