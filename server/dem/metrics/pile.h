#pragma once
/// Pile metrics from particle positions (DESIGN.md, "Measuring a pile"): one
/// function per metric, all on the same list of spheres, platform top centred at
/// the origin, z up.
#include <vector>

#include "server/dem/types.h"

namespace snowpile::dem {

struct PileSphere {
  Vec3 pos;
  double radius_m;
};

enum class FlankMethod {
  /// Outer radius of the pile in height bins, radius fitted against height between
  /// inner and outer fractions of the pile height: sees vertical flanks (blocks,
  /// columns: 90 degrees), which a height-against-radius fit cannot. Piles too flat
  /// for three height bins on the flank fall back to kRadialBins.
  kHeightBins,
  /// Top of the pile in radial bins, height fitted against radius between inner and
  /// outer fractions of the pile radius (DESIGN.md's first method).
  kRadialBins,
};

struct PileMeasureParams {
  FlankMethod method = FlankMethod::kHeightBins;
  double platform_radius_m = 0.0125;
  unsigned sectors = 8;
  double inner_fraction = 0.2;  // kRadialBins: of the pile radius (tip left out)
  double outer_fraction = 0.9;  // and the rim
  double low_fraction = 0.2;    // kHeightBins: of the pile height (skirt left out)
  double high_fraction = 0.8;   // and the tip
  double bin_width_m = 0.0;     // 0: two mean radii
  double density_cube_m = 0.005;
};

/// Spheres on the platform: centre above the platform top, within its radius, and
/// linked to the platform top through a chain of touching spheres (gaps up to
/// `gap_fraction` of the smaller radius count as touching), so grains still in the
/// air are left out of a particle file's pile.
std::vector<PileSphere> spheres_on_platform(const std::vector<PileSphere>& all, double platform_radius_m,
                                            double gap_fraction = 0.02);

/// Radius of the pile's base: the platform radius, or less for a pile that does
/// not cover it.
double pile_radius_m(const std::vector<PileSphere>& pile, double platform_radius_m);

/// Highest point of the pile above the platform top.
double pile_height_m(const std::vector<PileSphere>& pile);

struct SectorSurface {
  std::vector<double> radius_m, height_m;  // outermost sphere top in each radial bin
};

/// The outer surface of the pile in each azimuthal sector: the top in radial bins.
std::vector<SectorSurface> sector_surfaces(const std::vector<PileSphere>& pile, const PileMeasureParams& params);

/// The outer surface of the pile in each azimuthal sector: the outermost sphere
/// edge in height bins.
std::vector<SectorSurface> sector_sides(const std::vector<PileSphere>& pile, const PileMeasureParams& params);

struct AngleOfRepose {
  FlankMethod method = FlankMethod::kHeightBins;  // the one used
  double mean_deg = 0.0;
  double std_deg = 0.0;  // spread over sectors
  std::vector<double> sector_deg;
  double fit_intercept_m = 0.0, fit_slope = 0.0;  // all sectors pooled: h = intercept - slope r
  double inner_radius_m = 0.0, outer_radius_m = 0.0;
};

/// Angle of repose: a line fit of the outer surface inside the fit window, in
/// every sector (see FlankMethod); the mean over sectors and its spread.
AngleOfRepose angle_of_repose(const std::vector<PileSphere>& pile, const PileMeasureParams& params);

/// Surface profile pooled over sectors: mean outer height per radial bin.
std::vector<std::pair<double, double>> surface_profile(const std::vector<PileSphere>& pile,
                                                       const PileMeasureParams& params);

struct BulkDensity {
  double density_kg_m3 = 0.0;
  double solid_fraction = 0.0;
  Vec3 cube_center_m = Vec3::Zero();
  double cube_side_m = 0.0;
};

/// Bulk density in a cube on the pile's axis (thesis section 4.6), its base two
/// mean radii above the platform; solid volume from 120^3 quasi-random points.
BulkDensity bulk_density(const std::vector<PileSphere>& pile, double particle_density_kg_m3,
                         const PileMeasureParams& params);

/// Bulk density in a given axis-aligned cube.
BulkDensity bulk_density_in_cube(const std::vector<PileSphere>& spheres, double particle_density_kg_m3,
                                 const Vec3& center_m, double side_m, int lattice = 120);

}  // namespace snowpile::dem
