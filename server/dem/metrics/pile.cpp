#include "server/dem/metrics/pile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace snowpile::dem {

namespace {

double mean_radius(const std::vector<PileSphere>& s) {
  double sum = 0.0;
  for (const auto& p : s) sum += p.radius_m;
  return s.empty() ? 0.0 : sum / static_cast<double>(s.size());
}

double bin_width(const std::vector<PileSphere>& pile, const PileMeasureParams& params) {
  return params.bin_width_m > 0.0 ? params.bin_width_m : 2.0 * mean_radius(pile);
}

struct Line {
  double intercept, slope;  // h = intercept - slope r
  bool ok;
};

Line fit(const std::vector<double>& r, const std::vector<double>& h, double r_lo, double r_hi) {
  double n = 0, sr = 0, sh = 0, srr = 0, srh = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    if (r[i] < r_lo || r[i] > r_hi) continue;
    n += 1;
    sr += r[i];
    sh += h[i];
    srr += r[i] * r[i];
    srh += r[i] * h[i];
  }
  const double den = n * srr - sr * sr;
  if (n < 3 || den <= 0.0) return {0, 0, false};
  const double b = (n * srh - sr * sh) / den;
  return {(sh - b * sr) / n, -b, true};
}

}  // namespace

std::vector<PileSphere> spheres_on_platform(const std::vector<PileSphere>& all, double platform_radius_m,
                                            double gap_fraction) {
  std::vector<size_t> idx;
  double r_max = 0.0;
  for (size_t i = 0; i < all.size(); ++i) {
    if (all[i].pos.z() >= 0.0 && std::hypot(all[i].pos.x(), all[i].pos.y()) <= platform_radius_m) {
      idx.push_back(i);
      r_max = std::max(r_max, all[i].radius_m);
    }
  }
  // Breadth-first search from the spheres touching the platform top, over a hash
  // grid of cell 2 r_max (1 + gap).
  const double cell = 2.0 * r_max * (1.0 + gap_fraction) + 1e-12;
  auto key = [&](const Vec3& p) {
    const auto c = (p / cell).array().floor().cast<int64_t>();
    return (c.x() * 73856093) ^ (c.y() * 19349663) ^ (c.z() * 83492791);
  };
  std::unordered_multimap<int64_t, size_t> grid;
  for (size_t k = 0; k < idx.size(); ++k) grid.emplace(key(all[idx[k]].pos), k);
  std::vector<uint8_t> seen(idx.size(), 0);
  std::vector<size_t> queue;
  for (size_t k = 0; k < idx.size(); ++k) {
    const auto& s = all[idx[k]];
    if (s.pos.z() - s.radius_m <= gap_fraction * s.radius_m) {
      seen[k] = 1;
      queue.push_back(k);
    }
  }
  for (size_t q = 0; q < queue.size(); ++q) {
    const auto& s = all[idx[queue[q]]];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Vec3 probe = s.pos + cell * Vec3(dx, dy, dz);
          auto range = grid.equal_range(key(probe));
          for (auto it = range.first; it != range.second; ++it) {
            const size_t k = it->second;
            if (seen[k]) continue;
            const auto& o = all[idx[k]];
            const double reach = s.radius_m + o.radius_m + gap_fraction * std::min(s.radius_m, o.radius_m);
            if ((o.pos - s.pos).squaredNorm() <= reach * reach) {
              seen[k] = 1;
              queue.push_back(k);
            }
          }
        }
  }
  std::vector<PileSphere> out;
  for (size_t k = 0; k < idx.size(); ++k) {
    if (seen[k]) out.push_back(all[idx[k]]);
  }
  return out;
}

double pile_radius_m(const std::vector<PileSphere>& pile, double platform_radius_m) {
  double r = 0.0;
  for (const auto& s : pile) r = std::max(r, std::hypot(s.pos.x(), s.pos.y()) + s.radius_m);
  return std::min(r, platform_radius_m);
}

double pile_height_m(const std::vector<PileSphere>& pile) {
  double h = 0.0;
  for (const auto& s : pile) h = std::max(h, s.pos.z() + s.radius_m);
  return h;
}

