#include "evaluation/metrics.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

#include "core/printable.hpp"

namespace cafarm {

Proportion wilson(std::uint64_t k, std::uint64_t n) {
  if (n == 0) return {};
  constexpr double z = 1.959963984540054;
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2n = z * z / nn;
  const double centre = (p + z2n / 2.0) / (1.0 + z2n);
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2n / (4.0 * nn)) / (1.0 + z2n);
  return {p, std::max(0.0, centre - half), std::min(1.0, centre + half), n};
}

void OutcomeCounts::add(const JobResult& r) {
  ++n;
  switch (r.outcome) {
    case Outcome::cr: ++cr; break;
    case Outcome::cd: ++cd; break;
    case Outcome::fa: ++fa; break;
    case Outcome::md: ++md; break;
    case Outcome::in: ++in; break;
    case Outcome::la: ++la; break;
  }
  if (r.alert) {
    if (r.conflicts > 1) ++secondary_conflicts;
    if (r.clear_of_conflict) ++clear_of_conflict;
    sum_feedback_availability += r.feedback_availability;
    sum_feedback_error += r.feedback_error;
    for (std::size_t e = 0; e < kEmergencyConditions.size(); ++e) {
      const EmergencyCondition& c = kEmergencyConditions[e];
      if (r.first_alert_range_v_m < c.max_vertical_range_m && r.first_alert_range_h_m < c.max_horizontal_range_m &&
          r.first_alert_tcpa_s < c.max_time_to_cpa_s) {
        ++emergencies[e];
        emergency_nmacs[e] += r.nmac;
      }
    }
  }
}

Metrics compute_metrics(const OutcomeCounts& c) {
  Metrics m;
  const std::uint64_t a = c.alerts();
  m.rr = wilson(c.nmac(), c.necessary_alerts());
  m.pr_nmac = wilson(c.nmac(), c.n);
  m.pr_ua = wilson(c.fa + c.in, a);
  m.pr_sc = wilson(c.secondary_conflicts, a);
  m.pr_coc = wilson(c.clear_of_conflict, a);
  m.e_ava = a > 0 ? c.sum_feedback_availability / static_cast<double>(a) : 0.0;
  m.e_err = a > 0 ? c.sum_feedback_error / static_cast<double>(a) : 0.0;
  return m;
}

nlohmann::json metrics_row(const OutcomeCounts& c) {
  const Metrics m = compute_metrics(c);
  nlohmann::json j;
  // "<name>" and "<name>_ci95": null without a denominator.
  auto put = [&j](const std::string& name, const Proportion& p) {
    j[name] = p.defined() ? nlohmann::json(p.value) : nlohmann::json(nullptr);
    j[name + "_ci95"] = p.defined() ? nlohmann::json::array({p.lo, p.hi}) : nlohmann::json(nullptr);
  };
  j["n"] = c.n;
  j["cr"] = c.cr;
  j["cd"] = c.cd;
  j["fa"] = c.fa;
  j["md"] = c.md;
  j["in"] = c.in;
  j["la"] = c.la;
  j["nmac"] = c.nmac();
  j["alerts"] = c.alerts();
  j["necessary_alerts"] = c.necessary_alerts();
  j["secondary_conflicts"] = c.secondary_conflicts;
  j["clear_of_conflict"] = c.clear_of_conflict;
  put("rr", m.rr);
  put("pr_nmac", m.pr_nmac);
  put("pr_ua", m.pr_ua);
  put("pr_sc", m.pr_sc);
  put("pr_coc", m.pr_coc);
  const bool alerted = c.alerts() > 0;
  j["e_ava"] = alerted ? nlohmann::json(m.e_ava) : nlohmann::json(nullptr);
  j["e_err"] = alerted ? nlohmann::json(m.e_err) : nlohmann::json(nullptr);
  j["nm_res"] = c.resolution_nmacs();
  nlohmann::json emergencies = nlohmann::json::array();
  for (std::size_t e = 0; e < kEmergencyConditions.size(); ++e) {
    const Proportion p = wilson(c.emergency_nmacs[e], c.emergencies[e]);
    emergencies.push_back({{"condition", kEmergencyConditions[e].name},
                           {"n", c.emergencies[e]},
                           {"nmac", c.emergency_nmacs[e]},
                           {"pr_nm_given_e", p.defined() ? nlohmann::json(p.value) : nlohmann::json(nullptr)},
                           {"pr_nm_given_e_ci95",
                            p.defined() ? nlohmann::json::array({p.lo, p.hi}) : nlohmann::json(nullptr)}});
  }
  j["emergencies"] = emergencies;
  return j;
}

