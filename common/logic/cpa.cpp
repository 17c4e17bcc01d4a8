#include "logic/cpa.hpp"

#include <cmath>
#include <sstream>

namespace cafarm {

double range_m(const Vec3& r) { return r.norm(); }

double range_rate_mps(const Vec3& r, const Vec3& v_ab) {
  const double n = r.norm();
  if (n <= 0.0) return 0.0;
  return -v_ab.dot(r) / n;
}

double time_to_cpa_s(const Vec3& r, const Vec3& v_ab) {
  const double v2 = v_ab.squaredNorm();
  // The thesis uses eq. 3.6.6 because its only singularity is |V_AB| = 0
  // (footnote 3 of §3.6.1); there the separation is constant.
  if (v2 <= kCpaMinRelativeSpeedMps * kCpaMinRelativeSpeedMps) return 0.0;
  return r.dot(v_ab) / v2;
}

Vec3 miss_vector_m(const Vec3& r, const Vec3& v_ab) { return time_to_cpa_s(r, v_ab) * v_ab - r; }

double miss_distance_m(const Vec3& r, const Vec3& v_ab) { return miss_vector_m(r, v_ab).norm(); }

double horizontal_range_m(const Vec3& r) { return std::hypot(r.x(), r.y()); }

double vertical_range_m(const Vec3& r) { return std::abs(r.z()); }

CpaGeometry cpa_geometry(const Vec3& r, const Vec3& v_ab) {
  CpaGeometry g;
  g.range_m = range_m(r);
  g.range_rate_mps = range_rate_mps(r, v_ab);
  g.time_to_cpa_s = time_to_cpa_s(r, v_ab);
  g.miss_vector_m = g.time_to_cpa_s * v_ab - r;
  g.miss_distance_m = g.miss_vector_m.norm();
  g.horizontal_range_m = horizontal_range_m(r);
  g.vertical_range_m = vertical_range_m(r);
  g.horizontal_miss_m = horizontal_range_m(g.miss_vector_m);
  g.vertical_miss_m = vertical_range_m(g.miss_vector_m);
  return g;
}

CpaGeometry cpa_geometry(const Vec3& host_position_m, const Vec3& host_velocity_mps,
                         const Vec3& intruder_position_m, const Vec3& intruder_velocity_mps) {
  return cpa_geometry(intruder_position_m - host_position_m, host_velocity_mps - intruder_velocity_mps);
}

bool alert_condition(const CpaGeometry& g, const ConflictDetectionParams& p) {
  return g.miss_distance_m <= p.distance_threshold_m && g.time_to_cpa_s > 0.0 &&
         g.time_to_cpa_s <= p.time_threshold_s;
}

bool in_trigger_zone(const CpaGeometry& g, const ConflictDetectionParams& p) {
  return g.range_m <= p.trigger_range_m && g.vertical_range_m <= p.trigger_altitude_m;
}

bool conflict_detected(const CpaGeometry& g, const ConflictDetectionParams& p) {
  return in_trigger_zone(g, p) && alert_condition(g, p);
}

const params::Registry<ConflictDetectionParams>& detection_registry() {
  using namespace params;
  static const Registry<ConflictDetectionParams> r = [] {
    Registry<ConflictDetectionParams> g;
    g.number("time_threshold_s", "time_threshold_s", [](auto& p) -> auto& { return p.time_threshold_s; },
             {.unit = unit::s, .lo = 0, .hi = 3600, .lo_open = true,
              .doc = "t_TH: alert when the linear CPA is at most this far ahead", .ref = "eq. 3.6.10, Table 4.4"})
        .number("distance_threshold_ft", "distance_threshold_m", [](auto& p) -> auto& { return p.distance_threshold_m; },
                {.unit = unit::ft, .lo = 0, .hi = 1e6, .lo_open = true,
                 .doc = "R_TH: alert when the linear miss distance is at most this", .ref = "eq. 3.6.10, Table 4.4"})
        .number("trigger_range_nm", "trigger_range_m", [](auto& p) -> auto& { return p.trigger_range_m; },
                {.unit = unit::nm, .lo = 0, .hi = 1000, .lo_open = true,
                 .doc = "r_TH: trigger-zone range (open value: the FOR range)", .ref = "eq. 3.6.11, Table 3.8"})
        .number("trigger_altitude_ft", "trigger_altitude_m", [](auto& p) -> auto& { return p.trigger_altitude_m; },
                {.unit = unit::ft, .lo = 0, .hi = 1e6, .lo_open = true,
                 .doc = "dh_TH: trigger-zone altitude difference (open value)", .ref = "eq. 3.6.11"});
    return g;
  }();
  return r;
}

std::vector<std::string> ConflictDetectionParams::validate(const std::string& prefix) const {
  return detection_registry().validate(*this, prefix);
}

}  // namespace cafarm
