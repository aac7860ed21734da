#include "client/tables.h"

#include <cstdio>

namespace snowpile::client {

std::vector<std::pair<const google::protobuf::FieldDescriptor*, v1::TimeSection>> time_sections() {
  std::vector<std::pair<const google::protobuf::FieldDescriptor*, v1::TimeSection>> rows;
  const auto* descriptor = v1::TimeBreakdown::descriptor();
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const auto* f = descriptor->field(i);
    if (f->options().HasExtension(v1::time_section)) rows.emplace_back(f, f->options().GetExtension(v1::time_section));
  }
  return rows;
}

std::string sweep_csv(const v1::Sweep& sweep) {
  std::string out = "job_id";
  for (const auto& a : sweep.axes()) out += "," + a.path();
  out += ",seed,state,angle_of_repose_deg,angle_of_repose_std_deg,pile_mass_kg,bulk_density_kg_m3,wall_time_s\n";
  for (const auto& row : sweep.rows()) {
    out += std::to_string(row.job_id());
    for (const auto& v : row.axis_values()) out += "," + v;
    char metrics[256];
    std::snprintf(metrics, sizeof metrics, ",%llu,%s,%.9g,%.9g,%.9g,%.9g,%.6g\n",
                  static_cast<unsigned long long>(row.seed()), v1::JobState_Name(row.state()).c_str(),
                  row.angle_of_repose_deg(), row.angle_of_repose_std_deg(), row.pile_mass_kg(),
                  row.bulk_density_kg_m3(), row.wall_time_s());
    out += metrics;
  }
  return out;
}

}  // namespace snowpile::client
