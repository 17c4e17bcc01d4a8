#pragma once
// The campaign store: one SQLite file (WAL mode) holding campaigns, their
// encounter database, conditions, logics, job table, results and the workers
// seen (schema_v1.sql .. schema_v9.sql, docs/schema.md), and per-(condition,
// logic) totals of the results, kept by write() and retry_failed(), which the
// metric views read instead of the results (schema_v4.sql). The coordinator
// is its only writer; `status`, `query`, `digest` and `report` open it read-only.
//
// Opening checks the schema version (PRAGMA user_version), the application id
// and the file's integrity (PRAGMA quick_check) before anything is written, so
// a database of another version or a corrupt file is refused unchanged.
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"
#include "sweep/sweep.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace cafarm::store {

inline constexpr int kSchemaVersion = 9;
inline constexpr int kApplicationId = 0x43414652;  // "CAFR"
// The page size of a new store [bytes] (an existing one keeps its own).
inline constexpr int kPageSizeBytes = 16384;

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// create_campaign with refuse_unfinished found an unfinished campaign of the
// same sweep (and part): `campaign` is its id, for the `resume` hint.
class UnfinishedCampaignError : public StoreError {
 public:
  UnfinishedCampaignError(const std::string& what, std::int64_t campaign) : StoreError(what), campaign(campaign) {}
  std::int64_t campaign;
};

// The sampled variables of one encounter (thesis §3.2.2), for the encounters table.
struct EncounterRow {
  std::uint64_t index = 0;
  int encounter_class = 0;
  int vmd_bin = 0;
  double hmd_m = 0, vmd_m = 0, approach_angle_rad = 0, altitude_m = 0, tca_s = 0;
  std::string variables_json;  // every sampled variable
};
// Returns the variables of encounter `index` of a campaign seed, or nothing
// (then the row keeps only its index).
using EncounterSampler = std::function<std::optional<EncounterRow>(std::uint64_t seed, std::uint64_t index)>;

// `outside`: a job of another part of the campaign (CampaignPart), which this store has no row for.
enum class JobState : std::uint8_t { pending = 0, leased = 1, done = 2, failed = 3, outside = 4 };

struct CampaignInfo {
  std::int64_t id = 0;
  std::string name;
  std::string token;
  std::string sweep_json;
  Sweep sweep;
  std::uint64_t job_count = 0;  // the whole sweep's, also for a part
  // The part of the sweep this campaign holds (schema_v7.sql); empty: all of it.
  std::optional<CampaignPart> part;
  bool finished = false;
  std::uint64_t duplicates = 0;
  std::uint64_t rejected = 0;
  std::string created_at;
  std::optional<int> local_workers;  // `cafarm run`'s local worker processes; empty: a standalone coordinator
  std::string cafarm_version;        // the cafarm that created it ("<version> (git <commit>)"); empty before schema 3
  // The jobs this campaign runs and has rows for: job_count, or its part's share.
  std::uint64_t jobs_held() const { return part ? part->job_count(sweep) : job_count; }
  bool holds_job(std::uint64_t job) const {
    return job < job_count && (!part || part->holds_encounter(sweep.numbering().encounter(job), sweep.encounter_count));
  }
};

// What Store::merge_parts made.
struct MergeSummary {
  std::int64_t campaign_id = 0;
  std::string name;
  std::uint64_t parts_count = 0;       // N of the parts' K/N
  std::vector<std::string> merged;     // "K/N from FILE (campaign ID)", in part order
  std::vector<std::uint64_t> missing;  // the part numbers no input held: their jobs are pending
  std::uint64_t jobs = 0, recorded = 0;
};

// One result as the coordinator records it.
struct StoredResult {
  std::uint64_t job = 0;
  std::string worker_id;
  double elapsed_s = 0.0;
  bool ok = false;
  JobResult result;   // when ok (its canonical text is canonical_result(result))
  std::string error;  // when !ok
};

struct Assignment {
  std::uint64_t job = 0;
  std::string worker_id;
};

