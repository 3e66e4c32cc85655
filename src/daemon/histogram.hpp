// Fixed-size latency histogram: 1 us buckets to 1 ms, then 10 us to 10 ms,
// then 1 ms to 1 s. Recording is a few instructions and never allocates;
// the loop records, the socket thread reads a copy.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>

namespace corvid {

class LatencyHistogram {
 public:
  static constexpr int kBuckets = 1000 + 900 + 990 + 1;

  void record(std::int64_t ns) {
    const std::int64_t us = ns < 0 ? 0 : ns / 1000;
    counts_[static_cast<std::size_t>(bucket(us))].fetch_add(1, std::memory_order_relaxed);
    std::int64_t seen = max_us_.load(std::memory_order_relaxed);
    while (us > seen && !max_us_.compare_exchange_weak(seen, us, std::memory_order_relaxed)) {
    }
    total_.fetch_add(1, std::memory_order_relaxed);
  }
  std::uint64_t count() const { return total_.load(std::memory_order_relaxed); }
  std::int64_t max_us() const { return max_us_.load(std::memory_order_relaxed); }
  // The upper edge of the bucket holding quantile q (0..1), in
  // microseconds, but never above the largest value recorded: a bucket's
  // edge is only a bound, and a p50 above the max reads as nonsense.
  std::int64_t quantile_us(double q) const {
    const std::uint64_t n = count();
    if (n == 0) return 0;
    const std::int64_t max = max_us();
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(n - 1)) + 1;
    std::uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
      seen += counts_[static_cast<std::size_t>(b)].load(std::memory_order_relaxed);
      if (seen >= target) return b == kBuckets - 1 ? max : std::min(upper(b), max);
    }
    return max;
  }

 private:
  static int bucket(std::int64_t us) {
    if (us < 1000) return static_cast<int>(us);
    if (us < 10000) return 1000 + static_cast<int>((us - 1000) / 10);
    if (us < 1000000) return 1900 + static_cast<int>((us - 10000) / 1000);
    return kBuckets - 1;
  }
  static std::int64_t upper(int b) {
    if (b < 1000) return b + 1;
    if (b < 1900) return 1000 + (b - 1000 + 1) * 10;
    if (b < kBuckets - 1) return 10000 + (b - 1900 + 1) * 1000;
    return 1000000;
  }
  std::array<std::atomic<std::uint64_t>, kBuckets> counts_{};
  std::atomic<std::int64_t> max_us_{0};
  std::atomic<std::uint64_t> total_{0};
};

}  // namespace corvid
