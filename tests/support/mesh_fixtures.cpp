// Shared fixtures of the tet mesh format tests (see mesh_fixtures.h).
#include "mesh_fixtures.h"

#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

namespace tetlod::test {

double signedTetVolume(const lod::TetMesh& m, size_t t) {
  auto p = [&](int k) { return m.position(m.tets[4 * t + size_t(k)]); };
  auto a = p(0), b = p(1), c = p(2), d = p(3);
  double u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = double(b[i]) - a[i];
    v[i] = double(c[i]) - a[i];
    w[i] = double(d[i]) - a[i];
  }
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) /
         6.0;
}

std::map<int32_t, size_t> labelCounts(const lod::TetMesh& m) {
  std::map<int32_t, size_t> counts;
  for (int32_t l : m.tet_labels) ++counts[l];
  return counts;
}

std::map<int32_t, double> volumeByLabel(const lod::TetMesh& m) {
  std::map<int32_t, double> out;
  for (size_t t = 0; t < m.tetCount(); ++t) {
    out[m.tet_labels.at(t)] += std::fabs(signedTetVolume(m, t));
  }
  return out;
}

void requireTwoBoxes(const lod::TetMesh& m, size_t vertices, size_t tets) {
  REQUIRE(m.vertexCount() == vertices);
  REQUIRE(m.tetCount() == tets);
  double volume = 0;
  for (size_t t = 0; t < m.tetCount(); ++t) {
    double v = signedTetVolume(m, t);
    REQUIRE(v > 0);
    volume += v;
  }
  CHECK(volume == Approx(2.0).epsilon(1e-6));
  CHECK(m.position(0) == std::array<float, 3>{0.f, 0.f, 1.f});
  std::map<int32_t, size_t> expected = {{5, tets / 2}, {9, tets / 2}};
  CHECK(labelCounts(m) == expected);
}

lod::TetMesh randomBitsMesh(uint32_t seed, size_t nv, size_t nt, bool labels, float fourth,
                            int32_t label_min, int32_t label_max) {
  std::mt19937 rng(seed);
  lod::TetMesh m;
  std::uniform_int_distribution<uint32_t> bits;
  for (size_t i = 0; i < 3 * nv; ++i) {
    float f;
    do {
      uint32_t b = bits(rng);
      std::memcpy(&f, &b, 4);
    } while (!std::isfinite(f));
    m.positions.push_back(f);
  }
  if (nv >= 2) {
    m.positions[0] = 1e-42f;  // subnormal
    m.positions[1] = -0.0f;
    m.positions[2] = 0.1f;
    m.positions[3] = fourth;
  }
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(nv - 1));
  std::uniform_int_distribution<int32_t> label(label_min, label_max);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 4; ++k) m.tets.push_back(vertex(rng));
    if (labels) m.tet_labels.push_back(label(rng));
  }
  return m;
}

void requireSameBits(const lod::TetMesh& a, const lod::TetMesh& b) {
  REQUIRE(a.positions.size() == b.positions.size());
  REQUIRE((a.positions.empty() ||
           std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * 4) == 0));
  REQUIRE(a.tets == b.tets);
  REQUIRE(a.tet_labels == b.tet_labels);
}

lod::TetMesh tinyMesh() {
  lod::TetMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1.5f, 1.25f, 1};
  m.tets = {0, 1, 2, 3, 1, 2, 3, 4};
  m.tet_labels = {3, 4};
  return m;
}

}  // namespace tetlod::test