struct WorkerRow {
  std::string worker_id, host;
  std::int64_t pid = 0;
  std::string state;  // idle, busy, stopping, left, lost
  std::uint64_t jobs_done = 0, jobs_failed = 0;
  double busy_s = 0.0;
  double last_seen = 0.0;  // unix time the coordinator last heard of it [s] (read back; the writer sets it)
};

// A coordinator lock whose holder has been silent this long may be taken over [s].
inline constexpr double kCoordinatorLockStaleS = 30.0;

// This machine's host name, as locks and worker ids record it.
std::string local_host_name();

// The holder of a campaign's coordinator lock (coordinator_locks).
struct CoordinatorLock {
  std::string host;
  std::int64_t pid = 0;
  double heartbeat_age_s = 0.0;  // seconds since its last heartbeat
  // Still coordinating: heard within kCoordinatorLockStaleS, and not a
  // process of this host that is gone (killed, crashed).
  bool live() const;
};

// Everything the coordinator writes in one transaction.
struct WriteBatch {
  std::vector<Assignment> assignments;  // jobs handed out (state leased, attempts + 1)
  std::vector<std::uint64_t> requeued;  // leased jobs taken back (state pending)
  std::vector<StoredResult> results;
  std::vector<WorkerRow> workers;
  std::uint64_t duplicates = 0;  // found by the caller before the insert
  std::uint64_t rejected = 0;
  bool empty() const {
    return assignments.empty() && requeued.empty() && results.empty() && workers.empty() && duplicates == 0 &&
           rejected == 0;
  }
};

struct Progress {
  std::uint64_t total = 0, done = 0, failed = 0, leased = 0, pending = 0;
  std::uint64_t duplicates = 0, rejected = 0;
  double mean_elapsed_s = 0.0;  // mean run_job time over stored results
};

struct FailedJob {
  std::uint64_t job = 0;
  std::string worker_id;
  std::string error;
  std::string spec_json;
};

class BackgroundCheckpoints;

// A `cafarm merge` input: "FILE" (every campaign part in it) or "FILE:ID"
// (only campaign ID); a file named exactly as given wins. Throws StoreError
// naming the entry when neither exists.
std::pair<std::string, std::optional<std::int64_t>> parse_part_store(const std::string& entry);