std::vector<SectorSurface> sector_surfaces(const std::vector<PileSphere>& pile, const PileMeasureParams& params) {
  const unsigned sectors = std::max(1u, params.sectors);
  const double w = bin_width(pile, params);
  const double r_pile = pile_radius_m(pile, params.platform_radius_m);
  const int bins = std::max(1, static_cast<int>(std::ceil(r_pile / w)));
  // Highest sphere top per (sector, bin), and the radius of that sphere.
  std::vector<double> top(sectors * bins, -std::numeric_limits<double>::infinity()), at(sectors * bins, 0.0);
  for (const auto& s : pile) {
    const double r = std::hypot(s.pos.x(), s.pos.y());
    const int bin = std::min(bins - 1, static_cast<int>(r / w));
    double phi = std::atan2(s.pos.y(), s.pos.x());
    if (phi < 0.0) phi += 2.0 * M_PI;
    const unsigned sector = std::min(sectors - 1, static_cast<unsigned>(phi / (2.0 * M_PI) * sectors));
    const size_t k = sector * bins + bin;
    const double h = s.pos.z() + s.radius_m;
    if (h > top[k]) {
      top[k] = h;
      at[k] = r;
    }
  }
  std::vector<SectorSurface> out(sectors);
  for (unsigned sec = 0; sec < sectors; ++sec) {
    for (int b = 0; b < bins; ++b) {
      const size_t k = sec * bins + b;
      if (!std::isfinite(top[k])) continue;
      out[sec].radius_m.push_back(at[k]);
      out[sec].height_m.push_back(top[k]);
    }
  }
  return out;
}

std::vector<SectorSurface> sector_sides(const std::vector<PileSphere>& pile, const PileMeasureParams& params) {
  const unsigned sectors = std::max(1u, params.sectors);
  const double w = bin_width(pile, params);
  const double height = pile_height_m(pile);
  const int bins = std::max(1, static_cast<int>(std::ceil(height / w)));
  std::vector<double> edge(sectors * bins, -1.0);
  for (const auto& s : pile) {
    const double r = std::hypot(s.pos.x(), s.pos.y()) + s.radius_m;
    const int bin = std::min(bins - 1, static_cast<int>(std::max(0.0, s.pos.z()) / w));
    double phi = std::atan2(s.pos.y(), s.pos.x());
    if (phi < 0.0) phi += 2.0 * M_PI;
    const unsigned sector = std::min(sectors - 1, static_cast<unsigned>(phi / (2.0 * M_PI) * sectors));
    edge[sector * bins + bin] = std::max(edge[sector * bins + bin], r);
  }
  std::vector<SectorSurface> out(sectors);
  for (unsigned sec = 0; sec < sectors; ++sec) {
    for (int b = 0; b < bins; ++b) {
      if (edge[sec * bins + b] < 0.0) continue;
      out[sec].radius_m.push_back(edge[sec * bins + b]);
      out[sec].height_m.push_back((b + 0.5) * w);
    }
  }
  return out;
}

