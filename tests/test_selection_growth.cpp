// Model selection past the top of its grid (issue 23, select_model_growing):
// a larger size is tried only while the largest so far wins, in the grid's
// step, up to the bound; the best of every run is the one returned.
#include "corvid/encoding.hpp"
#include "corvid/trainer.hpp"

#include <catch2/catch.hpp>

#include <algorithm>

using namespace corvid;

namespace {

// Eight targets, each a different input: one hidden unit carries one
// direction of them, so every unit more explains more.
Dataset wiggly(Eigen::Index n) {
  Rng rng(21);
  Dataset d;
  d.inputs.resize(kInputSize, n);
  d.targets.resize(kOutputSize, n);
  for (Eigen::Index c = 0; c < n; ++c) {
    for (int r = 0; r < kInputSize; ++r) d.inputs(r, c) = rng.uniform(-1.0F, 1.0F);
    for (int o = 0; o < kOutputSize; ++o) {
      d.targets(o, c) = 0.8F * d.inputs(o + 2, c);
    }
  }
  d.changes_m = d.targets * kOutputChangeScale_m;
  return d;
}

SelectionParams small(std::vector<int> sizes) {
  SelectionParams s;
  s.hidden_sizes = std::move(sizes);
  s.restarts = 1;
  s.seed = 5;
  s.train.max_iterations = 150;
  s.train.criterion = Criterion::mse;
  return s;
}

}  // namespace

TEST_CASE("selection growth: without a bound above the grid it is select_model") {
  const Dataset d = wiggly(200);
  const auto plain = select_model(d, small({1, 2}));
  const auto grown = select_model_growing(d, small({1, 2}), 2);
  REQUIRE(plain);
  REQUIRE(grown);
  CHECK(grown->table.size() == plain->table.size());
  CHECK(grown->model == plain->model);
  CHECK(select_model_growing(d, small({1, 2}), 0)->table.size() == 2);
}

TEST_CASE("selection growth: sizes past the grid only while the largest wins, best of all kept") {
  const Dataset d = wiggly(300);
  // One size: it always sits at the top, so the next is always tried.
  const auto grown = select_model_growing(d, small({1}), 6);
  REQUIRE(grown);
  REQUIRE(grown->table.size() >= 2);
  CHECK(grown->table[1].hidden == 2);
  int tried_above = 0;
  for (std::size_t i = 1; i < grown->table.size(); ++i) {
    const int h = grown->table[i].hidden;
    INFO("entry " << i << " hidden " << h);
    CHECK(h == grown->table[i - 1].hidden + 1);  // the grid's step: one size at a time
    CHECK(h <= 6);
    // Tried because the best before it had the largest size before it.
    const auto best_before =
        std::min_element(grown->table.begin(), grown->table.begin() + static_cast<std::ptrdiff_t>(i),
                         [](const auto& a, const auto& b) { return a.validation_error < b.validation_error; });
    CHECK(best_before->hidden == h - 1);
    ++tried_above;
  }
  CHECK(tried_above >= 1);
  const auto best = std::min_element(grown->table.begin(), grown->table.end(), [](const auto& a, const auto& b) {
    return a.validation_error < b.validation_error;
  });
  CHECK(grown->table[grown->best_index].hidden == best->hidden);
  CHECK(grown->model.hidden() == best->hidden);
  // On these targets more units do better: it grew past 2.
  CHECK(grown->model.hidden() > 1);
}
