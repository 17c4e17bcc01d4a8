#include "encounter/encounter_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "core/exact_shortcuts.hpp"
#include "core/units.hpp"

namespace cafarm {

// ---------------------------------------------------------------- parameters

int EncounterModelParams::samples() const {
  return static_cast<int>(std::lround((window_end_s - window_start_s) / dt_s)) + 1;
}

const params::Registry<EncounterModelParams>& encounter_model_registry() {
  using namespace params;
  static const Registry<EncounterModelParams> r = [] {
    Registry<EncounterModelParams> g;
    auto num = [&g](const char* key, auto access, Decl d) { g.number(key, key, access, d); };
    // This struct keeps the rejection limits in the thesis's units (Table 3.7), not SI.
    constexpr Unit ft_min{"ft/min", 1.0, "_ft_min"}, kt{"kt", 1.0, "_kt"}, ft{"ft", 1.0, "_ft"};
    num("window_start_s", [](auto& p) -> auto& { return p.window_start_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "t_s: start of the encounter window", .ref = "eq. 3.2.1"});
    num("tca_s", [](auto& p) -> auto& { return p.tca_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "tca: reference time of the encounter characteristics (inside the window)", .ref = "eq. 3.2.1"});
    num("window_end_s", [](auto& p) -> auto& { return p.window_end_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "t_e: end of the window (> window_start_s)", .ref = "eq. 3.2.1"});
    num("dt_s", [](auto& p) -> auto& { return p.dt_s; },
        {.unit = unit::s, .lo = 0, .hi = 1, .lo_open = true, .doc = "sample period of the nominal trajectories (divides the window)", .ref = "eq. 3.2.2"});
    num("host_vertical_speed_min_ft_min", [](auto& p) -> auto& { return p.host_vertical_speed_min_ft_min; },
        {.unit = ft_min, .lo = -1e5, .hi = 0, .hi_open = true, .doc = "rejection sampling: lowest host vertical speed", .ref = "Table 3.7"});
    num("host_vertical_speed_max_ft_min", [](auto& p) -> auto& { return p.host_vertical_speed_max_ft_min; },
        {.unit = ft_min, .lo = 0, .hi = 1e5, .lo_open = true, .doc = "rejection sampling: highest host vertical speed", .ref = "Table 3.7"});
    num("host_ground_speed_min_kt", [](auto& p) -> auto& { return p.host_ground_speed_min_kt; },
        {.unit = kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "rejection sampling: lowest host ground speed (< the highest)", .ref = "Table 3.7"});
    num("host_ground_speed_max_kt", [](auto& p) -> auto& { return p.host_ground_speed_max_kt; },
        {.unit = kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "rejection sampling: highest host ground speed", .ref = "Table 3.7"});
    num("intruder_ground_speed_min_kt", [](auto& p) -> auto& { return p.intruder_ground_speed_min_kt; },
        {.unit = kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "rejection sampling: lowest intruder ground speed (< the highest)", .ref = "Table 3.7"});
    num("intruder_ground_speed_max_kt", [](auto& p) -> auto& { return p.intruder_ground_speed_max_kt; },
        {.unit = kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "rejection sampling: highest intruder ground speed", .ref = "Table 3.7"});
    num("accel_start_earliest_rel_tca_s", [](auto& p) -> auto& { return p.accel_start_earliest_rel_tca_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "vertical acceleration starts no earlier than tca + this", .ref = "ICAO SEM"});
    num("accel_start_latest_rel_tca_s", [](auto& p) -> auto& { return p.accel_start_latest_rel_tca_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "... no later than tca + this", .ref = "ICAO SEM"});
    num("accel_end_latest_rel_tca_s", [](auto& p) -> auto& { return p.accel_end_latest_rel_tca_s; },
        {.unit = unit::s, .lo = -1e4, .hi = 1e4, .doc = "the final rate is reached no later than tca + this", .ref = "ICAO SEM"});
    num("crossing_separation_ft", [](auto& p) -> auto& { return p.crossing_separation_ft; },
        {.unit = ft, .lo = 0, .hi = 1e5, .doc = "a crossing has more than this at both ends of the window, order reversed", .ref = "ICAO SEM"});
    g.integer("max_redraws", "max_redraws", [](auto& p) -> auto& { return p.max_redraws; },
              {.lo = 1, .hi = 1e8, .doc = "rejection sampling gives up after this many redraws of one characteristic", .ref = "-"});
    return g;
  }();
  return r;
}

std::vector<std::string> EncounterModelParams::validate() const {
  std::vector<std::string> e = encounter_model_registry().validate(*this);
  auto need = [&e](bool ok, const std::string& message) {
    if (!ok) e.push_back(message);
  };
  // The relations between fields the per-field ranges cannot say.
  need(window_end_s > window_start_s, "window_end_s: allowed > window_start_s");
  need(tca_s > window_start_s && tca_s < window_end_s, "tca_s: allowed inside (window_start_s, window_end_s)");
  if (e.empty()) {
    const double steps = (window_end_s - window_start_s) / dt_s;
    need(std::abs(steps - std::round(steps)) < 1e-9, "dt_s must divide window_end_s - window_start_s");
    const double tca_steps = (tca_s - window_start_s) / dt_s;
    need(std::abs(tca_steps - std::round(tca_steps)) < 1e-9, "tca_s - window_start_s must be a multiple of dt_s");
    need(steps <= 1e6, "the window holds more than 1e6 samples");
  }
  need(host_ground_speed_max_kt > host_ground_speed_min_kt, "host_ground_speed_min_kt: allowed < host_ground_speed_max_kt");
  need(intruder_ground_speed_max_kt > intruder_ground_speed_min_kt,
       "intruder_ground_speed_min_kt: allowed < intruder_ground_speed_max_kt");
  need(accel_start_earliest_rel_tca_s <= accel_start_latest_rel_tca_s,
       "accel_start_earliest_rel_tca_s must be <= accel_start_latest_rel_tca_s");
  need(accel_end_latest_rel_tca_s >= accel_start_latest_rel_tca_s,
       "accel_end_latest_rel_tca_s must be >= accel_start_latest_rel_tca_s");
  need(tca_s + accel_start_earliest_rel_tca_s >= window_start_s - 1e-9 &&
           tca_s + accel_end_latest_rel_tca_s <= window_end_s + 1e-9,
       "the vertical acceleration interval [tca + accel_start_earliest_rel_tca_s, tca + "
       "accel_end_latest_rel_tca_s] must lie inside the window");
  return e;
}

// ---------------------------------------------------------------- classes

EncounterClass encounter_class_definition(int encounter_class) {
  if (encounter_class < 1 || encounter_class > 19) {
    throw std::invalid_argument("encounter_class must be in [1, 19], got " + std::to_string(encounter_class));
  }
  // The ten unordered pairs of {LL, LT, TL, TT}, aircraft 1 first; the first
  // element of each pattern is the start, the second the end (true = level).
  struct Pattern {
    bool start, end;
  };
  constexpr Pattern LL{true, true}, LT{true, false}, TL{false, true}, TT{false, false};
  constexpr std::array<std::array<Pattern, 2>, 10> pairs{{{LL, LL},
                                                          {LL, LT},
                                                          {LL, TL},
                                                          {LL, TT},
                                                          {LT, LT},
                                                          {LT, TL},
                                                          {LT, TT},
                                                          {TL, TL},
                                                          {TL, TT},
                                                          {TT, TT}}};
  const int pair = encounter_class == 1 ? 0 : (encounter_class - 2) / 2 + 1;
  const bool crossing = encounter_class != 1 && (encounter_class - 2) % 2 == 1;
  const auto& p = pairs[static_cast<std::size_t>(pair)];
  return EncounterClass{p[0].start, p[0].end, p[1].start, p[1].end, crossing};
}

// ---------------------------------------------------------------- model

EncounterModel::EncounterModel(EncounterTables tables, EncounterModelParams params)
    : tables_(std::move(tables)), params_(params) {
  std::vector<std::string> errors = params_.validate();
  for (auto& m : errors) m = "EncounterModelParams: " + m;
  for (const auto& m : tables_.validate()) errors.push_back("EncounterTables: " + m);
  if (!errors.empty()) {
    std::ostringstream out;
    out << "invalid encounter model:";
    for (const auto& m : errors) out << "\n  " << m;
    throw std::invalid_argument(out.str());
  }
}

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Sub-streams of RandomStream(seed, index, streams::encounter, sub): one per
// characteristic, so that redrawing one never shifts the draws of another.
enum Sub : std::uint64_t { geometry = 0, host_vertical = 1, intruder_vertical = 2, host_horizontal = 3,
                           intruder_horizontal = 4, vmd = 5 };

// Vertical profile: rate z1 until t_a, constant acceleration to z2, then z2.
// All in SI (m/s, m/s^2, s).
struct VerticalProfile {
  double z1 = 0.0, z2 = 0.0;
  double accel = 0.0;      // signed
  double t_a = 0.0;        // acceleration start
  double duration = 0.0;   // (z2 - z1) / accel, 0 when z1 == z2

