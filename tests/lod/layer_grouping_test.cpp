// Tests of the layer grouping (lod/src/layer_grouping.cpp): eq. 1-2 of the paper, its Table 1
// layer counts, the budgets, and the slab cover of the input layers.
#include "tetlod/lod/layer_grouping.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

using namespace tetlod;
using namespace tetlod::lod;

namespace {

/// Every input layer in exactly one slab, slabs contiguous bottom-up, kept planes the slab ends.
void requireConsistentGrouping(const LayerGrouping& g, const std::vector<size_t>& tets_per_layer) {
  const size_t lt = tets_per_layer.size();
  REQUIRE(g.input_layers == lt);
  REQUIRE(g.slabs == g.slab_list.size());
  REQUIRE(g.kept_planes.size() == g.slabs + 1);
  REQUIRE(g.kept_planes.front() == 0);
  REQUIRE(g.kept_planes.back() == lt);
  std::vector<int> covered(lt, 0);
  size_t next_layer = 0, tets = 0;
  for (size_t s = 0; s < g.slabs; ++s) {
    const LayerSlab& slab = g.slab_list[s];
    REQUIRE(slab.first_layer == next_layer);
    REQUIRE(slab.layer_count >= 1);
    REQUIRE(slab.layer_count <= g.layers_per_slab);
    // Only the top slab may be thinner than M.
    if (s + 1 < g.slabs) REQUIRE(slab.layer_count == g.layers_per_slab);
    REQUIRE(g.kept_planes[s] == slab.first_layer);
    REQUIRE(g.kept_planes[s + 1] == slab.first_layer + slab.layer_count);
    size_t slab_tets = 0;
    for (size_t i = slab.first_layer; i < slab.first_layer + slab.layer_count; ++i) {
      REQUIRE(i < lt);
      ++covered[i];
      slab_tets += tets_per_layer[i];
    }
    REQUIRE(slab.input_tets == slab_tets);
    tets += slab_tets;
    next_layer = slab.first_layer + slab.layer_count;
  }
  REQUIRE(next_layer == lt);
  for (size_t i = 0; i < lt; ++i) REQUIRE(covered[i] == 1);
  REQUIRE(tets == g.input_tets);
  REQUIRE(g.input_tets == std::accumulate(tets_per_layer.begin(), tets_per_layer.end(), size_t(0)));
  REQUIRE(g.target_tets == Approx((1.0 - g.rate) * double(g.input_tets)));
  REQUIRE(g.tets_per_slab * double(g.slabs) == Approx(g.target_tets));
}

}  // namespace

TEST_CASE("layer_grouping: Table 1 layer counts for the 23-layer pelvis") {
  // The pelvis of the paper: 16104 tets in 23 layers. Spread them unevenly over the layers.
  std::vector<size_t> tets_per_layer(23);
  for (size_t i = 0; i < 23; ++i) tets_per_layer[i] = 600 + 20 * i;
  tets_per_layer[22] +=
      16104 - std::accumulate(tets_per_layer.begin(), tets_per_layer.end(), size_t(0));
  REQUIRE(std::accumulate(tets_per_layer.begin(), tets_per_layer.end(), size_t(0)) == 16104);

  struct Row {
    double rate;
    size_t m;
    size_t layers;
  };
  const Row table[] = {{0.50, 1, 23}, {0.75, 2, 12}, {0.90, 3, 8}, {0.95, 4, 6}, {0.99, 10, 3}};
  for (const Row& row : table) {
    INFO("rate " << row.rate);
    auto g = groupLayers(row.rate, tets_per_layer);
    REQUIRE(g.isOk());
    CHECK(g->layers_per_slab == row.m);
    CHECK(layersPerSlab(row.rate) == row.m);
    CHECK(g->slabs == row.layers);
    CHECK(g->input_tets == 16104);
    CHECK(g->target_tets == Approx((1.0 - row.rate) * 16104.0));
    CHECK(g->tets_per_slab == Approx((1.0 - row.rate) * 16104.0 / double(row.layers)));
    requireConsistentGrouping(*g, tets_per_layer);
  }

  // The budgets themselves: 8052, 4026, 1610.4, 805.2, 161.04 tets.
  auto g90 = groupLayers(0.90, tets_per_layer);
  REQUIRE(g90.isOk());
  CHECK(g90->target_tets == Approx(1610.4));
  CHECK(g90->tets_per_slab == Approx(201.3));
  // 23 = 7 * 3 + 2: kept planes 0, 3, ..., 21 and the top plane 23; the top slab is 2 thick.
  CHECK(g90->kept_planes == std::vector<size_t>{0, 3, 6, 9, 12, 15, 18, 21, 23});
  CHECK(g90->slab_list.back().first_layer == 21);
  CHECK(g90->slab_list.back().layer_count == 2);
  CHECK(g90->slab_list.back().input_tets == tets_per_layer[21] + tets_per_layer[22]);
  auto g99 = groupLayers(0.99, tets_per_layer);
  REQUIRE(g99.isOk());
  CHECK(g99->kept_planes == std::vector<size_t>{0, 10, 20, 23});
  CHECK(g99->target_tets == Approx(161.04));
}

