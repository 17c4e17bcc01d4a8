#include "sim/trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <ostream>
#include <stdexcept>

namespace cafarm {

const char* logic_mode_name(LogicMode mode) {
  switch (mode) {
    case LogicMode::conflict_detection: return "conflict_detection";
    case LogicMode::conflict_resolution: return "conflict_resolution";
    case LogicMode::conflict_clearance: return "conflict_clearance";
    case LogicMode::estimated_conflict_resolution: return "estimated_conflict_resolution";
  }
  return "unknown";
}

const char* track_status_name(TrackStatus status) {
  switch (status) {
    case TrackStatus::no_track: return "no_track";
    case TrackStatus::new_track: return "new_track";
    case TrackStatus::updated_track: return "updated_track";
    case TrackStatus::predicted_track: return "predicted_track";
  }
  return "unknown";
}

namespace {

// A value of one column: a number, a flag, a name, or nothing (an empty CSV
// field, a JSON null).
struct Cell {
  enum class Kind { number, flag, text, none } kind = Kind::none;
  double number = 0.0;
  bool flag = false;
  const char* text = "";
};
Cell num(double v) { return Cell{Cell::Kind::number, v}; }
Cell flag(bool v) { return Cell{Cell::Kind::flag, 0.0, v}; }
Cell text(const char* v) { return Cell{Cell::Kind::text, 0.0, false, v}; }
Cell none() { return Cell{}; }

struct Column {
  const char* name;
  std::function<Cell(const RunSample&, bool equipped)> value;
};

Vec3 relative(const RunSample& s) { return s.intruder.position_m - s.host.position_m; }
bool has_estimate(const RunSample& s, bool equipped) { return equipped && s.track.status != TrackStatus::no_track; }

// The step columns, in order (docs/trace.md lists them with their units).
const std::vector<Column>& step_columns() {
  static const std::vector<Column> columns = [] {
    std::vector<Column> c;
    c.push_back({"time_s", [](const RunSample& s, bool) { return num(s.time_s); }});
    c.push_back({"host_n_m", [](const RunSample& s, bool) { return num(s.host.position_m.x()); }});
    c.push_back({"host_e_m", [](const RunSample& s, bool) { return num(s.host.position_m.y()); }});
    c.push_back({"host_d_m", [](const RunSample& s, bool) { return num(s.host.position_m.z()); }});
    c.push_back({"host_vn_mps", [](const RunSample& s, bool) { return num(s.host.velocity_mps.x()); }});
    c.push_back({"host_ve_mps", [](const RunSample& s, bool) { return num(s.host.velocity_mps.y()); }});
    c.push_back({"host_vd_mps", [](const RunSample& s, bool) { return num(s.host.velocity_mps.z()); }});
    c.push_back({"host_roll_rad", [](const RunSample& s, bool) { return num(s.host.roll_rad); }});
    c.push_back({"host_pitch_rad", [](const RunSample& s, bool) { return num(s.host.pitch_rad); }});
    c.push_back({"host_yaw_rad", [](const RunSample& s, bool) { return num(s.host.yaw_rad); }});
    c.push_back({"host_airspeed_mps", [](const RunSample& s, bool) { return num(s.host.airspeed_mps); }});
    c.push_back({"flown_ground_speed_mps", [](const RunSample& s, bool) { return num(s.flown.ground_speed_mps); }});
    c.push_back({"flown_track_rad", [](const RunSample& s, bool) { return num(s.flown.track_rad); }});
    c.push_back({"flown_vertical_speed_mps", [](const RunSample& s, bool) { return num(s.flown.vertical_speed_mps); }});
    c.push_back({"nominal_ground_speed_mps", [](const RunSample& s, bool) { return num(s.nominal.ground_speed_mps); }});
    c.push_back({"nominal_track_rad", [](const RunSample& s, bool) { return num(s.nominal.track_rad); }});
    c.push_back(
        {"nominal_vertical_speed_mps", [](const RunSample& s, bool) { return num(s.nominal.vertical_speed_mps); }});
    c.push_back({"intruder_n_m", [](const RunSample& s, bool) { return num(s.intruder.position_m.x()); }});
    c.push_back({"intruder_e_m", [](const RunSample& s, bool) { return num(s.intruder.position_m.y()); }});
    c.push_back({"intruder_d_m", [](const RunSample& s, bool) { return num(s.intruder.position_m.z()); }});
    c.push_back({"intruder_vn_mps", [](const RunSample& s, bool) { return num(s.intruder.velocity_mps.x()); }});
    c.push_back({"intruder_ve_mps", [](const RunSample& s, bool) { return num(s.intruder.velocity_mps.y()); }});
    c.push_back({"intruder_vd_mps", [](const RunSample& s, bool) { return num(s.intruder.velocity_mps.z()); }});
    c.push_back({"track_status", [](const RunSample& s, bool eq) {
                   return eq ? text(track_status_name(s.track.status)) : none();
                 }});
    c.push_back({"track_in_for", [](const RunSample& s, bool eq) { return eq ? flag(s.track.in_field_of_regard) : none(); }});
    const char* estimate_names[6] = {"track_n_m", "track_e_m", "track_d_m", "track_vn_mps", "track_ve_mps", "track_vd_mps"};
    for (int k = 0; k < 6; ++k) {
      c.push_back({estimate_names[k], [k](const RunSample& s, bool eq) {
                     if (!has_estimate(s, eq)) return none();
                     return num(k < 3 ? s.track.position_m[k] : s.track.velocity_mps[k - 3]);
                   }});
    }
    c.push_back({"mode", [](const RunSample& s, bool eq) { return eq ? text(logic_mode_name(s.logic.mode)) : none(); }});
    c.push_back({"alert", [](const RunSample& s, bool eq) { return eq ? flag(s.logic.alert) : none(); }});
    c.push_back({"conflicts", [](const RunSample& s, bool eq) {
                   return eq ? num(static_cast<double>(s.logic.conflicts_detected)) : none();
                 }});
    c.push_back({"horizontal_separation_m", [](const RunSample& s, bool) {
                   const Vec3 r = relative(s);
                   return num(std::hypot(r.x(), r.y()));
                 }});
    c.push_back({"vertical_separation_m", [](const RunSample& s, bool) { return num(std::abs(relative(s).z())); }});
    c.push_back({"nmac", [](const RunSample& s, bool) {
                   const NmacVolume v;
                   const Vec3 r = relative(s);
                   return flag(std::hypot(r.x(), r.y()) < v.horizontal_m && std::abs(r.z()) < v.vertical_m);
                 }});
    return c;
  }();
  return columns;
}

// Shortest text that reads back as the same double (so a CSV round-trips).
std::string format_number(double v) {
  char buffer[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, v);
    if (std::strtod(buffer, nullptr) == v) break;
  }
  return buffer;
}

void write_cell(std::ostream& out, const Cell& cell) {
  switch (cell.kind) {
    case Cell::Kind::number: out << format_number(cell.number); break;
    case Cell::Kind::flag: out << (cell.flag ? 1 : 0); break;
    case Cell::Kind::text: out << cell.text; break;
    case Cell::Kind::none: break;
  }
}

nlohmann::json json_cell(const Cell& cell) {
  switch (cell.kind) {
    case Cell::Kind::number: return cell.number;
    case Cell::Kind::flag: return cell.flag;
    case Cell::Kind::text: return cell.text;
    case Cell::Kind::none: break;
  }
  return nullptr;
}

bool wants(TraceRuns runs, bool equipped) {
  return runs == TraceRuns::both || (runs == TraceRuns::equipped) == equipped;
}

}  // namespace

