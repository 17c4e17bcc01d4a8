#pragma once
// The parameter registry of a model (issue 11): each field of a parameter
// struct is declared once, with
//   key    as a sweep file writes it, its unit in the name ("separation_vertical_ft"),
//   member the struct's SI field it sets, the key of the JSON ("separation_vertical_m"),
//   unit   the unit the key is given in and its factor to SI (units at the edge),
//   range  allowed, in the key's unit, with the doc line and the thesis reference;
// the default is the struct's own. That one declaration parses a sweep's
// tables (sweep/sweep.cpp), validates (the messages name key, value and
// range), writes and reads the JSON of job specs and the store, and renders
// docs/parameters.md (`cafarm logics`, tests/tools).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/units.hpp"
#include "core/validation.hpp"

namespace cafarm::params {

// A unit a key is given in: SI value = given value * si; a key given in it
// ends with `suffix` ("separation_vertical_ft").
struct Unit {
  const char* name;    // "" for a dimensionless value
  double si;
  const char* suffix;  // "" for a dimensionless value
};
namespace unit {
inline constexpr Unit none{"", 1.0, ""}, s{"s", 1.0, "_s"}, hz{"Hz", 1.0, "_hz"}, m{"m", 1.0, "_m"},
    ft{"ft", units::ft, "_ft"}, nm{"NM", units::nm, "_nm"}, kt{"kt", units::kt, "_kt"},
    ft_min{"ft/min", units::ft_per_min, "_ft_min"}, ft_s{"ft/s", units::ft_per_s, "_ft_s"},
    ft_s2{"ft/s^2", units::ft_per_s2, "_ft_s2"}, deg{"deg", units::deg, "_deg"},
    deg_s{"deg/s", units::deg_per_s, "_deg_s"}, rad{"rad", 1.0, "_rad"}, mps{"m/s", 1.0, "_mps"},
    mps2{"m/s^2", 1.0, "_mps2"}, mps3{"m/s^3", 1.0, "_mps3"}, per_s{"1/s", 1.0, "_per_s"},
    per_rad{"1/rad", 1.0, "_per_rad"}, kg{"kg", 1.0, "_kg"}, m2{"m^2", 1.0, "_m2"}, W{"W", 1.0, "_W"},
    N{"N", 1.0, "_N"}, pct{"%", 1.0, "_pct"}, m2s{"m^2 s", 1.0, "_m2s"},
    deg_per_m{"deg/m", units::deg, "_deg_per_m"}, deg_per_m_s{"deg/(m s)", units::deg, "_deg_per_m_s"},
    deg_s_per_m{"deg s/m", units::deg, "_deg_s_per_m"};
// Every unit above, for the messages that name a key's unit.
inline constexpr Unit all[] = {s,     hz,   m,     ft, nm,  kt, ft_min, ft_s, ft_s2,     deg,         deg_s,      rad,
                               mps,   mps2, mps3,  per_s, per_rad, kg, m2, W, N, pct, m2s, deg_per_m, deg_per_m_s, deg_s_per_m};
}  // namespace unit

enum class Type { number, integer, boolean, choice };

inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();

// What a numeric declaration says beside its key and member; bounds in the key's unit.
struct Decl {
  Unit unit = unit::none;
  double lo = -kUnbounded;
  double hi = kUnbounded;
  bool lo_open = false;
  bool hi_open = false;
  const char* doc = "";
  const char* ref = "";
};

template <class S>
struct Field {
  std::string key;     // sweep key, e.g. "planner.separation_vertical_ft"
  std::string member;  // JSON key (the SI member path), e.g. "planner.separation_vertical_m"
  Type type = Type::number;
  Unit unit = unit::none;
  double lo = -kUnbounded, hi = kUnbounded;
  bool lo_open = false, hi_open = false;
  std::vector<std::string> choices;  // Type::choice: the allowed names, in value order
  std::string doc, ref;
  std::function<double(const S&)> get;  // SI value; booleans 0/1; choices their index
  std::function<void(S&, double)> set;

