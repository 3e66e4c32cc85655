// The loop's latency histogram as status reports it.
#include "histogram.hpp"

#include <catch2/catch.hpp>

using corvid::LatencyHistogram;

TEST_CASE("a quantile is the upper edge of its bucket, never above the largest value recorded") {
  LatencyHistogram h;
  CHECK(h.quantile_us(0.5) == 0);
  // 1 us buckets below 1 ms: 40.2 us lies in [40, 41).
  h.record(40'200);
  CHECK(h.max_us() == 40);
  CHECK(h.quantile_us(0.5) == 40);  // the bucket's edge would say 41
  CHECK(h.quantile_us(0.99) == 40);
  // 10 us buckets to 10 ms: 1234 us lies in [1230, 1240).
  for (int i = 0; i < 9; ++i) h.record(1'234'000);
  CHECK(h.quantile_us(0.5) == 1234);
  CHECK(h.quantile_us(0.05) == 41);  // below the max: the edge
  // Past 1 s, one overflow bucket: its quantile is the max.
  LatencyHistogram slow;
  slow.record(3'500'000'000);
  CHECK(slow.quantile_us(0.5) == 3'500'000);
  // Below the max, bucket edges as before: 0.5 us..1 ms, 2 ms in 10 us steps.
  LatencyHistogram mixed;
  for (int i = 0; i < 10; ++i) mixed.record(500'500);
  mixed.record(2'000'000);
  CHECK(mixed.quantile_us(0.5) == 501);
  CHECK(mixed.quantile_us(1.0) == 2000);
}