  double rate(double t) const {
    if (duration <= 0.0 || t <= t_a) return z1;
    if (t >= t_a + duration) return z2;
    return z1 + accel * (t - t_a);
  }
  // An antiderivative of rate(t), zero at t_a.
  double integral(double t) const {
    const double s = t - t_a;
    if (duration <= 0.0 || s <= 0.0) return z1 * s;
    if (s <= duration) return z1 * s + 0.5 * accel * s * s;
    return z1 * duration + 0.5 * accel * duration * duration + z2 * (s - duration);
  }
};

// Horizontal profile: ground speed linear in time, track rate piecewise constant.
struct HorizontalProfile {
  double v_tca = 0.0;       // [m/s]
  double speed_rate = 0.0;  // [m/s^2] over the whole window
  double turn_rate = 0.0;   // [rad/s], signed
  double turn_start = 0.0, turn_end = 0.0;  // [s]
  double track_tca = 0.0;   // [rad]
  double tca = 0.0;

  double speed(double t) const { return v_tca + speed_rate * (t - tca); }
  double turned(double t) const {  // integral of the track rate up to t, from turn_start
    if (turn_rate == 0.0) return 0.0;
    return turn_rate * (std::clamp(t, turn_start, turn_end) - turn_start);
  }
  double track(double t) const { return track_tca + turned(t) - turned(tca); }

