// Deciding between learners (issue 38): the p-values behind a paired
// interval, Holm's correction over a family of claims, and a bootstrap
// over seeds for a statistic, such as a ratio of means, whose Student's t
// interval rests on a linearisation.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace corvid {

// P(|T| >= |t|) for Student's t with `df` degrees of freedom (df >= 1).
double student_t_two_sided_p(double t, int df);

// Holm's step-down adjustment: each p-value of a family made as large as
// controls the family-wise error (p_(i) x (m - i + 1), never below the
// one before, at most 1), in the order given.
std::vector<double> holm_adjust(const std::vector<double>& p);

// A bootstrap percentile interval (`level`, e.g. 0.95) of `statistic`
// over `n` seeds resampled with replacement `resamples` times from
// `seed`: the statistic is given the resampled seeds' indices. The same
// seed gives the same interval on every machine.
std::pair<double, double> bootstrap_interval(std::size_t n,
                                             const std::function<double(const std::vector<std::size_t>&)>& statistic,
                                             double level = 0.95, int resamples = 2000, std::uint64_t seed = 38);

}  // namespace corvid
