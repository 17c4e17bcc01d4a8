// Reading a campaign: progress, workers, results per worker, failed jobs,
// metrics and `cafarm query`'s CSV.
#include "store_internal.hpp"

#include <cstdio>
#include <map>
#include <ostream>

namespace cafarm::store {

using detail::state_from;
using detail::Stmt;

Progress Store::progress(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  Progress p;
  p.total = c.jobs_held();
  p.duplicates = c.duplicates;
  p.rejected = c.rejected;
  Stmt s(db_, "SELECT state, count(*) FROM jobs WHERE campaign_id = ? GROUP BY state");
  s.bind(1, id);
  while (s.step()) {
    const auto n = static_cast<std::uint64_t>(s.i64(1));
    switch (state_from(s.text(0))) {
      case JobState::pending: p.pending = n; break;
      case JobState::leased: p.leased = n; break;
      case JobState::done: p.done = n; break;
      case JobState::failed: p.failed = n; break;
      case JobState::outside: break;  // never a stored state
    }
  }
  // From the totals (schema_v4.sql), not a scan of the results.
  Stmt m(db_, "SELECT coalesce(sum(sum_elapsed_s) / nullif(sum(results), 0), 0) FROM result_totals WHERE campaign_id = ?");
  m.bind(1, id);
  if (m.step()) p.mean_elapsed_s = m.f64(0);
  return p;
}

std::vector<WorkerRow> Store::workers() const {
  std::vector<WorkerRow> out;
  Stmt s(db_,
         "SELECT worker_id, host, pid, state, jobs_done, jobs_failed, busy_s, last_seen FROM workers ORDER BY last_seen DESC");
  while (s.step()) {
    WorkerRow w;
    w.worker_id = s.text(0);
    w.host = s.text(1);
    w.pid = s.i64(2);
    w.state = s.text(3);
    w.jobs_done = static_cast<std::uint64_t>(s.i64(4));
    w.jobs_failed = static_cast<std::uint64_t>(s.i64(5));
    w.busy_s = s.f64(6);
    w.last_seen = s.f64(7);
    out.push_back(std::move(w));
  }
  return out;
}

std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> Store::results_by_worker(std::int64_t id) const {
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> out;
  Stmt s(db_,
         "SELECT worker_id, sum(error IS NULL), sum(error IS NOT NULL) FROM results WHERE campaign_id = ? "
         "GROUP BY worker_id");
  s.bind(1, id);
  while (s.step())
    out[s.text(0)] = {static_cast<std::uint64_t>(s.i64(1)), static_cast<std::uint64_t>(s.i64(2))};
  return out;
}

std::vector<FailedJob> Store::failed_jobs(std::int64_t id, std::size_t limit) const {
  const CampaignInfo c = campaign(id);
  std::vector<FailedJob> out;
  Stmt s(db_, "SELECT job, worker_id, error FROM results WHERE campaign_id = ? AND error IS NOT NULL ORDER BY job LIMIT ?");
  s.bind(1, id).bind(2, static_cast<std::int64_t>(limit));
  while (s.step()) {
    FailedJob f;
    f.job = static_cast<std::uint64_t>(s.i64(0));
    f.worker_id = s.text(1);
    f.error = s.text(2);
    if (f.job < c.job_count) f.spec_json = nlohmann::json(c.sweep.job(f.job)).dump();
    out.push_back(std::move(f));
  }
  return out;
}
std::vector<nlohmann::json> Store::metrics(std::int64_t id) const {
  std::vector<nlohmann::json> rows;
  Stmt s(db_, "SELECT * FROM metrics WHERE campaign_id = ?");
  s.bind(1, id);
  const int columns = sqlite3_column_count(s.get());
  while (s.step()) {
    nlohmann::json row = nlohmann::json::object();
    for (int c = 0; c < columns; ++c) {
      const std::string name = sqlite3_column_name(s.get(), c);
      switch (sqlite3_column_type(s.get(), c)) {
        case SQLITE_INTEGER: row[name] = s.i64(c); break;
        case SQLITE_FLOAT: row[name] = s.f64(c); break;
        case SQLITE_NULL: row[name] = nullptr; break;
        default: row[name] = s.text(c); break;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

void Store::query_csv(const std::string& sql, std::ostream& out, const QueryOptions& options) const {
  if (options.significant_digits < 1 || options.significant_digits > 17)
    throw StoreError("query: significant digits " + std::to_string(options.significant_digits) + ": allowed 1 to 17");
  struct DropShadows {
    const Store& store;
    bool active;
    ~DropShadows() {
      if (!active) return;
      try {
        std::vector<std::string> views;
        {
          Stmt temp(store.db_, "SELECT name FROM temp.sqlite_master WHERE type = 'view'");
          while (temp.step()) views.push_back(temp.text(0));
        }
        for (const std::string& v : views)
          sqlite3_exec(store.db_, ("DROP VIEW temp.\"" + v + "\"").c_str(), nullptr, nullptr, nullptr);
      } catch (const StoreError&) {
        // Only this connection sees them; they go with it.
      }
    }
  } drop_shadows{*this, options.campaign.has_value()};
  if (options.campaign) {
    campaign(*options.campaign);  // throws if absent
    // Unqualified names find the temp schema first, so these views stand in
    // for main's tables and views; main's own views keep reading main's
    // tables. Dropped when the query ends (drop_shadows), so a Store can run several.
    std::vector<std::string> names;
    {
      Stmt objects(db_,
                   "SELECT m.name FROM main.sqlite_master m WHERE m.type IN ('table', 'view') AND m.name <> 'campaigns' AND "
                   "EXISTS (SELECT 1 FROM pragma_table_info(m.name) p WHERE p.name = 'campaign_id') ORDER BY m.name");
      while (objects.step()) names.push_back(objects.text(0));
    }
    for (const std::string& name : names)
      exec(("CREATE TEMP VIEW \"" + name + "\" AS SELECT * FROM main.\"" + name +
            "\" WHERE campaign_id = " + std::to_string(*options.campaign))
               .c_str());
  }
  sqlite3_stmt* raw = nullptr;
  const char* tail = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &raw, &tail) != SQLITE_OK)
    throw StoreError(std::string("query refused: ") + sqlite3_errmsg(db_));
  struct Finalize {
    sqlite3_stmt* s;
    ~Finalize() { sqlite3_finalize(s); }
  } guard{raw};
  if (raw == nullptr) throw StoreError("query refused: the query is empty");
  for (const char* p = tail; p != nullptr && *p != '\0'; ++p) {
    if (*p != ' ' && *p != '\n' && *p != '\t' && *p != '\r' && *p != ';')
      throw StoreError("query refused: give one statement at a time");
  }
  if (!sqlite3_stmt_readonly(raw)) throw StoreError("query refused: the statement would write; `cafarm query` is read-only");
  auto csv = [](const std::string& v) {
    if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
    std::string q = "\"";
    for (char ch : v) {
      if (ch == '"') q += '"';
      q += ch;
    }
    return q + "\"";
  };
  const int columns = sqlite3_column_count(raw);
  for (int c = 0; c < columns; ++c) out << (c ? "," : "") << csv(sqlite3_column_name(raw, c));
  out << "\n";
  for (;;) {
    const int rc = sqlite3_step(raw);
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) throw StoreError(std::string("query failed: ") + sqlite3_errmsg(db_));
    for (int c = 0; c < columns; ++c) {
      if (c) out << ",";
      if (sqlite3_column_type(raw, c) == SQLITE_FLOAT) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.*g", options.significant_digits, sqlite3_column_double(raw, c));
        out << buf;
      } else if (sqlite3_column_type(raw, c) != SQLITE_NULL) {
        const auto* p = sqlite3_column_text(raw, c);
        out << csv(std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(raw, c)));
      }
    }
    out << "\n";
  }
}

}  // namespace cafarm::store
