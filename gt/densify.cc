#include "gt/densify.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/memory.h"

// Every CGAL container of this file allocates from the strip's huge-page arena (see Densify). The
// vertex info below is a type of this file only, so these CGAL instantiations cannot collide
// with others built with CGAL's default allocator.
#define CGAL_ALLOCATOR(T) dimkit::ArenaAllocator<T>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

namespace dimkit::gt {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
struct SiteId {
  uint32_t k = 0;
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<SiteId, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;

}  // namespace

DenseDepth Densify(const ProjectedPoints& p, const SparseDepth& s, double pixel_angle,
                   bool value_is_height, const DensifyOptions& o) {
  o.Check();
  // The output covers the image; the sites include the selection's margin, so that triangles
  // reach the image border.
  const int w = s.ImageWidth(), h = s.ImageHeight(), m = s.margin;
  const int ext_w = s.value.Width(), ext_h = s.value.Height();
  DenseDepth d{DepthMap(w, h, kInvalidDepth), Raster<uint8_t>(w, h, 0)};
  // The kept points copied out in pixel order, so that the triangles' vertices (CGAL hands out
  // faces roughly in its spatially sorted insertion order) are near each other in memory; the
  // projected points themselves are in Lidar order, where every vertex would be a cache miss.
  struct Site { float u, v, range, value; };
  // Counted then filled per row, in parallel (the reads into the points are random). Within a
  // row the sites are in increasing u (one per pixel).
  std::vector<size_t> row_start(ext_h + 1, 0);
  tbb::parallel_for(0, ext_h, [&](int v) {
    size_t c = 0;
    for (int u = 0; u < ext_w; ++u) c += s.index.At(u, v) >= 0;
    row_start[v + 1] = c;
  });
  for (int v = 0; v < ext_h; ++v) row_start[v + 1] += row_start[v];
  std::vector<Site> site;
  ResizeHuge(&site, row_start[ext_h]);
  tbb::parallel_for(0, ext_h, [&](int v) {
    size_t k = row_start[v];
    for (int u = 0; u < ext_w; ++u) {
      const int32_t i = s.index.At(u, v);
      if (i >= 0) site[k++] = {p.u[i], p.v[i], p.range[i], p.value[i]};
    }
  });
  const size_t n_sites = site.size();
  if (n_sites < 3) {
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        if (s.IndexAt(u, v) >= 0) { d.value.At(u, v) = s.value.At(u + m, v + m); d.source.At(u, v) = 1; ++d.lidar_pixels; }
    return d;
  }

  // Edge limit from the mean point spacing sqrt(area / points): nearest-neighbour distances
  // would understate it (scan lines and overlapping strips put points close in pairs).
  double limit = o.max_edge_px;
  if (limit <= 0) {
    const double spacing = std::sqrt(static_cast<double>(ext_w) * ext_h / n_sites);
    limit = std::max(2.0, 3.0 * spacing);
  }
  d.max_edge_px = limit;
  const double spacing_px = std::sqrt(static_cast<double>(ext_w) * ext_h / n_sites);
  const double rim = o.rim_spacings * spacing_px, edge = o.edge_fill_spacings * spacing_px;
  const double slope = std::tan(o.max_incidence_deg * M_PI / 180.0);
  const double min_sin = std::sin(o.min_angle_deg * M_PI / 180.0);

  // The image is cut into vertical strips triangulated in parallel. Each strip takes the points
  // of its core plus an overlap of 3 edge limits; a triangle touching the core is rasterised
  // only over the core's pixels. Delaunay is local: kept triangles (edges <= limit) of the core
  // are those of the whole triangulation away from density jumps. The strip count is fixed, so
  // the result does not depend on the number of cores.
  // Eight strips rather than one per core: the strips running at a time are what touches fresh
  // memory (later ones reuse their arena chunks through the pool), at 3 % of sites in overlaps.
  const int strips = std::clamp(w / 256, 1, 8);
  ChunkPool pool;
  struct Counts { uint64_t triangles = 0, kept = 0, lng = 0, jump = 0, sliver = 0; };
  std::vector<Counts> counts(strips);
  tbb::parallel_for(0, strips, [&](int t) {
    const double x0 = static_cast<double>(w) * t / strips - 0.5, x1 = static_cast<double>(w) * (t + 1) / strips - 0.5;
    const double margin = 3 * limit;
    // The strip's sites, row by row: each row's run is found by binary search on u. The runs
    // index the shared site array: no copy of the points per strip.
    std::vector<std::pair<size_t, size_t>> runs;  // [begin, end) into site, non-empty rows only
    size_t mine = 0;
    auto by_u = [](const Site& a, float u) { return a.u < u; };
    for (int v = 0; v < ext_h; ++v) {
      const Site* row = site.data() + row_start[v];
      const Site* end = site.data() + row_start[v + 1];
      const Site* lo = std::lower_bound(row, end, static_cast<float>(x0 - margin), by_u);
      const Site* hi = std::lower_bound(lo, end, static_cast<float>(x1 + margin), by_u);
      if (hi == lo) continue;
      runs.emplace_back(lo - site.data(), hi - site.data());
      mine += hi - lo;
    }
    if (mine < 3) return;
    // Insertion row by row, each point located from the previous vertex: the sites come in
    // pixel order, so consecutive ones are neighbours and every locate is a step or two. This is
    // 20 % faster than CGAL's range insertion, whose spatial sort is the cost this order makes
    // unnecessary. The rows go in four interleaved sweeps (0, 4, 8, ..., then 1, 5, 9, ...),
    // each serpentine: in a plain top-to-bottom sweep every point falls outside the convex hull
    // built so far, and inserting there costs more than inside a triangle between two inserted
    // rows (measured at 10 M points, CPU over the strips: insertion 5.3 -> 4.6 s, the faces'
    // rasterisation 1.7 -> 1.8 s as the faces' memory order loosens; 2 sweeps gave 4.9 s, 8 gave
    // 4.8 s). The triangulation is the same (Delaunay is unique up to the diagonal chosen among
    // cocircular points).
    HugePageArena arena(&pool);  // declared before, so destroyed after, the triangulation
    const ScopedArena scope(&arena);
    Delaunay dt;
    Delaunay::Vertex_handle hint;
    auto insert = [&](size_t k) {
      const Kernel::Point_2 q(site[k].u, site[k].v);
      hint = hint == Delaunay::Vertex_handle() ? dt.insert(q) : dt.insert(q, hint->face());
      hint->info().k = static_cast<uint32_t>(k);
    };
    constexpr size_t kSweeps = 4;
    for (size_t sweep = 0; sweep < kSweeps; ++sweep)
      for (size_t r = sweep; r < runs.size(); r += kSweeps) {
        if ((r / kSweeps) % 2 == 0) {
          for (size_t k = runs[r].first; k < runs[r].second; ++k) insert(k);
        } else {
          for (size_t k = runs[r].second; k-- > runs[r].first;) insert(k);
        }
      }
    Counts& c = counts[t];
    const int core_u0 = static_cast<int>(std::ceil(x0)), core_u1 = static_cast<int>(std::ceil(x1)) - 1;
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
      // Positions from the vertices themselves: the site (range, value) is read only for the
      // triangles that hold a pixel centre, about half of them.
      double x[3], y[3], r[3], val[3];
      for (int k = 0; k < 3; ++k) {
        const Kernel::Point_2& q = f->vertex(k)->point();
        x[k] = q.x(); y[k] = q.y();
      }
      const int u0 = std::max({0, core_u0, static_cast<int>(std::ceil(std::min({x[0], x[1], x[2]})))});
      const int u1 = std::min({w - 1, core_u1, static_cast<int>(std::floor(std::max({x[0], x[1], x[2]})))});
      const double cx = (x[0] + x[1] + x[2]) / 3;
      const bool counted = cx >= x0 && cx < x1;  // each triangle counted by one strip
      if (counted) ++c.triangles;
      // Rows too, before any classification: most small triangles hold no pixel centre.
      const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({y[0], y[1], y[2]}))));
      const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({y[0], y[1], y[2]}))));
      if (u0 > u1 || v0 > v1) continue;  // covers no pixel of this core
      for (int k = 0; k < 3; ++k) {
        const Site& q = site[f->vertex(k)->info().k];
        r[k] = q.range; val[k] = q.value;
      }
      double len[3];
      bool jump = false;
      for (int k = 0; k < 3; ++k) {
        const int a = k, b = (k + 1) % 3;
        len[k] = std::sqrt((x[a] - x[b]) * (x[a] - x[b]) + (y[a] - y[b]) * (y[a] - y[b]));  // not hypot: 5x slower, no overflow here
        // A surface tilted by up to max_incidence changes range by at most slope x footprint.
        const double footprint = std::min(r[a], r[b]) * pixel_angle * len[k];
        if (std::abs(r[a] - r[b]) > slope * footprint + o.jump_tolerance_m) jump = true;
      }
      const double longest = std::max({len[0], len[1], len[2]});
      // Long triangles and slivers on one surface (no jump) still fill their pixels within
      // `rim` of a vertex: those pixels are as near a Lidar point as any in a kept triangle.
      // Triangles across a discontinuity fill only their pixels within `edge` of a vertex, each
      // with its nearest vertex's value: the surface of the nearest Lidar point, never a blend.
      bool rim_only = false, nearest_only = false;
      if (longest > limit) {
        c.lng += counted;
        if (jump) { if (edge <= 0) continue; nearest_only = true; }
        else if (rim <= 0) continue;
        else rim_only = true;
      } else if (jump) {
        c.jump += counted;
        if (edge <= 0) continue;
        nearest_only = true;
      } else {
        const double area2 = std::abs((x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]));
        // Smallest angle's sine = 2 area / (product of the two longest edges).
        std::sort(len, len + 3);
        if (area2 / (len[1] * len[2]) < min_sin) {
          c.sliver += counted;
          if (rim <= 0) continue;
          rim_only = true;
        } else {
          c.kept += counted;
        }
      }
      // Rasterise: pixel centres inside the triangle (barycentric), inverse depth for pinhole.
      const double det = (y[1] - y[2]) * (x[0] - x[2]) + (x[2] - x[1]) * (y[0] - y[2]);
      const double inv_det = 1 / det;
      const double inv_val[3] = {1 / val[0], 1 / val[1], 1 / val[2]};
      const double reach = nearest_only ? edge : rim;
      auto fill = [&](int u, int v) {
        const double l0 = ((y[1] - y[2]) * (u - x[2]) + (x[2] - x[1]) * (v - y[2])) * inv_det;
        const double l1 = ((y[2] - y[0]) * (u - x[2]) + (x[0] - x[2]) * (v - y[2])) * inv_det;
        const double l2 = 1 - l0 - l1;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) return;
        if (rim_only || nearest_only) {
          int best = 0;
          double near2 = 1e300;
          for (int k = 0; k < 3; ++k) {
            const double dd = (u - x[k]) * (u - x[k]) + (v - y[k]) * (v - y[k]);
            if (dd < near2) { near2 = dd; best = k; }
          }
          if (near2 > reach * reach) return;
          if (nearest_only) {
            d.value.At(u, v) = static_cast<float>(val[best]);
            d.source.At(u, v) = 2;
            return;
          }
        }
        double value;
        if (value_is_height) value = l0 * val[0] + l1 * val[1] + l2 * val[2];
        else value = 1.0 / (l0 * inv_val[0] + l1 * inv_val[1] + l2 * inv_val[2]);
        d.value.At(u, v) = static_cast<float>(value);
        d.source.At(u, v) = 2;
      };
      if (!rim_only && !nearest_only) {
        for (int v = v0; v <= v1; ++v)
          for (int u = u0; u <= u1; ++u) fill(u, v);
        continue;
      }
      // Only pixels near a vertex: the boxes around the vertices, not the (long) triangle's.
      // A pixel in two boxes gets the same value twice.
      for (int k = 0; k < 3; ++k) {
        const int bu0 = std::max(u0, static_cast<int>(std::ceil(x[k] - reach)));
        const int bu1 = std::min(u1, static_cast<int>(std::floor(x[k] + reach)));
        const int bv0 = std::max(v0, static_cast<int>(std::ceil(y[k] - reach)));
        const int bv1 = std::min(v1, static_cast<int>(std::floor(y[k] + reach)));
        for (int v = bv0; v <= bv1; ++v)
          for (int u = bu0; u <= bu1; ++u) fill(u, v);
      }
    }
  });
  for (const Counts& c : counts) {
    d.triangles += c.triangles; d.kept_triangles += c.kept; d.rejected_long += c.lng;
    d.rejected_jump += c.jump; d.rejected_sliver += c.sliver;
  }
  // Pixels holding a Lidar point are marked as such. Their value stays the interpolated one at
  // the pixel centre when a triangle covers it (the point itself sits up to half a pixel away,
  // which on a tilted roof is centimetres); isolated points give their own value.
  std::vector<uint64_t> row_lidar(h, 0), row_interpolated(h, 0);
  tbb::parallel_for(0, h, [&](int v) {
    for (int u = 0; u < w; ++u) {
      if (s.IndexAt(u, v) >= 0) {
        if (!IsValid(d.value.At(u, v))) d.value.At(u, v) = s.value.At(u + m, v + m);
        d.source.At(u, v) = 1;
      }
      row_lidar[v] += d.source.At(u, v) == 1;
      row_interpolated[v] += d.source.At(u, v) == 2;
    }
  });
  for (int v = 0; v < h; ++v) { d.lidar_pixels += row_lidar[v]; d.interpolated_pixels += row_interpolated[v]; }
  return d;
}

}  // namespace dimkit::gt