  // "[0, 600] s", "(0, 1000] Hz", "> 0 ft", "true or false", "straight_line or baseline_resolution".
  std::string range_text() const {
    const std::string u = unit.name[0] != '\0' ? std::string(" ") + unit.name : "";
    switch (type) {
      case Type::boolean: return "true or false";
      case Type::choice: {
        std::string out;
        for (std::size_t i = 0; i < choices.size(); ++i)
          out += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + ("\"" + choices[i] + "\"");
        return out;
      }
      default: break;
    }
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (has_lo && has_hi)
      return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + (hi_open ? ")" : "]") + u;
    if (has_lo) return std::string(lo_open ? "> " : ">= ") + number_text(lo) + u;
    if (has_hi) return std::string(hi_open ? "< " : "<= ") + number_text(hi) + u;
    return "any finite value" + u;
  }
  // The value in the key's unit, as text ("500", "true", "\"sqp\"").
  std::string value_text(double si) const {
    switch (type) {
      case Type::boolean: return si != 0.0 ? "true" : "false";
      case Type::choice: {
        // An unknown choice is -1 (or any index out of range): its number, never a cast of it.
        if (!(si >= 0.0 && si < static_cast<double>(choices.size()))) return number_text(si);
        return "\"" + choices[static_cast<std::size_t>(si)] + "\"";
      }
      default: return number_text(si / unit.si);
    }
  }
  // Empty when `si` is allowed; otherwise "<prefix><key> = <value>: allowed <range>"
  // (the value in the key's unit, which the key names).
  std::string check(double si, const std::string& prefix) const {
    bool ok = true;
    if (type == Type::number || type == Type::integer) {
      // Bounds go to SI with the same factor a given value does, so a bound written in the sweep passes.
      const double l = lo * unit.si, h = hi * unit.si;
      // Not NaN; infinity only where a bound is (a host's "no rate limit").
      ok = !std::isnan(si) && (lo_open ? si > l : si >= l) && (hi_open ? si < h : si <= h);
      if (ok && type == Type::integer) ok = std::floor(si) == si;
    } else if (type == Type::choice) {
      ok = si >= 0.0 && si < static_cast<double>(choices.size()) && std::floor(si) == si;
    }
    if (ok) return {};
    return prefix + key + " = " + value_text(si) + ": allowed " + range_text();
  }
};

template <class S>
class Registry {
 public:
  // `access` is a generic lambda `[](auto& p) -> auto& { return p.field; }`, so
  // that one accessor serves the const reader and the writer.
  template <class F>
  Registry& number(std::string key, std::string member, F access, Decl d) {
    Field<S> f = base(std::move(key), std::move(member), Type::number, d);
    f.get = [access](const S& s) { return static_cast<double>(access(s)); };
    f.set = [access](S& s, double v) { access(s) = v; };
    fields_.push_back(std::move(f));
    return *this;
  }
  template <class F>
  Registry& integer(std::string key, std::string member, F access, Decl d) {
    Field<S> f = base(std::move(key), std::move(member), Type::integer, d);
    f.get = [access](const S& s) { return static_cast<double>(access(s)); };
    f.set = [access](S& s, double v) { access(s) = static_cast<std::remove_reference_t<decltype(access(s))>>(v); };
    fields_.push_back(std::move(f));
    return *this;
  }
  template <class F>
  Registry& boolean(std::string key, std::string member, F access, const char* doc, const char* ref) {
    Field<S> f = base(std::move(key), std::move(member), Type::boolean, Decl{.doc = doc, .ref = ref});
    f.get = [access](const S& s) { return access(s) ? 1.0 : 0.0; };
    f.set = [access](S& s, double v) { access(s) = v != 0.0; };
    fields_.push_back(std::move(f));
    return *this;
  }
  // An enum whose values are 0, 1, ... in the order of `names`.
  template <class F>
  Registry& choice(std::string key, std::string member, F access, std::vector<std::string> names, const char* doc,
                   const char* ref) {
    Field<S> f = base(std::move(key), std::move(member), Type::choice, Decl{.doc = doc, .ref = ref});
    f.choices = std::move(names);
    f.get = [access](const S& s) { return static_cast<double>(static_cast<int>(access(s))); };
    f.set = [access](S& s, double v) {
      access(s) = static_cast<std::remove_reference_t<decltype(access(s))>>(static_cast<int>(v));
    };
    fields_.push_back(std::move(f));
    return *this;
  }
  // A string member restricted to `names` (e.g. the planner's solver).
  template <class F>
  Registry& text_choice(std::string key, std::string member, F access, std::vector<std::string> names,
                        const char* doc, const char* ref) {
    Field<S> f = base(std::move(key), std::move(member), Type::choice, Decl{.doc = doc, .ref = ref});
    f.choices = names;
    f.get = [access, names](const S& s) {
      for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == access(s)) return static_cast<double>(i);
      return -1.0;  // not an allowed name: check() refuses it
    };
    f.set = [access, names](S& s, double v) {
      if (!(v >= 0.0 && v < static_cast<double>(names.size())))
        throw std::out_of_range("choice index " + std::to_string(v) + " of " + std::to_string(names.size()));
      access(s) = names[static_cast<std::size_t>(v)];
    };
    fields_.push_back(std::move(f));
    return *this;
  }
  // Every field of `inner` under `key_prefix` / `member_prefix`, reached through `access`.
  template <class T, class F>
  Registry& mount(const std::string& key_prefix, const std::string& member_prefix, const Registry<T>& inner,
                  F access) {
    for (const Field<T>& g : inner.fields()) {
      Field<S> f;
      f.key = key_prefix + g.key;
      f.member = member_prefix + g.member;
      f.type = g.type;
      f.unit = g.unit;
      f.lo = g.lo, f.hi = g.hi, f.lo_open = g.lo_open, f.hi_open = g.hi_open;
      f.choices = g.choices;
      f.doc = g.doc, f.ref = g.ref;
      f.get = [access, get = g.get](const S& s) { return get(access(s)); };
      f.set = [access, set = g.set](S& s, double v) { set(access(s), v); };
      fields_.push_back(std::move(f));
    }
    return *this;
  }