  // Direction cosines of the straight legs before and after the turn, so that
  // trigonometric functions are evaluated only inside the turn.
  double cos_before = 1.0, sin_before = 0.0, cos_after = 1.0, sin_after = 0.0;
  void prepare() {
    const double before = track(turn_rate == 0.0 ? tca : turn_start);
    const double after = track(turn_rate == 0.0 ? tca : turn_end);
    cos_before = std::cos(before);
    sin_before = std::sin(before);
    cos_after = std::cos(after);
    sin_after = std::sin(after);
  }
  Vec3 horizontal_velocity(double t) const {
    const double v = speed(t);
    if (turn_rate == 0.0 || t <= turn_start) return Vec3(v * cos_before, v * sin_before, 0.0);
    if (t >= turn_end) return Vec3(v * cos_after, v * sin_after, 0.0);
    const double chi = track(t);
    return Vec3(v * std::cos(chi), v * std::sin(chi), 0.0);
  }
};

[[noreturn]] void give_up(std::uint64_t seed, std::uint64_t index, const char* what, int redraws) {
  throw std::runtime_error("encounter model: no feasible " + std::string(what) + " after " +
                           std::to_string(redraws) + " redraws (campaign seed " + std::to_string(seed) +
                           ", encounter index " + std::to_string(index) +
                           "); the tables and the rejection limits are incompatible");
}

struct Generator {
  const EncounterTables& tables;
  const EncounterModelParams& p;
  std::uint64_t seed, index;
  std::uint32_t redraws = 0;

