#pragma once
// Outcome counts and the thesis's metrics (§4.2.2, §4.3.2), each proportion
// with a Wilson 95% interval. The SQL view `metrics` (schema/) computes the
// same numbers from the store; tests hold the two to each other.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"

namespace cafarm {

struct Proportion {
  double value = 0.0;  // k / n (0 when n = 0: then undefined, see defined())
  double lo = 0.0;     // Wilson 95% lower bound
  double hi = 0.0;     // Wilson 95% upper bound
  std::uint64_t n = 0; // the denominator
  // A proportion of nothing is no measurement: metrics_row writes it as null.
  bool defined() const { return n > 0; }
};

// Wilson score interval at 95% (z = 1.959964).
Proportion wilson(std::uint64_t k, std::uint64_t n);

// Emergency conditions at the first alert (§6.3.1, eq. 6.3.1-6.3.3): the
// distance emergencies of Table 6.4 (r_V < TH1 and r_H < TH2) and the time
// emergencies of Table 6.5 (linear time to CPA < TH), plus eq. 6.3.1's 15 s.
struct EmergencyCondition {
  const char* name;
  double max_vertical_range_m;    // r_V,CD < this
  double max_horizontal_range_m;  // r_H,CD < this
  double max_time_to_cpa_s;       // t_lin,CD < this
};
inline constexpr double kUnbounded = 1e300;
inline constexpr std::array<EmergencyCondition, 8> kEmergencyConditions{{
    {"r_V<50ft,r_H<750ft", 50.0 * 0.3048, 750.0 * 0.3048, kUnbounded},
    {"r_V<200ft,r_H<1000ft", 200.0 * 0.3048, 1000.0 * 0.3048, kUnbounded},
    {"r_V<400ft,r_H<2000ft", 400.0 * 0.3048, 2000.0 * 0.3048, kUnbounded},
    {"r_V<1300ft,r_H<2100ft", 1300.0 * 0.3048, 2100.0 * 0.3048, kUnbounded},
    {"t_lin<3s", kUnbounded, kUnbounded, 3.0},
    {"t_lin<6s", kUnbounded, kUnbounded, 6.0},
    {"t_lin<9s", kUnbounded, kUnbounded, 9.0},
    {"t_lin<15s", kUnbounded, kUnbounded, 15.0},
}};

struct OutcomeCounts {
  std::uint64_t n = 0, cr = 0, cd = 0, fa = 0, md = 0, in = 0, la = 0;
  std::uint64_t secondary_conflicts = 0;  // SC: alerted encounters with N_con > 1
  std::uint64_t clear_of_conflict = 0;    // CoC: alerted encounters with every conflict cleared
  double sum_feedback_availability = 0.0;  // over alerted encounters
  double sum_feedback_error = 0.0;         // over alerted encounters
  // Per emergency condition: alerted encounters in it (E) and those with an NMAC (NM and E).
  std::array<std::uint64_t, kEmergencyConditions.size()> emergencies{}, emergency_nmacs{};

  void add(const JobResult& result);
  std::uint64_t nmac() const { return md + in + la; }             // NM
  std::uint64_t alerts() const { return cd + fa + in + la; }      // A
  std::uint64_t necessary_alerts() const { return cd + md + la; } // NA
  std::uint64_t resolution_nmacs() const { return la + in; }       // NM_res = UN + IN = NM - MD (eq. 6.3.4)
};

struct Metrics {
  Proportion rr;       // risk ratio NM / NA (eq. 4.2.1); the interval treats it as a proportion of NA
  Proportion pr_nmac;  // NM / N (eq. 4.2.2)
  Proportion pr_ua;    // (FA + IN) / A (eq. 4.2.3)
  Proportion pr_sc;    // SC / A (eq. 4.3.5)
  Proportion pr_coc;   // CoC / A (eq. 4.3.6)
  double e_ava = 0.0;  // E(lambda_ava) (eq. 4.3.7)
  double e_err = 0.0;  // E(lambda_err) (eq. 4.3.8)
};

Metrics compute_metrics(const OutcomeCounts& counts);

// The JSON object of one (condition, logic) row, with the field names shared
// by `cafarm simulate --json` and the SQL view `metrics`. A proportion whose
// denominator is 0 (no necessary alert, no alert, no result) and the
// feedback means without an alert are null, never 0.
nlohmann::json metrics_row(const OutcomeCounts& counts);

// The metric table `cafarm report`, `run` and `simulate` print: one line per
// row (condition, logic, the counts, RR, Pr(NMAC) and Pr(UA) with their
// Wilson 95% intervals, Pr(SC), Pr(CoC), E(ava), E(err); NULL where a metric
// has no denominator). A row is metrics_row's with "condition" and "logic"
// (intervals as key_ci95 arrays) or a row of the store's view `metrics`
// (key_ci95_lo, key_ci95_hi).
std::string format_metric_table(const std::vector<nlohmann::json>& rows);

}  // namespace cafarm
