// Tests of the packed slab store (lod/src/packed_slab.h): exact round trips of layered liver
// slabs and of arbitrary values (index differences that wrap, kNoInputVertex, empty slabs), the
// size it saves on real slabs, and the errors for malformed slabs.
#include "../../lod/src/packed_slab.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "liver_fixture.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_simplification.h"

using namespace tetlod;
using namespace tetlod::lod;
using detail::PackedSlab;

namespace {

void requireSame(const SlabMesh& a, const SlabMesh& b) {
  CHECK(a.slab_index == b.slab_index);
  CHECK(a.bottom_plane == b.bottom_plane);
  CHECK(a.top_plane == b.top_plane);
  CHECK(a.z_bottom == b.z_bottom);
  CHECK(a.z_top == b.z_top);
  CHECK(a.positions == b.positions);
  CHECK(a.tets == b.tets);
  CHECK(a.input_vertex == b.input_vertex);
  CHECK(a.vertex_plane == b.vertex_plane);
  CHECK(a.vertex_flags == b.vertex_flags);
}

}  // namespace

TEST_CASE("packed_slab: layered liver slabs round-trip exactly and pack to a fraction",
          "[packed_slab]") {
  const VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (liver == nullptr) return;
  auto model = analyzeLayeredModel(liver->mesh);
  REQUIRE(model.isOk());
  size_t packed_bytes = 0, raw_bytes = 0, slabs = 0;
  for (size_t first = 0; first + 3 <= model->layerCount(); first += 3) {
    LayerSlab range;
    range.first_layer = first;
    range.layer_count = 3;
    for (size_t l = first; l < first + 3; ++l) range.input_tets += model->tets_per_layer[l];
    auto slab = extractSlab(liver->mesh, *model, range, first / 3);
    REQUIRE(slab.isOk());
    // Layered when it can be (a slab that cannot keeps its extracted tets: packed all the same).
    (void)removeIntermediateVertices(*slab, {});
    slab->vertex_flags[0] = kSlabVertexCore | kSlabVertexLocked;
    auto packed = PackedSlab::pack(*slab);
    REQUIRE(packed.isOk());
    CHECK(packed->vertexCount() == slab->vertexCount());
    CHECK(packed->tetCount() == slab->tetCount());
    CHECK(packed->bottomPlane() == slab->bottom_plane);
    CHECK(packed->topPlane() == slab->top_plane);
    CHECK(packed->slabIndex() == first / 3);
    auto back = packed->unpack();
    REQUIRE(back.isOk());
    requireSame(*slab, *back);
    packed_bytes += packed->packedBytes();
    raw_bytes += packed->unpackedBytes();
    ++slabs;
  }
  REQUIRE(slabs >= 6);
  INFO(slabs << " slabs: " << raw_bytes << " bytes packed into " << packed_bytes);
  CHECK(raw_bytes >= 21 * 1000);
  // Measured 6-12x on the liver; a quarter is the least the store is worth keeping for.
  CHECK(4 * packed_bytes < raw_bytes);
}

TEST_CASE("packed_slab: any values round-trip, index differences that wrap included",
          "[packed_slab]") {
  std::mt19937 rng(7);
  SlabMesh slab;
  slab.slab_index = 3;
  slab.bottom_plane = 5;
  slab.top_plane = 9;
  slab.z_bottom = -1.25f;
  slab.z_top = 7.5f;
  const size_t n = 777;
  for (size_t v = 0; v < n; ++v) {
    slab.positions.push_back(std::uniform_real_distribution<float>(-1e6f, 1e6f)(rng));
    slab.positions.push_back(v % 7 == 0 ? -0.0f : float(v) * 0.37f);
    slab.positions.push_back(v % 2 ? slab.z_top : slab.z_bottom);
    // Large jumps both ways (the differences wrap modulo 2^32) and the "no input vertex" mark.
    slab.input_vertex.push_back(v % 5 == 0 ? kNoInputVertex : uint32_t(rng()));
    slab.vertex_plane.push_back(v % 3 == 0 ? UINT32_MAX : uint32_t(v % 2 ? 9 : 5));
    slab.vertex_flags.push_back(uint8_t(rng()));
  }
  for (size_t t = 0; t < 4 * 1001; ++t) slab.tets.push_back(t % 11 == 0 ? UINT32_MAX : uint32_t(rng() % n));
  auto packed = PackedSlab::pack(slab);
  REQUIRE(packed.isOk());
  auto back = packed->unpack();
  REQUIRE(back.isOk());
  requireSame(slab, *back);
  // The sign bit of -0.0f survives (positions are stored bit for bit).
  CHECK(std::signbit(back->positions[1]));

  SlabMesh empty;
  empty.top_plane = 1;
  auto packed_empty = PackedSlab::pack(empty);
  REQUIRE(packed_empty.isOk());
  auto back_empty = packed_empty->unpack();
  REQUIRE(back_empty.isOk());
  requireSame(empty, *back_empty);
  CHECK(back_empty->tetCount() == 0);
}

TEST_CASE("packed_slab: a malformed slab is an argument error", "[packed_slab]") {
  SlabMesh slab;
  slab.positions = {0, 0, 0, 1, 0, 0};
  slab.input_vertex = {0, 1};
  slab.vertex_plane = {0, 0};
  slab.vertex_flags = {0};  // one short
  CHECK(PackedSlab::pack(slab).status().code() == StatusCode::kInvalidArgument);
  slab.vertex_flags = {0, 0};
  slab.tets = {0, 1, 0};  // not 4 per tet
  CHECK(PackedSlab::pack(slab).status().code() == StatusCode::kInvalidArgument);
  slab.positions.push_back(2);  // not 3 per vertex
  slab.tets.push_back(1);
  CHECK(PackedSlab::pack(slab).status().code() == StatusCode::kInvalidArgument);
}
