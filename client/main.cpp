// snowpile: the command-line client. `snowpile run` embeds the DEM core for
// one-off local runs; the service commands join with the daemon.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include <google/protobuf/descriptor.h>

#include "client/progress_bar.h"
#include "client/remote.h"
#include "client/tables.h"
#include "server/dem/io/particles_io.h"
#include "server/dem/metrics/pile.h"
#include "server/dem/simulation.h"
#include "server/jobs/field_path.h"
#include "server/jobs/presets.h"
#include "server/jobs/ranges.h"
#include "server/jobs/run.h"
#include "server/jobs/spec.h"

namespace {

namespace pb = google::protobuf;

// CLI11 saturates a number past its type (job 99999999999999999999 was asked for
// as job 9223372036854775807): the text itself must be a whole number in range.
CLI::Validator whole_number_in(int64_t lo, int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        if (snowpile::jobs::whole_number(text, lo, hi)) return "";
        return "'" + text + "' is not a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

constexpr int64_t kMaxId = std::numeric_limits<int64_t>::max();
using snowpile::jobs::SpecError;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitJobFailed = 4;
constexpr int kExitInterrupted = 130;

std::atomic<bool> g_cancel{false};

void on_sigint(int) { g_cancel.store(true); }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SpecError("--spec", "cannot read spec file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string kind_name(const snowpile::v1::JobSpec& spec) {
  const auto* field = spec.GetDescriptor()->FindFieldByNumber(spec.kind_case());
  return field ? field->name() : "";
}

// Prints the scalar fields of a result message, one per line; names carry units.
void print_message(const pb::Message& msg, const std::string& indent) {
  const auto* desc = msg.GetDescriptor();
  for (int i = 0; i < desc->field_count(); ++i) {
    const auto* f = desc->field(i);
    if (f->is_repeated() || f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    std::string value;
    std::string error;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE) {
      char text[32];
      std::snprintf(text, sizeof text, "%.6g", msg.GetReflection()->GetDouble(msg, f));
      value = text;
    } else {
      snowpile::jobs::get_field(msg, f->name(), value, error);
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING && value.empty()) continue;
    std::printf("%s%-34s %s\n", indent.c_str(), f->name().c_str(), value.c_str());
  }
}

// LAMMPS's "timing breakdown" at the end of a run: each section's seconds and
// share of this process's wall time, in the order and with the names that
// result.proto's time_section options give (the dashboard shows the same); a
// part of a section indented under it, left out where the result has none.
void print_time_breakdown(const snowpile::v1::TimeBreakdown& t) {
  if (t.wall_s() <= 0.0) return;
  std::printf("\nwhere this process's %.3g s of wall time went\n", t.wall_s());
  for (const auto& [field, section] : snowpile::client::time_sections()) {
    const double seconds = t.GetReflection()->GetDouble(t, field);
    const bool part = !section.part_of().empty();
    if (part && seconds <= 0.0) continue;
    char what[96];
    std::snprintf(what, sizeof what, "%s%-10s %s", part ? "  " : "", section.name().c_str(), section.holds().c_str());
    std::printf("  %-56s %10.3f s %6.1f%%\n", what, seconds, 100.0 * seconds / t.wall_s());
  }
}

void print_human(const snowpile::v1::JobSpec& spec, const snowpile::v1::JobResult& result) {
  if (!spec.name().empty()) std::printf("%s\n\n", spec.name().c_str());
  const auto* refl = result.GetReflection();
  const auto* kind = result.GetDescriptor()->FindFieldByName(kind_name(spec));
  if (kind && refl->HasField(result, kind)) {
    std::printf("%s result\n", kind->name().c_str());
    print_message(refl->GetMessage(result, kind), "  ");
  }
  const auto& s = result.stats();
  std::printf("\nrun\n");
  print_message(s, "  ");
  print_time_breakdown(s.time_breakdown());
  for (const auto& r : s.interactions()) {
    std::printf("\ninteraction %s-%s\n", r.material_a().c_str(), r.material_b().c_str());
    print_message(r, "  ");
  }
  for (const auto& w : result.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

// The spec from a file or a preset, with --set overrides applied; `kind`, when
// given, must match the spec's kind.
snowpile::v1::JobSpec load_spec(const std::string& kind, const std::string& spec_file, const std::string& preset,
                                const std::vector<std::string>& sets) {
  std::string text;
  if (!spec_file.empty()) {
    text = read_file(spec_file);
  } else {
    const std::string name = preset.empty() ? kind : preset;
    const auto& table = snowpile::jobs::presets();
    const auto it = table.find(name);
    if (it == table.end()) {
      std::string names;
      for (const auto& [n, _] : table) names += " " + n;
      if (preset.empty()) {
        // A pile has no one default: the thesis's takes hours, quick's ten seconds.
        throw SpecError("--preset", "a '" + kind + "' job needs --preset NAME or --spec FILE (--preset quick: a first look " +
                                        "in about ten seconds; --preset thesis: the thesis pile, hours on 2 cores; " +
                                        "`snowpile presets` says what each is); presets:" + names);
      }
      throw SpecError("--preset", "no preset named '" + name + "'; presets:" + names);
    }
    text = it->second;
  }
  auto spec = snowpile::jobs::parse_spec_json(text);
  if (!kind.empty() && kind_name(spec) != kind) {
    throw SpecError("kind", "the spec is a '" + kind_name(spec) + "' job, not '" + kind + "'");
  }
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw SpecError("--set", "--set '" + s + "' is not PATH=VALUE");
    const std::string err = snowpile::jobs::set_field(spec, s.substr(0, eq), s.substr(eq + 1));
    if (!err.empty()) throw SpecError(s.substr(0, eq), err);
  }
  return spec;
}

int run_command(const std::string& kind, const std::string& spec_file, const std::string& preset,
                const std::vector<std::string>& sets, bool json, bool print_spec, bool quiet,
                const std::string& output_dir) {
  const auto spec = load_spec(kind, spec_file, preset, sets);
  const auto canonical = snowpile::jobs::canonicalize(spec);
  if (print_spec) {
    std::printf("%s\n", snowpile::jobs::to_json(canonical, true).c_str());
    return kExitOk;
  }
  // Refused before the run, as bad input: the scene would fail its first step on it.
  if (const auto why = output_dir.empty() ? "" : snowpile::dem::make_output_folder(output_dir); !why.empty()) {
    throw SpecError("--output", "--output " + why);
  }
  snowpile::client::ProgressBar bar(stderr);
  snowpile::dem::RunControl control;
  control.cancel = &g_cancel;
  if (!quiet && !json && isatty(STDERR_FILENO)) control.observer = &bar;
  std::signal(SIGINT, on_sigint);
  const auto result = snowpile::jobs::run_job(canonical, control, output_dir);
  bar.finish();
  if (json) {
    std::printf("%s\n", snowpile::jobs::to_json(result, true).c_str());
  } else {
    print_human(canonical, result);
  }
  return kExitOk;
}

int measure_command(const std::string& file, double platform_diameter_m, double density, unsigned sectors,
                    double inner, double outer, bool radial, bool json) {
  // The ranges of the spec fields these options stand for (repose.platform_diameter_m,
  // the particle material's density_kg_m3, repose.measurement.*).
  using snowpile::jobs::check_range;
  check_range("--platform-diameter-m", platform_diameter_m, snowpile::jobs::kPlatformDiameter);
  check_range("--particle-density-kg-m3", density, snowpile::jobs::kDensity);
  check_range("--sectors", sectors, snowpile::jobs::kSectors);
  check_range("--inner-fraction", inner, snowpile::jobs::kStartFraction);
  check_range("--outer-fraction", outer, snowpile::jobs::kFraction);
  if (inner >= outer) {
    char text[128];
    std::snprintf(text, sizeof text, "--inner-fraction = %g must be below --outer-fraction = %g", inner, outer);
    throw SpecError("--inner-fraction", text);
  }
  std::vector<snowpile::dem::PileSphere> all;
  try {
    all = snowpile::dem::read_particles(file);
  } catch (const std::runtime_error& e) {
    throw SpecError("file", e.what());
  }
  snowpile::dem::PileMeasureParams params;
  params.platform_radius_m = 0.5 * platform_diameter_m;
  params.sectors = sectors;
  params.inner_fraction = inner;
  params.outer_fraction = outer;
  params.method = radial ? snowpile::dem::FlankMethod::kRadialBins : snowpile::dem::FlankMethod::kHeightBins;
  const auto pile = snowpile::dem::spheres_on_platform(all, params.platform_radius_m);
  const auto angle = snowpile::dem::angle_of_repose(pile, params);
  const auto rho = snowpile::dem::bulk_density(pile, density, params);
  snowpile::v1::ReposeResult r;
  r.set_angle_of_repose_deg(angle.mean_deg);
  r.set_angle_of_repose_std_deg(angle.std_deg);
  for (double a : angle.sector_deg) r.add_sector_angles_deg(a);
  double mass = 0.0;
  for (const auto& s : pile) mass += density * 4.0 / 3.0 * snowpile::dem::kPi * std::pow(s.radius_m, 3);
  r.set_pile_mass_kg(mass);
  r.set_pile_particle_count(pile.size());
  r.set_pile_height_m(snowpile::dem::pile_height_m(pile));
  r.set_bulk_density_kg_m3(rho.density_kg_m3);
  for (int k = 0; k < 3; ++k) r.add_density_cube_center_m(rho.cube_center_m[k]);
  r.set_density_cube_side_m(rho.cube_side_m);
  for (const auto& [radius, height] : snowpile::dem::surface_profile(pile, params)) {
    auto* p = r.add_profile();
    p->set_radius_m(radius);
    p->set_height_m(height);
  }
  r.set_fit_intercept_m(angle.fit_intercept_m);
  r.set_fit_slope(angle.fit_slope);
  r.set_fit_inner_radius_m(angle.inner_radius_m);
  r.set_fit_outer_radius_m(angle.outer_radius_m);
  r.set_particles_file(file);
  r.set_flank_method(angle.method == snowpile::dem::FlankMethod::kRadialBins ? "radial_bins" : "height_bins");
  if (json) {
    std::printf("%s\n", snowpile::jobs::to_json(r, true).c_str());
  } else {
    std::printf("%s: %zu of %zu spheres on the platform\n", file.c_str(), pile.size(), all.size());
    print_message(r, "  ");
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "snowpile: DEM simulation of cohesive ice particles (Hertz-Mindlin + JKR), after\n"
      "Tanneru 2020, 'Snow contamination on cars'. Parameters are the fields of the\n"
      "JobSpec proto (proto/snowpile/v1/spec.proto); units are in the field names.\n\n"
      "Examples:\n"
      "  snowpile run repose --preset quick                    a small pile in about ten seconds\n"
      "  snowpile run repose --preset thesis --output out/     the thesis pile, particles for ParaView\n"
      "  snowpile measure out/final.vtp                        re-measure a pile from its particles\n"
      "  snowpile run impact                                   thesis defaults\n"
      "  snowpile run impact --set impact.restitution=0.6 --json\n"
      "  snowpile run pulloff --set pulloff.contact.jkr_detachment=JKR_DETACH_MAX_TENSION\n"
      "  snowpile run impact --print-spec                      every field with its default\n"
      "  snowpile presets                                      shipped presets\n"
      "  snowpiled & snowpile submit --preset quick --watch    the same through the daemon\n\n"
      "Exit codes: 0 ok, 2 bad input (the message names the field and its range), 3 daemon\n"
      "unreachable, 4 job failed or cancelled, 5 not authorized (no or wrong token), 130 interrupted."};
  app.require_subcommand(1);

  auto* run = app.add_subcommand("run", "run one job in this process and print its result");
  std::string kind, spec_file, preset, output_dir;
  std::vector<std::string> sets;
  bool json = false, print_spec = false, quiet = false;
  run->add_option("kind", kind, "job kind")->required()->check(CLI::IsMember({"repose", "impact", "pulloff"}));
  run->add_option("--spec", spec_file, "scene file: protobuf JSON of JobSpec");
  run->add_option("--preset", preset, "a shipped preset (default: the one named like the kind; repose has none: quick or thesis)");
  run->add_option("--set", sets, "override a field: PATH=VALUE, e.g. impact.normal_speed_m_s=1.2")
      ->type_name("PATH=VALUE");
  run->add_flag("--json", json, "print the result as protobuf JSON (proto field names)");
  run->add_flag("--print-spec", print_spec, "print the canonical spec (all defaults filled) and exit");
  run->add_flag("--quiet", quiet, "no progress bar");
  run->add_option("--output", output_dir,
                  "folder for particle files (repose): final.vtp, and frames.pvd when repose.frame_interval_s > 0");

  auto* measure = app.add_subcommand("measure", "measure a pile in a particle file (CSV x,y,z,radius or .vtp)");
  std::string measure_file;
  double platform_diameter = 0.025, particle_density = 920.0;
  unsigned sectors = 8;
  double inner = 0.2, outer = 0.9;
  bool measure_json = false;
  measure->add_option("file", measure_file, "CSV (x,y,z,radius in metres, platform top centred at the origin, z up) or .vtp")
      ->required();
  measure->add_option("--platform-diameter-m", platform_diameter, "platform diameter (default 0.025)");
  measure->add_option("--particle-density-kg-m3", particle_density, "for mass and bulk density (default 920, ice)");
  measure->add_option("--sectors", sectors, "azimuthal sectors (default 8)");
  measure->add_option("--inner-fraction", inner, "fit window start, fraction of the pile radius (default 0.2)");
  measure->add_option("--outer-fraction", outer, "fit window end (default 0.9)");
  std::string method = "height";
  measure->add_option("--method", method, "flank fit: height (radius against height, sees vertical sides; default) "
                                          "or radial (height against radius)")
      ->check(CLI::IsMember({"height", "radial"}));
  measure->add_flag("--json", measure_json, "print the ReposeResult fields as JSON");

  auto* list = app.add_subcommand("presets", "list the shipped presets");
  bool list_json = false;
  list->add_flag("--json", list_json, "print as JSON: name -> spec");

  app.add_subcommand("version", "print the core version");

  // Service commands: a gRPC client of snowpiled.
  snowpile::client::Remote remote;
  if (const char* env = std::getenv("SNOWPILE_SERVER"); env && *env) remote.server = env;
  if (const char* env = std::getenv("SNOWPILE_TOKEN"); env && *env) remote.token = env;
  if (const char* env = std::getenv("SNOWPILE_TLS_CA"); env && *env) remote.tls_ca_file = env;
  auto add_remote = [&](CLI::App* cmd) {
    cmd->add_option("--server", remote.server, "daemon address (default 127.0.0.1:50051 or $SNOWPILE_SERVER)");
    cmd->add_option("--token", remote.token, "bearer token (default $SNOWPILE_TOKEN)");
    cmd->add_option("--tls-ca", remote.tls_ca_file, "PEM roots to check a TLS daemon by (default $SNOWPILE_TLS_CA)")
        ->check(CLI::ExistingFile);
    cmd->add_flag("--json", remote.json, "protobuf JSON output");
  };
  auto* submit = app.add_subcommand("submit", "submit a job to the daemon; prints its id");
  std::string submit_file, submit_preset;
  std::vector<std::string> submit_sets;
  int64_t priority = 0;
  bool rerun = false, submit_watch = false;
  submit->add_option("file", submit_file, "scene file: protobuf JSON of JobSpec");
  submit->add_option("--preset", submit_preset, "a shipped preset instead of a file");
  submit->add_option("--set", submit_sets, "override a field: PATH=VALUE")->type_name("PATH=VALUE");
  submit->add_option("--priority", priority, "higher runs first (default 0)")
      ->check(whole_number_in(std::numeric_limits<int64_t>::min(), kMaxId));
  submit->add_flag("--rerun", rerun, "run even if an identical spec already succeeded");
  submit->add_flag("--watch", submit_watch, "then watch it to the end");
  add_remote(submit);
  int64_t job_id = 0;
  auto* status = app.add_subcommand("status", "a job's state and progress");
  status->add_option("id", job_id, "job id")->required()->check(whole_number_in(1, kMaxId));
  add_remote(status);
  auto* watch = app.add_subcommand("watch", "follow a job to its end (progress bar; --json streams events)");
  watch->add_option("id", job_id, "job id")->required()->check(whole_number_in(1, kMaxId));
  add_remote(watch);
  auto* result = app.add_subcommand("result", "a finished job's result (JSON, or --csv)");
  bool csv = false;
  result->add_option("id", job_id, "job id")->required()->check(whole_number_in(1, kMaxId));
  result->add_flag("--csv", csv, "one header line and one row");
  add_remote(result);
  auto* cancel = app.add_subcommand("cancel", "cancel a queued or running job");
  cancel->add_option("id", job_id, "job id")->required()->check(whole_number_in(1, kMaxId));
  add_remote(cancel);
  auto* sweep_cmd = app.add_subcommand("sweep", "submit a parameter sweep: a base spec and axes");
  std::string sweep_file, sweep_preset;
  std::vector<std::string> sweep_sets, sweep_axes;
  bool zip = false;
  unsigned repeats = 1;
  sweep_cmd->add_option("file", sweep_file, "base scene file: protobuf JSON of JobSpec");
  sweep_cmd->add_option("--preset", sweep_preset, "a shipped preset as the base");
  sweep_cmd->add_option("--set", sweep_sets, "override a base field: PATH=VALUE")->type_name("PATH=VALUE");
  sweep_cmd->add_option("--axis", sweep_axes, "a swept field: PATH=V1,V2,... (repeat for more axes)")
      ->type_name("PATH=V1,V2,...")
      ->required();
  sweep_cmd->add_flag("--zip", zip, "combine the axes' i-th values instead of every combination");
  sweep_cmd->add_option("--repeat", repeats, "runs per point on successive seeds (default 1)")->check(CLI::Range(1, 1000));
  sweep_cmd->add_option("--priority", priority, "higher runs first (default 0)")
      ->check(whole_number_in(std::numeric_limits<int64_t>::min(), kMaxId));
  add_remote(sweep_cmd);
  int64_t sweep_id = 0;
  bool export_csv = false;
  auto* export_cmd = app.add_subcommand("export", "a sweep's table: one row per job (JSON, or --csv)");
  export_cmd->add_option("sweep", sweep_id, "sweep id")->required()->check(whole_number_in(1, kMaxId));
  export_cmd->add_flag("--csv", export_csv, "CSV instead of JSON");
  add_remote(export_cmd);
  auto* jobs_cmd = app.add_subcommand("jobs", "list jobs");
  std::string state_filter, kind_filter;
  int64_t sweep_filter = 0;
  jobs_cmd->add_option("--state", state_filter, "QUEUED, RUNNING, SUCCEEDED, FAILED or CANCELLED");
  jobs_cmd->add_option("--kind", kind_filter, "repose, impact or pulloff");
  jobs_cmd->add_option("--sweep", sweep_filter, "sweep id")->check(whole_number_in(1, kMaxId));
  add_remote(jobs_cmd);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (app.got_subcommand("version")) {
      std::printf("snowpile %s\n", SNOWPILE_CORE_VERSION);
      return kExitOk;
    }
    if (app.got_subcommand("presets")) {
      const auto& table = snowpile::jobs::presets();
      if (list_json) {
        std::printf("{");
        bool first = true;
        for (const auto& [name, text] : table) {
          std::printf("%s\n  \"%s\": %s", first ? "" : ",", name.c_str(), text.c_str());
          first = false;
        }
        std::printf("\n}\n");
      } else {
        for (const auto& [name, text] : table) {
          const auto spec = snowpile::jobs::parse_spec_json(text);
          std::printf("%-18s %s\n", name.c_str(), spec.name().c_str());
        }
      }
      return kExitOk;
    }
    if (app.got_subcommand("submit")) {
      if (submit_file.empty() && submit_preset.empty()) throw SpecError("file", "give a scene file or --preset NAME");
      const auto spec = load_spec("", submit_file, submit_preset, submit_sets);
      return snowpile::client::submit(remote, spec, priority, rerun, submit_watch);
    }
    if (app.got_subcommand("sweep")) {
      if (sweep_file.empty() && sweep_preset.empty()) throw SpecError("file", "give a base scene file or --preset NAME");
      const auto base = load_spec("", sweep_file, sweep_preset, sweep_sets);
      return snowpile::client::sweep(remote, base, sweep_axes, zip, repeats, priority);
    }
    if (app.got_subcommand("export")) return snowpile::client::export_sweep(remote, sweep_id, export_csv);
    if (app.got_subcommand("status")) return snowpile::client::status(remote, job_id);
    if (app.got_subcommand("watch")) return snowpile::client::watch(remote, job_id);
    if (app.got_subcommand("result")) return snowpile::client::result(remote, job_id, csv);
    if (app.got_subcommand("cancel")) return snowpile::client::cancel(remote, job_id);
    if (app.got_subcommand("jobs")) return snowpile::client::list(remote, state_filter, sweep_filter, kind_filter);
    if (app.got_subcommand("measure")) {
      return measure_command(measure_file, platform_diameter, particle_density, sectors, inner, outer,
                             method == "radial", measure_json);
    }
    return run_command(kind, spec_file, preset, sets, json, print_spec, quiet, output_dir);
  } catch (const SpecError& e) {
    std::fprintf(stderr, "snowpile: invalid input: %s\n", e.what());
    return kExitBadInput;
  } catch (const snowpile::dem::NumericalFault& e) {
    std::fprintf(stderr, "snowpile: job failed: %s\n", e.what());
    return kExitJobFailed;
  } catch (const snowpile::dem::Cancelled&) {
    std::fprintf(stderr, "snowpile: interrupted\n");
    return kExitInterrupted;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowpile: job failed: %s\n", e.what());
    return kExitJobFailed;
  }
}