  const std::vector<Field<S>>& fields() const { return fields_; }
  const Field<S>* find(const std::string& key) const {
    for (const Field<S>& f : fields_)
      if (f.key == key) return &f;
    return nullptr;
  }
  const Field<S>* find_member(const std::string& member) const {
    for (const Field<S>& f : fields_)
      if (f.member == member) return &f;
    return nullptr;
  }
  // What to tell a sweep about an unknown `key` (written `path` + key), or ""
  // when nothing is close: the declared key when only its unit suffix is
  // missing or another unit's ("planner.separation_vertical",
  // "planner.separation_vertical_m" -> "planner.separation_vertical_ft"),
  // else the nearest declared key (or one of `other_keys`, the keys the
  // caller reads itself) by edit distance ("noise_levle" -> "noise_level").
  std::string unknown_key_hint(const std::string& key, const std::string& path,
                               const std::vector<std::string>& other_keys = {}) const {
    auto ends_with = [](const std::string& t, std::string_view end) {
      return t.size() > end.size() && t.compare(t.size() - end.size(), end.size(), end) == 0;
    };
    // The key without a unit suffix it ends with (the longest, "_ft_s" before "_s").
    auto stem_of = [&](const std::string& k) {
      std::size_t cut = 0;
      for (const Unit& u : unit::all)
        if (ends_with(k, u.suffix)) cut = std::max(cut, std::string_view(u.suffix).size());
      return k.substr(0, k.size() - cut);
    };
    const std::string stem = stem_of(key);
    std::string same_name;
    for (const Field<S>& f : fields_) {
      if (f.unit.suffix[0] == '\0' || !ends_with(f.key, f.unit.suffix)) continue;
      if (f.key.substr(0, f.key.size() - std::string_view(f.unit.suffix).size()) != stem) continue;
      same_name += (same_name.empty() ? "" : " or ") + std::string("in ") + f.unit.name + ", as '" + path + f.key + "'";
    }
    if (!same_name.empty())
      return (stem == key ? "the key ends with its unit: this parameter is given " : "this parameter is given ") +
             same_name;
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    auto consider = [&](const std::string& candidate) {
      const std::size_t d = edit_distance(key, candidate);
      if (d < best_distance) best_distance = d, best = candidate;
    };
    for (const Field<S>& f : fields_) consider(f.key);
    for (const std::string& k : other_keys) consider(k);
    // A slip of a few characters, not another word.
    if (best.empty() || best_distance > std::max<std::size_t>(1, std::min<std::size_t>(3, key.size() / 4))) return "";
    return "did you mean '" + path + best + "'?";
  }

