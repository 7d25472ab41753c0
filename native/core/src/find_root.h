// Union-find's root lookup (skeleton.cpp's joints, resample.cpp's chords,
// pipeline.cpp's moved regions).
#pragma once

#include <vector>

namespace polypipe::detail {

// The root of x's set in the forest `parent` (parent[r] == r at a root),
// halving the path on the way.
inline int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace polypipe::detail