  // One aircraft's vertical profile for its L/T pattern (§3.2.2 items 1b-1d).
  // Returns false when the draw is infeasible (caller redraws).
  bool draw_vertical(RandomStream& rng, const AircraftTables& a, bool level_start, bool level_end, bool is_host,
                     VerticalProfile& out, AircraftManoeuvre& m) const {
    const double z1_fpm = level_start ? a.level_rate_ft_min.sample(rng) : a.transition_rate_ft_min.sample(rng);
    double z2_fpm;
    if (!level_start && !level_end && rng.bernoulli(a.tt_same_rate_probability)) {
      z2_fpm = z1_fpm;
    } else {
      z2_fpm = level_end ? a.level_rate_ft_min.sample(rng) : a.transition_rate_ft_min.sample(rng);
    }
    if (is_host) {
      const double lo = p.host_vertical_speed_min_ft_min, hi = p.host_vertical_speed_max_ft_min;
      // The rate is monotone between z1 and z2, so the ends bound every sample.
      if (z1_fpm < lo || z1_fpm > hi || z2_fpm < lo || z2_fpm > hi) return false;
    }
    out = VerticalProfile{};
    out.z1 = z1_fpm * units::ft_per_min;
    out.z2 = z2_fpm * units::ft_per_min;
    m.level_start = level_start;
    m.level_end = level_end;
    m.vertical_rate_start_mps = out.z1;
    m.vertical_rate_end_mps = out.z2;
    m.vertical_accel_mps2 = 0.0;
    m.vertical_accel_start_s = 0.0;
    if (z1_fpm == z2_fpm) return true;
    // ICAO acceleration law: nominal magnitude of the case plus an error term;
    // an error that flips the sign is redrawn.
    const double nominal_ft_s2 = level_start && level_end     ? a.vertical_accel_ll_ft_s2
                                 : level_start                ? a.vertical_accel_lt_ft_s2
                                 : level_end                  ? a.vertical_accel_tl_ft_s2
                                                              : a.vertical_accel_tt_ft_s2;
    double magnitude_ft_s2 = 0.0;
    for (int k = 0;; ++k) {
      if (k >= p.max_redraws) give_up(seed, index, "vertical acceleration magnitude", k);
      magnitude_ft_s2 = nominal_ft_s2 + a.vertical_accel_error_sigma_ft_s2 * rng.normal();
      if (magnitude_ft_s2 > 0.0) break;
    }
    const double delta = out.z2 - out.z1;
    out.accel = std::copysign(magnitude_ft_s2 * units::ft_per_s2, delta);
    out.duration = delta / out.accel;
    // Start uniform on [tca + earliest, tca + latest], such that z2 is reached
    // by tca + end_latest; infeasible when the change cannot fit at all.
    const double earliest = p.tca_s + p.accel_start_earliest_rel_tca_s;
    const double latest =
        std::min(p.tca_s + p.accel_start_latest_rel_tca_s, p.tca_s + p.accel_end_latest_rel_tca_s - out.duration);
    if (latest < earliest) return false;
    out.t_a = rng.uniform(earliest, latest);
    m.vertical_accel_mps2 = out.accel;
    m.vertical_accel_start_s = out.t_a;
    return true;
  }

  // Ground speed at tca and speed change (§3.2.2 items 2c, 2f, 2g), given the
  // turn decision. Returns false when the speed leaves the aircraft's limits.
  bool draw_speed(RandomStream& rng, const AircraftTables& a, bool is_host, bool turns, bool vertically_accelerating,
                  HorizontalProfile& h, AircraftManoeuvre& m) const {
    const double v_kt = a.speed_at_tca_kt.sample(rng);
    const bool changes = rng.bernoulli(a.speed_change_probability[turns ? 1 : 0][vertically_accelerating ? 1 : 0]);
    double rate_kt_s = 0.0;
    if (changes) {
      rate_kt_s = a.speed_change_rate_kt_s.sample(rng);
      if (rng.bernoulli(0.5)) rate_kt_s = -rate_kt_s;
    }
    const double lo = is_host ? p.host_ground_speed_min_kt : p.intruder_ground_speed_min_kt;
    const double hi = is_host ? p.host_ground_speed_max_kt : p.intruder_ground_speed_max_kt;
    // Linear in time: the window ends bound every sample.
    const double v_start = v_kt + rate_kt_s * (p.window_start_s - p.tca_s);
    const double v_end = v_kt + rate_kt_s * (p.window_end_s - p.tca_s);
    if (v_kt < lo || v_kt > hi || v_start < lo || v_start > hi || v_end < lo || v_end > hi) return false;
    h.v_tca = v_kt * units::kt;
    h.speed_rate = rate_kt_s * units::kt;
    m.speed_at_tca_mps = h.v_tca;
    m.speed_changes = changes;
    m.speed_change_mps2 = h.speed_rate;
    return true;
  }