std::string format_metric_table(const std::vector<nlohmann::json>& rows) {
  std::ostringstream s;
  // A metric without a denominator (NULL in the view) prints as NULL, never as 0.
  auto num = [](const nlohmann::json& row, const std::string& key) -> std::string {
    const auto it = row.find(key);
    if (it == row.end() || it->is_null()) return "NULL";
    std::ostringstream v;
    v << std::fixed << std::setprecision(4) << it->get<double>();
    return v.str();
  };
  auto count = [](const nlohmann::json& row, const char* key) {
    const auto it = row.find(key);
    return it == row.end() || it->is_null() ? std::int64_t{0} : it->get<std::int64_t>();
  };
  s << std::left << std::setw(18) << "condition" << std::setw(18) << "logic" << std::right << std::setw(7) << "n"
    << std::setw(6) << "CR" << std::setw(6) << "CD" << std::setw(6) << "FA" << std::setw(6) << "MD" << std::setw(6)
    << "IN" << std::setw(6) << "LA" << std::setw(7) << "NMres" << "  " << std::setw(24) << "RR [95% CI]"
    << std::setw(24) << "Pr(NMAC) [95% CI]" << std::setw(24) << "Pr(UA) [95% CI]" << std::setw(8) << "Pr(SC)"
    << std::setw(8) << "Pr(CoC)" << std::setw(8) << "E(ava)" << std::setw(8) << "E(err)" << "\n";
  // The interval as the view names it (key_ci95_lo, key_ci95_hi) or as metrics_row does (key_ci95: [lo, hi]).
  auto ci = [&](const nlohmann::json& row, const std::string& key) {
    const std::string value = num(row, key);
    if (value == "NULL") return value;
    const auto pair = row.find(key + "_ci95");
    if (pair != row.end() && pair->is_array() && pair->size() == 2) {
      const nlohmann::json bounds = {{"lo", (*pair)[0]}, {"hi", (*pair)[1]}};
      return value + " [" + num(bounds, "lo") + "," + num(bounds, "hi") + "]";
    }
    return value + " [" + num(row, key + "_ci95_lo") + "," + num(row, key + "_ci95_hi") + "]";
  };
  for (const auto& row : rows) {
    s << std::left << std::setw(18) << printable(row.value("condition", "")) << std::setw(18) << printable(row.value("logic", ""))
      << std::right << std::setw(7) << count(row, "n") << std::setw(6) << count(row, "cr") << std::setw(6)
      << count(row, "cd") << std::setw(6) << count(row, "fa") << std::setw(6) << count(row, "md") << std::setw(6)
      << count(row, "in") << std::setw(6) << count(row, "la") << std::setw(7) << count(row, "nm_res") << "  "
      << std::setw(24) << ci(row, "rr") << std::setw(24) << ci(row, "pr_nmac") << std::setw(24) << ci(row, "pr_ua")
      << std::setw(8) << num(row, "pr_sc") << std::setw(8) << num(row, "pr_coc") << std::setw(8) << num(row, "e_ava")
      << std::setw(8) << num(row, "e_err") << "\n";
  }
  return s.str();
}


}  // namespace cafarm