void write_trace_csv(std::ostream& out, const JobTrace& trace, TraceRuns runs) {
  const auto& columns = step_columns();
  out << "run";
  for (const Column& c : columns) out << ',' << c.name;
  out << '\n';
  for (const bool equipped : {false, true}) {
    if (!wants(runs, equipped)) continue;
    for (const RunSample& s : equipped ? trace.equipped : trace.unequipped) {
      out << (equipped ? "equipped" : "unequipped");
      for (const Column& c : columns) {
        out << ',';
        write_cell(out, c.value(s, equipped));
      }
      out << '\n';
    }
  }
}

void write_plans_csv(std::ostream& out, const JobTrace& trace) {
  out << "update_s,flown,source,time_s,host_n_m,host_e_m,host_d_m,intruder_n_m,intruder_e_m,intruder_d_m,"
         "volume_horizontal_m,volume_vertical_m\n";
  for (const PlanSnapshot& plan : trace.plans) {
    for (const PlanSnapshotSample& s : plan.samples) {
      out << format_number(plan.time_s) << ',' << plan.flown << ',' << plan.source << ',' << format_number(s.t_s);
      for (int k = 0; k < 3; ++k) out << ',' << format_number(s.host_position_m[k]);
      for (int k = 0; k < 3; ++k) out << ',' << format_number(s.intruder_position_m[k]);
      out << ',' << format_number(s.volume_horizontal_m) << ',' << format_number(s.volume_vertical_m) << '\n';
    }
  }
}

