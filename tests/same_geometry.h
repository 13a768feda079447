// A vertex split keeps every triangle and its corners' positions (ref/scene/creases.h
// split_sheets): the check of creases_test and ring_split_test.
#pragma once

#include "ref/scene/mesh.h"

#include <doctest/doctest.h>

#include <cstddef>

inline void check_same_geometry(const lfm::Mesh& a, const lfm::Mesh& b) {
  REQUIRE(a.triangles.size() == b.triangles.size());
  for (std::size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) CHECK(a.vertices[a.triangles[t][k]] == b.vertices[b.triangles[t][k]]);
}
