// Tet mesh metrics: signed volumes, enclosed boundary volume, dihedral angles and radius ratio.
//
// Dihedral angle at the edge shared by faces i and j: pi minus the angle between their outward
// normals, cos(theta) = -n_i . n_j / (|n_i| |n_j|). Radius ratio 3 r_in / r_circ with
// r_in = 3 V / (total face area) and the circumcentre offset from p0
//   o = (|a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b)) / (2 a . (b x c)),  a,b,c = p1,p2,p3 - p0,
// which is 1 for a regular tet. Percentiles are exact order statistics of the float-rounded
// cosines (cos decreases with the angle, so no acos per angle), found by a two-pass radix
// selection that stores nothing per tet (nth_element over 6 x 19 M floats would need ~0.5 GB);
// min and max are tracked in double.
// Enclosed volume: sum over outward triangles of (q0 . (q1 x q2)) / 6 (divergence theorem).
#include "mesh_quality.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

namespace tetlod::lod::detail {

namespace {

struct Vec3 {
  double x, y, z;
};
inline Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double dot(const Vec3& a, const Vec3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 scale(const Vec3& a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline Vec3 add(const Vec3& a, const Vec3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}

constexpr double kPi = 3.14159265358979323846;
constexpr int kFaceLocal[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
constexpr int kFacePairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

double degreesFromCos(double c) {
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
}

/// Order-preserving map of a float to uint32 (radix selection on float values).
inline uint32_t orderedKey(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
inline float fromOrderedKey(uint32_t k) {
  const uint32_t u = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

constexpr size_t kBuckets = 65536;
using Histogram = std::vector<uint64_t>;

/// Finds the bucket holding the element of rank `rank` (0-based, ascending) and the rank left
/// inside that bucket.
void locate(const Histogram& h, uint64_t rank, uint32_t& bucket, uint64_t& rest) {
  uint64_t seen = 0;
  for (size_t b = 0; b < h.size(); ++b) {
    if (seen + h[b] > rank) {
      bucket = uint32_t(b);
      rest = rank - seen;
      return;
    }
    seen += h[b];
  }
  bucket = uint32_t(h.size() - 1);
  rest = 0;
}

/// One order statistic being selected: pass 1 histograms the high 16 bits of the ordered key and
/// fixes `high` and the rank `rest` left inside that bucket; pass 2 histograms the low 16 bits
/// inside the bucket, which pins the exact float `value`.
struct Selection {
  uint64_t rank = 0;
  uint32_t high = 0;
  uint64_t rest = 0;
  float value = 0;
};

/// Per-thread partial results.
struct Partial {
  double min_cos = 2, max_cos = -2;  // min cos = largest angle
  double min_ratio = 2;
  uint64_t measured = 0;
  std::array<size_t, 3> below{0, 0, 0};  // tets under kSliverDegrees
  Histogram cos_hist, ratio_hist;  // pass 1: high bits; pass 2: low bits per selection
  Histogram low[3];
};

/// Dihedral cosines (6) and radius ratio of one tet; returns the determinant 6V.
double tetQuality(const float* pos, const uint32_t* tv, bool quality, double cosines[6],
                  double& ratio) {
  Vec3 p[4];
  for (int k = 0; k < 4; ++k) {
    const float* q = pos + 3 * size_t(tv[k]);
    p[k] = {q[0], q[1], q[2]};
  }
  const Vec3 a = sub(p[1], p[0]), b = sub(p[2], p[0]), c = sub(p[3], p[0]);
  const Vec3 bxc = cross(b, c);
  const double det = dot(a, bxc);
  if (!quality) return det;
  Vec3 normal[4];
  double inverse_length[4];
  double area2 = 0;  // twice the total face area
  bool zero_area = false;
  for (int f = 0; f < 4; ++f) {
    const Vec3& q0 = p[kFaceLocal[f][0]];
    normal[f] = cross(sub(p[kFaceLocal[f][1]], q0), sub(p[kFaceLocal[f][2]], q0));
    const double length = std::sqrt(dot(normal[f], normal[f]));
    area2 += length;
    zero_area = zero_area || !(length > 0);
    inverse_length[f] = length > 0 ? 1.0 / length : 0.0;
  }
  for (int e = 0; e < 6; ++e) {
    const int f = kFacePairs[e][0], g = kFacePairs[e][1];
    // A zero-area face has no normal: count the tet's angles as 0 degrees (the worst).
    cosines[e] =
        zero_area ? 1.0
                  : std::clamp(-dot(normal[f], normal[g]) * inverse_length[f] * inverse_length[g],
                               -1.0, 1.0);
  }
  ratio = 0;
  if (det != 0 && area2 > 0) {
    const Vec3 num = add(add(scale(bxc, dot(a, a)), scale(cross(c, a), dot(b, b))),
                         scale(cross(a, b), dot(c, c)));
    const double circ = std::sqrt(dot(num, num)) / (2.0 * std::fabs(det));
    const double in = std::fabs(det) / area2;  // 3V / A = (|det| / 2) / (area2 / 2)
    ratio = circ > 0 ? 3.0 * in / circ : 0.0;
  }
  return det;
}

/// Counts a tet whose largest dihedral cosine (its smallest angle) is `max_cos` in `below`.
void countSliver(double max_cos, std::array<size_t, 3>& below) {
  static const std::array<double, 3> limits = [] {
    std::array<double, 3> c{};
    for (size_t k = 0; k < c.size(); ++k) c[k] = std::cos(kSliverDegrees[k] * M_PI / 180.0);
    return c;
  }();
  for (size_t k = 0; k < limits.size(); ++k) below[k] += max_cos > limits[k];
}

}  // namespace

void computeTetMetrics(const TetMesh& mesh, const std::vector<uint8_t>& usable, bool quality,
                       unsigned max_threads, MeshReport& report) {
  const size_t tet_count = mesh.tetCount();
  const float* pos = mesh.positions.data();
  const uint32_t* tets = mesh.tets.data();

  unsigned threads = 1;
  if (tet_count > 200000)
    threads =
        std::clamp(max_threads == 0 ? std::thread::hardware_concurrency() : max_threads, 1u, 8u);
  std::vector<Partial> parts(threads);
  // The threads take whole blocks of kBuckets tets: the volume is summed per block, then over
  // the blocks in order, so that it does not depend on the thread count.
  const size_t blocks = (tet_count + kBuckets - 1) / kBuckets;
  auto runParallel = [&](const auto& work) {
    if (threads == 1) {
      work(size_t(0), blocks, parts[0]);
      return;
    }
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < threads; ++k) {
      const size_t begin = blocks * k / threads, end = blocks * (k + 1) / threads;
      pool.emplace_back([&work, &parts, k, begin, end] { work(begin, end, parts[k]); });
    }
    for (auto& th : pool) th.join();
  };

  // Small meshes (the simplifier's levels, most tests): the order statistics straight from the
  // keys by nth_element, the same values the two histogram passes select, without clearing
  // 65 536-bucket histograms per call.
  if (tet_count <= kBuckets) {
    double volume = 0, min_cos = 2, max_cos = -2, min_ratio = 2;
    std::vector<uint32_t> cos_keys, ratio_keys;
    if (quality) {
      cos_keys.reserve(6 * tet_count);
      ratio_keys.reserve(tet_count);
    }
    double cosines[6], ratio = 0;
    for (size_t t = 0; t < tet_count; ++t) {
      if (!usable[t]) continue;
      volume += tetQuality(pos, tets + 4 * t, quality, cosines, ratio) / 6.0;
      if (!quality) continue;
      double tet_max_cos = -2;
      for (double cs : cosines) {
        min_cos = std::min(min_cos, cs);
        max_cos = std::max(max_cos, cs);
        tet_max_cos = std::max(tet_max_cos, cs);
        cos_keys.push_back(orderedKey(float(cs)));
      }
      countSliver(tet_max_cos, report.tets_below);
      min_ratio = std::min(min_ratio, ratio);
      ratio_keys.push_back(orderedKey(float(ratio)));
    }
    report.tet_volume = volume;
    if (!quality || ratio_keys.empty()) return;
    auto nth = [](std::vector<uint32_t>& keys, uint64_t rank) {
      std::nth_element(keys.begin(), keys.begin() + std::ptrdiff_t(rank), keys.end());
      return fromOrderedKey(keys[size_t(rank)]);
    };
    const uint64_t angles = cos_keys.size();
    const float p5 = nth(cos_keys, angles - 1 - uint64_t(0.05 * double(angles - 1)));
    const float median = nth(cos_keys, angles - 1 - (angles - 1) / 2);
    const float ratio_median = nth(ratio_keys, (ratio_keys.size() - 1) / 2);
    report.dihedral_min = degreesFromCos(max_cos);
    report.dihedral_max = degreesFromCos(min_cos);
    report.dihedral_p5 = std::clamp(degreesFromCos(p5), report.dihedral_min, report.dihedral_max);
    report.dihedral_median =
        std::clamp(degreesFromCos(median), report.dihedral_min, report.dihedral_max);
    report.radius_ratio_min = min_ratio;
    report.radius_ratio_median = std::max<double>(ratio_median, min_ratio);
    return;
  }

  // Pass 1: volume, extremes, high-bit histograms.
  std::vector<double> block_volume(blocks, 0.0);
  runParallel([&](size_t first_block, size_t end_block, Partial& part) {
    if (quality) {
      part.cos_hist.assign(kBuckets, 0);
      part.ratio_hist.assign(kBuckets, 0);
    }
    double cosines[6], ratio = 0;
    const size_t begin = first_block * kBuckets, end = std::min(tet_count, end_block * kBuckets);
    for (size_t t = begin; t < end; ++t) {
      if (!usable[t]) continue;
      block_volume[t / kBuckets] += tetQuality(pos, tets + 4 * t, quality, cosines, ratio) / 6.0;
      if (!quality) continue;
      ++part.measured;
      double tet_max_cos = -2;
      for (double cs : cosines) {
        part.min_cos = std::min(part.min_cos, cs);
        part.max_cos = std::max(part.max_cos, cs);
        tet_max_cos = std::max(tet_max_cos, cs);
        ++part.cos_hist[orderedKey(float(cs)) >> 16];
      }
      countSliver(tet_max_cos, part.below);
      part.min_ratio = std::min(part.min_ratio, ratio);
      ++part.ratio_hist[orderedKey(float(ratio)) >> 16];
    }
  });

  Partial total;
  total.cos_hist.assign(kBuckets, 0);
  total.ratio_hist.assign(kBuckets, 0);
  double volume = 0;
  for (double v : block_volume) volume += v;
  for (const Partial& part : parts) {
    total.min_cos = std::min(total.min_cos, part.min_cos);
    total.max_cos = std::max(total.max_cos, part.max_cos);
    total.min_ratio = std::min(total.min_ratio, part.min_ratio);
    total.measured += part.measured;
    for (size_t k = 0; k < part.below.size(); ++k) report.tets_below[k] += part.below[k];
    for (size_t b = 0; b < part.cos_hist.size(); ++b) total.cos_hist[b] += part.cos_hist[b];
    for (size_t b = 0; b < part.ratio_hist.size(); ++b) total.ratio_hist[b] += part.ratio_hist[b];
  }
  report.tet_volume = volume;
  if (!quality || total.measured == 0) return;

  // Angle percentile p (ascending angles, index floor(p (N - 1))) is the cosine at the mirrored
  // rank in ascending cosine order (cos decreases with the angle).
  const uint64_t angles = 6 * total.measured;
  Selection select[3];
  select[0].rank = angles - 1 - uint64_t(0.05 * double(angles - 1));  // p5 angle
  select[1].rank = angles - 1 - (angles - 1) / 2;                     // median angle
  select[2].rank = (total.measured - 1) / 2;                          // median ratio
  locate(total.cos_hist, select[0].rank, select[0].high, select[0].rest);
  locate(total.cos_hist, select[1].rank, select[1].high, select[1].rest);
  locate(total.ratio_hist, select[2].rank, select[2].high, select[2].rest);

  // Pass 2: low-bit histograms inside the selected buckets.
  runParallel([&](size_t first_block, size_t end_block, Partial& part) {
    for (Histogram& h : part.low) h.assign(kBuckets, 0);
    double cosines[6], ratio = 0;
    const size_t begin = first_block * kBuckets, end = std::min(tet_count, end_block * kBuckets);
    for (size_t t = begin; t < end; ++t) {
      if (!usable[t]) continue;
      tetQuality(pos, tets + 4 * t, true, cosines, ratio);
      for (double cs : cosines) {
        const uint32_t key = orderedKey(float(cs));
        for (int s = 0; s < 2; ++s)
          if ((key >> 16) == select[s].high) ++part.low[s][key & 0xffffu];
      }
      const uint32_t key = orderedKey(float(ratio));
      if ((key >> 16) == select[2].high) ++part.low[2][key & 0xffffu];
    }
  });
  for (int s = 0; s < 3; ++s) {
    Histogram low(kBuckets, 0);
    for (const Partial& part : parts)
      for (size_t b = 0; b < kBuckets; ++b) low[b] += part.low[s][b];
    uint32_t low_bits = 0;
    uint64_t unused = 0;
    locate(low, select[s].rest, low_bits, unused);
    select[s].value = fromOrderedKey((select[s].high << 16) | low_bits);
  }

  report.dihedral_min = degreesFromCos(total.max_cos);
  report.dihedral_max = degreesFromCos(total.min_cos);
  report.dihedral_p5 =
      std::clamp(degreesFromCos(select[0].value), report.dihedral_min, report.dihedral_max);
  report.dihedral_median =
      std::clamp(degreesFromCos(select[1].value), report.dihedral_min, report.dihedral_max);
  report.radius_ratio_min = total.min_ratio;
  report.radius_ratio_median = std::max<double>(select[2].value, total.min_ratio);
}

double enclosedVolume(const TetMesh& mesh, const std::vector<BoundaryFace>& faces,
                      const double origin[3]) {
  const Vec3 o{origin[0], origin[1], origin[2]};
  double sum = 0;
  for (const BoundaryFace& f : faces) {
    Vec3 q[3];
    for (int k = 0; k < 3; ++k) {
      const float* p = mesh.positions.data() + 3 * size_t(f.v[k]);
      q[k] = sub(Vec3{p[0], p[1], p[2]}, o);
    }
    sum += dot(q[0], cross(q[1], q[2]));
  }
  return sum / 6.0;
}

}  // namespace tetlod::lod::detail
