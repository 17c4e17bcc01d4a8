// `cafarm merge`: parsing its inputs and one whole campaign made from part campaigns.
#include "store_internal.hpp"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

namespace cafarm::store {

using detail::Stmt;

namespace {

// Copies the rows `select` gives (one campaign's, from another store) into
// `table` of `to`, every column as it is (type and bits) except campaign_id,
// which becomes `campaign`. `conflict`: the statement's ON CONFLICT clause, if any.
void copy_rows(Stmt& select, sqlite3* to, const std::string& table, std::int64_t campaign,
               const std::string& conflict = "") {
  Stmt* insert = nullptr;
  std::unique_ptr<Stmt> made;
  int campaign_column = -1;
  while (select.step()) {
    if (insert == nullptr) {
      std::string names, values;
      for (int c = 0; c < select.columns(); ++c) {
        const std::string name = select.column_name(c);
        if (name == "campaign_id") campaign_column = c;
        names += (c > 0 ? ", \"" : "\"") + name + "\"";
        values += c > 0 ? ", ?" : "?";
      }
      made = std::make_unique<Stmt>(to, ("INSERT INTO " + table + " (" + names + ") VALUES (" + values + ") " + conflict).c_str());
      insert = made.get();
    }
    for (int c = 0; c < select.columns(); ++c) {
      if (c == campaign_column)
        insert->bind(c + 1, campaign);
      else
        insert->bind_column(c + 1, select, c);
    }
    insert->run();
  }
}

}  // namespace

std::pair<std::string, std::optional<std::int64_t>> parse_part_store(const std::string& entry) {
  // A file by that name wins, so a path that itself ends in ":<digits>" still works.
  if (std::filesystem::exists(entry)) return {entry, std::nullopt};
  const std::size_t colon = entry.rfind(':');
  if (colon != std::string::npos && colon > 0 && colon + 1 < entry.size() && entry.size() - colon <= 19 &&
      std::all_of(entry.begin() + static_cast<std::ptrdiff_t>(colon) + 1, entry.end(),
                  [](char ch) { return ch >= '0' && ch <= '9'; })) {
    const std::string path = entry.substr(0, colon);
    if (std::filesystem::exists(path)) return {path, std::stoll(entry.substr(colon + 1))};
  }
  throw StoreError(entry + ": no such store (give a file, or FILE:ID for one campaign of it)");
}

MergeSummary Store::merge_parts(const std::vector<std::string>& part_paths, const EncounterSampler& sampler) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  if (part_paths.empty()) throw StoreError("merge: no part store given");
  struct Part {
    std::string path;
    const Store* store;
    CampaignInfo campaign;
  };
  std::vector<std::unique_ptr<Store>> stores;  // open read-only until the merge is written
  std::vector<Part> parts;
  for (const std::string& entry : part_paths) {
    const auto [path, only] = parse_part_store(entry);
    std::error_code ec;
    if (std::filesystem::equivalent(path, path_, ec))
      throw StoreError(path + ": is the store merged into (--db); give the parts' stores only");
    const Store* store = stores.emplace_back(std::make_unique<Store>(path, Mode::read_only)).get();
    std::vector<std::int64_t> ids;
    {
      Stmt s(store->db_, "SELECT campaign_id FROM campaigns WHERE part IS NOT NULL ORDER BY campaign_id");
      while (s.step()) ids.push_back(s.i64(0));
    }
    if (ids.empty()) throw StoreError(path + ": holds no campaign part (made by `cafarm run --part K/N`)");
    if (only) {
      if (std::find(ids.begin(), ids.end(), *only) == ids.end()) {
        std::string held;
        for (const std::int64_t id : ids) held += (held.empty() ? "" : ", ") + std::to_string(id);
        throw StoreError(entry + ": campaign " + std::to_string(*only) + " is not a campaign part of " + path +
                         " (its parts are campaigns " + held + ")");
      }
      ids = {*only};
    }
    for (const std::int64_t part_id : ids) {
      CampaignInfo c = store->campaign(part_id);
      const std::string where = path + " campaign " + std::to_string(c.id) + " (part " + c.part->text() + ")";
      if (const auto lock = store->coordinator_lock(c.id); lock && lock->live())
        throw StoreError(where + ": is being coordinated (host " + lock->host + ", pid " + std::to_string(lock->pid) +
                         "): merge it once its coordinator has stopped");
      if (const auto problems = store->inconsistencies(c.id); !problems.empty())
        throw StoreError(where + ": inconsistent: " + problems.front());
      parts.push_back(Part{path, store, std::move(c)});
    }
  }
  // One sweep, one N, one cafarm, each part once.
  const CampaignInfo& first = parts.front().campaign;
  auto where = [](const Part& p) { return p.path + " campaign " + std::to_string(p.campaign.id); };
  std::map<std::uint64_t, const Part*> by_index;
  for (const Part& p : parts) {
    const CampaignInfo& c = p.campaign;
    if (c.sweep_json != first.sweep_json)
      throw StoreError(where(p) + " ('" + c.name + "'): its sweep (sweep_json) differs from that of " +
                       where(parts.front()) + " ('" + first.name + "'): merge the parts of one sweep");
    if (c.part->count != first.part->count)
      throw StoreError(where(p) + ": part " + c.part->text() + " is not of the same split as " + where(parts.front()) +
                       "'s part " + first.part->text() + " (parts N)");
    if (c.cafarm_version != first.cafarm_version)
      throw StoreError(where(p) + ": made by cafarm " + c.cafarm_version + ", " + where(parts.front()) + " by " +
                       first.cafarm_version + " (cafarm_version): results of two versions are not one campaign");
    if (const auto [it, fresh] = by_index.emplace(c.part->index, &p); !fresh)
      throw StoreError("part " + c.part->text() + " is in both " + where(*it->second) + " and " + where(p) +
                       ": give the one to merge as FILE:ID");
  }

