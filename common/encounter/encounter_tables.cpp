// Probability tables of the encounter model: the piecewise-linear CDF, the
// checks shared by the loader and validate(), and the TOML loader
// (format: docs/encounter-tables.md).
#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/data_dir.hpp"
#include "encounter/encounter_model.hpp"

#if __has_include(<toml++/toml.hpp>)
#include <toml++/toml.hpp>
#else
#include <toml++/toml.h>
#endif

namespace cafarm {

// ---------------------------------------------------------------- PiecewiseCdf

double PiecewiseCdf::sample(double u) const {
  // First knot whose cumulative value exceeds u: u lies in [cdf[j-1], cdf[j]).
  const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
  if (it == cdf.end()) return x.back();
  const auto j = static_cast<std::size_t>(it - cdf.begin());
  if (j == 0) return x.front();
  const double c0 = cdf[j - 1], c1 = cdf[j];
  const double x0 = x[j - 1], x1 = x[j];
  if (x1 == x0) return x0;  // point mass
  return x0 + (u - c0) / (c1 - c0) * (x1 - x0);
}

double PiecewiseCdf::cdf_at(double value) const {
  if (value < x.front()) return 0.0;
  if (value >= x.back()) return 1.0;
  const auto it = std::upper_bound(x.begin(), x.end(), value);  // x[j-1] <= value < x[j]
  const auto j = static_cast<std::size_t>(it - x.begin());
  const double f = (value - x[j - 1]) / (x[j] - x[j - 1]);
  return cdf[j - 1] + f * (cdf[j] - cdf[j - 1]);
}

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Shape, monotonicity and support [lo, hi] of a CDF table.
void check_cdf(const PiecewiseCdf& c, const std::string& name, double lo, double hi, const std::string& unit,
               std::vector<std::string>& e) {
  if (c.x.size() < 2 || c.x.size() != c.cdf.size()) {
    e.push_back(name + ": x and cdf must have the same length, at least 2 (got " + std::to_string(c.x.size()) +
                " and " + std::to_string(c.cdf.size()) + ")");
    return;
  }
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    if (!std::isfinite(c.x[i]) || !std::isfinite(c.cdf[i])) {
      e.push_back(name + ": entry " + std::to_string(i) + " is not a finite number");
      return;
    }
    if (i > 0 && c.x[i] < c.x[i - 1]) {
      e.push_back(name + ": x must be non-decreasing (x[" + std::to_string(i) + "] = " + num(c.x[i]) + " < " +
                  num(c.x[i - 1]) + ")");
      return;
    }
    if (i > 0 && c.cdf[i] < c.cdf[i - 1]) {
      e.push_back(name + ": cdf must be non-decreasing (cdf[" + std::to_string(i) + "] = " + num(c.cdf[i]) +
                  " < " + num(c.cdf[i - 1]) + ")");
      return;
    }
  }
  if (c.cdf.front() != 0.0) e.push_back(name + ": cdf must start at 0 (got " + num(c.cdf.front()) + ")");
  if (std::abs(c.cdf.back() - 1.0) > 1e-6) e.push_back(name + ": cdf must end at 1 (got " + num(c.cdf.back()) + ")");
  if (c.x.front() < lo || c.x.back() > hi) {
    e.push_back(name + ": x must lie in [" + num(lo) + ", " + num(hi) + "] " + unit + " (got [" + num(c.x.front()) +
                ", " + num(c.x.back()) + "])");
  }
}

// Every bin carrying probability lies inside (level) or outside (transition)
// the level band (-limit, limit).
void check_band(const PiecewiseCdf& c, const std::string& name, double limit, bool level,
                std::vector<std::string>& e) {
  if (c.x.size() < 2 || c.x.size() != c.cdf.size()) return;
  for (std::size_t i = 0; i + 1 < c.x.size(); ++i) {
    if (!(c.cdf[i + 1] > c.cdf[i])) continue;
    const double a = c.x[i], b = c.x[i + 1];
    const bool point = a == b;
    const bool ok = level ? (point ? std::abs(a) < limit : (a >= -limit && b <= limit))
                          : (b <= -limit || a >= limit);
    if (!ok) {
      e.push_back(name + ": probability on [" + num(a) + ", " + num(b) + "] ft/min, but a " +
                  (level ? "level rate must lie inside" : "transition rate must lie outside") + " (-" +
                  num(limit) + ", " + num(limit) + ") ft/min (level_rate_limit_ft_min)");
      return;
    }
  }
}