TEST_CASE("layer_grouping: M rounds (1 - r)^(-1/2) to the nearest integer, at least 1") {
  CHECK(layersPerSlab(0.0) == 1);
  CHECK(layersPerSlab(0.5) == 1);   // 1.414
  CHECK(layersPerSlab(0.55) == 1);  // 1.491
  CHECK(layersPerSlab(0.56) == 2);  // 1.508
  CHECK(layersPerSlab(0.8) == 2);   // 2.236
  CHECK(layersPerSlab(0.85) == 3);  // 2.582
  CHECK(layersPerSlab(0.9999) == 100);
  // The largest double below 1: M about 9.5e7, no overflow.
  const double almost_one = std::nextafter(1.0, 0.0);
  CHECK(layersPerSlab(almost_one) == size_t(std::round(1.0 / std::sqrt(1.0 - almost_one))));
  // M never decreases as the rate grows.
  size_t previous = 1;
  for (int i = 0; i < 1000; ++i) {
    const size_t m = layersPerSlab(i / 1000.0);
    REQUIRE(m >= previous);
    previous = m;
  }
}

TEST_CASE("layer_grouping: grouping covers every layer once for many layer counts and rates") {
  const double rates[] = {0.0, 0.3, 0.5, 0.75, 0.8, 0.9, 0.95, 0.97, 0.99, 0.999};
  for (size_t lt = 1; lt <= 60; ++lt) {
    std::vector<size_t> tets_per_layer(lt);
    for (size_t i = 0; i < lt; ++i) tets_per_layer[i] = (i * 37 + 11) % 50;
    for (double rate : rates) {
      INFO("L_T " << lt << ", rate " << rate);
      auto g = groupLayers(rate, tets_per_layer);
      REQUIRE(g.isOk());
      const size_t m = layersPerSlab(rate);
      REQUIRE(g->layers_per_slab == m);
      REQUIRE(g->slabs == (lt + m - 1) / m);
      requireConsistentGrouping(*g, tets_per_layer);
      for (size_t s = 0; s + 1 < g->kept_planes.size(); ++s) REQUIRE(g->kept_planes[s] == s * m);
    }
  }
}

TEST_CASE("layer_grouping: edge cases L_T = 1, M > L_T, r = 0") {
  SECTION("one layer") {
    for (double rate : {0.0, 0.5, 0.99}) {
      auto g = groupLayers(rate, {42});
      REQUIRE(g.isOk());
      CHECK(g->slabs == 1);
      CHECK(g->kept_planes == std::vector<size_t>{0, 1});
      CHECK(g->slab_list[0].layer_count == 1);
      CHECK(g->slab_list[0].input_tets == 42);
      CHECK(g->tets_per_slab == Approx((1.0 - rate) * 42.0));
    }
  }
  SECTION("M larger than L_T: one slab of every layer") {
    auto g = groupLayers(0.99, {5, 6, 7});  // M = 10
    REQUIRE(g.isOk());
    CHECK(g->layers_per_slab == 10);
    CHECK(g->slabs == 1);
    CHECK(g->kept_planes == std::vector<size_t>{0, 3});
    CHECK(g->slab_list[0].first_layer == 0);
    CHECK(g->slab_list[0].layer_count == 3);
    CHECK(g->slab_list[0].input_tets == 18);
    CHECK(g->tets_per_slab == Approx(0.18));
  }
  SECTION("r = 0 keeps every plane and every tet") {
    const std::vector<size_t> counts{3, 1, 4, 1, 5};
    auto g = groupLayers(0.0, counts);
    REQUIRE(g.isOk());
    CHECK(g->layers_per_slab == 1);
    CHECK(g->slabs == 5);
    CHECK(g->kept_planes == std::vector<size_t>{0, 1, 2, 3, 4, 5});
    CHECK(g->target_tets == 14.0);
    CHECK(g->tets_per_slab == Approx(2.8));
    for (size_t s = 0; s < 5; ++s) CHECK(g->slab_list[s].input_tets == counts[s]);
  }
  SECTION("layers without tets still count") {
    auto g = groupLayers(0.75, {0, 0, 0, 0, 0});
    REQUIRE(g.isOk());
    CHECK(g->slabs == 3);
    CHECK(g->input_tets == 0);
    CHECK(g->target_tets == 0.0);
    CHECK(g->tets_per_slab == 0.0);
  }
}

TEST_CASE("layer_grouping: invalid rates and no layers are kInvalidArgument naming the value") {
  const std::vector<size_t> counts{10, 10};
  struct Case {
    double rate;
    const char* shown;
  };
  const Case cases[] = {{1.0, "1"},
                        {-0.25, "-0.25"},
                        {1.5, "1.5"},
                        {std::numeric_limits<double>::quiet_NaN(), "nan"},
                        {std::numeric_limits<double>::infinity(), "inf"},
                        {-std::numeric_limits<double>::infinity(), "-inf"},
                        {-0.0 - 1e-300, "-1e-300"}};
  for (const Case& c : cases) {
    INFO("rate " << c.shown);
    auto g = groupLayers(c.rate, counts);
    REQUIRE_FALSE(g.isOk());
    CHECK(g.status().code() == StatusCode::kInvalidArgument);
    INFO(g.status().message());
    CHECK(g.status().message().find(std::string("rate ") + c.shown + " ") != std::string::npos);
  }
  auto empty = groupLayers(0.5, {});
  REQUIRE_FALSE(empty.isOk());
  CHECK(empty.status().code() == StatusCode::kInvalidArgument);
  CHECK(empty.status().message().find("L_T = 0") != std::string::npos);
  // -0.0 is a valid rate (it equals 0).
  CHECK(groupLayers(-0.0, counts).isOk());
}