class Store {
 public:
  enum class Mode {
    read_only,   // SQLITE_OPEN_READONLY; the file must exist
    read_write,  // the file must exist and be a cafarm store of this version
    create,      // as read_write, but a missing or empty file is created with the schema
  };
  Store(const std::string& path, Mode mode);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return path_; }
  // True when opening upgraded a store of an older version to this one.
  bool migrated() const { return migrated_; }

  // Expands a (validated) sweep into a new campaign: campaigns, encounters,
  // conditions, logics and jobs, in one transaction. Returns the campaign id.
  // `local_workers`: the local worker processes `cafarm run` starts beside its
  // coordinator (empty for a standalone coordinator), for `resume`.
  // `part`: only that part of the sweep's encounters (and their jobs) get rows.
  // `refuse_unfinished`: throw UnfinishedCampaignError instead when the store
  // holds an unfinished campaign of the same sweep and part, looked for
  // inside the write transaction that creates, so of several processes
  // creating one sweep's campaign at once exactly one does (issue 26, item 6).
  std::int64_t create_campaign(const Sweep& sweep, const EncounterSampler& sampler,
                               std::optional<int> local_workers = std::nullopt,
                               std::optional<CampaignPart> part = std::nullopt, bool refuse_unfinished = false);
  // `cafarm merge`: one new whole campaign in this store from the part
  // campaigns (CampaignPart) in the stores `part_paths`, opened read-only
  // and left unchanged. An entry is a file (every campaign part in it) or
  // "FILE:ID" (only its campaign ID: a file that holds a part twice, say a
  // part run again into the same file). Every part campaign found must be of one sweep
  // (sweep_json, count N, the cafarm that made it), each part number at most
  // once, consistent (inconsistencies()) and not being coordinated (a live
  // lock). The merged campaign has every part's jobs as they are recorded
  // (a leased one pending), results and worker rows, the jobs of the parts
  // no input holds pending (finished with `cafarm resume`), the duplicates
  // and rejections summed and totals summed from the results; its row counts
  // are checked before the one transaction commits (the parts' rows passed
  // inconsistencies() and are copied as they are).
  // Throws StoreError naming the file, the campaign and the field; this store
  // is then unchanged.
  MergeSummary merge_parts(const std::vector<std::string>& part_paths, const EncounterSampler& sampler);
  // One live coordinator per campaign (table coordinator_locks). acquire
  // takes the lock for (host, pid) and returns its token, unless another
  // holder is still live (CoordinatorLock::live); then StoreError names it. heartbeat
  // refreshes it and throws StoreError when another coordinator has taken it
  // over; release drops it (only the holder's).
  std::string acquire_coordinator(std::int64_t id, const std::string& host, std::int64_t pid);
  void heartbeat_coordinator(std::int64_t id, const std::string& token);
  std::optional<CoordinatorLock> coordinator_lock(std::int64_t id) const;
  void release_coordinator(std::int64_t id, const std::string& token) noexcept;
  // The latest unfinished campaign of exactly this sweep, if any (run refuses to start a second one).
  std::optional<std::int64_t> unfinished_campaign_of(const Sweep& sweep,
                                                    std::optional<CampaignPart> part = std::nullopt) const;
  std::optional<std::int64_t> latest_campaign() const;
  std::uint64_t campaign_count() const;
  std::optional<std::int64_t> latest_unfinished_campaign() const;
  CampaignInfo campaign(std::int64_t id) const;  // throws StoreError if absent
  // State of every job of the campaign (index = job number; `outside` for the jobs of other parts).
  std::vector<JobState> job_states(std::int64_t id) const;
  // Sets every leased job back to pending (a restarted coordinator knows no lease).
  void reset_leases(std::int64_t id);
  // `resume --retry-failed`: the failed jobs' error results are removed (and
  // taken out of the totals) and the jobs are pending again (the campaign
  // unfinished); returns how many.
  std::uint64_t retry_failed(std::int64_t id);
  // Writes one batch in one transaction. A result of a job that has one is
  // ignored (ON CONFLICT DO NOTHING; any other refused value throws), each new
  // one is added to its group's totals (result_totals, emergency_totals);
  // returns the number that were already present (also added to the duplicates).
  std::uint64_t write(std::int64_t id, const WriteBatch& batch);
  void mark_finished(std::int64_t id);
  // Why the campaign is not finished by its rows, whatever its counters say
  // (issue 26): jobs neither done nor failed, done or failed jobs without their
  // result row, failed jobs without a reason. Empty when every job is answered.
  std::vector<std::string> completion_problems(std::int64_t id) const;

  Progress progress(std::int64_t id) const;
  std::vector<WorkerRow> workers() const;
  // This campaign's stored results per worker id: (successes, failures). What
  // `status` counts: a worker's own counters (WorkerRow) lag its last status
  // message, which a worker stopped by SIGINT may never send.
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> results_by_worker(std::int64_t id) const;
  std::vector<FailedJob> failed_jobs(std::int64_t id, std::size_t limit) const;
  // SHA-256 (evaluation/digest.hpp) over the campaign's labels (digest_labels)
  // and "<job>\t<canonical>\n" (failed jobs: "error: <message>") in job order,
  // the canonical text made from each row's typed columns (schema_v8.sql).
  std::string digest(std::int64_t id) const;
  // The campaign's seed, encounter count and step and its conditions' and
  // logics' rows as the digest covers them (= Sweep::digest_labels() of the
  // sweep that made them).
  DigestLabels digest_labels(std::int64_t id) const;
  // What is missing or wrong in a campaign's rows (a store edited or damaged
  // outside cafarm): job rows against the campaign, recorded jobs without a
  // result, results against their job's state, outcomes that disagree with
  // their flags (Table 4.1), values out of their range, totals that disagree
  // with the results. Empty when consistent.
  std::vector<std::string> inconsistencies(std::int64_t id) const;
  // The stored result of one job (worker, elapsed, the result from its typed
  // columns or the error), or nothing when not stored yet.
  std::optional<StoredResult> stored_result(std::int64_t id, std::uint64_t job) const;
  // Rows of the view `metrics` for the campaign, in sweep order.
  std::vector<nlohmann::json> metrics(std::int64_t id) const;

  // Runs one read-only statement and writes CSV (header line first) to out.
  // Refuses statements that would write (sqlite3_stmt_readonly) and more than one statement.
  // With options.campaign, every table and view with a campaign_id column but
  // `campaigns` (the list to choose from) is, for the statement, only that
  // campaign's rows (a TEMP view of the same name shadows it: `cafarm
  // query`'s default, so campaigns are never mixed).
  struct QueryOptions {
    std::optional<std::int64_t> campaign;  // empty: every campaign's rows
    int significant_digits = 17;            // of a REAL value; 17 gives back the double exactly
  };
  void query_csv(const std::string& sql, std::ostream& out) const { query_csv(sql, out, QueryOptions{}); }
  void query_csv(const std::string& sql, std::ostream& out, const QueryOptions& options) const;

 private:
  void exec(const char* sql) const;
  // Runs `body` in one write transaction (BEGIN IMMEDIATE .. COMMIT); an
  // exception rolls it back and propagates.
  void in_transaction(const std::function<void()>& body);
  // create_campaign's rows, inside the caller's transaction; without
  // `job_rows` the jobs are left to the caller (merge_parts).
  std::int64_t insert_campaign(const Sweep& sweep, const EncounterSampler& sampler, std::optional<int> local_workers,
                               std::optional<CampaignPart> part, bool job_rows = true);
  // Pending job rows for the encounters [first, end) of every group.
  void insert_job_rows(std::int64_t id, const Sweep& sweep, std::uint64_t first, std::uint64_t end);
  // Returns the schema version (after the checks that need no write).
  int check_header() const;
  void init_schema();
  std::int64_t table_count() const;  // entries of sqlite_master
  void set_wal_mode();
  // Runs the upgrades an older store lacks (schema_v2.sql .. schema_v9.sql), in one transaction.
  void migrate_older();
  // Runs `sql`, an edit of sqlite_master under writable_schema, then bumps
  // schema_version so every connection reloads the tables' text.
  void edit_table_text(const char* sql);
  // schema_v6.sql: the CHECK constraints without IN lists, checked.
  void rewrite_checks();
  void drop_result_text();
  // Fills logics.kind/parameters_json and conditions.parameters_json of the
  // campaigns made before schema version 5, from their stored sweeps.
  void fill_resolved_parameters();
  std::string path_;
  Mode mode_;
  sqlite3* db_ = nullptr;
  bool migrated_ = false;
  friend class BackgroundCheckpoints;  // hooks into this connection's commits
};

// A store's checkpoints on a thread and a connection of their own (issue 14,
// item 3). SQLite's automatic checkpoint copies the WAL into the database
// inside the commit that grows it past 1000 pages, so the committing thread
// waits for the copy (on disk, a third of the coordinator's time per result).
// While this object lives, each commit of `store` only wakes a thread that
// makes a PASSIVE checkpoint (it never blocks a writer or a reader) while the
// writer goes on. A commit that leaves the WAL longer than `max_wal_bytes`
// waits for that checkpoint, so the next transaction starts the WAL afresh:
// the WAL stays bounded however fast results come. The destructor makes a
// last checkpoint and gives the store its automatic checkpoints back. A
// failed checkpoint leaves every committed transaction in the WAL; error()
// says what failed.
class BackgroundCheckpoints {
 public:
  explicit BackgroundCheckpoints(Store& store, std::int64_t max_wal_bytes = 16 * 1024 * 1024);
  ~BackgroundCheckpoints();
  BackgroundCheckpoints(const BackgroundCheckpoints&) = delete;
  BackgroundCheckpoints& operator=(const BackgroundCheckpoints&) = delete;
  // Empty while every checkpoint succeeded, else the first failure.
  std::string error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cafarm::store
