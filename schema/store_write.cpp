// What the coordinator writes: leases reset, failed jobs retried, a batch
// written with its group totals (TotalsAdder), a campaign marked finished.
#include "store_internal.hpp"

#include <algorithm>
#include <map>
#include <type_traits>
#include <unordered_map>

#include "evaluation/metrics.hpp"

namespace cafarm::store {

using detail::unix_now;
using detail::Stmt;
using detail::result_columns;

namespace {

// (condition_id, logic_id): one group of a campaign's totals.
using GroupKey = std::pair<std::int64_t, std::int64_t>;

// One group's totals (schema_v4.sql: result_totals and emergency_totals).
struct GroupTotals {
  std::uint64_t results = 0;   // stored results, failed ones too
  double sum_elapsed_s = 0.0;  // their run_job time [s]
  OutcomeCounts counts;        // the successful ones
};

// Adds the results Store::write stores to their groups' totals, in its
// transaction: each group's row is read once, the results are added in the
// order they are stored (so a sum is the running sum of a scan in that
// order) and flush() writes the rows back.
class TotalsAdder {
 public:
  TotalsAdder(sqlite3* db, std::int64_t campaign) : db_(db), campaign_(campaign) {}
  void add(const GroupKey& group, const StoredResult& r) {
    auto it = groups_.find(group);
    if (it == groups_.end()) it = groups_.emplace(group, load(group)).first;
    GroupTotals& t = it->second;
    ++t.results;
    t.sum_elapsed_s += r.elapsed_s;
    if (r.ok) t.counts.add(r.result);
  }
  void flush() {
    Stmt totals(db_,
                "UPDATE result_totals SET results = ?, sum_elapsed_s = ?, n = ?, cr = ?, cd = ?, fa = ?, md = ?, "
                "\"in\" = ?, la = ?, secondary_conflicts = ?, clear_of_conflict = ?, sum_feedback_availability = ?, "
                "sum_feedback_error = ? WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    Stmt emergency(db_,
                   "UPDATE emergency_totals SET n = ?, nmac = ? "
                   "WHERE campaign_id = ? AND condition_id = ? AND logic_id = ? AND emergency_id = ?");
    for (const auto& [group, t] : groups_) {
      const OutcomeCounts& c = t.counts;
      totals.bind(1, t.results).bind(2, t.sum_elapsed_s).bind(3, c.n).bind(4, c.cr).bind(5, c.cd).bind(6, c.fa);
      totals.bind(7, c.md).bind(8, c.in).bind(9, c.la).bind(10, c.secondary_conflicts).bind(11, c.clear_of_conflict);
      totals.bind(12, c.sum_feedback_availability).bind(13, c.sum_feedback_error);
      totals.bind(14, campaign_).bind(15, group.first).bind(16, group.second);
      totals.run();
      for (std::size_t e = 0; e < kEmergencyConditions.size(); ++e) {
        emergency.bind(1, c.emergencies[e]).bind(2, c.emergency_nmacs[e]).bind(3, campaign_).bind(4, group.first);
        emergency.bind(5, group.second).bind(6, static_cast<std::int64_t>(e));
        emergency.run();
      }
    }
    groups_.clear();
  }