namespace {

// 23 layers of 100, 107, 114, ... tets.
std::vector<size_t> rampLayers() {
  std::vector<size_t> tets_per_layer(23);
  for (size_t i = 0; i < 23; ++i) tets_per_layer[i] = 100 + 7 * i;
  return tets_per_layer;
}

}  // namespace

TEST_CASE("layer_grouping: regrouping on other kept planes") {
  const std::vector<size_t> tets_per_layer = rampLayers();
  auto g = groupLayers(0.9, tets_per_layer);
  REQUIRE(g.isOk());
  REQUIRE(g->slabs == 8);
  const std::vector<size_t> planes{0, 2, 5, 9, 12, 15, 18, 21, 23};
  auto r = regroupLayers(*g, planes, tets_per_layer);
  REQUIRE(r.isOk());
  CHECK(r->kept_planes == planes);
  CHECK(r->slabs == g->slabs);
  CHECK(r->target_tets == g->target_tets);
  CHECK(r->layers_per_slab == g->layers_per_slab);
  REQUIRE(r->slab_list.size() == 8);
  size_t tets = 0;
  for (size_t s = 0; s < 8; ++s) {
    const LayerSlab& slab = r->slab_list[s];
    CHECK(slab.first_layer == planes[s]);
    CHECK(slab.layer_count == planes[s + 1] - planes[s]);
    size_t expected = 0;
    for (size_t l = planes[s]; l < planes[s + 1]; ++l) expected += tets_per_layer[l];
    CHECK(slab.input_tets == expected);
    tets += slab.input_tets;
  }
  CHECK(tets == g->input_tets);
  // Not slabs + 1 planes, not from 0 to L_T, not increasing, wrong layer count.
  CHECK(regroupLayers(*g, {0, 5, 23}, tets_per_layer).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(regroupLayers(*g, {1, 2, 5, 9, 12, 15, 18, 21, 23}, tets_per_layer).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(regroupLayers(*g, {0, 2, 5, 9, 9, 15, 18, 21, 23}, tets_per_layer).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(regroupLayers(*g, {0, 2, 5, 9, 12, 15, 18, 21, 22}, tets_per_layer).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(regroupLayers(*g, planes, std::vector<size_t>(22, 1)).status().code() ==
        StatusCode::kInvalidArgument);
}

TEST_CASE("layer_grouping: spreading the layers over more slabs") {
  const std::vector<size_t> tets_per_layer = rampLayers();
  auto g = groupLayers(0.99, tets_per_layer);
  REQUIRE(g.isOk());
  REQUIRE(g->slabs == 3);
  auto r = spreadLayers(*g, 5, tets_per_layer);
  REQUIRE(r.isOk());
  // 23 / 5 = 4.6: round(0, 4.6, 9.2, 13.8, 18.4, 23).
  CHECK(r->kept_planes == std::vector<size_t>{0, 5, 9, 14, 18, 23});
  CHECK(r->slabs == 5);
  CHECK(r->layers_per_slab == g->layers_per_slab);
  CHECK(r->target_tets == g->target_tets);
  CHECK(r->tets_per_slab == Approx(g->target_tets / 5));
  REQUIRE(r->slab_list.size() == 5);
  size_t tets = 0;
  for (const LayerSlab& slab : r->slab_list) tets += slab.input_tets;
  CHECK(tets == g->input_tets);
  // Every count from 1 to L_T spreads into strictly increasing planes 0 .. L_T.
  for (size_t slabs = 1; slabs <= 23; ++slabs) {
    auto s = spreadLayers(*g, slabs, tets_per_layer);
    REQUIRE(s.isOk());
    REQUIRE(s->kept_planes.size() == slabs + 1);
    CHECK(s->kept_planes.front() == 0);
    CHECK(s->kept_planes.back() == 23);
    for (size_t i = 0; i < slabs; ++i) {
      const size_t span = s->kept_planes[i + 1] - s->kept_planes[i];
      CHECK(span >= 23 / slabs);
      CHECK(span <= (23 + slabs - 1) / slabs);
    }
  }
  CHECK(spreadLayers(*g, 24, tets_per_layer).status().code() == StatusCode::kInvalidArgument);
  CHECK(spreadLayers(*g, 0, tets_per_layer).status().code() == StatusCode::kInvalidArgument);
  CHECK(spreadLayers(*g, 4, std::vector<size_t>(22, 1)).status().code() ==
        StatusCode::kInvalidArgument);
}
