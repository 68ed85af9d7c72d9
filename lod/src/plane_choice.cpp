#include "tetlod/lod/plane_choice.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "parallel.h"
#include "tetlod/lod/plane_sections.h"

namespace tetlod::lod {
namespace {

// A raster over the model's (x, y) bounding box: cell (i, j) has its centre at
// (x0 + (i + 0.5) h, y0 + (j + 0.5) h); cells are stored row by row (index j * nx + i).
struct Grid {
  double x0 = 0, y0 = 0, h = 1;
  size_t nx = 0, ny = 0;
  size_t size() const { return nx * ny; }
};

// Cell window [i0, i1) x [j0, j1).
struct Window {
  size_t i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  bool empty() const { return i0 >= i1 || j0 >= j1; }
  void add(const Window& o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    i0 = std::min(i0, o.i0), i1 = std::max(i1, o.i1);
    j0 = std::min(j0, o.j0), j1 = std::max(j1, o.j1);
  }
};

// Marks the cells whose centre lies in one of the region's triangles (edges included);
// returns the window of the marked cells.
Window rasterise(const Grid& g, const TetMesh& mesh, const SectionRegion& region,
                 std::vector<uint8_t>& mask) {
  Window w;
  for (const SectionTriangle& tri : region.triangles) {
    double px[3], py[3];
    for (int c = 0; c < 3; ++c) {
      const auto p = mesh.position(tri.v[c]);
      px[c] = (double(p[0]) - g.x0) / g.h - 0.5;  // in cell-centre units
      py[c] = (double(p[1]) - g.y0) / g.h - 0.5;
    }
    const double lo_x = std::min({px[0], px[1], px[2]}), hi_x = std::max({px[0], px[1], px[2]});
    const double lo_y = std::min({py[0], py[1], py[2]}), hi_y = std::max({py[0], py[1], py[2]});
    const long i_lo = std::max(0L, long(std::ceil(lo_x)));
    const long i_hi = std::min(long(g.nx) - 1, long(std::floor(hi_x)));
    const long j_lo = std::max(0L, long(std::ceil(lo_y)));
    const long j_hi = std::min(long(g.ny) - 1, long(std::floor(hi_y)));
    const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (area == 0) continue;
    const double sign = area > 0 ? 1.0 : -1.0;
    for (long j = j_lo; j <= j_hi; ++j)
      for (long i = i_lo; i <= i_hi; ++i) {
        bool in = true;
        for (int e = 0; e < 3 && in; ++e) {
          const int f = (e + 1) % 3;
          const double s = (px[f] - px[e]) * (double(j) - py[e]) -
                           (double(i) - px[e]) * (py[f] - py[e]);
          in = sign * s >= 0;
        }
        if (!in) continue;
        mask[size_t(j) * g.nx + size_t(i)] = 1;
        w.add(Window{size_t(i), size_t(i) + 1, size_t(j), size_t(j) + 1});
      }
  }
  return w;
}

// One-dimensional squared distance transform of f (Felzenszwalb and Huttenlocher 2012), in
// place, over n samples at unit spacing; v and z are scratch buffers.
void distance1d(float* f, size_t stride, size_t n, std::vector<float>& d, std::vector<size_t>& v,
                std::vector<double>& z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  d.resize(n), v.resize(n), z.resize(n + 1);
  size_t k = 0;
  bool any = false;
  for (size_t q = 0; q < n; ++q) {
    const double fq = f[q * stride];
    if (!std::isfinite(fq)) continue;
    if (!any) {
      v[0] = q, z[0] = -kInf, z[1] = kInf, any = true;
      continue;
    }
    double s;
    for (;;) {
      const size_t p = v[k];
      s = ((fq + double(q) * double(q)) - (double(f[p * stride]) + double(p) * double(p))) /
          (2.0 * (double(q) - double(p)));
      if (s > z[k]) break;  // z[0] = -inf ends it
      --k;
    }
    ++k;
    v[k] = q, z[k] = s, z[k + 1] = kInf;
  }
  if (!any) return;  // all infinite: stays so
  k = 0;
  for (size_t q = 0; q < n; ++q) {
    while (z[k + 1] < double(q)) ++k;
    const double dq = double(q) - double(v[k]);
    d[q] = float(dq * dq + double(f[v[k] * stride]));
  }
  for (size_t q = 0; q < n; ++q) f[q * stride] = d[q];
}

// Euclidean distance (mm) from every cell centre to the nearest marked cell centre; infinite
// when no cell is marked.
std::vector<float> distanceTo(const Grid& g, const std::vector<uint8_t>& marked) {
  std::vector<float> f(g.size());
  for (size_t c = 0; c < g.size(); ++c)
    f[c] = marked[c] ? 0.0f : std::numeric_limits<float>::infinity();
  std::vector<float> d;
  std::vector<size_t> v;
  std::vector<double> z;
  for (size_t j = 0; j < g.ny; ++j) distance1d(&f[j * g.nx], 1, g.nx, d, v, z);
  for (size_t i = 0; i < g.nx; ++i) distance1d(&f[i], g.nx, g.ny, d, v, z);
  for (float& x : f) x = std::isfinite(x) ? float(std::sqrt(double(x)) * g.h) : x;
  return f;
}

// Signed distance (mm) to the region marked in `in`: negative inside; `far` everywhere when the
// region is empty.
std::vector<float> signedDistance(const Grid& g, const std::vector<uint8_t>& in, float far) {
  std::vector<uint8_t> out(g.size());
  bool any = false;
  for (size_t c = 0; c < g.size(); ++c) out[c] = !in[c], any = any || in[c];
  if (!any) return std::vector<float>(g.size(), far);
  const std::vector<float> to_in = distanceTo(g, in), to_out = distanceTo(g, out);
  std::vector<float> sd(g.size());
  const float half = float(0.5 * g.h);
  for (size_t c = 0; c < g.size(); ++c)
    sd[c] = in[c] ? -(std::min(to_out[c], far) - half) : (std::min(to_in[c], far) - half);
  return sd;
}

// What one plane contributes: the signed distances of its two sections, and its boundary cells
// (the contours of both sections and the caps between them) with the distance to them.
struct PlaneRaster {
  std::vector<float> sd_below, sd_above;
  std::vector<uint32_t> boundary_cells;
  std::vector<float> to_boundary;
  Window window;  // of both sections, grown by two cells
};

PlaneRaster rasterPlane(const Grid& g, const TetMesh& mesh, const PlaneSection& section,
                        float far) {
  PlaneRaster r;
  std::vector<uint8_t> below(g.size(), 0), above(g.size(), 0);
  r.window = rasterise(g, mesh, section.below, below);
  r.window.add(rasterise(g, mesh, section.above, above));
  if (!r.window.empty()) {
    r.window.i0 = r.window.i0 >= 2 ? r.window.i0 - 2 : 0;
    r.window.j0 = r.window.j0 >= 2 ? r.window.j0 - 2 : 0;
    r.window.i1 = std::min(g.nx, r.window.i1 + 2);
    r.window.j1 = std::min(g.ny, r.window.j1 + 2);
  }
  r.sd_below = signedDistance(g, below, far);
  r.sd_above = signedDistance(g, above, far);
  std::vector<uint8_t> boundary(g.size(), 0);
  auto edgeOf = [&](const std::vector<uint8_t>& m, size_t i, size_t j) {
    const size_t c = j * g.nx + i;
    if (!m[c]) return false;
    return i == 0 || j == 0 || i + 1 == g.nx || j + 1 == g.ny || !m[c - 1] || !m[c + 1] ||
           !m[c - g.nx] || !m[c + g.nx];
  };
  for (size_t j = 0; j < g.ny; ++j)
    for (size_t i = 0; i < g.nx; ++i) {
      const size_t c = j * g.nx + i;
      if (below[c] != above[c] || edgeOf(below, i, j) || edgeOf(above, i, j)) {
        boundary[c] = 1;
        r.boundary_cells.push_back(uint32_t(c));
      }
    }
  r.to_boundary = distanceTo(g, boundary);
  return r;
}

// The error of the slab between planes a < b at its skipped plane k (see the header).
double skippedPlaneError(const Grid& g, const std::vector<PlaneRaster>& r,
                         const std::vector<double>& z, size_t a, size_t b, size_t k,
                         const Window& w, std::vector<float>& f) {
  const double t = (z[k] - z[a]) / (z[b] - z[a]);
  const double dz = z[b] - z[a];
  const std::vector<float>& sa = r[a].sd_above;
  const std::vector<float>& sb = r[b].sd_below;
  const PlaneRaster& rk = r[k];
  double worst = 0;
  // The input's boundary on plane k against the interpolated surface.
  for (uint32_t c : rk.boundary_cells) {
    const double fa = sa[c], fb = sb[c];
    const double value = (1 - t) * fa + t * fb;
    const double slope = (fb - fa) / dz;
    worst = std::max(worst, std::abs(value) / std::sqrt(1 + slope * slope));
  }
  // The interpolated surface's trace on plane k against the input's boundary there.
  if (w.empty()) return worst;
  f.resize(g.size());
  for (size_t j = w.j0; j < w.j1; ++j)
    for (size_t i = w.i0; i < w.i1; ++i) {
      const size_t c = j * g.nx + i;
      f[c] = float((1 - t) * sa[c] + t * sb[c]);
    }
  for (size_t j = w.j0; j < w.j1; ++j)
    for (size_t i = w.i0; i < w.i1; ++i) {
      const size_t c = j * g.nx + i;
      if (f[c] > 0) continue;
      const bool edge = i == w.i0 || j == w.j0 || i + 1 == w.i1 || j + 1 == w.j1 ||
                        f[c - 1] > 0 || f[c + 1] > 0 || f[c - g.nx] > 0 || f[c + g.nx] > 0;
      if (edge) worst = std::max(worst, double(std::min(rk.to_boundary[c], float(1e30))));
    }
  return worst;
}

struct Score {
  double worst = std::numeric_limits<double>::infinity();
  double sum = std::numeric_limits<double>::infinity();
  bool betterThan(const Score& o, PlaneObjective objective) const {
    if (objective == PlaneObjective::kSlabSum)
      return sum < o.sum || (sum == o.sum && worst < o.worst);
    return worst < o.worst || (worst == o.worst && sum < o.sum);
  }
};

}  // namespace

StatusOr<SlabErrorTable> slabErrorTable(const TetMesh& mesh, const LayeredModel& model,
                                        size_t span, const PlaneChoiceOptions& options) {
  if (model.planes.size() < 2 || model.vertex_plane.size() != mesh.vertexCount())
    return Status(StatusCode::kInvalidArgument,
                  "slab error table: the layered model does not match the mesh");
  if (span == 0)
    return Status(StatusCode::kInvalidArgument, "slab error table: a slab span of 0 layers");
  if (options.raster_cells < 8)
    return Status(StatusCode::kInvalidArgument,
                  "plane choice: raster_cells " + std::to_string(options.raster_cells) +
                      " is below 8");
  const size_t planes = model.planes.size();

  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], double(mesh.positions[3 * v + a]));
      hi[a] = std::max(hi[a], double(mesh.positions[3 * v + a]));
    }
  Grid g;
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-9});
  g.h = extent / double(options.raster_cells);
  g.x0 = lo[0] - 2 * g.h, g.y0 = lo[1] - 2 * g.h;
  g.nx = size_t(std::ceil((hi[0] - lo[0]) / g.h)) + 4;
  g.ny = size_t(std::ceil((hi[1] - lo[1]) / g.h)) + 4;
  const float far = float(2 * std::hypot(double(g.nx), double(g.ny)) * g.h);

  // The sections are made a few planes at a time and gone once rasterised: the sections of all
  // planes at once (their faces and arrangements) held four times the rasters' memory.
  std::vector<PlaneRaster> raster(planes);
  const size_t chunk = 8;
  for (size_t first = 0; first < planes; first += chunk) {
    std::vector<size_t> some;
    for (size_t p = first; p < std::min(planes, first + chunk); ++p) some.push_back(p);
    auto sections = planeSections(mesh, model, some);
    if (!sections) return sections.status();
    detail::parallelFor(some.size(), options.threads, [&](size_t i) {
      raster[some[i]] = rasterPlane(g, mesh, (*sections)[i], far);
    });
  }

  SlabErrorTable table;
  table.planes = planes;
  table.span = span;
  table.cell_mm = g.h;
  table.errors.assign(planes * span, 0.0);
  detail::parallelFor(planes, options.threads, [&](size_t a) {
    std::vector<float> f;
    for (size_t b = a + 2; b < planes && b <= a + span; ++b) {
      Window w;
      for (size_t p = a; p <= b; ++p) w.add(raster[p].window);
      double worst = 0;
      for (size_t k = a + 1; k < b; ++k)
        worst = std::max(worst, skippedPlaneError(g, raster, model.planes, a, b, k, w, f));
      // Below a cell the raster cannot tell (a prism's slabs come out at half a cell).
      table.errors[a * span + (b - a - 1)] = worst < g.h ? 0.0 : worst;
    }
  });
  return table;
}