 private:
  GroupTotals load(const GroupKey& group) const {
    GroupTotals t;
    Stmt s(db_,
           "SELECT results, sum_elapsed_s, n, cr, cd, fa, md, \"in\", la, secondary_conflicts, clear_of_conflict, "
           "sum_feedback_availability, sum_feedback_error FROM result_totals "
           "WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    s.bind(1, campaign_).bind(2, group.first).bind(3, group.second);
    // Made with the campaign; missing only in a store edited outside cafarm.
    if (!s.step())
      throw StoreError("campaign " + std::to_string(campaign_) + " has no totals for condition " +
                       std::to_string(group.first) + ", logic " + std::to_string(group.second) +
                       " (table result_totals edited outside cafarm?)");
    auto count = [&](int column) { return static_cast<std::uint64_t>(s.i64(column)); };
    OutcomeCounts& c = t.counts;
    t.results = count(0);
    t.sum_elapsed_s = s.f64(1);
    c.n = count(2);
    c.cr = count(3);
    c.cd = count(4);
    c.fa = count(5);
    c.md = count(6);
    c.in = count(7);
    c.la = count(8);
    c.secondary_conflicts = count(9);
    c.clear_of_conflict = count(10);
    c.sum_feedback_availability = s.f64(11);
    c.sum_feedback_error = s.f64(12);
    Stmt e(db_,
           "SELECT emergency_id, n, nmac FROM emergency_totals WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    e.bind(1, campaign_).bind(2, group.first).bind(3, group.second);
    while (e.step()) {
      const auto index = static_cast<std::size_t>(e.i64(0));
      if (index >= kEmergencyConditions.size()) continue;  // the schema has exactly kEmergencyConditions
      c.emergencies[index] = static_cast<std::uint64_t>(e.i64(1));
      c.emergency_nmacs[index] = static_cast<std::uint64_t>(e.i64(2));
    }
    return t;
  }
  sqlite3* db_;
  std::int64_t campaign_;
  std::map<GroupKey, GroupTotals> groups_;
};

}  // namespace

void Store::reset_leases(std::int64_t id) {
  Stmt s(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND state = 'leased'");
  s.bind(1, id);
  s.run();
}

std::uint64_t Store::retry_failed(std::int64_t id) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  std::uint64_t removed = 0;
  in_transaction([&] {
    // The failed results leave their groups' totals (results, sum_elapsed_s; schema_v4.sql).
    Stmt untotal(db_,
                 "UPDATE result_totals SET results = result_totals.results - f.results, "
                 "sum_elapsed_s = result_totals.sum_elapsed_s - f.sum_elapsed_s FROM "
                 "(SELECT j.condition_id, j.logic_id, count(*) AS results, sum(r.elapsed_s) AS sum_elapsed_s "
                 "FROM results AS r JOIN jobs AS j ON j.campaign_id = r.campaign_id AND j.job = r.job "
                 "WHERE r.campaign_id = ?1 AND r.error IS NOT NULL GROUP BY j.condition_id, j.logic_id) AS f "
                 "WHERE result_totals.campaign_id = ?1 AND result_totals.condition_id = f.condition_id "
                 "AND result_totals.logic_id = f.logic_id");
    untotal.bind(1, id);
    untotal.run();
    Stmt drop(db_, "DELETE FROM results WHERE campaign_id = ? AND error IS NOT NULL");
    drop.bind(1, id);
    drop.run();
    removed = static_cast<std::uint64_t>(sqlite3_changes(db_));
    Stmt pend(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND state = 'failed'");
    pend.bind(1, id);
    pend.run();
    if (removed > 0) {
      Stmt reopen(db_, "UPDATE campaigns SET finished_at = NULL WHERE campaign_id = ?");
      reopen.bind(1, id);
      reopen.run();
    }
  });
  return removed;
}

std::uint64_t Store::write(std::int64_t id, const WriteBatch& batch) {
  if (batch.empty()) return 0;
  const double now = unix_now();
  std::uint64_t duplicates = 0;
  // A job handed out and answered within this one batch (cheap jobs, the
  // usual case at thousands a second) has its row updated once, done with the
  // hand-out counted, instead of leased and then done: the row ends the same.
  // Only a job handed out once, not taken back, answered once in the batch.
  struct Uses {
    const Assignment* handout = nullptr;
    int handouts = 0, answers = 0;
    bool taken_back = false;
  };
  std::unordered_map<std::uint64_t, Uses> uses;
  for (const Assignment& a : batch.assignments) {
    Uses& u = uses[a.job];
    u.handout = &a;
    ++u.handouts;
  }
  for (std::uint64_t job : batch.requeued) uses[job].taken_back = true;
  for (const StoredResult& r : batch.results)
    if (auto it = uses.find(r.job); it != uses.end()) ++it->second.answers;
  std::unordered_map<std::uint64_t, const Assignment*> folded;  // job -> its hand-out
  for (const auto& [job, u] : uses)
    if (u.handouts == 1 && u.answers == 1 && !u.taken_back) folded.emplace(job, u.handout);
  in_transaction([&] {
    Stmt lease(db_,
               "UPDATE jobs SET state = 'leased', worker_id = ?, attempts = attempts + 1, leased_at = ? "
               "WHERE campaign_id = ? AND job = ? AND state IN ('pending', 'leased')");
    for (const Assignment& a : batch.assignments) {
      if (folded.count(a.job) > 0) continue;
      lease.bind(1, a.worker_id).bind(2, now).bind(3, id).bind(4, a.job);
      lease.run();
    }
    if (!batch.requeued.empty()) {
      Stmt s(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND job = ? AND state = 'leased'");
      for (std::uint64_t job : batch.requeued) {
        s.bind(1, id).bind(2, job);
        s.run();
      }
    }
    if (!batch.results.empty()) {
      // Columns 1-6, then the typed result columns (result_columns(), for_each_result_field's order).
      static const std::string insert_sql = [] {
        std::string values = "?, ?, ?, ?, ?, ?";
        JobResult r;
        for_each_result_field(r, [&](const char*, const auto&) { values += ", ?"; });
        // Only a second result of a job is ignored (a duplicate): a value a column refuses (a NaN
        // for NOT NULL, issue 26) fails the write loudly instead of passing for a duplicate.
        return "INSERT INTO results (campaign_id, job, worker_id, elapsed_s, finished_at, error, " + result_columns() +
               ") VALUES (" + values + ") ON CONFLICT (campaign_id, job) DO NOTHING";
      }();
      Stmt ins(db_, insert_sql.c_str());
      // A result's group for the totals, from its job number (JobNumbering).
      // Not read back from the job row: UPDATE .. RETURNING builds a temporary
      // table per statement, a third of the statement's cost.
      Stmt shape(db_,
                 "SELECT encounter_count, (SELECT count(*) FROM logics WHERE campaign_id = ?1) FROM campaigns "
                 "WHERE campaign_id = ?1");
      shape.bind(1, id);
      if (!shape.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
      const JobNumbering numbering{static_cast<std::uint64_t>(std::max<std::int64_t>(1, shape.i64(1))),
                                   static_cast<std::uint64_t>(std::max<std::int64_t>(1, shape.i64(0)))};
      Stmt done(db_, "UPDATE jobs SET state = ?, worker_id = ? WHERE campaign_id = ? AND job = ?");
      Stmt leased_and_done(db_,
                           "UPDATE jobs SET state = ?, worker_id = ?, attempts = attempts + 1, leased_at = ? "
                           "WHERE campaign_id = ? AND job = ?");
      TotalsAdder totals(db_, id);
      for (const StoredResult& r : batch.results) {
        ins.bind(1, id).bind(2, r.job).bind(3, r.worker_id).bind(4, r.elapsed_s).bind(5, now);
        if (r.ok) {
          ins.bind_null(6);
          int column = 7;
          for_each_result_value(r.result, [&](const char*, const auto& value, bool has_value) {
            if (!has_value)
              ins.bind_null(column++);  // schema_v9.sql: NULL where the run has no value
            else if constexpr (std::is_same_v<std::decay_t<decltype(value)>, Outcome>)
              ins.bind(column++, std::string(outcome_name(value)));
            else
              ins.bind(column++, value);
          });
        } else {
          ins.bind(6, r.error);
        }
        ins.run();
        const auto fold = folded.find(r.job);
        if (sqlite3_changes(db_) == 0) {
          ++duplicates;
          if (fold != folded.end()) {  // not answered after all: its hand-out as written unfolded
            lease.bind(1, fold->second->worker_id).bind(2, now).bind(3, id).bind(4, r.job);
            lease.run();
          }
          continue;
        }
        if (fold != folded.end()) {
          leased_and_done.bind(1, std::string(r.ok ? "done" : "failed")).bind(2, r.worker_id).bind(3, now);
          leased_and_done.bind(4, id).bind(5, r.job);
          leased_and_done.run();
        } else {
          done.bind(1, std::string(r.ok ? "done" : "failed")).bind(2, r.worker_id).bind(3, id).bind(4, r.job);
          done.run();
        }
        // A result without a job row is in no group, as in the views of version 3.
        if (sqlite3_changes(db_) > 0) {
          totals.add({static_cast<std::int64_t>(numbering.condition(r.job)), static_cast<std::int64_t>(numbering.logic(r.job))},
                     r);
        }
      }
      totals.flush();
    }
    if (!batch.workers.empty()) {
      Stmt s(db_,
             "INSERT INTO workers (worker_id, host, pid, state, first_seen, last_seen, jobs_done, jobs_failed, busy_s) "
             "VALUES (?1, ?2, ?3, ?4, ?5, ?5, ?6, ?7, ?8) ON CONFLICT (worker_id) DO UPDATE SET "
             "host = coalesce(nullif(excluded.host, ''), host), pid = CASE WHEN excluded.pid > 0 THEN excluded.pid ELSE pid END, "
             "state = excluded.state, last_seen = excluded.last_seen, "
             "jobs_done = max(jobs_done, excluded.jobs_done), jobs_failed = max(jobs_failed, excluded.jobs_failed), "
             "busy_s = max(busy_s, excluded.busy_s)");
      for (const WorkerRow& w : batch.workers) {
        s.bind(1, w.worker_id).bind(2, w.host).bind(3, w.pid).bind(4, w.state).bind(5, now);
        s.bind(6, w.jobs_done).bind(7, w.jobs_failed).bind(8, w.busy_s);
        s.run();
      }
    }
    const std::uint64_t all_duplicates = duplicates + batch.duplicates;
    if (all_duplicates > 0 || batch.rejected > 0) {
      Stmt s(db_, "UPDATE campaigns SET duplicates = duplicates + ?, rejected = rejected + ? WHERE campaign_id = ?");
      s.bind(1, all_duplicates).bind(2, batch.rejected).bind(3, id);
      s.run();
    }
  });
  return duplicates;
}
void Store::mark_finished(std::int64_t id) {
  Stmt s(db_,
         "UPDATE campaigns SET finished_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') "
         "WHERE campaign_id = ? AND finished_at IS NULL");
  s.bind(1, id);
  s.run();
}

}  // namespace cafarm::store
