#pragma once
/// Particle files people open in ParaView (VTK XML PolyData, .vtp, with a .pvd
/// time series) or a spreadsheet (CSV), and the reader `snowpile measure` uses.
#include <string>
#include <vector>

#include "server/dem/metrics/pile.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

/// Writes every member sphere: points plus radius, velocity, type and body id.
/// Throws std::runtime_error when the file cannot be written.
void write_vtp(const Simulation& sim, const std::string& path);

/// Writes x,y,z,radius,vx,vy,vz,type,body (SI units) with a header line.
void write_csv(const Simulation& sim, const std::string& path);

/// A ParaView collection of frames: (simulated time, file name relative to the .pvd).
void write_pvd(const std::vector<std::pair<double, std::string>>& frames, const std::string& path);

/// Makes the folder the particle files go to (and its parents). Returns an empty
/// string, or why `path` is not a folder and cannot be made one.
std::string make_output_folder(const std::string& path);

/// Reads spheres from a CSV with columns x,y,z,radius (more columns are ignored)
/// or from a .vtp written by write_vtp. Throws std::runtime_error naming the
/// file and line on malformed input.
std::vector<PileSphere> read_particles(const std::string& path);

}  // namespace snowpile::dem