  // Turn decision and turn variables (§3.2.2 items 2d, 2e). A coordinated turn
  // at the speed at tca: rate g tan(bank) / V_CPA, lasting |extent| / rate and
  // ending at T_turnEnd.
  void draw_turn(RandomStream& rng, const AircraftTables& a, AircraftManoeuvre& m) const {
    m.turns = rng.bernoulli(a.turn_probability);
    m.turn_extent_rad = 0.0;
    m.bank_rad = 0.0;
    m.turn_end_s = 0.0;
    if (!m.turns) return;
    double extent = a.turn_extent_deg.sample(rng) * units::deg;
    if (rng.bernoulli(0.5)) extent = -extent;
    m.turn_extent_rad = extent;
    m.bank_rad = a.bank_deg.sample(rng) * units::deg;
    m.turn_end_s = p.tca_s + a.turn_end_rel_tca_s.sample(rng);
  }

  void fill_turn(const AircraftManoeuvre& m, HorizontalProfile& h) const {
    h.turn_rate = 0.0;
    if (!m.turns || m.turn_extent_rad == 0.0 || m.bank_rad <= 0.0) return;
    const double rate = units::g0 * std::tan(m.bank_rad) / h.v_tca;
    h.turn_rate = std::copysign(rate, m.turn_extent_rad);
    h.turn_end = m.turn_end_s;
    h.turn_start = m.turn_end_s - std::abs(m.turn_extent_rad) / rate;
  }

  template <class Draw>
  void redraw_until(const char* what, Draw&& draw) {
    for (int k = 0;; ++k) {
      if (k >= p.max_redraws) give_up(seed, index, what, k);
      if (draw()) return;
      ++redraws;
    }
  }
};

// Separation (intruder minus host altitude) at time t [m].
double separation(const VerticalProfile& host, double host_alt_tca, const VerticalProfile& intruder,
                  double intruder_alt_tca, double tca, double t) {
  const double hh = host_alt_tca + host.integral(t) - host.integral(tca);
  const double hi = intruder_alt_tca + intruder.integral(t) - intruder.integral(tca);
  return hi - hh;
}

// Builds one trajectory on the window's grid, outwards from tca (§3.2.3 steps
// 2-3): altitude from the exact integral of the vertical rate, horizontal
// position by Simpson's rule on the analytic N/E velocity (error << 1 mm).
void build_trajectory(const EncounterModelParams& p, const VerticalProfile& vp, double alt_tca_m,
                      const HorizontalProfile& hp, const Vec3& position_tca, NominalTrajectory& out) {
  const int n = p.samples();
  const int k_tca = static_cast<int>(std::lround((p.tca_s - p.window_start_s) / p.dt_s));
  out.dt_s = p.dt_s;
  out.position_m.resize(static_cast<std::size_t>(n));
  out.velocity_mps.resize(static_cast<std::size_t>(n));
  const double z_tca = vp.integral(p.tca_s);
  auto time = [&p](int k) { return p.window_start_s + p.dt_s * k; };
  for (int k = 0; k < n; ++k) {
    const double t = time(k);
    const Vec3 vh = hp.horizontal_velocity(t);
    out.velocity_mps[static_cast<std::size_t>(k)] = Vec3(vh.x(), vh.y(), -vp.rate(t));
    out.position_m[static_cast<std::size_t>(k)].z() = -(alt_tca_m + vp.integral(t) - z_tca);
  }
  auto set_horizontal = [&out](int k, double north, double east) {
    out.position_m[static_cast<std::size_t>(k)].x() = north;
    out.position_m[static_cast<std::size_t>(k)].y() = east;
  };
  set_horizontal(k_tca, position_tca.x(), position_tca.y());
  auto simpson = [&](int k_from, int k_to) {  // integral of the velocity over [t(k_from), t(k_to)]
    const double t0 = time(k_from), t1 = time(k_to);
    const Vec3 mid = hp.horizontal_velocity(0.5 * (t0 + t1));
    const Vec3& v0 = out.velocity_mps[static_cast<std::size_t>(k_from)];
    const Vec3& v1 = out.velocity_mps[static_cast<std::size_t>(k_to)];
    const double s = (t1 - t0) / 6.0;
    return Vec3(s * (v0.x() + 4.0 * mid.x() + v1.x()), s * (v0.y() + 4.0 * mid.y() + v1.y()), 0.0);
  };
  for (int k = k_tca + 1; k < n; ++k) {
    const Vec3 d = simpson(k - 1, k);
    const Vec3& prev = out.position_m[static_cast<std::size_t>(k - 1)];
    set_horizontal(k, prev.x() + d.x(), prev.y() + d.y());
  }
  for (int k = k_tca - 1; k >= 0; --k) {
    const Vec3 d = simpson(k, k + 1);
    const Vec3& next = out.position_m[static_cast<std::size_t>(k + 1)];
    set_horizontal(k, next.x() - d.x(), next.y() - d.y());
  }
}

}  // namespace

