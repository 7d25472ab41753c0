// Values grouped by a key by a counting sort (topology.cpp's half-edges,
// tips.cpp's input vertices by face and by nearest quad vertex).
#pragma once

#include <cstddef>
#include <numeric>
#include <vector>

namespace polypipe::detail {

// Values grouped by a key in 0..num_keys-1 by a counting sort, each group in
// the order `each` gives them: group k is values[start[k]..start[k + 1]).
template <typename T>
struct Grouped {
  std::vector<size_t> start;  // num_keys + 1
  std::vector<T> values;
};

// `each(emit)` must call emit(key, value) for every item, the same way each
// time: it runs twice, to count and to fill.
template <typename T, typename Each>
Grouped<T> grouped_by_key(size_t num_keys, const Each& each) {
  Grouped<T> g;
  g.start.assign(num_keys + 1, 0);
  each([&](size_t key, const T&) { ++g.start[key + 1]; });
  std::partial_sum(g.start.begin(), g.start.end(), g.start.begin());
  g.values.resize(g.start.back());
  std::vector<size_t> fill(g.start.begin(), g.start.end() - 1);
  each([&](size_t key, const T& value) { g.values[fill[key]++] = value; });
  return g;
}

}  // namespace polypipe::detail