nlohmann::json trace_json(const JobSpec& spec, const JobResult& result, const JobTrace& trace, TraceRuns runs) {
  nlohmann::json j;
  j["spec"] = spec;
  j["result"] = result_output_json(result);  // null where the run has no value
  j["frame"] = "NED: n north, e east, d down [m], velocities [m/s], angles [rad], time [s]";
  const auto& columns = step_columns();
  for (const bool equipped : {false, true}) {
    if (!wants(runs, equipped)) continue;
    nlohmann::json run = nlohmann::json::object();
    const auto& steps = equipped ? trace.equipped : trace.unequipped;
    for (const Column& c : columns) {
      nlohmann::json values = nlohmann::json::array();
      for (const RunSample& s : steps) values.push_back(json_cell(c.value(s, equipped)));
      run[c.name] = std::move(values);
    }
    j[equipped ? "equipped" : "unequipped"] = std::move(run);
  }
  nlohmann::json plans = nlohmann::json::array();
  for (const PlanSnapshot& plan : trace.plans) {
    nlohmann::json p = {{"update_s", plan.time_s}, {"flown", plan.flown}, {"source", plan.source}};
    nlohmann::json samples = nlohmann::json::array();
    for (const PlanSnapshotSample& s : plan.samples) {
      samples.push_back({{"time_s", s.t_s},
                         {"host_m", {s.host_position_m.x(), s.host_position_m.y(), s.host_position_m.z()}},
                         {"intruder_m", {s.intruder_position_m.x(), s.intruder_position_m.y(), s.intruder_position_m.z()}},
                         {"volume_horizontal_m", s.volume_horizontal_m},
                         {"volume_vertical_m", s.volume_vertical_m}});
    }
    p["samples"] = std::move(samples);
    plans.push_back(std::move(p));
  }
  j["plans"] = std::move(plans);
  return j;
}

void write_trace_daa(std::ostream& out, const JobTrace& trace, bool equipped, double step_s,
                     double simulation_step_s) {
  const long every = std::lround(step_s / simulation_step_s);
  if (every < 1 || std::abs(every * simulation_step_s - step_s) > 1e-9)
    throw std::invalid_argument("daa step " + format_number(step_s) + " s: allowed a multiple of the simulation step (" +
                                format_number(simulation_step_s) + " s)");
  // DAIDALUS's Euclidean frame: x east, y north, z up (NED -> ENU).
  out << "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\n";
  const auto& steps = equipped ? trace.equipped : trace.unequipped;
  auto row = [&](const char* name, const Vec3& p, const Vec3& v, double t) {
    out << name << ", " << format_number(p.y()) << ", " << format_number(p.x()) << ", " << format_number(-p.z()) << ", "
        << format_number(v.y()) << ", " << format_number(v.x()) << ", " << format_number(-v.z()) << ", "
        << format_number(t) << '\n';
  };
  for (std::size_t k = 0; k < steps.size(); k += static_cast<std::size_t>(every)) {
    const RunSample& s = steps[k];
    row("Ownship", s.host.position_m, s.host.velocity_mps, s.time_s);
    row("Intruder", s.intruder.position_m, s.intruder.velocity_mps, s.time_s);
  }
}

TraceSummary trace_summary(const std::vector<RunSample>& steps) {
  TraceSummary summary;
  const NmacVolume volume;
  double least = std::numeric_limits<double>::infinity();
  for (const RunSample& s : steps) {
    const Vec3 r = relative(s);
    const double horizontal = std::hypot(r.x(), r.y());
    const double vertical = std::abs(r.z());
    if (horizontal < least) {
      least = horizontal;
      summary.min_horizontal_m = horizontal;
      summary.min_vertical_m = vertical;
    }
    if (horizontal < volume.horizontal_m && vertical < volume.vertical_m) summary.nmac = true;
    if (s.logic.alert && !summary.alert) {
      summary.alert = true;
      summary.first_alert_s = s.time_s;
    }
  }
  return summary;
}

RouteDeviation route_deviation(const JobTrace& trace) {
  RouteDeviation d;
  const std::size_t n = std::min(trace.equipped.size(), trace.unequipped.size());
  std::size_t first = 0;
  while (first < n && !trace.equipped[first].logic.alert) ++first;
  if (first == n) return d;
  d.alert = true;
  double sum = 0.0, sum_vertical = 0.0;
  for (std::size_t k = first; k < n; ++k) {
    const Vec3 delta = trace.equipped[k].host.position_m - trace.unequipped[k].host.position_m;
    sum += delta.norm();
    sum_vertical += std::abs(delta.z());
    d.max_m = std::max(d.max_m, delta.norm());
  }
  d.mean_m = sum / static_cast<double>(n - first);
  d.mean_vertical_m = sum_vertical / static_cast<double>(n - first);
  return d;
}

}  // namespace cafarm