  // One message per field out of its range, each key after `prefix`.
  std::vector<std::string> validate(const S& s, const std::string& prefix = "") const {
    std::vector<std::string> errors;
    for (const Field<S>& f : fields_) {
      std::string e = f.check(f.get(s), prefix);
      if (!e.empty()) errors.push_back(std::move(e));
    }
    return errors;
  }

  // Every field, SI, keyed by member (nlohmann's doubles round-trip exactly).
  nlohmann::json to_json(const S& s) const {
    nlohmann::json j = nlohmann::json::object();
    for (const Field<S>& f : fields_) {
      const double v = f.get(s);
      switch (f.type) {
        case Type::number: j[f.member] = v; break;
        case Type::integer: j[f.member] = static_cast<std::int64_t>(v); break;
        case Type::boolean: j[f.member] = v != 0.0; break;
        case Type::choice: {
          const bool known = v >= 0.0 && v < static_cast<double>(f.choices.size());
          j[f.member] = known ? f.choices[static_cast<std::size_t>(v)] : std::string("?");
          break;
        }
      }
    }
    return j;
  }
  // The fields of `j` onto `s` (what `j` does not name keeps `s`'s value);
  // throws std::invalid_argument naming an unknown member or a value of the wrong type.
  void from_json(const nlohmann::json& j, S& s, const std::string& what) const {
    if (!j.is_object()) throw std::invalid_argument(what + ": must be an object");
    for (const auto& [member, value] : j.items()) {
      const Field<S>* f = find_member(member);
      if (f == nullptr) throw std::invalid_argument(what + ": unknown parameter '" + member + "'");
      f->set(s, json_value(*f, value, what));
    }
  }

 private:
  static Field<S> base(std::string key, std::string member, Type type, const Decl& d) {
    Field<S> f;
    f.key = std::move(key);
    f.member = std::move(member);
    f.type = type;
    f.unit = d.unit;
    f.lo = d.lo, f.hi = d.hi, f.lo_open = d.lo_open, f.hi_open = d.hi_open;
    f.doc = d.doc, f.ref = d.ref;
    return f;
  }
  static double json_value(const Field<S>& f, const nlohmann::json& v, const std::string& what) {
    const std::string where = what + "." + f.member;
    switch (f.type) {
      case Type::boolean:
        if (!v.is_boolean()) throw std::invalid_argument(where + ": must be true or false");
        return v.get<bool>() ? 1.0 : 0.0;
      case Type::choice: {
        if (v.is_string())
          for (std::size_t i = 0; i < f.choices.size(); ++i)
            if (f.choices[i] == v.get<std::string>()) return static_cast<double>(i);
        throw std::invalid_argument(where + ": allowed " + f.range_text());
      }
      case Type::integer:
        if (!v.is_number_integer()) throw std::invalid_argument(where + ": must be an integer");
        if (v.is_number_unsigned() ? v.get<std::uint64_t>() > (1ull << 53)
                                   : std::abs(v.get<std::int64_t>()) > (1ll << 53))
          throw std::invalid_argument(where + ": out of range");
        return static_cast<double>(v.get<std::int64_t>());
      case Type::number:
        if (!v.is_number()) throw std::invalid_argument(where + ": must be a number");
        return v.get<double>();
    }
    return 0.0;
  }

  std::vector<Field<S>> fields_;
};

// The reference table of a registry (docs/parameters.md): key, unit, default
// (of `defaults`, in the key's unit), allowed range, meaning and thesis reference.
template <class S>
std::string markdown_table(const Registry<S>& r, const S& defaults) {
  std::string out = "| key | unit | default | allowed | meaning | thesis |\n|---|---|---|---|---|---|\n";
  for (const Field<S>& f : r.fields()) {
    std::string range = f.range_text();
    const std::string u = f.unit.name;
    if (!u.empty() && range.size() > u.size() && range.compare(range.size() - u.size(), u.size(), u) == 0)
      range.resize(range.size() - u.size() - 1);  // the unit has its own column
    out += "| `" + f.key + "` | " + (u.empty() ? "-" : u) + " | " + f.value_text(f.get(defaults)) + " | " + range +
           " | " + f.doc + " | " + (f.ref.empty() ? "-" : f.ref) + " |\n";
  }
  return out;
}

}  // namespace cafarm::params