std::uint64_t EncounterModel::index_of(int encounter_class, VmdBin bin, int id_in_set, std::uint64_t repeat) {
  if (encounter_class < 1 || encounter_class > 19) {
    throw std::invalid_argument("encounter_class must be in [1, 19], got " + std::to_string(encounter_class));
  }
  if (id_in_set < 1 || id_in_set > kPerSet) {
    throw std::invalid_argument("id_in_set must be in [1, 100], got " + std::to_string(id_in_set));
  }
  const auto set = static_cast<std::uint64_t>(encounter_class - 1 + (bin == VmdBin::risk_ratio ? 0 : 19));
  return repeat * kStandardSetSize + static_cast<std::uint64_t>(id_in_set - 1) * kSets + set;
}

Encounter EncounterModel::generate(std::uint64_t campaign_seed, std::uint64_t index) const {
  Encounter e;
  generate_into(campaign_seed, index, e);
  return e;
}

void EncounterModel::generate_into(std::uint64_t campaign_seed, std::uint64_t index, Encounter& e) const {
  const EncounterModelParams& p = params_;
  Generator g{tables_, p, campaign_seed, index};
  const int set = set_of(index);
  const int cls = class_of(index);
  const VmdBin bin = vmd_bin_of(index);
  const auto b = static_cast<std::size_t>(bin);
  const EncounterClass def = encounter_class_definition(cls);
  const AircraftTables& host_tables = tables_.aircraft[0];
  const AircraftTables& intruder_tables = tables_.aircraft[1];
  (void)set;

  e.index = index;
  e.encounter_class = cls;
  e.vmd_bin = bin;
  e.tca_s = p.tca_s;
  e.host = AircraftManoeuvre{};
  e.intruder = AircraftManoeuvre{};

  // Encounter characteristics (Table 3.1).
  RandomStream geo(campaign_seed, index, streams::encounter, Sub::geometry);
  const double altitude_ft = geo.uniform(tables_.altitude_min_ft, tables_.altitude_max_ft);
  const double hmd_ft = tables_.hmd_ft[b].sample(geo);
  const double approach_deg = tables_.approach_angle_deg[b].sample(geo);
  const double approach_side = geo.bernoulli(0.5) ? 1.0 : -1.0;  // intruder track +/- Theta_app
  const double miss_side = geo.bernoulli(0.5) ? 1.0 : -1.0;      // which side of the relative velocity
  e.altitude_m = altitude_ft * units::ft;
  e.hmd_m = hmd_ft * units::ft;
  e.approach_angle_rad = approach_deg * units::deg;
  double host_alt_tca = 0.0, intruder_alt_tca = 0.0;

  // vmd and the vertical profiles, redrawn together until each aircraft's
  // profile is feasible and the class's crossing condition holds (vmd takes
  // part: e.g. TL/TL crossing is impossible for vmd near 0, because both
  // aircraft are level soon after tca).
  RandomStream vmd_rng(campaign_seed, index, streams::encounter, Sub::vmd);
  RandomStream hv(campaign_seed, index, streams::encounter, Sub::host_vertical);
  RandomStream iv(campaign_seed, index, streams::encounter, Sub::intruder_vertical);
  VerticalProfile host_v, intruder_v;
  const double crossing_m = p.crossing_separation_ft * units::ft;
  g.redraw_until("vmd and vertical profiles for the encounter class", [&] {
    double vmd_ft = tables_.vmd_ft[b].sample(vmd_rng);
    if (vmd_rng.bernoulli(0.5)) vmd_ft = -vmd_ft;  // intruder below the host
    e.vmd_m = vmd_ft * units::ft;
    host_alt_tca = e.altitude_m - 0.5 * e.vmd_m;
    intruder_alt_tca = e.altitude_m + 0.5 * e.vmd_m;
    g.redraw_until("host vertical profile", [&] {
      return g.draw_vertical(hv, host_tables, def.host_level_start, def.host_level_end, true, host_v, e.host);
    });
    g.redraw_until("intruder vertical profile", [&] {
      return g.draw_vertical(iv, intruder_tables, def.intruder_level_start, def.intruder_level_end, false,
                             intruder_v, e.intruder);
    });
    const double s0 = separation(host_v, host_alt_tca, intruder_v, intruder_alt_tca, p.tca_s, p.window_start_s);
    const double s1 = separation(host_v, host_alt_tca, intruder_v, intruder_alt_tca, p.tca_s, p.window_end_s);
    const bool crossing = std::abs(s0) > crossing_m && std::abs(s1) > crossing_m && (s0 > 0.0) != (s1 > 0.0);
    return crossing == def.crossing;
  });

  // Horizontal profiles: the turn is drawn once; speed and speed change are
  // redrawn until the ground speed stays inside the limits (Table 3.7).
  HorizontalProfile host_h, intruder_h;
  host_h.tca = intruder_h.tca = p.tca_s;
  RandomStream hh(campaign_seed, index, streams::encounter, Sub::host_horizontal);
  RandomStream ih(campaign_seed, index, streams::encounter, Sub::intruder_horizontal);
  g.draw_turn(hh, host_tables, e.host);
  g.draw_turn(ih, intruder_tables, e.intruder);
  const bool host_va = host_v.duration > 0.0, intruder_va = intruder_v.duration > 0.0;
  g.redraw_until("host ground speed", [&] {
    return g.draw_speed(hh, host_tables, true, e.host.turns, host_va, host_h, e.host);
  });
  g.redraw_until("intruder ground speed", [&] {
    return g.draw_speed(ih, intruder_tables, false, e.intruder.turns, intruder_va, intruder_h, e.intruder);
  });
  g.fill_turn(e.host, host_h);
  g.fill_turn(e.intruder, intruder_h);

  // Initialisation at tca (§3.2.3 step 1, Figure 3.7): host at the origin
  // flying north; intruder track at +/- Theta_app; the intruder sits hmd away
  // from the host, perpendicular to the horizontal relative velocity, so that
  // tca is the horizontal closest approach of the local straight-line motion.
  host_h.track_tca = 0.0;
  intruder_h.track_tca = wrap_pi(approach_side * e.approach_angle_rad);
  host_h.prepare();
  intruder_h.prepare();
  const Vec3 v_rel = intruder_h.horizontal_velocity(p.tca_s) - host_h.horizontal_velocity(p.tca_s);
  const double v_rel_norm = std::hypot(v_rel.x(), v_rel.y());
  Vec3 normal(0.0, 1.0, 0.0);  // east when the relative velocity vanishes
  if (v_rel_norm > 1e-9) normal = Vec3(-v_rel.y() / v_rel_norm, v_rel.x() / v_rel_norm, 0.0);
  const Vec3 intruder_tca = miss_side * e.hmd_m * normal;

  build_trajectory(p, host_v, host_alt_tca, host_h, Vec3::Zero(), e.host_nominal);
  build_trajectory(p, intruder_v, intruder_alt_tca, intruder_h, intruder_tca, e.intruder_nominal);
  e.redraws = g.redraws;
}