StatusOr<PlaneChoice> chooseKeptPlanes(const SlabErrorTable& table, size_t slabs,
                                       const std::vector<size_t>& uniform,
                                       PlaneObjective objective) {
  const size_t layers = table.planes - 1;
  if (slabs == 0 || slabs > layers)
    return Status(StatusCode::kInvalidArgument,
                  "plane choice: " + std::to_string(slabs) + " slabs for " +
                      std::to_string(layers) + " layers");
  bool uniform_ok = uniform.size() == slabs + 1 && uniform.front() == 0 &&
                    uniform.back() == layers;
  for (size_t i = 1; uniform_ok && i < uniform.size(); ++i)
    uniform_ok = uniform[i] > uniform[i - 1];
  if (!uniform_ok)
    return Status(StatusCode::kInvalidArgument,
                  "plane choice: the uniform planes are not " + std::to_string(slabs + 1) +
                      " increasing planes from 0 to " + std::to_string(layers));
  auto slabError = [&](size_t a, size_t b) {
    return b - a > table.span ? std::numeric_limits<double>::infinity() : table.error(a, b);
  };
  PlaneChoice choice;
  choice.cell_mm = table.cell_mm;
  Score uniform_score{0, 0};
  for (size_t i = 0; i + 1 < uniform.size(); ++i) {
    const double e = slabError(uniform[i], uniform[i + 1]);
    uniform_score.worst = std::max(uniform_score.worst, e);
    uniform_score.sum += e;
  }
  // best[s][p]: the best score of s slabs covering planes 0 .. p; from[s][p] its previous plane.
  std::vector<std::vector<Score>> best(slabs + 1, std::vector<Score>(table.planes));
  std::vector<std::vector<size_t>> from(slabs + 1, std::vector<size_t>(table.planes, 0));
  best[0][0] = Score{0, 0};
  for (size_t s = 1; s <= slabs; ++s)
    for (size_t p = s; p <= layers; ++p)
      for (size_t q = (p > table.span ? p - table.span : 0); q < p; ++q) {
        if (!std::isfinite(best[s - 1][q].worst)) continue;
        const double e = slabError(q, p);
        const Score cand{std::max(best[s - 1][q].worst, e), best[s - 1][q].sum + e};
        if (cand.betterThan(best[s][p], objective)) best[s][p] = cand, from[s][p] = q;
      }
  const Score found = best[slabs][layers];
  choice.uniform_estimate_mm = uniform_score.worst;
  if (!std::isfinite(found.worst) && !std::isfinite(uniform_score.worst))
    return Status(StatusCode::kInvalidArgument,
                  "plane choice: no " + std::to_string(slabs) + " slabs of at most " +
                      std::to_string(table.span) + " layers cover " + std::to_string(layers) +
                      " layers");
  if (!found.betterThan(uniform_score, objective)) {
    choice.kept_planes = uniform;
    choice.estimate_mm = uniform_score.worst;
    return choice;
  }
  choice.kept_planes.assign(slabs + 1, 0);
  size_t p = layers;
  for (size_t s = slabs; s > 0; --s) {
    choice.kept_planes[s] = p;
    p = from[s][p];
  }
  choice.estimate_mm = found.worst;
  return choice;
}

StatusOr<SlabErrorTable> choiceTable(const TetMesh& mesh, const LayeredModel& model,
                                     const std::vector<size_t>& uniform,
                                     const PlaneChoiceOptions& options) {
  const size_t layers = model.planes.size() > 0 ? model.planes.size() - 1 : 0;
  size_t span = options.max_span == 0 ? layers : std::min(options.max_span, layers);
  // The uniform planes must be in the table.
  for (size_t i = 0; i + 1 < uniform.size(); ++i)
    if (uniform[i + 1] > uniform[i]) span = std::max(span, uniform[i + 1] - uniform[i]);
  return slabErrorTable(mesh, model, std::max<size_t>(1, span), options);
}

StatusOr<PlaneChoice> chooseKeptPlanes(const TetMesh& mesh, const LayeredModel& model,
                                       size_t slabs, const std::vector<size_t>& uniform,
                                       const PlaneChoiceOptions& options) {
  auto table = choiceTable(mesh, model, uniform, options);
  if (!table) return table.status();
  return chooseKeptPlanes(*table, slabs, uniform, options.objective);
}

}  // namespace tetlod::lod
