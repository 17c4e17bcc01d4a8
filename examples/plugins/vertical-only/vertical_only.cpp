// vertical-only: a collision avoidance logic that resolves in the vertical
// plane only, as a cafarm plug-in (cafarm/logic_plugin.h, docs/plugins.md).
//
// Detection, at every update (update_period_s), on the track: the linear
// closest point of approach (CPA) of host and intruder. A conflict is a CPA
// within time_threshold_s ahead whose horizontal miss distance is below
// distance_threshold_ft and whose vertical separation there is below
// vertical_threshold_ft.
// Resolution: the host keeps its nominal ground speed and track and climbs at
// vertical_speed_mps when the intruder will be below it at the CPA (descends
// when above), until the CPA is behind it (the aircraft diverge); then it
// flies the nominal command again.
//
// Parameters (the sweep's [logics.parameters] table, every key optional):
//   time_threshold_s      (default 30)   look-ahead of the CPA test [s]
//   distance_threshold_ft (default 500)  horizontal miss distance threshold [ft]
//   vertical_threshold_ft (default 500)  vertical separation threshold at the CPA [ft]
//   vertical_speed_mps    (default 5)    climb or descent rate of the resolution [m/s]
//   update_period_s       (default 0.1)  update interval [s]
#include <cafarm/logic_plugin.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

namespace {

constexpr double kMetresPerFoot = 0.3048;

struct Params {
  double time_threshold_s = 30.0;
  double distance_threshold_m = 500.0 * kMetresPerFoot;
  double vertical_threshold_m = 500.0 * kMetresPerFoot;
  double vertical_speed_mps = 5.0;
  double update_period_s = 0.1;
};

// The parameters from their JSON object; throws std::invalid_argument naming the key.
Params parse(const char* text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  if (!j.is_object()) throw std::invalid_argument("parameters: must be a JSON object");
  Params p;
  auto number = [](const nlohmann::json& v, const std::string& key, double lo, double hi) {
    if (!v.is_number()) throw std::invalid_argument(key + ": must be a number");
    const double x = v.get<double>();
    if (!(x > lo && x <= hi))
      throw std::invalid_argument(key + " = " + v.dump() + ": allowed (" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  };
  for (const auto& [key, v] : j.items()) {
    if (key == "time_threshold_s") p.time_threshold_s = number(v, key, 0.0, 300.0);
    else if (key == "distance_threshold_ft") p.distance_threshold_m = number(v, key, 0.0, 20000.0) * kMetresPerFoot;
    else if (key == "vertical_threshold_ft") p.vertical_threshold_m = number(v, key, 0.0, 20000.0) * kMetresPerFoot;
    else if (key == "vertical_speed_mps") p.vertical_speed_mps = number(v, key, 0.0, 30.0);
    else if (key == "update_period_s") p.update_period_s = number(v, key, 0.0, 10.0);
    else
      throw std::invalid_argument("unknown parameter '" + key +
                                  "' (allowed: time_threshold_s, distance_threshold_ft, vertical_threshold_ft, "
                                  "vertical_speed_mps, update_period_s)");
  }
  return p;
}

// The linear CPA of the intruder relative to the host.
struct Cpa {
  double time_s;          // time to the CPA [s] (negative: behind)
  double horizontal_m;    // horizontal miss distance there [m]
  double intruder_up_m;   // intruder altitude minus host altitude there [m]
};

Cpa cpa(const cafarm_host_navigation& h, const cafarm_track& t) {
  const double rn = t.position_north_m - h.position_north_m, re = t.position_east_m - h.position_east_m;
  const double rd = t.position_down_m - h.position_down_m;
  const double vn = t.velocity_north_mps - h.velocity_north_mps, ve = t.velocity_east_mps - h.velocity_east_mps;
  const double vd = t.velocity_down_mps - h.velocity_down_mps;
  const double v2 = vn * vn + ve * ve;
  const double time_s = v2 > 1e-9 ? -(rn * vn + re * ve) / v2 : 0.0;
  const double n = rn + vn * time_s, e = re + ve * time_s;
  return Cpa{time_s, std::sqrt(n * n + e * e), -(rd + vd * time_s)};
}

}  // namespace

struct cafarm_logic {
  Params params;
  bool resolving = false;
  double direction = 0.0;  // +1 climb, -1 descend, while resolving
  int conflicts = 0;
  std::string error;
};

namespace {

thread_local std::string create_error;

cafarm_logic* create(const char* parameters_json) {
  try {
    auto* logic = new cafarm_logic;
    try {
      logic->params = parse(parameters_json);
    } catch (...) {
      delete logic;
      throw;
    }
    return logic;
  } catch (const std::exception& e) {  // no exception crosses the C ABI
    create_error = e.what();
    return nullptr;
  }
}

double update_period_s(const cafarm_logic* logic) { return logic->params.update_period_s; }

int update(cafarm_logic* logic, const cafarm_logic_input* in, cafarm_logic_output* out) {
  const Params& p = logic->params;
  const bool known = in->track.status != CAFARM_TRACK_NONE;
  if (known) {
    const Cpa c = cpa(in->host, in->track);
    const bool conflict = c.time_s >= 0.0 && c.time_s <= p.time_threshold_s && c.horizontal_m < p.distance_threshold_m &&
                          std::fabs(c.intruder_up_m) < p.vertical_threshold_m;
    if (!logic->resolving && conflict) {
      logic->resolving = true;
      ++logic->conflicts;
      logic->direction = c.intruder_up_m > 0.0 ? -1.0 : 1.0;  // away from where the intruder will be
    } else if (logic->resolving && c.time_s < 0.0) {
      logic->resolving = false;  // the CPA is behind: clear of conflict
    }
    out->has_intruder_estimate = 1;
    out->intruder_position_north_m = in->track.position_north_m;
    out->intruder_position_east_m = in->track.position_east_m;
    out->intruder_position_down_m = in->track.position_down_m;
    out->intruder_velocity_north_mps = in->track.velocity_north_mps;
    out->intruder_velocity_east_mps = in->track.velocity_east_mps;
    out->intruder_velocity_down_mps = in->track.velocity_down_mps;
  }
  out->command = in->nominal;
  if (logic->resolving) out->command.vertical_speed_mps = logic->direction * p.vertical_speed_mps;
  out->mode = logic->resolving ? CAFARM_MODE_CONFLICT_RESOLUTION : CAFARM_MODE_CONFLICT_DETECTION;
  out->alert = logic->resolving ? 1 : 0;
  out->resolving = out->alert;
  out->conflicts_detected = logic->conflicts;
  out->all_cleared = logic->resolving ? 0 : 1;
  return 0;
}

void destroy(cafarm_logic* logic) { delete logic; }

const char* last_error(const cafarm_logic* logic) {
  return logic != nullptr ? logic->error.c_str() : create_error.c_str();
}

const cafarm_logic_plugin kTable = {CAFARM_LOGIC_PLUGIN_ABI_VERSION,
                                    sizeof(cafarm_logic_plugin),
                                    "vertical-only",
                                    create,
                                    update_period_s,
                                    update,
                                    destroy,
                                    last_error};

}  // namespace

extern "C" CAFARM_PLUGIN_EXPORT const cafarm_logic_plugin* cafarm_logic_plugin_entry(void) { return &kTable; }