// ---------------------------------------------------------------- statistics

ManoeuvreFlags classify_manoeuvres(const NominalTrajectory& trajectory, const ManoeuvreThresholds& thresholds) {
  ManoeuvreFlags f;
  const auto& v = trajectory.velocity_mps;
  if (v.size() < 3) return f;
  const double turn_limit = thresholds.turn_rate_deg_s * units::deg_per_s;
  const double speed_limit = thresholds.ground_speed_rate_ft_s2 * units::ft_per_s2;
  const double vertical_limit = thresholds.vertical_accel_ft_s2 * units::ft_per_s2;
  const double inv_2dt = 1.0 / (2.0 * trajectory.dt_s);
  // Ground speeds of samples k-1, k and k+1, each computed once (exact shortcut
  // for a zero component: core/exact_shortcuts.hpp).
  auto ground_speed = [&v](std::size_t k) { return exact::hypot(v[k].x(), v[k].y()); };
  double vg_prev = ground_speed(0), vg_cur = ground_speed(1);
  for (std::size_t k = 1; k + 1 < v.size(); ++k) {
    const double vg_next = ground_speed(k + 1);
    const Vec3 a = (v[k + 1] - v[k - 1]) * inv_2dt;
    const double vg2 = v[k].x() * v[k].x() + v[k].y() * v[k].y();
    if (vg2 > 1e-6) {
      const double track_rate = (v[k].x() * a.y() - v[k].y() * a.x()) / vg2;
      if (std::abs(track_rate) > turn_limit) f.turning = true;
    }
    const double vg_rate = (vg_next - vg_prev) * inv_2dt;
    if (std::abs(vg_rate) > speed_limit) f.horizontally_accelerating = true;
    if (std::abs(a.z()) > vertical_limit) f.vertically_accelerating = true;
    vg_prev = vg_cur;
    vg_cur = vg_next;
  }
  return f;
}

