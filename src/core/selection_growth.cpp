#include "corvid/trainer.hpp"

#include <algorithm>

namespace corvid {

Result<SelectionResult> select_model_growing(const Dataset& data, const SelectionParams& params, int hidden_max,
                                             const TrainControl& control) {
  auto result = select_model(data, params, control);
  if (!result || result->cancelled) return result;
  std::vector<int> sizes = params.hidden_sizes;
  std::sort(sizes.begin(), sizes.end());
  int top = sizes.back();
  const int step = sizes.size() >= 2 ? std::max(1, top - sizes[sizes.size() - 2]) : 1;
  hidden_max = std::min(hidden_max, kMaxHidden);
  // The same seed: the same split, so validation errors compare.
  SelectionParams next = params;
  while (result->model.hidden() == top && top + step <= hidden_max) {
    top += step;
    next.hidden_sizes = {top};
    auto grown = select_model(data, next, control);
    if (!grown) break;
    const std::size_t offset = result->table.size();
    result->table.insert(result->table.end(), grown->table.begin(), grown->table.end());
    if (grown->table[grown->best_index].validation_error < result->table[result->best_index].validation_error) {
      result->model = grown->model;
      result->best_index = offset + grown->best_index;
      result->validation = grown->validation;
    }
    if (grown->cancelled) {
      result->cancelled = true;
      break;
    }
  }
  return result;
}

}  // namespace corvid