namespace {

void summarize(AngleOfRepose& out) {
  if (out.sector_deg.empty()) return;
  double sum = 0.0;
  for (double a : out.sector_deg) sum += a;
  out.mean_deg = sum / static_cast<double>(out.sector_deg.size());
  double var = 0.0;
  for (double a : out.sector_deg) var += (a - out.mean_deg) * (a - out.mean_deg);
  out.std_deg = out.sector_deg.size() > 1 ? std::sqrt(var / static_cast<double>(out.sector_deg.size() - 1)) : 0.0;
}

AngleOfRepose radial_angle(const std::vector<PileSphere>& pile, const PileMeasureParams& params) {
  AngleOfRepose out;
  out.method = FlankMethod::kRadialBins;
  const double r_pile = pile_radius_m(pile, params.platform_radius_m);
  out.inner_radius_m = params.inner_fraction * r_pile;
  out.outer_radius_m = params.outer_fraction * r_pile;
  std::vector<double> all_r, all_h;
  for (const auto& sec : sector_surfaces(pile, params)) {
    const Line line = fit(sec.radius_m, sec.height_m, out.inner_radius_m, out.outer_radius_m);
    if (line.ok) out.sector_deg.push_back(std::atan(line.slope) * 180.0 / M_PI);
    all_r.insert(all_r.end(), sec.radius_m.begin(), sec.radius_m.end());
    all_h.insert(all_h.end(), sec.height_m.begin(), sec.height_m.end());
  }
  summarize(out);
  const Line pooled = fit(all_r, all_h, out.inner_radius_m, out.outer_radius_m);
  if (pooled.ok) {
    out.fit_intercept_m = pooled.intercept;
    out.fit_slope = pooled.slope;
  }
  return out;
}

// Radius fitted against height, r = r0 - c h, so a vertical flank (c = 0) is as
// well posed as any: the angle is atan(1/c).
AngleOfRepose height_angle(const std::vector<PileSphere>& pile, const PileMeasureParams& params, bool& enough) {
  AngleOfRepose out;
  out.method = FlankMethod::kHeightBins;
  const double h_pile = pile_height_m(pile);
  const double h_lo = params.low_fraction * h_pile, h_hi = params.high_fraction * h_pile;
  enough = (h_hi - h_lo) >= 3.0 * bin_width(pile, params);
  if (!enough) return out;
  std::vector<double> all_r, all_h;
  for (const auto& sec : sector_sides(pile, params)) {
    // fit() fits its second argument against its first: here r against h.
    const Line line = fit(sec.height_m, sec.radius_m, h_lo, h_hi);
    if (line.ok) out.sector_deg.push_back(std::atan2(1.0, line.slope) * 180.0 / M_PI);
    all_r.insert(all_r.end(), sec.radius_m.begin(), sec.radius_m.end());
    all_h.insert(all_h.end(), sec.height_m.begin(), sec.height_m.end());
  }
  summarize(out);
  const Line pooled = fit(all_h, all_r, h_lo, h_hi);
  if (pooled.ok && pooled.slope > 0.0) {
    // The same line as h = intercept - slope r.
    out.fit_slope = 1.0 / pooled.slope;
    out.fit_intercept_m = pooled.intercept / pooled.slope;
  } else if (pooled.ok) {
    out.fit_slope = std::numeric_limits<double>::infinity();
    out.fit_intercept_m = 0.0;
  }
  // The window in radius that the height window covers, for the plots.
  out.inner_radius_m = pooled.ok ? pooled.intercept - pooled.slope * h_hi : 0.0;
  out.outer_radius_m = pooled.ok ? pooled.intercept - pooled.slope * h_lo : 0.0;
  return out;
}

}  // namespace

AngleOfRepose angle_of_repose(const std::vector<PileSphere>& pile, const PileMeasureParams& params) {
  if (params.method == FlankMethod::kHeightBins) {
    bool enough = false;
    AngleOfRepose out = height_angle(pile, params, enough);
    if (enough && !out.sector_deg.empty()) return out;
  }
  return radial_angle(pile, params);
}

std::vector<std::pair<double, double>> surface_profile(const std::vector<PileSphere>& pile,
                                                       const PileMeasureParams& params) {
  const double w = bin_width(pile, params);
  std::vector<double> sum_r, sum_h;
  std::vector<int> count;
  for (const auto& sec : sector_surfaces(pile, params)) {
    for (size_t i = 0; i < sec.radius_m.size(); ++i) {
      const size_t bin = static_cast<size_t>(sec.radius_m[i] / w);
      if (bin >= count.size()) {
        sum_r.resize(bin + 1, 0.0);
        sum_h.resize(bin + 1, 0.0);
        count.resize(bin + 1, 0);
      }
      sum_r[bin] += sec.radius_m[i];
      sum_h[bin] += sec.height_m[i];
      ++count[bin];
    }
  }
  std::vector<std::pair<double, double>> out;
  for (size_t b = 0; b < count.size(); ++b) {
    if (count[b] > 0) out.emplace_back(sum_r[b] / count[b], sum_h[b] / count[b]);
  }
  return out;
}