  MergeSummary summary;
  summary.name = first.name;
  summary.parts_count = first.part->count;
  in_transaction([&] {
    const std::int64_t id = insert_campaign(first.sweep, sampler, std::nullopt, std::nullopt, /*job_rows=*/false);
    summary.campaign_id = id;
    std::uint64_t duplicates = 0, rejected = 0;
    for (const auto& [index, part] : by_index) {
      sqlite3* from = part->store->db_;
      const std::int64_t part_id = part->campaign.id;
      // A leased job's lease ended with its coordinator: pending, as a restarted coordinator makes it.
      Stmt jobs(from,
                "SELECT campaign_id, job, encounter_index, condition_id, logic_id, "
                "CASE state WHEN 'leased' THEN 'pending' ELSE state END AS state, worker_id, attempts, leased_at "
                "FROM jobs WHERE campaign_id = ? ORDER BY job");
      jobs.bind(1, part_id);
      copy_rows(jobs, db_, "jobs", id);
      Stmt results(from, "SELECT * FROM results WHERE campaign_id = ? ORDER BY job");
      results.bind(1, part_id);
      copy_rows(results, db_, "results", id);
      // The workers that ran a job of the part (the workers table is the
      // file's, not a campaign's: another campaign's workers stay out). A
      // worker seen by several parts keeps its latest row (its counts are its
      // process's, not a part's).
      Stmt workers(from,
                   "SELECT * FROM workers WHERE worker_id IN (SELECT worker_id FROM results WHERE campaign_id = ?1 "
                   "UNION SELECT worker_id FROM jobs WHERE campaign_id = ?1 AND worker_id IS NOT NULL)");
      workers.bind(1, part_id);
      copy_rows(workers, db_, "workers", id,
                "ON CONFLICT (worker_id) DO UPDATE SET host = excluded.host, pid = excluded.pid, state = excluded.state, "
                "first_seen = min(first_seen, excluded.first_seen), last_seen = excluded.last_seen, "
                "jobs_done = excluded.jobs_done, jobs_failed = excluded.jobs_failed, busy_s = excluded.busy_s "
                "WHERE excluded.last_seen > workers.last_seen");
      duplicates += part->campaign.duplicates;
      rejected += part->campaign.rejected;
      summary.merged.push_back(part->campaign.part->text() + " from " + where(*part));
    }
    // The totals from the merged results (schema_v4.sql's upgrade, for this campaign).
    Stmt totals(db_,
                "UPDATE result_totals SET results = s.results, sum_elapsed_s = s.sum_elapsed_s, n = s.n, cr = s.cr, "
                "cd = s.cd, fa = s.fa, md = s.md, \"in\" = s.\"in\", la = s.la, "
                "secondary_conflicts = s.secondary_conflicts, clear_of_conflict = s.clear_of_conflict, "
                "sum_feedback_availability = s.sum_feedback_availability, sum_feedback_error = s.sum_feedback_error "
                "FROM (SELECT * FROM result_totals_from_results WHERE campaign_id = ?1) AS s "
                "WHERE result_totals.campaign_id = ?1 AND result_totals.condition_id = s.condition_id "
                "AND result_totals.logic_id = s.logic_id");
    totals.bind(1, id);
    totals.run();
    Stmt emergency(db_,
                   "UPDATE emergency_totals SET n = s.n, nmac = s.nmac "
                   "FROM (SELECT * FROM emergency_totals_from_results WHERE campaign_id = ?1) AS s "
                   "WHERE emergency_totals.campaign_id = ?1 AND emergency_totals.condition_id = s.condition_id "
                   "AND emergency_totals.logic_id = s.logic_id AND emergency_totals.emergency_id = s.emergency_id");
    emergency.bind(1, id);
    emergency.run();
    // The parts' cafarm made the results: the merged campaign says so.
    Stmt c(db_, "UPDATE campaigns SET duplicates = ?, rejected = ?, cafarm_version = ? WHERE campaign_id = ?");
    c.bind(1, duplicates).bind(2, rejected);
    if (first.cafarm_version.empty())
      c.bind_null(3);
    else
      c.bind(3, first.cafarm_version);
    c.bind(4, id);
    c.run();
    // The parts no input holds: their jobs pending.
    const std::uint64_t encounters = first.sweep.encounter_count;
    for (std::uint64_t k = 1; k <= first.part->count; ++k) {
      if (by_index.count(k) > 0) continue;
      summary.missing.push_back(k);
      const CampaignPart missing{k, first.part->count};
      insert_job_rows(id, first.sweep, missing.first_encounter(encounters), missing.end_encounter(encounters));
    }
    const Progress p = progress(id);
    summary.jobs = p.total;
    summary.recorded = p.done + p.failed;
    // Each part passed inconsistencies() and its rows are copied as they are:
    // what is left to check is that they add up (the full check would read
    // every result once more: 9 s at 10^6 results).
    Stmt results(db_, "SELECT count(*) FROM results WHERE campaign_id = ?");
    results.bind(1, id);
    results.step();
    if (p.done + p.failed + p.pending + p.leased != first.job_count || p.leased != 0 ||
        static_cast<std::uint64_t>(results.i64(0)) != summary.recorded)
      throw StoreError(path_ + ": the merged campaign would be inconsistent (" + std::to_string(results.i64(0)) +
                       " results for " + std::to_string(summary.recorded) + " recorded jobs, " +
                       std::to_string(p.done + p.failed + p.pending + p.leased) + " job rows for " +
                       std::to_string(first.job_count) + " jobs); nothing was written");
    if (summary.recorded == summary.jobs) mark_finished(id);
  });
  return summary;
}

}  // namespace cafarm::store
