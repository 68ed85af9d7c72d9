// Tests of the face table of the slab quality pass (lod/src/face_table.h) against std::map:
// random inserts, updates and erases on a small key space (long probe runs, wrap-around at the
// end of the table, backward shifts across it), growth from empty and from a reserve.
#include "../../lod/src/face_table.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <map>
#include <random>

using tetlod::lod::detail::FaceKey;
using tetlod::lod::detail::FaceTable;

namespace {

// Every key of `reference` is found with its value, and the sizes agree; a sample of absent
// keys is not found.
void requireSame(const FaceTable& table, const std::map<FaceKey, FaceTable::Value>& reference,
                 uint32_t range) {
  REQUIRE(table.size() == reference.size());
  for (const auto& [key, value] : reference) {
    const FaceTable::Value* found = table.find(key);
    REQUIRE(found != nullptr);
    CHECK(*found == value);
  }
  for (uint32_t a = 0; a < range; ++a)
    for (uint32_t b = a + 1; b < range; ++b) {
      const FaceKey key{a, b, b + 1};
      CHECK(table.contains(key) == (reference.count(key) > 0));
    }
}

}  // namespace

TEST_CASE("face_table: random inserts and erases agree with std::map", "[face_table]") {
  for (uint32_t seed : {1u, 2u, 3u, 4u}) {
    std::mt19937 rng(seed);
    // Few distinct keys, so that the table is often near half full and its runs are long.
    const uint32_t range = seed <= 2 ? 8 : 40;
    std::uniform_int_distribution<uint32_t> vertex(0, range);
    FaceTable table;
    if (seed % 2 == 0) table.reserve(50);
    std::map<FaceKey, FaceTable::Value> reference;
    for (int step = 0; step < 20000; ++step) {
      uint32_t a = vertex(rng), b = vertex(rng), c = vertex(rng);
      if (a == b || b == c || a == c) continue;
      FaceKey key{a, b, c};
      std::sort(key.begin(), key.end());
      const uint32_t op = rng() % 3;
      if (op < 2) {
        const FaceTable::Value value{uint32_t(step), op == 0 ? FaceTable::kNone : uint32_t(a)};
        auto [slot, inserted] = table.tryEmplace(key, value);
        const bool absent = reference.count(key) == 0;
        REQUIRE(inserted == absent);
        if (absent) {
          reference[key] = value;
        } else {
          CHECK(*slot == reference[key]);
          (*slot)[1] = uint32_t(step);  // updated through the returned slot
          reference[key][1] = uint32_t(step);
        }
      } else if (reference.count(key)) {
        table.erase(key);
        reference.erase(key);
        CHECK_FALSE(table.contains(key));
      }
      if (step % 2500 == 0) requireSame(table, reference, range);
    }
    requireSame(table, reference, range);
    // Emptied again, key by key.
    while (!reference.empty()) {
      table.erase(reference.begin()->first);
      reference.erase(reference.begin());
    }
    requireSame(table, reference, range);
  }
}

TEST_CASE("face_table: an empty table finds nothing", "[face_table]") {
  const FaceTable table;
  CHECK(table.size() == 0);
  CHECK(table.find(FaceKey{0, 1, 2}) == nullptr);
  CHECK_FALSE(table.contains(FaceKey{3, 4, 5}));
}

TEST_CASE("face_table: the id table agrees with std::map, keys read from the face list",
          "[face_table]") {
  using tetlod::lod::detail::FaceIdTable;
  for (uint32_t seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    const uint32_t range = seed == 1 ? 7 : 30;
    std::uniform_int_distribution<uint32_t> vertex(0, range);
    // As in the collapse engines: faces are appended in any orientation, ids never reused; the
    // table maps a sorted key to its newest id.
    FaceIdTable::Faces faces;
    FaceIdTable table;
    table.reset(seed == 3 ? 64 : 0);
    std::map<FaceKey, uint32_t> reference;
    auto sorted = [](FaceKey f) {
      std::sort(f.begin(), f.end());
      return f;
    };
    for (int step = 0; step < 20000; ++step) {
      const FaceKey face{vertex(rng), vertex(rng), vertex(rng)};
      if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2]) continue;
      const FaceKey key = sorted(face);
      if (rng() % 3 < 2) {
        const auto id = uint32_t(faces.size());
        faces.push_back(face);
        table.put(key, id, faces);
        reference[key] = id;
      } else if (reference.count(key)) {
        table.erase(key, faces);
        reference.erase(key);
      }
      CHECK(table.find(key, faces) == (reference.count(key) ? reference[key] : FaceIdTable::kNone));
      if (step % 2000 == 0) {
        for (const auto& [k, id] : reference) REQUIRE(table.find(k, faces) == id);
        for (uint32_t a = 0; a < range; ++a)
          for (uint32_t b = a + 1; b + 1 < range; ++b) {
            const FaceKey probe{a, b, b + 1};
            CHECK((table.find(probe, faces) != FaceIdTable::kNone) == (reference.count(probe) > 0));
          }
      }
    }
    while (!reference.empty()) {
      table.erase(reference.begin()->first, faces);
      reference.erase(reference.begin());
    }
    for (const FaceKey& f : faces) CHECK(table.find(sorted(f), faces) == FaceIdTable::kNone);
  }
}