BulkDensity bulk_density_in_cube(const std::vector<PileSphere>& spheres, double particle_density_kg_m3,
                                 const Vec3& center, double side, int lattice) {
  BulkDensity out;
  out.cube_center_m = center;
  out.cube_side_m = side;
  // Hash the spheres that can reach the cube into cells of the largest diameter.
  double r_max = 0.0;
  const Vec3 lo = center - Vec3::Constant(0.5 * side), hi = center + Vec3::Constant(0.5 * side);
  std::vector<const PileSphere*> near;
  for (const auto& s : spheres) {
    if ((s.pos.array() >= lo.array() - s.radius_m).all() && (s.pos.array() <= hi.array() + s.radius_m).all()) {
      near.push_back(&s);
      r_max = std::max(r_max, s.radius_m);
    }
  }
  if (near.empty()) return out;
  // A dense grid of cells one largest diameter wide over the cube and a cell of
  // margin, spheres counting-sorted by cell (a hash map here took 0.4 s of a
  // 14 s pile run: docs/performance.md).
  const double cell = 2.0 * r_max;
  const Vec3 origin = lo - Vec3::Constant(cell);
  const int n = static_cast<int>(std::ceil(side / cell)) + 3;
  // `along`: a coordinate from the grid's origin in cells.
  auto cell_at = [&](double along) { return std::clamp(static_cast<int>(std::floor(along)), 0, n - 1); };
  auto cell_of = [&](double v, double o) { return cell_at((v - o) / cell); };
  auto index = [&](int x, int y, int z) { return (static_cast<size_t>(z) * n + y) * n + x; };
  std::vector<uint32_t> start(static_cast<size_t>(n) * n * n + 1, 0), cell_index(near.size());
  for (size_t k = 0; k < near.size(); ++k) {
    const Vec3& p = near[k]->pos;
    cell_index[k] = static_cast<uint32_t>(index(cell_of(p.x(), origin.x()), cell_of(p.y(), origin.y()), cell_of(p.z(), origin.z())));
    ++start[cell_index[k] + 1];
  }
  for (size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  std::vector<const PileSphere*> sorted(near.size());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t k = 0; k < near.size(); ++k) sorted[fill[cell_index[k]]++] = near[k];
  }
  // Quasi-random points (the R3 Kronecker sequence, Roberts 2018) rather than a
  // regular lattice, which would alias with an ordered packing.
  const long points = static_cast<long>(lattice) * lattice * lattice;
  const double g = 1.22074408460575947536;
  const Vec3 alpha(1.0 / g, 1.0 / (g * g), 1.0 / (g * g * g));
  long inside = 0;
  for (long m = 0; m < points; ++m) {
    const Vec3 u = (0.5 + alpha.array() * static_cast<double>(m + 1)).unaryExpr([](double v) { return v - std::floor(v); });
    const Vec3 p = lo + side * u;
    // A sphere holding the point has its centre within r_max of it, so in the
    // point's cell or, along each axis, the neighbour on the point's nearer side
    // (cells are 2 r_max wide): 8 cells, not 27. The point is inside the cube,
    // so those are on the grid.
    int first[3];
    for (int axis = 0; axis < 3; ++axis) {
      const double along = (p[axis] - origin[axis]) / cell;
      const int c = cell_at(along);
      first[axis] = along - c < 0.5 ? c - 1 : c;
    }
    bool hit = false;
    for (int z = first[2]; z <= first[2] + 1 && !hit; ++z)
      for (int y = first[1]; y <= first[1] + 1 && !hit; ++y)
        for (int x = first[0]; x <= first[0] + 1 && !hit; ++x) {
          const size_t c = index(x, y, z);
          for (uint32_t k = start[c]; k < start[c + 1]; ++k) {
            const auto* s = sorted[k];
            if ((s->pos - p).squaredNorm() < s->radius_m * s->radius_m) {
              hit = true;
              break;
            }
          }
        }
    if (hit) ++inside;
  }
  out.solid_fraction = static_cast<double>(inside) / static_cast<double>(points);
  out.density_kg_m3 = out.solid_fraction * particle_density_kg_m3;
  return out;
}

BulkDensity bulk_density(const std::vector<PileSphere>& pile, double particle_density_kg_m3,
                         const PileMeasureParams& params) {
  const double side = params.density_cube_m;
  const Vec3 center(0.0, 0.0, 2.0 * mean_radius(pile) + 0.5 * side);
  return bulk_density_in_cube(pile, particle_density_kg_m3, center, side);
}

}  // namespace snowpile::dem
