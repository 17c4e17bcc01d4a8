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
#include <cafarm/logic_plugin_parameters.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

namespace {

constexpr double kMetresPerFoot = 0.3048;

struct Params {
  double time_threshold_s = 30.0;
  double distance_threshold_ft = 500.0;
  double vertical_threshold_ft = 500.0;
  double vertical_speed_mps = 5.0;
  double update_period_s = 0.1;
};

// The parameters from their JSON object (a flat table of numbers, read with
// cafarm/logic_plugin_parameters.h); throws std::invalid_argument naming the key.
Params parse(const char* json) {
  static const char* const kKeys[] = {"time_threshold_s", "distance_threshold_ft", "vertical_threshold_ft",
                                      "vertical_speed_mps", "update_period_s"};
  char unknown[64];
  const int keys = cafarm_parameters_unknown_key(json, kKeys, 5, unknown, sizeof unknown);
  if (keys == CAFARM_PARAMETER_MALFORMED) throw std::invalid_argument("parameters: must be a JSON object");
  if (keys == CAFARM_PARAMETER_UNKNOWN_KEY)
    throw std::invalid_argument(std::string("unknown parameter '") + unknown +
                                "' (allowed: time_threshold_s, distance_threshold_ft, vertical_threshold_ft, "
                                "vertical_speed_mps, update_period_s)");
  // The key's number into `value` (its default when absent), in (lo, hi].
  auto number = [json](const char* key, double lo, double hi, double& value) {
    if (cafarm_parameter_number(json, key, &value) == CAFARM_PARAMETER_NOT_A_NUMBER)
      throw std::invalid_argument(std::string(key) + ": must be a number");
    if (!(value > lo && value <= hi))
      throw std::invalid_argument(std::string(key) + " = " + std::to_string(value) + ": allowed (" + std::to_string(lo) +
                                  ", " + std::to_string(hi) + "]");
  };
  Params p;
  number("time_threshold_s", 0.0, 300.0, p.time_threshold_s);
  number("distance_threshold_ft", 0.0, 20000.0, p.distance_threshold_ft);
  number("vertical_threshold_ft", 0.0, 20000.0, p.vertical_threshold_ft);
  number("vertical_speed_mps", 0.0, 30.0, p.vertical_speed_mps);
  number("update_period_s", 0.0, 10.0, p.update_period_s);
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
    const bool conflict = c.time_s >= 0.0 && c.time_s <= p.time_threshold_s &&
                          c.horizontal_m < p.distance_threshold_ft * kMetresPerFoot &&
                          std::fabs(c.intruder_up_m) < p.vertical_threshold_ft * kMetresPerFoot;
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