void check_range(double v, const std::string& name, double lo, double hi, const std::string& unit,
                 std::vector<std::string>& e) {
  if (!(std::isfinite(v) && v >= lo && v <= hi)) {
    e.push_back(name + " must be in [" + num(lo) + ", " + num(hi) + "]" + (unit.empty() ? "" : " " + unit) +
                " (got " + num(v) + ")");
  }
}

}  // namespace

std::vector<std::string> PiecewiseCdf::validate(const std::string& name) const {
  std::vector<std::string> e;
  check_cdf(*this, name, -1e300, 1e300, "", e);
  return e;
}

std::vector<std::string> AircraftTables::validate(const std::string& prefix) const {
  std::vector<std::string> e;
  check_range(level_rate_limit_ft_min, prefix + "level_rate_limit_ft_min", 1.0, 6000.0, "ft/min", e);
  check_cdf(level_rate_ft_min, prefix + "level_rate", -6000.0, 6000.0, "ft/min", e);
  check_band(level_rate_ft_min, prefix + "level_rate", level_rate_limit_ft_min, true, e);
  check_cdf(transition_rate_ft_min, prefix + "transition_rate", -10000.0, 10000.0, "ft/min", e);
  check_band(transition_rate_ft_min, prefix + "transition_rate", level_rate_limit_ft_min, false, e);
  check_range(tt_same_rate_probability, prefix + "tt_same_rate_probability", 0.0, 1.0, "", e);
  check_range(vertical_accel_ll_ft_s2, prefix + "vertical_accel_ft_s2.ll", 0.01, 32.0, "ft/s^2", e);
  check_range(vertical_accel_lt_ft_s2, prefix + "vertical_accel_ft_s2.lt", 0.01, 32.0, "ft/s^2", e);
  check_range(vertical_accel_tl_ft_s2, prefix + "vertical_accel_ft_s2.tl", 0.01, 32.0, "ft/s^2", e);
  check_range(vertical_accel_tt_ft_s2, prefix + "vertical_accel_ft_s2.tt", 0.01, 32.0, "ft/s^2", e);
  check_range(vertical_accel_error_sigma_ft_s2, prefix + "vertical_accel_ft_s2.error_sigma", 0.0, 10.0, "ft/s^2",
              e);
  check_cdf(speed_at_tca_kt, prefix + "speed_at_tca", 1.0, 1000.0, "kt", e);
  check_range(turn_probability, prefix + "turn_probability", 0.0, 1.0, "", e);
  check_cdf(turn_extent_deg, prefix + "turn_extent", 0.0, 360.0, "deg", e);
  check_cdf(bank_deg, prefix + "bank", 0.0, 75.0, "deg", e);
  check_cdf(turn_end_rel_tca_s, prefix + "turn_end_rel_tca", -1000.0, 1000.0, "s", e);
  const char* turn_key[2] = {"no_turn", "turn"};
  const char* vert_key[2] = {"[0] (vertically level)", "[1] (vertically accelerating)"};
  for (int t = 0; t < 2; ++t) {
    for (int v = 0; v < 2; ++v) {
      check_range(speed_change_probability[static_cast<std::size_t>(t)][static_cast<std::size_t>(v)],
                  prefix + "speed_change_probability." + turn_key[t] + vert_key[v], 0.0, 1.0, "", e);
    }
  }
  check_cdf(speed_change_rate_kt_s, prefix + "speed_change_rate", 0.0, 20.0, "kt/s", e);
  return e;
}

std::vector<std::string> EncounterTables::validate() const {
  std::vector<std::string> e;
  check_range(altitude_min_ft, "encounter.altitude_ft[0]", -2000.0, 60000.0, "ft", e);
  check_range(altitude_max_ft, "encounter.altitude_ft[1]", -2000.0, 60000.0, "ft", e);
  if (!(altitude_max_ft > altitude_min_ft)) e.push_back("encounter.altitude_ft: [min, max] needs min < max");
  const char* bins[2] = {"risk_ratio", "unnecessary_alert"};
  for (std::size_t b = 0; b < 2; ++b) {
    check_cdf(vmd_ft[b], std::string("vmd.") + bins[b], 0.0, 10000.0, "ft", e);
    check_cdf(hmd_ft[b], std::string("hmd.") + bins[b], 0.0, 200000.0, "ft", e);
    check_cdf(approach_angle_deg[b], std::string("approach_angle.") + bins[b], 0.0, 180.0, "deg", e);
  }
  for (const auto& m : aircraft[0].validate("aircraft1.")) e.push_back(m);
  for (const auto& m : aircraft[1].validate("aircraft2.")) e.push_back(m);
  return e;
}

