// Checking a campaign: its completion problems, digest labels and digest, its
// inconsistencies and the stored result of one job.
#include "store_internal.hpp"

#include <algorithm>

#include "core/printable.hpp"
#include "evaluation/digest.hpp"

namespace cafarm::store {

using detail::Stmt;
using detail::result_columns;
using detail::result_from_row;

namespace {

// Jobs recorded as done or failed without their result row (completion_problems, inconsistencies).
constexpr const char* kRecordedWithoutResultSql =
    "SELECT count(*), min(j.job) FROM jobs j LEFT JOIN results r ON r.campaign_id = j.campaign_id AND r.job = j.job "
    "WHERE j.campaign_id = ? AND j.state IN ('done', 'failed') AND r.job IS NULL";
constexpr const char* kRecordedWithoutResult = "job(s) recorded as done or failed have no result";

// One check of a campaign's rows: `sql` (campaign id bound to ?) counts the
// rows at fault and names the first job; a count above 0 adds
// "<count> <what> (first: job <job>)" to `out`.
void count_rows(sqlite3* db, std::int64_t id, std::vector<std::string>& out, const char* sql, const std::string& what) {
  Stmt s(db, sql);
  s.bind(1, id);
  if (s.step() && s.i64(0) > 0)
    out.push_back(std::to_string(s.i64(0)) + " " + what + " (first: job " + std::to_string(s.i64(1)) + ")");
}

}  // namespace

std::vector<std::string> Store::completion_problems(std::int64_t id) const {
  std::vector<std::string> out;
  count_rows(db_, id, out, "SELECT count(*), min(job) FROM jobs WHERE campaign_id = ? AND state NOT IN ('done', 'failed')",
             "job(s) neither done nor failed");
  count_rows(db_, id, out, kRecordedWithoutResultSql, kRecordedWithoutResult);
  count_rows(db_, id, out,
             "SELECT count(*), min(j.job) FROM jobs j JOIN results r ON r.campaign_id = j.campaign_id AND r.job = j.job "
             "WHERE j.campaign_id = ? AND j.state = 'failed' AND coalesce(r.error, '') = ''",
             "failed job(s) without a reason");
  return out;
}
DigestLabels Store::digest_labels(std::int64_t id) const {
  // From the rows the views and the report label their figures with, not
  // from the stored sweep (inconsistencies() holds the two together).
  DigestLabels labels;
  Stmt c(db_, "SELECT seed, encounter_count, step_s FROM campaigns WHERE campaign_id = ?");
  c.bind(1, id);
  if (!c.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
  labels.seed = static_cast<std::uint64_t>(c.i64(0));
  labels.encounter_count = static_cast<std::uint64_t>(c.i64(1));
  labels.step_s = c.f64(2);
  auto json_or_null = [&](const Stmt& row, int column, const char* what) {
    if (row.null(column)) return nlohmann::json();
    try {
      return nlohmann::json::parse(row.text(column));
    } catch (const nlohmann::json::exception& e) {
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": " + what + " does not parse: " + e.what());
    }
  };
  Stmt cond(db_,
            "SELECT name, field_of_regard, noise, noise_level, roll_stabilised_for, intruder_disturbance, "
            "parameters_json FROM conditions WHERE campaign_id = ? ORDER BY condition_id");
  cond.bind(1, id);
  while (cond.step())
    labels.conditions.push_back({cond.text(0), cond.i64(1) != 0, cond.i64(2) != 0, cond.f64(3), cond.i64(4) != 0,
                                 cond.i64(5) != 0, json_or_null(cond, 6, "conditions.parameters_json")});
  Stmt logic(db_, "SELECT name, kind, parameters_json FROM logics WHERE campaign_id = ? ORDER BY logic_id");
  logic.bind(1, id);
  while (logic.step())
    labels.logics.push_back(DigestLabels::logic(logic.text(0), logic.null(1) ? nlohmann::json() : nlohmann::json(logic.text(1)),
                                                json_or_null(logic, 2, "logics.parameters_json")));
  return labels;
}

std::string Store::digest(std::int64_t id) const {
  ResultsDigest digest(digest_labels(id));
  Stmt s(db_, ("SELECT job, error, " + result_columns() + " FROM results WHERE campaign_id = ? ORDER BY job").c_str());
  s.bind(1, id);
  while (s.step()) {
    const auto job = static_cast<std::uint64_t>(s.i64(0));
    if (s.null(1))
      digest.add(job, result_from_row(s, 2));
    else
      digest.add(job, "error: " + s.text(1));
  }
  return digest.hex();
}

std::vector<std::string> Store::inconsistencies(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  std::vector<std::string> out;
  // Each check: how many rows and the first job, in one statement.
  auto check = [&](const char* sql, const std::string& what) { count_rows(db_, id, out, sql, what); };
  {
    Stmt n(db_, "SELECT count(*) FROM jobs WHERE campaign_id = ?");
    n.bind(1, id);
    n.step();
    if (static_cast<std::uint64_t>(n.i64(0)) != c.jobs_held())
      out.push_back("the job table has " + std::to_string(n.i64(0)) + " rows for " + std::to_string(c.jobs_held()) +
                    " jobs" + (c.part ? " of part " + c.part->text() : std::string()));
    // Rows of jobs the campaign does not hold: numbers past the sweep, or another part's encounters.
    const CampaignPart whole;
    Stmt outside(db_,
                 "SELECT count(*), min(job) FROM jobs WHERE campaign_id = ? AND (job < 0 OR job >= ? OR "
                 "encounter_index <> job % ? OR encounter_index < ? OR encounter_index >= ?)");
    const std::uint64_t encounters = c.sweep.encounter_count;
    outside.bind(1, id).bind(2, c.job_count).bind(3, encounters);
    outside.bind(4, c.part.value_or(whole).first_encounter(encounters));
    outside.bind(5, c.part.value_or(whole).end_encounter(encounters));
    if (outside.step() && outside.i64(0) > 0)
      out.push_back(std::to_string(outside.i64(0)) + " job row(s) not of the campaign" +
                    (c.part ? " part " + c.part->text() : std::string()) + " (first: job " +
                    std::to_string(outside.i64(1)) + ")");
  }
  // The labels the report and the digest read (the campaign's, conditions'
  // and logics' rows) against the stored sweep, which resume makes the job
  // specs from: an edit of one of them alone is named here (issue 26, item 7).
  {
    const DigestLabels rows = digest_labels(id);
    const Sweep& sweep = c.sweep;
    auto quoted = [](const std::string& name) {
      std::string q(1, '\'');  // appended, not `"'" + ...`: GCC 12's -Wrestrict false positive (bug 105329)
      q += printable(name);
      q += '\'';
      return q;
    };
    if (rows.seed != sweep.seed || rows.encounter_count != sweep.encounter_count || rows.step_s != sweep.step_s)
      out.push_back("the campaign's seed, encounter count or step disagree with its stored sweep");
    if (rows.conditions.size() != sweep.conditions.size())
      out.push_back("the conditions table has " + std::to_string(rows.conditions.size()) + " rows for the " +
                    std::to_string(sweep.conditions.size()) + " conditions of the stored sweep");
    for (std::size_t k = 0; k < std::min(rows.conditions.size(), sweep.conditions.size()); ++k) {
      const DigestLabels::Condition& a = rows.conditions[k];
      const ConditionSpec& b = sweep.conditions[k];
      if (a.name != b.name || a.field_of_regard != b.field_of_regard || a.noise != b.noise ||
          a.noise_level != b.noise_level || a.roll_stabilised_for != b.roll_stabilised_for ||
          a.intruder_disturbance != b.intruder_disturbance)
        out.push_back("condition " + std::to_string(k) + " is " + quoted(a.name) + " in the conditions table and " +
                      quoted(b.name) + " in the stored sweep" + (a.name == b.name ? ", with other switches" : ""));
    }
    if (rows.logics.size() != sweep.logics.size())
      out.push_back("the logics table has " + std::to_string(rows.logics.size()) + " rows for the " +
                    std::to_string(sweep.logics.size()) + " logics of the stored sweep");
    for (std::size_t k = 0; k < std::min(rows.logics.size(), sweep.logics.size()); ++k) {
      const DigestLabels::Logic& a = rows.logics[k];
      // A shorthand resolves with this cafarm's defaults, perhaps not those it was stored with: its name alone is compared.
      bool same = a.name == sweep.logics[k].name;
      if (same && !sweep.logics[k].kind.empty()) {
        const nlohmann::json resolved = sweep.resolved_logic(k);
        const DigestLabels::Logic b = DigestLabels::logic(a.name, resolved.at("kind"), resolved.at("parameters"));
        same = a.kind == b.kind && a.parameters == b.parameters;
      }
      if (!same)
        out.push_back("logic " + std::to_string(k) + " is " + quoted(a.name) + " in the logics table and " +
                      quoted(sweep.logics[k].name) + " in the stored sweep" +
                      (a.name == sweep.logics[k].name ? ", with other parameters" : ""));
    }
  }
  check(kRecordedWithoutResultSql, kRecordedWithoutResult);
  check("SELECT count(*), min(r.job) FROM results r LEFT JOIN jobs j ON j.campaign_id = r.campaign_id AND j.job = r.job "
        "WHERE r.campaign_id = ? AND (j.job IS NULL OR (r.error IS NULL AND j.state <> 'done') "
        "OR (r.error IS NOT NULL AND j.state <> 'failed'))",
        "result(s) disagree with their job's state");
  // Table 4.1 (classify_outcome): the outcome follows from NA, A and NM.
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND outcome IS NOT "
        "CASE WHEN NOT alert THEN (CASE WHEN nmac THEN 'MD' ELSE 'CR' END) "
        "WHEN nmac_unequipped THEN (CASE WHEN nmac THEN 'LA' ELSE 'CD' END) "
        "ELSE (CASE WHEN nmac THEN 'IN' ELSE 'FA' END) END",
        "result(s) whose outcome disagrees with their NMAC and alert flags");
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND (conflicts < 0 "
        "OR feedback_availability < 0 OR feedback_availability > 1 OR feedback_error < 0 OR min_horizontal_m < 0 "
        "OR min_vertical_m < 0 OR (alert AND conflicts < 1) OR (NOT alert AND conflicts <> 0))",
        "result(s) with values out of their range (conflicts, feedback availability in [0, 1], separations >= 0)");
  // schema_v9.sql: NULL only where a run has no value, which an alerted run always has.
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND alert AND "
        "(clear_of_conflict IS NULL OR feedback_availability IS NULL OR feedback_error IS NULL OR first_alert_s IS NULL "
        "OR first_alert_tcpa_s IS NULL OR first_alert_range_h_m IS NULL OR first_alert_range_v_m IS NULL)",
        "alerted result(s) without a first-alert, conflict or feedback value (NULL)");
  // The totals the views read (schema_v4.sql) against a new sum of the
  // results (seconds at 10^6 results: both sides are summed once): counts
  // exactly, sums to 1e-9 (relative), as a running sum depends on the order
  // the results arrived in.
  Stmt totals(db_,
              "WITH groups AS (SELECT c.condition_id, l.logic_id, c.name || ' / ' || l.name AS name "
              "  FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id WHERE c.campaign_id = ?1) "
              "SELECT g.condition_id, g.logic_id, g.name FROM groups AS g "
              "LEFT JOIN result_totals AS t ON t.campaign_id = ?1 AND t.condition_id = g.condition_id "
              "  AND t.logic_id = g.logic_id "
              "LEFT JOIN (SELECT * FROM result_totals_from_results WHERE campaign_id = ?1) AS s "
              "  ON s.condition_id = g.condition_id AND s.logic_id = g.logic_id "
              "WHERE t.campaign_id IS NULL OR t.results <> coalesce(s.results, 0) OR t.n <> coalesce(s.n, 0) "
              "  OR t.cr <> coalesce(s.cr, 0) OR t.cd <> coalesce(s.cd, 0) OR t.fa <> coalesce(s.fa, 0) "
              "  OR t.md <> coalesce(s.md, 0) OR t.\"in\" <> coalesce(s.\"in\", 0) OR t.la <> coalesce(s.la, 0) "
              "  OR t.secondary_conflicts <> coalesce(s.secondary_conflicts, 0) "
              "  OR t.clear_of_conflict <> coalesce(s.clear_of_conflict, 0) "
              "  OR abs(t.sum_elapsed_s - coalesce(s.sum_elapsed_s, 0.0)) > 1e-9 * max(1.0, abs(t.sum_elapsed_s)) "
              "  OR abs(t.sum_feedback_availability - coalesce(s.sum_feedback_availability, 0.0)) "
              "     > 1e-9 * max(1.0, abs(t.sum_feedback_availability)) "
              "  OR abs(t.sum_feedback_error - coalesce(s.sum_feedback_error, 0.0)) "
              "     > 1e-9 * max(1.0, abs(t.sum_feedback_error)) "
              "UNION "
              "SELECT g.condition_id, g.logic_id, g.name FROM groups AS g CROSS JOIN emergency_conditions AS e "
              "LEFT JOIN emergency_totals AS t ON t.campaign_id = ?1 AND t.condition_id = g.condition_id "
              "  AND t.logic_id = g.logic_id AND t.emergency_id = e.emergency_id "
              "LEFT JOIN (SELECT * FROM emergency_totals_from_results WHERE campaign_id = ?1) AS s "
              "  ON s.condition_id = g.condition_id AND s.logic_id = g.logic_id AND s.emergency_id = e.emergency_id "
              "WHERE t.campaign_id IS NULL OR t.n <> coalesce(s.n, 0) OR t.nmac <> coalesce(s.nmac, 0) "
              "ORDER BY 1, 2");
  totals.bind(1, id);
  std::uint64_t stale_groups = 0;
  std::string first_stale;
  while (totals.step()) {
    if (stale_groups++ == 0) first_stale = totals.text(2);
  }
  if (stale_groups > 0)
    out.push_back(std::to_string(stale_groups) +
                  " (condition, logic) group(s) whose totals (result_totals, emergency_totals) disagree with their "
                  "results (first: " + first_stale + ")");
  return out;
}

std::optional<StoredResult> Store::stored_result(std::int64_t id, std::uint64_t job) const {
  Stmt s(db_, ("SELECT worker_id, elapsed_s, error, " + result_columns() + " FROM results WHERE campaign_id = ? AND job = ?")
                  .c_str());
  s.bind(1, id).bind(2, static_cast<std::int64_t>(job));
  if (!s.step()) return std::nullopt;
  StoredResult r;
  r.job = job;
  r.worker_id = s.text(0);
  r.elapsed_s = s.f64(1);
  r.ok = s.null(2);
  if (r.ok) {
    r.result = result_from_row(s, 3);
  } else {
    r.error = s.text(2);
  }
  return r;
}

}  // namespace cafarm::store
