#include "server/dem/io/particles_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace snowpile::dem {

namespace {

std::ofstream open_out(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  out.precision(9);
  return out;
}

Vec3 sphere_velocity(const Simulation& sim, size_t s) {
  const auto& b = sim.bodies();
  const uint32_t body = sim.spheres().body[s];
  return b.vel[body] + b.omega[body].cross(sim.spheres().pos[s] - b.pos[body]);
}

}  // namespace

std::string make_output_folder(const std::string& path) {
  std::error_code error;
  std::filesystem::create_directories(path, error);
  if (!error && std::filesystem::is_directory(path)) return "";
  return "'" + path + "' is not a folder and cannot be made one: " + (error ? error.message() : "it is a file");
}

void write_vtp(const Simulation& sim, const std::string& path) {
  const auto& s = sim.spheres();
  const size_t n = s.size();
  auto out = open_out(path);
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
      << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
      << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
      << "<PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
      << "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << s.radius[i] << "\n";
  out << "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) {
    const Vec3 v = sphere_velocity(sim, i);
    out << v.x() << " " << v.y() << " " << v.z() << "\n";
  }
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"type\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << sim.bodies().type[s.body[i]] << "\n";
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"body\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << sim.bodies().id[s.body[i]] << "\n";
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"frozen\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << (sim.bodies().motion[s.body[i]] == Motion::kFrozen ? 1 : 0) << "\n";
  out << "</DataArray>\n</PointData>\n<Points>\n"
      << "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << s.pos[i].x() << " " << s.pos[i].y() << " " << s.pos[i].z() << "\n";
  out << "</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << i << "\n";
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out << i + 1 << "\n";
  out << "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  if (!out) throw std::runtime_error("failed writing '" + path + "'");
}

void write_csv(const Simulation& sim, const std::string& path) {
  const auto& s = sim.spheres();
  auto out = open_out(path);
  out << "x,y,z,radius,vx,vy,vz,type,body\n";
  for (size_t i = 0; i < s.size(); ++i) {
    const Vec3 v = sphere_velocity(sim, i);
    out << s.pos[i].x() << "," << s.pos[i].y() << "," << s.pos[i].z() << "," << s.radius[i] << "," << v.x() << ","
        << v.y() << "," << v.z() << "," << sim.bodies().type[s.body[i]] << "," << sim.bodies().id[s.body[i]] << "\n";
  }
  if (!out) throw std::runtime_error("failed writing '" + path + "'");
}

void write_pvd(const std::vector<std::pair<double, std::string>>& frames, const std::string& path) {
  auto out = open_out(path);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [t, file] : frames) {
    out << "<DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << file << "\"/>\n";
  }
  out << "</Collection>\n</VTKFile>\n";
}

namespace {

// The text between the opening tag of the DataArray named `name` and its close.
std::string data_array(const std::string& xml, const std::string& name, const std::string& path) {
  const auto at = xml.find("Name=\"" + name + "\"");
  if (at == std::string::npos) throw std::runtime_error(path + ": no DataArray named '" + name + "'");
  const auto open_end = xml.find('>', at);
  const auto close = xml.find("</DataArray>", open_end);
  if (open_end == std::string::npos || close == std::string::npos) {
    throw std::runtime_error(path + ": DataArray '" + name + "' is not closed");
  }
  if (xml.substr(at, open_end - at).find("format=\"ascii\"") == std::string::npos) {
    throw std::runtime_error(path + ": DataArray '" + name + "' is not ascii (only ascii .vtp is read)");
  }
  return xml.substr(open_end + 1, close - open_end - 1);
}

std::vector<PileSphere> read_vtp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  std::istringstream pts(data_array(xml, "Points", path)), rad(data_array(xml, "radius", path));
  std::vector<PileSphere> out;
  double x, y, z, r;
  while (pts >> x >> y >> z) {
    if (!(rad >> r)) throw std::runtime_error(path + ": fewer radii than points");
    out.push_back({Vec3(x, y, z), r});
  }
  return out;
}

std::vector<PileSphere> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<PileSphere> out;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    if (line_no == 1 && (line[0] == 'x' || line[0] == 'X')) continue;  // header
    std::stringstream ls(line);
    std::string cell;
    double v[4];
    for (int c = 0; c < 4; ++c) {
      if (!std::getline(ls, cell, ',')) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected x,y,z,radius");
      }
      char* end = nullptr;
      v[c] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": '" + cell + "' is not a number");
      }
    }
    if (!(v[3] > 0.0)) throw std::runtime_error(path + ":" + std::to_string(line_no) + ": radius must be > 0");
    out.push_back({Vec3(v[0], v[1], v[2]), v[3]});
  }
  return out;
}

}  // namespace

std::vector<PileSphere> read_particles(const std::string& path) {
  std::ifstream probe(path);
  if (!probe) throw std::runtime_error("cannot read '" + path + "'");
  const bool vtp = path.size() >= 4 && path.substr(path.size() - 4) == ".vtp";
  return vtp ? read_vtp(path) : read_csv(path);
}

}  // namespace snowpile::dem