bool nominal_nmac(const NominalTrajectory& host, const NominalTrajectory& intruder) {
  const std::size_t n = std::min(host.position_m.size(), intruder.position_m.size());
  const double h_limit = 500.0 * units::ft, v_limit = 100.0 * units::ft;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 d = intruder.position_m[k] - host.position_m[k];
    if (std::abs(d.z()) < v_limit && d.x() * d.x() + d.y() * d.y() < h_limit * h_limit) return true;
  }
  return false;
}

void ManoeuvreStatistics::add(const Encounter& encounter, const ManoeuvreThresholds& thresholds) {
  const ManoeuvreFlags h = classify_manoeuvres(encounter.host_nominal, thresholds);
  const ManoeuvreFlags i = classify_manoeuvres(encounter.intruder_nominal, thresholds);
  ++encounters;
  host_turning += h.turning;
  host_horizontal += h.horizontally_accelerating;
  host_vertical += h.vertically_accelerating;
  host_manoeuvring += h.manoeuvring();
  intruder_turning += i.turning;
  intruder_horizontal += i.horizontally_accelerating;
  intruder_vertical += i.vertically_accelerating;
  intruder_manoeuvring += i.manoeuvring();
  neither_manoeuvring += !h.manoeuvring() && !i.manoeuvring();
  nominal_nmac += cafarm::nominal_nmac(encounter.host_nominal, encounter.intruder_nominal);
  redraws += encounter.redraws;
}

ManoeuvreStatistics standard_set_statistics(const EncounterModel& model, std::uint64_t campaign_seed,
                                            std::uint64_t count, std::uint64_t first_index,
                                            const ManoeuvreThresholds& thresholds) {
  ManoeuvreStatistics s;
  Encounter e;
  for (std::uint64_t i = first_index; i < first_index + count; ++i) {
    model.generate_into(campaign_seed, i, e);
    s.add(e, thresholds);
  }
  return s;
}

}  // namespace cafarm
