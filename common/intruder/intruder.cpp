#include "intruder/intruder.hpp"
#include "core/validation.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "core/exact_shortcuts.hpp"
#include "core/random.hpp"

namespace cafarm {

namespace {
inline double clamp_to(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
// wrap_pi without the fmod when the angle is already in (-pi, pi].
// ned_velocity (core/frames.hpp) with the exact shortcut at a zero track.
// A one-entry per-thread memo of the sine and cosine: on straight legs the
// track repeats exactly from step to step (compared bit for bit, so that
// +0 and -0 stay apart).
inline Vec3 ned_velocity_fast(double ground_speed_mps, double track_rad, double vertical_speed_mps) {
  thread_local bool memo_valid = false;
  thread_local std::uint64_t memo_track = 0;
  thread_local exact::SinCos memo{0.0, 1.0};
  if (!memo_valid || std::bit_cast<std::uint64_t>(track_rad) != memo_track) {
    memo = exact::sincos(track_rad);
    memo_track = std::bit_cast<std::uint64_t>(track_rad);
    memo_valid = true;
  }
  const exact::SinCos t = memo;
  return Vec3(ground_speed_mps * t.c, ground_speed_mps * t.s, -vertical_speed_mps);
}
inline double wrap_fast(double a) { return (a > -std::numbers::pi && a <= std::numbers::pi) ? a : wrap_pi(a); }
}  // namespace

const params::Registry<IntruderParams>& intruder_registry() {
  using namespace params;
  static const Registry<IntruderParams> r = [] {
    Registry<IntruderParams> g;
    g.number("sigma_ground_speed_kt", "sigma_ground_speed_mps", [](auto& p) -> auto& { return p.sigma_ground_speed_mps; },
             {.unit = unit::kt, .lo = 0, .hi = 1000, .doc = "sigma_Vg: command disturbance (open)", .ref = "eq. 3.3.2"})
        .number("sigma_track_deg", "sigma_track_rad", [](auto& p) -> auto& { return p.sigma_track_rad; },
                {.unit = unit::deg, .lo = 0, .hi = 180, .doc = "sigma_chi: command disturbance (open)", .ref = "eq. 3.3.2"})
        .number("sigma_vertical_speed_ft_min", "sigma_vertical_speed_mps",
                [](auto& p) -> auto& { return p.sigma_vertical_speed_mps; },
                {.unit = unit::ft_min, .lo = 0, .hi = 1e5, .doc = "sigma_Vv: command disturbance (open)", .ref = "eq. 3.3.2"})
        .number("ground_speed_min_kt", "ground_speed_min_mps", [](auto& p) -> auto& { return p.ground_speed_min_mps; },
                {.unit = unit::kt, .lo = 0, .hi = 2000, .doc = "limiter: lowest ground speed (< ground_speed_max_kt)", .ref = "Table 3.3"})
        .number("ground_speed_max_kt", "ground_speed_max_mps", [](auto& p) -> auto& { return p.ground_speed_max_mps; },
                {.unit = unit::kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "limiter: highest ground speed", .ref = "Table 3.3"})
        .number("turn_rate_max_deg_s", "turn_rate_max_rad_s", [](auto& p) -> auto& { return p.turn_rate_max_rad_s; },
                {.unit = unit::deg_s, .lo = 0, .hi = 360, .lo_open = true, .doc = "limiter: largest turn rate", .ref = "Table 3.3"})
        .number("vertical_speed_min_ft_min", "vertical_speed_min_mps", [](auto& p) -> auto& { return p.vertical_speed_min_mps; },
                {.unit = unit::ft_min, .lo = -1e5, .hi = 1e5, .doc = "limiter: lowest vertical speed (< the highest)", .ref = "Table 3.7"})
        .number("vertical_speed_max_ft_min", "vertical_speed_max_mps", [](auto& p) -> auto& { return p.vertical_speed_max_mps; },
                {.unit = unit::ft_min, .lo = -1e5, .hi = 1e5, .doc = "limiter: highest vertical speed", .ref = "Table 3.7"});
    return g;
  }();
  return r;
}

std::vector<std::string> IntruderParams::validate() const {
  std::vector<std::string> e = intruder_registry().validate(*this, "intruder.");
  check(e, ground_speed_min_mps < ground_speed_max_mps, "intruder.ground_speed_min_kt: allowed < ground_speed_max_kt");
  check(e, vertical_speed_min_mps < vertical_speed_max_mps,
        "intruder.vertical_speed_min_ft_min: allowed < vertical_speed_max_ft_min");
  return e;
}

IntruderModel::IntruderModel(IntruderParams params) : params_(std::move(params)) {
  require_valid(params_.validate(), "intruder parameters");
}

ManoeuvreCommand IntruderModel::limit(const ManoeuvreCommand& c, double current_track_rad, double dt) const {
  const auto& p = params_;
  ManoeuvreCommand out;
  out.ground_speed_mps = clamp_to(c.ground_speed_mps, p.ground_speed_min_mps, p.ground_speed_max_mps);
  out.vertical_speed_mps = clamp_to(c.vertical_speed_mps, p.vertical_speed_min_mps, p.vertical_speed_max_mps);
  const double max_change = p.turn_rate_max_rad_s * dt;
  const double change = clamp_to(wrap_fast(c.track_rad - current_track_rad), -max_change, max_change);
  out.track_rad = wrap_fast(current_track_rad + change);
  return out;
}

IntruderState IntruderModel::init(const Vec3& position_m, const ManoeuvreCommand& command) const {
  IntruderState s;
  s.position_m = position_m;
  const ManoeuvreCommand c = limit(command, wrap_pi(command.track_rad), 0.0);
  s.ground_speed_mps = c.ground_speed_mps;
  s.track_rad = c.track_rad;
  s.vertical_speed_mps = c.vertical_speed_mps;
  s.velocity_mps = ned_velocity_fast(c.ground_speed_mps, c.track_rad, c.vertical_speed_mps);
  return s;
}

void IntruderModel::step(IntruderState& s, const ManoeuvreCommand& nominal, RandomStream* disturbance,
                         double dt) const {
  const auto& p = params_;
  ManoeuvreCommand c = nominal;
  if (p.command_disturbance && disturbance != nullptr) {  // eq. 3.3.2-3.3.3
    c.ground_speed_mps += p.sigma_ground_speed_mps * disturbance->normal();
    c.track_rad += p.sigma_track_rad * disturbance->normal();
    c.vertical_speed_mps += p.sigma_vertical_speed_mps * disturbance->normal();
  }
  c = limit(c, s.track_rad, dt);
  // Kinematics (eq. 3.3.4): velocity linear over the step, position its exact integral.
  const Vec3 v1 = ned_velocity_fast(c.ground_speed_mps, c.track_rad, c.vertical_speed_mps);
  s.position_m += (0.5 * dt) * (s.velocity_mps + v1);
  s.velocity_mps = v1;
  s.ground_speed_mps = c.ground_speed_mps;
  s.track_rad = c.track_rad;
  s.vertical_speed_mps = c.vertical_speed_mps;
  s.time_s += dt;
}

IntruderTruth IntruderModel::truth(const IntruderState& s) const {
  return IntruderTruth{s.position_m, s.velocity_mps};
}

}  // namespace cafarm