// ---------------------------------------------------------------- loader

namespace {

class Loader {
 public:
  explicit Loader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw std::runtime_error("encounter tables " + path_ + ": key '" + key + "': " + message);
  }

  const toml::table& table(const toml::table& parent, std::string_view key, const std::string& where) const {
    const toml::node* n = parent.get(key);
    if (!n) fail(where, "missing (a table is required)");
    if (!n->is_table()) fail(where, "must be a table");
    return *n->as_table();
  }

  void only_keys(const toml::table& t, const std::string& where, std::initializer_list<std::string_view> allowed) const {
    for (const auto& [k, v] : t) {
      (void)v;
      if (std::find(allowed.begin(), allowed.end(), k.str()) == allowed.end()) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(where.empty() ? std::string(k.str()) : where + "." + std::string(k.str()),
             "unknown key (allowed here: " + list + ")");
      }
    }
  }

  double number(const toml::node& n, const std::string& where) const {
    if (auto v = n.value<double>(); v && (n.is_floating_point() || n.is_integer())) return *v;
    fail(where, "must be a number");
  }

  double number(const toml::table& t, std::string_view key, const std::string& where, double lo, double hi,
                const std::string& unit) const {
    const toml::node* n = t.get(key);
    if (!n) fail(where, "missing (a number in [" + num(lo) + ", " + num(hi) + "] " + unit + " is required)");
    const double v = number(*n, where);
    std::vector<std::string> e;
    check_range(v, "value", lo, hi, unit, e);
    if (!e.empty()) fail(where, e.front());
    return v;
  }

  std::vector<double> numbers(const toml::table& t, std::string_view key, const std::string& where) const {
    const toml::node* n = t.get(key);
    if (!n) fail(where, "missing (an array of numbers is required)");
    const toml::array* a = n->as_array();
    if (!a) fail(where, "must be an array of numbers");
    std::vector<double> out;
    out.reserve(a->size());
    for (std::size_t i = 0; i < a->size(); ++i) out.push_back(number(*a->get(i), where + "[" + std::to_string(i) + "]"));
    return out;
  }

  // {x_<unit> = [...], cdf = [...]}, checked against [lo, hi].
  PiecewiseCdf cdf(const toml::table& parent, std::string_view key, const std::string& where,
                   const std::string& x_key, double lo, double hi, const std::string& unit) const {
    const toml::table& t = table(parent, key, where);
    only_keys(t, where, {x_key, "cdf"});
    PiecewiseCdf c{numbers(t, x_key, where + "." + x_key), numbers(t, "cdf", where + ".cdf")};
    std::vector<std::string> e;
    check_cdf(c, "table", lo, hi, unit, e);
    if (!e.empty()) fail(where, e.front().substr(7));  // drop the "table: " prefix
    return c;
  }

  // An aircraft key: from [aircraftN] when present there, else from [aircraft].
  struct AircraftSource {
    const toml::table* common;
    const toml::table* own;
    std::string own_name;
    const toml::table& holder(std::string_view key) const {
      return own && own->contains(key) ? *own : *common;
    }
    std::string where(std::string_view key) const {
      return (own && own->contains(key) ? own_name : std::string("aircraft")) + "." + std::string(key);
    }
  };

  AircraftTables aircraft(const AircraftSource& s) const {
    AircraftTables a;
    auto missing_check = [&](std::string_view key) {
      if (!s.holder(key).contains(key)) fail(s.where(key), "missing");
    };
    for (auto k : {"level_rate_limit_ft_min", "level_rate", "transition_rate", "tt_same_rate_probability",
                   "vertical_accel_ft_s2", "speed_at_tca", "turn_probability", "turn_extent", "bank",
                   "turn_end_rel_tca", "speed_change_probability", "speed_change_rate"}) {
      missing_check(k);
    }
    a.level_rate_limit_ft_min = number(s.holder("level_rate_limit_ft_min"), "level_rate_limit_ft_min",
                                       s.where("level_rate_limit_ft_min"), 1.0, 6000.0, "ft/min");
    a.level_rate_ft_min =
        cdf(s.holder("level_rate"), "level_rate", s.where("level_rate"), "x_ft_min", -6000.0, 6000.0, "ft/min");
    a.transition_rate_ft_min = cdf(s.holder("transition_rate"), "transition_rate", s.where("transition_rate"),
                                   "x_ft_min", -10000.0, 10000.0, "ft/min");
    {
      std::vector<std::string> e;
      check_band(a.level_rate_ft_min, "table", a.level_rate_limit_ft_min, true, e);
      if (!e.empty()) fail(s.where("level_rate"), e.front().substr(7));
      check_band(a.transition_rate_ft_min, "table", a.level_rate_limit_ft_min, false, e);
      if (!e.empty()) fail(s.where("transition_rate"), e.front().substr(7));
    }
    a.tt_same_rate_probability = number(s.holder("tt_same_rate_probability"), "tt_same_rate_probability",
                                        s.where("tt_same_rate_probability"), 0.0, 1.0, "");
    {
      const std::string w = s.where("vertical_accel_ft_s2");
      const toml::table& t = table(s.holder("vertical_accel_ft_s2"), "vertical_accel_ft_s2", w);
      only_keys(t, w, {"ll", "lt", "tl", "tt", "error_sigma"});
      a.vertical_accel_ll_ft_s2 = number(t, "ll", w + ".ll", 0.01, 32.0, "ft/s^2");
      a.vertical_accel_lt_ft_s2 = number(t, "lt", w + ".lt", 0.01, 32.0, "ft/s^2");
      a.vertical_accel_tl_ft_s2 = number(t, "tl", w + ".tl", 0.01, 32.0, "ft/s^2");
      a.vertical_accel_tt_ft_s2 = number(t, "tt", w + ".tt", 0.01, 32.0, "ft/s^2");
      a.vertical_accel_error_sigma_ft_s2 = number(t, "error_sigma", w + ".error_sigma", 0.0, 10.0, "ft/s^2");
    }
    a.speed_at_tca_kt =
        cdf(s.holder("speed_at_tca"), "speed_at_tca", s.where("speed_at_tca"), "x_kt", 1.0, 1000.0, "kt");
    a.turn_probability =
        number(s.holder("turn_probability"), "turn_probability", s.where("turn_probability"), 0.0, 1.0, "");
    a.turn_extent_deg =
        cdf(s.holder("turn_extent"), "turn_extent", s.where("turn_extent"), "x_deg", 0.0, 360.0, "deg");
    a.bank_deg = cdf(s.holder("bank"), "bank", s.where("bank"), "x_deg", 0.0, 75.0, "deg");
    a.turn_end_rel_tca_s = cdf(s.holder("turn_end_rel_tca"), "turn_end_rel_tca", s.where("turn_end_rel_tca"), "x_s",
                               -1000.0, 1000.0, "s");
    {
      const std::string w = s.where("speed_change_probability");
      const toml::table& t = table(s.holder("speed_change_probability"), "speed_change_probability", w);
      only_keys(t, w, {"no_turn", "turn"});
      const char* keys[2] = {"no_turn", "turn"};
      for (std::size_t k = 0; k < 2; ++k) {
        const std::string wk = w + "." + keys[k];
        const std::vector<double> p = numbers(t, keys[k], wk);
        if (p.size() != 2) fail(wk, "must be [Pr(speed change | vertically level), Pr(speed change | vertically accelerating)], two numbers in [0, 1]");
        for (std::size_t v = 0; v < 2; ++v) {
          std::vector<std::string> e;
          check_range(p[v], "value", 0.0, 1.0, "", e);
          if (!e.empty()) fail(wk + "[" + std::to_string(v) + "]", e.front());
          a.speed_change_probability[k][v] = p[v];
        }
      }
    }
    a.speed_change_rate_kt_s = cdf(s.holder("speed_change_rate"), "speed_change_rate", s.where("speed_change_rate"),
                                   "x_kt_s", 0.0, 20.0, "kt/s");
    return a;
  }

  EncounterTables load() const {
    toml::table root;
    try {
      root = toml::parse_file(path_);
    } catch (const toml::parse_error& err) {
      std::ostringstream out;
      out << "encounter tables " << path_ << ": cannot parse: " << err.description() << " (line "
          << err.source().begin.line << ", column " << err.source().begin.column << ")";
      throw std::runtime_error(out.str());
    }
    only_keys(root, "", {"format", "version", "name", "description", "encounter", "vmd", "hmd", "approach_angle",
                         "aircraft", "aircraft1", "aircraft2"});
    const auto format = root["format"].value<std::string>();
    if (!format || *format != "cafarm-encounter-tables") fail("format", "must be the string \"cafarm-encounter-tables\"");
    const auto version = root["version"].value<std::int64_t>();
    if (!version || *version != 1) fail("version", "must be the integer 1 (the only format version)");
    EncounterTables t;
    t.source_path = path_;
    t.name = root["name"].value_or(std::string());
    if (t.name.empty()) fail("name", "missing (a non-empty string is required)");

    const toml::table& enc = table(root, "encounter", "encounter");
    only_keys(enc, "encounter", {"altitude_ft"});
    const std::vector<double> alt = numbers(enc, "altitude_ft", "encounter.altitude_ft");
    if (alt.size() != 2 || !(alt[0] < alt[1]) || alt[0] < -2000.0 || alt[1] > 60000.0) {
      fail("encounter.altitude_ft", "must be [min, max] with -2000 <= min < max <= 60000 ft");
    }
    t.altitude_min_ft = alt[0];
    t.altitude_max_ft = alt[1];

    const char* bins[2] = {"risk_ratio", "unnecessary_alert"};
    struct Geo {
      const char* key;
      const char* x_key;
      double hi;
      const char* unit;
      std::array<PiecewiseCdf, 2> EncounterTables::*member;
    };
    const Geo geos[3] = {{"vmd", "x_ft", 10000.0, "ft", &EncounterTables::vmd_ft},
                         {"hmd", "x_ft", 200000.0, "ft", &EncounterTables::hmd_ft},
                         {"approach_angle", "x_deg", 180.0, "deg", &EncounterTables::approach_angle_deg}};
    for (const Geo& g : geos) {
      const toml::table& gt = table(root, g.key, g.key);
      only_keys(gt, g.key, {"risk_ratio", "unnecessary_alert"});
      for (std::size_t b = 0; b < 2; ++b) {
        (t.*g.member)[b] = cdf(gt, bins[b], std::string(g.key) + "." + bins[b], g.x_key, 0.0, g.hi, g.unit);
      }
    }

    const toml::table& common = table(root, "aircraft", "aircraft");
    const std::initializer_list<std::string_view> aircraft_keys = {
        "level_rate_limit_ft_min", "level_rate",       "transition_rate", "tt_same_rate_probability",
        "vertical_accel_ft_s2",    "speed_at_tca",     "turn_probability", "turn_extent",
        "bank",                    "turn_end_rel_tca", "speed_change_probability", "speed_change_rate"};
    only_keys(common, "aircraft", aircraft_keys);
    // [aircraft] is complete and checked on its own, even where both aircraft
    // override a key, so an error in it is never silently ignored.
    (void)aircraft(AircraftSource{&common, nullptr, ""});
    for (std::size_t i = 0; i < 2; ++i) {
      const std::string own_name = "aircraft" + std::to_string(i + 1);
      const toml::node* own = root.get(own_name);
      if (own && !own->is_table()) fail(own_name, "must be a table");
      if (own) only_keys(*own->as_table(), own_name, aircraft_keys);
      t.aircraft[i] = aircraft(AircraftSource{&common, own ? own->as_table() : nullptr, own_name});
    }
    // Cross-checks of the assembled tables (all single-key checks passed above).
    const std::vector<std::string> e = t.validate();
    if (!e.empty()) throw std::runtime_error("encounter tables " + path_ + ": " + e.front());
    return t;
  }

 private:
  std::string path_;
};

}  // namespace

EncounterTables load_encounter_tables(const std::string& path) { return Loader(path).load(); }

std::string default_encounter_tables_path() { return data_path("encounter/icao-sem-default.toml"); }

}  // namespace cafarm
