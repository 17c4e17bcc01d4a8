#include "coordinator.hpp"
#include "core/printable.hpp"
#include "sweep/job_cost.hpp"
#include "leases.hpp"
#include "store_writer.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/build_info.hpp"
#include "core/duration_text.hpp"
#include "core/validation.hpp"
#include "evaluation/digest.hpp"
#include "samples.hpp"

namespace cafarm::farm {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct WorkerInfo {
  bus::WorkerStatus status;
  bool alive = false;
  // Leases that expired on it: no new work while there are any, until it answers one of its leases.
  std::set<std::uint64_t> expired_leases;
  std::map<std::uint64_t, std::set<std::uint64_t>> batches;  // lease id of an outstanding batch -> jobs not yet answered
  // Outstanding jobs in all its batches.
  std::size_t held() const {
    std::size_t n = 0;
    for (const auto& [id, jobs] : batches) n += jobs.size();
    return n;
  }
};

const char* state_text(bus::WorkerState s) {
  switch (s) {
    case bus::WorkerState::idle: return "idle";
    case bus::WorkerState::busy: return "busy";
    case bus::WorkerState::stopping: return "stopping";
  }
  return "idle";
}

// The longest error text of a failed job the store keeps [characters].
constexpr std::size_t kMaxErrorText = 4096;

// An error text is a message, not a payload: the store keeps its first kMaxErrorText characters.
std::string bounded_error(const std::string& error) {
  return error.size() <= kMaxErrorText ? error
                                       : error.substr(0, kMaxErrorText) + "... (" + std::to_string(error.size()) + " bytes)";
}

class Coordinator {
 public:
  Coordinator(store::Store& store, std::int64_t id, const CoordinatorOptions& options)
      : store_(store),
        id_(id),
        options_(options),
        out_(options.out ? *options.out : std::cerr),
        campaign_(store_.campaign(id)),
        cost_(campaign_.sweep),
        group_specs_(campaign_.sweep.conditions.size() * campaign_.sweep.logics.size()) {
    const std::vector<store::JobState> states = store_.job_states(id);
    states_.resize(states.size());
    for (std::size_t j = 0; j < states.size(); ++j) {
      if (states[j] == store::JobState::outside) {  // another part's (CampaignPart): never handed out here
        states_[j] = kOutside;
        continue;
      }
      ++total_;
      const bool finished = states[j] == store::JobState::done || states[j] == store::JobState::failed;
      states_[j] = finished ? kDone : kPending;
      if (finished) ++done_;
      if (!finished) cost_.add_remaining(j);
      if (states[j] == store::JobState::failed) ++failed_;
    }
    done_at_start_ = done_;
    // The first pending job of every (condition, logic) goes out first, so each
    // group's cost is known to the ETA (JobCostModel) from the start: an
    // expensive logic late in the sweep is otherwise unseen until it begins
    // (issue 27: an ETA of 10.7 s at 5 s for a run that took 26.4 s).
    const std::uint64_t encounters = campaign_.sweep.encounter_count;
    for (std::uint64_t first = 0; first < states_.size(); first += encounters)
      for (std::uint64_t j = first; j < first + encounters && j < states_.size(); ++j)
        if (states_[j] == kPending) {
          retry_.push_back(j);
          break;
        }
    // One live coordinator per campaign: a second one refuses, naming the first.
    lock_token_ = store_.acquire_coordinator(id, store::local_host_name(), static_cast<std::int64_t>(getpid()));
    // Leases of an earlier coordinator are unknown here: those jobs are pending again.
    store_.reset_leases(id);
    style_ = options.progress;
    if (style_ == ProgressStyle::automatic) {
      const bool to_stderr = options.out == nullptr || options.out == &std::cerr;
      style_ = to_stderr && isatty(STDERR_FILENO) ? ProgressStyle::tty : ProgressStyle::log;
    }
  }

  ~Coordinator() {
    writer_.finish();  // the store is this thread's again
    store_.release_coordinator(id_, lock_token_);
  }
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  CampaignSummary run() {
    const auto start = Clock::now();
    start_ = start;
    log("campaign " + std::to_string(id_) + " '" + campaign_.name + "': " +
        (campaign_.part ? "part " + campaign_.part->text() + ", " + std::to_string(total_) + " of " +
                              std::to_string(campaign_.job_count) + " jobs"
                        : std::to_string(total_) + " jobs") +
        ", " + std::to_string(done_) + " already recorded");
    if (done_ > 0 && !campaign_.cafarm_version.empty() && campaign_.cafarm_version != cafarm_build())
      log("warning: campaign " + std::to_string(id_) + " was made by cafarm " + campaign_.cafarm_version +
          " and this coordinator is cafarm " + cafarm_build() + ": the results recorded from now on come from " +
          "another build than the " + std::to_string(done_) + " already recorded, so its digest will be neither " +
          "build's alone (resume it with the cafarm that made it to keep one build)");
    auto last_flush = Clock::now();
    auto last_lease_check = Clock::now();
    auto last_heartbeat = Clock::now();
    auto last_progress = Clock::now() - std::chrono::hours(1);
    while (done_ < total_) {
      if (options_.stop != nullptr && options_.stop->load()) break;
      // Up to 50 ms, and no later than the end of the settle wait: the first
      // jobs go out the moment it ends (the whole 50 ms wait that could run
      // past it was 38 ms of a 0.68 s campaign of cheap jobs; issue 14 item 1).
      const double to_settle = options_.settle_s - since(start);
      endpoint_.wait(to_settle > 0.0 ? std::min(0.05, to_settle) : 0.05);
      // Results before statuses: a worker that flushed its results and then
      // left (SIGTERM) had them in our reader before its departure, so they
      // count under its lease before the departure takes the lease back.
      handle_results();
      handle_status();
      if (since(start) >= options_.settle_s) assign();
      if (since(last_lease_check) >= 0.5) {
        check_leases();
        record_unrunnable_failures();
        record_jobs_nobody_may_run();
        last_lease_check = Clock::now();
      }
      if (since(last_heartbeat) >= kLockHeartbeatS) {
        writer_.drain();  // one user of the store at a time
        store_.heartbeat_coordinator(id_, lock_token_);  // throws if another coordinator took the campaign over
        last_heartbeat = Clock::now();
      }
      if (pending_write_.results.size() >= options_.flush_results || since(last_flush) >= options_.flush_interval_s) {
        flush();
        last_flush = Clock::now();
      }
      if (!hinted_ && since(start) > 10.0 && alive_workers() == 0) {
        hinted_ = true;
        log("no worker on the domain yet: start `cafarm worker` with the same CYCLONEDDS_URI and --domain");
      }
      const double progress_period = style_ == ProgressStyle::tty ? 0.25 : options_.log_interval_s;
      if (style_ != ProgressStyle::none && since(last_progress) >= progress_period) {
        print_progress(false);
        last_progress = Clock::now();
      }
    }
    flush();
    writer_.drain();
    // The counters are this process's view; the store's own rows decide (issue 26,
    // item 2: results lost in the store while every job was counted done).
    std::vector<std::string> store_problems;
    if (done_ >= total_) {
      store_problems = store_.completion_problems(id_);
      if (!store_problems.empty())
        log("campaign " + std::to_string(id_) + " not marked finished: every job is counted, but its store has " +
            joined_messages(store_problems));
    }
    const bool complete = done_ >= total_ && store_problems.empty();
    if (complete) store_.mark_finished(id_);
    if (style_ != ProgressStyle::none) print_progress(true);
    const store::CampaignInfo info = store_.campaign(id_);
    CampaignSummary s;
    s.campaign_id = id_;
    s.jobs = total_;
    s.done = done_;
    s.failed = failed_;
    s.duplicates = info.duplicates;
    s.rejected = info.rejected;
    s.status_refused = status_refused_;
    s.store_problems = std::move(store_problems);
    s.reissued = reissued_;
    s.wall_s = since(start);
    s.job_busy_s = cost_.observed_busy_s();
    if (last_result_at_.size() >= 2) {
      auto first_done = Clock::time_point::max();
      for (const auto& [worker, at] : last_result_at_) first_done = std::min(first_done, at);
      s.tail_s = std::chrono::duration<double>(Clock::now() - first_done).count();
    }
    s.complete = complete;
    return s;
  }

 private:
  // kOutside: a job of another part of the campaign (store::JobState::outside).
  static constexpr std::uint8_t kPending = 0, kLeased = 1, kDone = 2, kOutside = 3;
  // The campaign lock (store::Store::acquire_coordinator): refreshed every
  // 2 s, taken over by another coordinator only after
  // store::kCoordinatorLockStaleS of silence (a stalled coordinator, SIGSTOP
  // or swapping, keeps its campaign that long) or at once when its process is
  // gone on this host.
  static constexpr double kLockHeartbeatS = 2.0;
  std::string lock_token_;

  void log(const std::string& line) {
    if (style_ == ProgressStyle::none) return;
    if (style_ == ProgressStyle::tty) out_ << "\r\033[K";
    out_ << "cafarm: " << printable(line) << std::endl;  // names and errors from the bus, escaped
  }

  void handle_status() {
    for (const bus::StatusEvent& e : endpoint_.take_status()) {
      const std::string& id = e.status.worker_id;
      // With DDS Security a worker identity speaks only for its own ids (issue 13: one
      // identity of the campaign's CA answered for another).
      if (!bus::speaks_for(e.identity, id)) {
        if (++impostors_logged_ <= 20)
          log("ignored worker " + id + " announced by the DDS Security identity " + e.identity +
              ": an identity speaks only for its own workers (" + e.identity + ".*)");
        continue;
      }
      if (e.kind == bus::StatusEvent::Kind::update) {
        if (e.status.protocol != bus::kProtocolVersion) {
          if (ignored_.insert(id).second)
            log("worker " + id + " speaks protocol " + std::to_string(e.status.protocol) + ", expected " +
                std::to_string(bus::kProtocolVersion) + ": ignored");
          continue;
        }
        if (e.status.build != cafarm_build()) {
          // A result is a function of its spec and of the code that ran it:
          // another build's would not be this campaign's (nor its digest).
          if (ignored_.insert(id).second)
            log("worker " + id + " runs cafarm " + e.status.build + ", this coordinator cafarm " + cafarm_build() +
                ": ignored (a campaign's results come from one build; start workers of this build)");
          continue;
        }
        // Every number checked before it touches a decision or the store (issue 26, item 1:
        // a NaN busy_s stopped the coordinator on the workers table's NOT NULL).
        if (const std::vector<std::string> problems = bus::status_problems(e.status); !problems.empty()) {
          if (++status_refused_ <= 20)
            log("refused a status sample of worker " + id + ": " + joined_messages(problems));
          continue;
        }
        WorkerInfo& w = workers_[id];
        if (w.alive && (w.status.pid != e.status.pid || w.status.host != e.status.host)) {
          // Same id, another process (a restarted service): the old one's jobs are lost with it.
          // An id whose process changes again within the flap interval is an impostor or a
          // crash loop: ignored until it settles (issue 13: 1,316 re-issues from alternating pids).
          auto last = last_restart_.find(id);
          if (last != last_restart_.end() && since(last->second) < options_.restart_flap_s) {
            if (flap_logged_.insert(id).second)
              log("worker " + id + " changes its process again within " + std::to_string(options_.restart_flap_s) +
                  " s: ignored until it settles");
            continue;
          }
          last_restart_[id] = Clock::now();
          log("worker " + id + " restarted (pid " + std::to_string(w.status.pid) + " -> " + std::to_string(e.status.pid) +
              "): re-issuing its jobs");
          take_back(w, true);
        } else if (!w.alive) {
          log("worker " + id + " joined (" + e.status.host + ", pid " + std::to_string(e.status.pid) + ")");
          // Across hosts the bus leaves the machine: say so loudly once when it is unsecured.
          if (!options_.bus.security.enabled() && !warned_unsecured_hosts_ && e.status.host != bus::this_host_name()) {
            warned_unsecured_hosts_ = true;
            log("WARNING: worker " + id + " of host " + e.status.host +
                " joined a farm without DDS Security: anyone on this network can read every job and forge results. "
                "Run every process with --security DIR (deploy/security/make-certs.sh, docs/deploy.md section 5), "
                "or --security none only on a trusted lab network");
          }
        }
        w.alive = true;
        w.status = e.status;
        worker_rows_[id] = row(w.status, state_text(w.status.state));
      } else {
        auto it = workers_.find(id);
        if (it == workers_.end() || !it->second.alive) continue;
        const bool lost = e.kind == bus::StatusEvent::Kind::lost;
        const std::size_t taken_back = take_back(it->second, lost);
        it->second.alive = false;
        endpoint_.forget_worker(id);
        worker_rows_[id] = row(it->second.status, lost ? "lost" : "left");
        log("worker " + id + (lost ? " lost (no liveliness)" : " left") +
            (taken_back ? ": re-issuing " + std::to_string(taken_back) + " jobs" : ""));
      }
    }
  }

  // Re-issues every job outstanding at a worker; returns how many. `lost`:
  // the worker died or vanished holding them (not a clean exit), which counts
  // against each job (lost_holder).
  std::size_t take_back(WorkerInfo& w, bool lost) {
    std::size_t n = 0;
    const bool alone = w.held() == 1;  // then it is the job that was running
    for (auto& [batch, jobs] : w.batches) {
      for (std::uint64_t job : jobs) {
        if (lost) lost_holder(job, w.status.worker_id, alone);
        requeue(job);
        ++n;
      }
    }
    w.batches.clear();
    return n;
  }

  // A worker lost while running a job (a crash, say a plug-in's segfault, or
  // a cut link) is an attempt of that job like a failure (max_attempts): the
  // job is re-issued and recorded as failed with the reason after
  // max_attempts (a job that kills its workers must not be handed to every
  // worker in turn; issue 13). Unlike a failure it does not bar that worker
  // id from the job: a restarted service comes back under the same id, and a
  // lost link is no verdict on the host. Only a job its worker held alone is
  // known to be the one that was running: the jobs of a worker lost holding
  // several are from then on handed out one at a time, each to a worker
  // holding nothing else (isolated_), and counted then.
  void lost_holder(std::uint64_t job, const std::string& worker, bool alone) {
    if (job >= states_.size() || states_[job] != kLeased) return;
    if (!alone) {
      isolated_.insert(job);
      return;
    }
    const std::uint32_t lost = ++lost_holders_[job];
    const std::size_t failed_on = failed_on_.count(job) ? failed_on_[job].size() : 0;
    const std::size_t attempts = lost + failed_on;
    store::StoredResult stored;
    stored.job = job;
    stored.worker_id = worker;
    stored.ok = false;
    stored.error = "the worker running it was lost " + std::to_string(lost) +
                   " times (a crash or a cut link each time)";
    if (failed_on > 0) stored.error += ", and it failed on " + std::to_string(failed_on) + " other worker(s)";
    if (attempts < options_.max_attempts) {
      // Re-issued (take_back requeues it); recorded with this reason if no
      // worker that may run it turns up within kRejoinGraceS (record_unrunnable_failures).
      last_failure_[job] = std::move(stored);
      return;
    }
    leases_.release(job);
    last_failure_.erase(job);
    stored.error += ": recorded as failed after " + std::to_string(attempts) + " attempts";
    if (failed_logged_ < 20) {
      ++failed_logged_;
      log("job " + std::to_string(job) + ": " + stored.error);
    }
    record_failed(std::move(stored));
  }

  // The observed cost of the next job to hand out (its own group's,
  // JobCostModel::observed_s): the first waiting re-issue, else the cursor's.
  std::optional<double> next_job_cost_s() const {
    for (std::uint64_t job : retry_)
      if (states_[job] == kPending) return cost_.observed_s(cost_.group_of(job));
    // A bounded look past the cursor (recorded jobs of a resumed campaign may lie ahead).
    for (std::uint64_t job = cursor_; job < states_.size() && job < cursor_ + 1024; ++job)
      if (states_[job] == kPending) return cost_.observed_s(cost_.group_of(job));
    return cursor_ < states_.size() ? cost_.observed_s(cost_.group_of(cursor_)) : std::nullopt;
  }

  bool holds_isolated(const WorkerInfo& w) const {
    for (const auto& [id, jobs] : w.batches)
      for (std::uint64_t job : jobs)
        if (isolated_.count(job) > 0) return true;
    return false;
  }

  // How long a job may be out before it is re-issued: a multiple of its
  // (condition, logic)'s observed cost, at least min_lease_s, at most lease_s;
  // lease_s while no job has been measured (JobCostModel). check_leases adds
  // the expected cost of everything its worker holds (the job may wait behind it).
  double lease_for(std::uint64_t job) const {
    const std::optional<double> cost = cost_.expected_s(cost_.group_of(job));
    if (!cost) return options_.lease_s;
    // The --lease maximum wins over the floor (a user asking for 2 s gets 2 s).
    return std::min(options_.lease_s, std::max(options_.lease_cost_factor * *cost, options_.min_lease_s));
  }

  // The longest a job of `group` may run on a worker (JobBatch::job_time_limit_s):
  // --job-timeout when given, else job_timeout_cost_factor x the group's observed
  // mean cost, at least min_job_timeout_s; unmeasured_job_timeout_s before the group's
  // first result. A worker whose job passes it answers "timed out" and stops itself.
  double job_time_limit_s(std::uint64_t group) const {
    double limit = options_.job_timeout_s;
    if (limit <= 0.0) {
      const std::optional<double> cost = cost_.observed_s(group);
      limit = cost ? std::max(options_.min_job_timeout_s, options_.job_timeout_cost_factor * *cost)
                   : options_.unmeasured_job_timeout_s;
    }
    return std::clamp(limit, bus::kMinJobTimeLimitS, bus::kMaxJobTimeLimitS);
  }

  static store::WorkerRow row(const bus::WorkerStatus& s, const char* state) {
    store::WorkerRow r;
    r.worker_id = s.worker_id;
    r.host = s.host;
    r.pid = s.pid;
    r.state = state;
    r.jobs_done = s.jobs_done;
    r.jobs_failed = s.jobs_failed;
    r.busy_s = s.busy_s;
    return r;
  }

  // Takes a leased job out of its worker's outstanding batches (the lease itself stays).
  void unbatch(std::uint64_t job, const Lease& lease) {
    auto w = workers_.find(lease.worker_id);
    if (w == workers_.end()) return;
    auto b = w->second.batches.find(lease.lease_id);
    if (b == w->second.batches.end()) return;
    b->second.erase(job);
    if (b->second.empty()) w->second.batches.erase(b);
  }

  // Records a job as failed without a result from a worker (lost holders, no
  // worker left to retry it): its error is the stored result.
  void record_failed(store::StoredResult stored) {
    cost_.forget(stored.job);
    states_[stored.job] = kDone;
    ++done_;
    ++failed_;
    pending_write_.results.push_back(std::move(stored));
  }

  // A leased job goes back to the queue (worker gone, lease expired, batch cut short).
  void requeue(std::uint64_t job) {
    if (job >= states_.size() || states_[job] != kLeased) return;
    states_[job] = kPending;
    leases_.release(job);
    retry_.push_back(job);
    pending_write_.requeued.push_back(job);
    ++reissued_;
  }

  void reject(const std::string& worker, const std::string& why) {
    ++pending_write_.rejected;
    if (++rejected_logged_ <= 20) log("rejected a result from " + worker + ": " + why);
  }

  // A result of the lease holder that had to be refused (wrong spec,
  // unreadable, not canonical, impossible): the job goes back at once, so a
  // refused answer never keeps a job out until its lease expires.
  void reject_from_holder(const std::string& worker, std::uint64_t job, const std::string& why) {
    reject(worker, why);
    unbatch(job, *leases_.find(job));
    requeue(job);
  }

  // The JobSpec JSON of a (condition, logic) group, encounter_index 0, as
  // job batches carry it (farm.idl JobBatch.specs); made once per group.
  const std::string& group_spec(std::uint64_t group) {
    std::string& text = group_specs_.at(group);
    if (text.empty()) {
      JobSpec spec = campaign_.sweep.job(campaign_.sweep.numbering().job(group, 0));
      spec.encounter_index = 0;
      text = nlohmann::json(spec).dump();
    }
    return text;
  }

  void handle_results() {
    for (bus::ResultBatch& batch : endpoint_.take_results()) {
      if (!bus::speaks_for(batch.identity, batch.worker_id)) {
        // Read from another identity's partition: whatever its lease id, not this worker's answer.
        pending_write_.rejected += batch.results.size();
        if (++rejected_logged_ <= 20)
          log("rejected " + std::to_string(batch.results.size()) + " results under worker id " + batch.worker_id +
              " from the DDS Security identity " + batch.identity + ": an identity speaks only for its own workers (" +
              batch.identity + ".*)");
        continue;
      }
      if (batch.campaign != campaign_.token) {
        // Results of another campaign (an old coordinator's store, another user): not ours.
        pending_write_.rejected += batch.results.size();
        if (++foreign_logged_ <= 5)
          log("ignored " + std::to_string(batch.results.size()) + " results of another campaign from " +
              batch.worker_id);
        continue;
      }
      auto wit = workers_.find(batch.worker_id);
      // Only an answer to one of its own leases is the worker heard from: a
      // batch under its id with another lease id is a stranger's.
      const bool own_lease = wit != workers_.end() && wit->second.batches.count(batch.lease_id) > 0;
      if (wit != workers_.end() && (own_lease || wit->second.expired_leases.count(batch.lease_id) > 0))
        wit->second.expired_leases.clear();
      // The group each echoed spec was found equal to (compared once per batch, not per job).
      std::vector<std::optional<std::uint64_t>> spec_group(batch.specs_run.size());
      for (bus::Result& r : batch.results) accept(batch.worker_id, batch.lease_id, batch.specs_run, spec_group, r);
      if (own_lease && !batch.results.empty()) last_result_at_[batch.worker_id] = Clock::now();
      // Jobs of this batch that came back unanswered (worker stopping): re-issue now.
      if (wit != workers_.end()) {
        auto bit = wit->second.batches.find(batch.lease_id);
        if (bit != wit->second.batches.end()) {
          for (std::uint64_t job : bit->second) requeue(job);
          wit->second.batches.erase(bit);
        }
      }
    }
  }

  void accept(const std::string& worker, std::uint64_t lease_id, const std::vector<std::string>& specs_run,
              std::vector<std::optional<std::uint64_t>>& spec_group, bus::Result& r) {
    const std::uint64_t job = r.job_number;
    if (job >= states_.size() || states_[job] == kOutside)
      return reject(worker, "job " + std::to_string(job) + " is not in the campaign" +
                                (campaign_.part ? " part " + campaign_.part->text() : std::string()));
    if (states_[job] == kDone) {
      ++pending_write_.duplicates;
      ++duplicates_;
      return;
    }
    // Only the worker holding the job's lease answers it, under that lease (issue 13:
    // strangers raced every job with forged results). A late answer of a lease that
    // expired or was taken back is not stored either: the job is out again elsewhere.
    if (!leases_.held_by(job, worker, lease_id) && count_late_failure(job, worker, lease_id, r)) return;
    if (!leases_.held_by(job, worker, lease_id))
      return reject(worker, "job " + std::to_string(job) + " is not leased to it under lease " +
                                std::to_string(lease_id) + " (a stranger's, or a late answer of an expired or earlier lease)");
    // What it ran: its batch's spec of the job's group, as the worker read it, and the job's encounter.
    const std::uint64_t group = cost_.group_of(job);
    if (r.spec >= specs_run.size())
      return reject_from_holder(worker, job, "job " + std::to_string(job) + " names spec " + std::to_string(r.spec) +
                                                 " of the " + std::to_string(specs_run.size()) + " it echoed");
    if (spec_group[r.spec] != group) {
      if (specs_run[r.spec] != group_spec(group))
        return reject_from_holder(worker, job, "job " + std::to_string(job) + " ran " + specs_run[r.spec].substr(0, 300) +
                                                   ", expected " + group_spec(group));
      spec_group[r.spec] = group;
    }
    const std::uint64_t encounter = campaign_.sweep.numbering().encounter(job);
    if (r.encounter_index != encounter)
      return reject_from_holder(worker, job, "job " + std::to_string(job) + " ran encounter " +
                                                 std::to_string(r.encounter_index) + ", expected " +
                                                 std::to_string(encounter));
    // A result no simulation can give (issue 13: a forged CR with an NMAC fed E(ava) = 46; the
    // typed fields could carry any double: every one must be finite), or a job time it cannot have
    // taken (issue 26, item 2: NaN, inf and -1e308 were stored or lost). Its job goes back.
    if (const std::vector<std::string> problems = bus::result_sample_problems(r, since(leases_.find(job)->leased_at));
        !problems.empty())
      return reject_from_holder(worker, job, "job " + std::to_string(job) + ": impossible result: " + joined_messages(problems));
    store::StoredResult stored;
    stored.job = job;
    stored.worker_id = worker;
    stored.elapsed_s = r.elapsed_s;
    stored.ok = r.ok;
    if (r.ok) {
      stored.result = r.result;
    } else {
      stored.error = bounded_error(r.error);
    }
    unbatch(job, *leases_.find(job));
    leases_.release(job);
    if (!r.ok) {
      if (!failure_is_final(job, worker, stored)) {
        states_[job] = kPending;
        retry_.push_back(job);
        pending_write_.requeued.push_back(job);
        ++reissued_;
        last_failure_[job] = std::move(stored);
        return;
      }
    } else {
      ++successes_of_[worker];
      last_failure_.erase(job);
    }
    states_[job] = kDone;
    ++done_;
    if (!r.ok) ++failed_;
    // A failure's time says nothing of its group's cost (a timed-out job's is its limit,
    // which would raise the next limit): only results are observed.
    if (r.ok)
      cost_.observe(job, r.elapsed_s);
    else
      cost_.forget(job);
    pending_write_.results.push_back(std::move(stored));
  }

  // Counts `worker`'s failure of `job` (error in `stored`) as an attempt and
  // against the worker (quarantine). True when it was the last attempt
  // (max_attempts, with the job's lost workers): `stored.error` then names the
  // workers; else the job is to run again on a worker that has not failed it
  // (a replacement, say of a worker that stopped itself at a job's time limit,
  // gets kRejoinGraceS to join: record_unrunnable_failures).
  bool failure_is_final(std::uint64_t job, const std::string& worker, store::StoredResult& stored) {
    ++failures_of_[worker];
    last_error_of_[worker] = stored.error;
    std::set<std::string>& tried = failed_on_[job];
    tried.insert(worker);
    // Its lost workers count as attempts too (lost_holder).
    const std::size_t attempts = tried.size() + (lost_holders_.count(job) ? lost_holders_[job] : 0);
    const bool again = attempts < options_.max_attempts;
    const bool another = again && eligible_worker_for(job);
    if (failed_logged_ < 20) {
      ++failed_logged_;
      log("job " + std::to_string(job) + " failed on " + worker + " (attempt " + std::to_string(attempts) + " of " +
          std::to_string(options_.max_attempts) + "): " + stored.error +
          (another ? "; re-issuing it to another worker"
           : again ? "; re-issuing it if a worker that may run it joins within " +
                         std::to_string(static_cast<int>(kRejoinGraceS)) + " s"
                   : ""));
    }
    quarantine_if_failing(worker);
    if (again) return false;
    last_failure_.erase(job);
    if (tried.size() > 1) {
      std::string on;
      for (const std::string& w : tried) on += (on.empty() ? "" : ", ") + w;
      stored.error += " (failed on " + std::to_string(tried.size()) + " workers: " + on + ")";
    }
    if (const auto lost = lost_holders_.find(job); lost != lost_holders_.end())
      stored.error += " (and its worker was lost " + std::to_string(lost->second) + " times before)";
    return true;
  }

  // A failure that the worker of an expired lease reports under it, late: a
  // job past its time limit on a worker whose lease was the shorter (one on
  // probation keeps the cost lease, 10 s at least, and a replacement is on
  // probation). It is an attempt all the same, or a job that never returns
  // would be handed out for ever; no more than that worker's timely error
  // would be (a stranger gains nothing by answering late). The job is out
  // again already; on its last attempt it is recorded at once, taken from
  // whoever holds it now (that one's answer is then a duplicate).
  bool count_late_failure(std::uint64_t job, const std::string& worker, std::uint64_t lease_id, const bus::Result& r) {
    const auto expired = expired_holders_.find(job);
    if (r.ok || r.error.empty() || expired == expired_holders_.end() || expired->second.erase({worker, lease_id}) == 0 ||
        r.encounter_index != campaign_.sweep.numbering().encounter(job))
      return false;
    store::StoredResult stored;
    stored.job = job;
    stored.worker_id = worker;
    stored.elapsed_s = std::isfinite(r.elapsed_s) && r.elapsed_s >= 0.0 ? r.elapsed_s : 0.0;
    stored.ok = false;
    stored.error = bounded_error(r.error);
    if (!failure_is_final(job, worker, stored)) {
      last_failure_[job] = std::move(stored);
      return true;
    }
    if (const Lease* now = leases_.find(job)) {
      const Lease holder = *now;
      unbatch(job, holder);
      leases_.release(job);
    }
    record_failed(std::move(stored));
    return true;
  }

  // A re-issued failed job that no live worker may run any more (the others
  // left, failed it too or were quarantined) is recorded with its last error
  // after kRejoinGraceS of that, instead of waiting for ever.
  void record_unrunnable_failures() {
    for (auto it = last_failure_.begin(); it != last_failure_.end();) {
      const std::uint64_t job = it->first;
      if (states_[job] != kPending || eligible_worker_for(job)) {
        rejoin_grace_until_.erase(job);
        ++it;
        continue;
      }
      // From the moment none may run it, a crashed or timed-out worker's replacement
      // (a restarted local worker or service, under a new id) gets time to join.
      const auto grace = rejoin_grace_until_.find(job);
      if (grace == rejoin_grace_until_.end()) {
        rejoin_grace_until_[job] =
            Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kRejoinGraceS));
        ++it;
        continue;
      }
      if (Clock::now() < grace->second) {
        ++it;
        continue;
      }
      rejoin_grace_until_.erase(grace);
      store::StoredResult stored = std::move(it->second);
      it = last_failure_.erase(it);
      stored.error += " (no other worker could run it)";
      record_failed(std::move(stored));
    }
  }

  // Workers on the domain, every one quarantined, nothing running: the jobs
  // left would wait for ever (e.g. every worker has another build of the
  // campaign's plug-in). After kRejoinGraceS, for a worker that can run them
  // to join, they are recorded as failed, with the workers' last errors.
  void record_jobs_nobody_may_run() {
    bool any_alive = false, any_usable = false;
    for (const auto& [id, w] : workers_) {
      if (!w.alive) continue;
      any_alive = true;
      any_usable = any_usable || quarantined_.count(id) == 0;
    }
    if (!any_alive || any_usable || leases_.size() > 0 || pending_count() == 0) {
      all_quarantined_since_.reset();
      return;
    }
    if (!all_quarantined_since_) {
      all_quarantined_since_ = Clock::now();
      log("every worker on the domain is quarantined for this campaign: the " + std::to_string(pending_count()) +
          " jobs left are recorded as failed unless a worker that can run them joins within " +
          std::to_string(static_cast<int>(kRejoinGraceS)) + " s");
      return;
    }
    if (since(*all_quarantined_since_) < kRejoinGraceS) return;
    std::string why = "no worker could run it: every worker on the domain was quarantined for this campaign (";
    std::size_t named = 0;
    for (const auto& [id, w] : workers_) {
      if (!w.alive || named++ >= 3) continue;
      const auto e = last_error_of_.find(id);
      why += (named > 1 ? "; " : "") + id + ": " + (e != last_error_of_.end() ? e->second.substr(0, 600) : "?");
    }
    why += ")";
    std::uint64_t n = 0;
    for (std::uint64_t job = 0; job < states_.size(); ++job) {
      if (states_[job] != kPending) continue;
      last_failure_.erase(job);
      store::StoredResult stored;
      stored.job = job;
      stored.ok = false;
      stored.error = why;
      record_failed(std::move(stored));
      ++n;
    }
    log(std::to_string(n) + " jobs recorded as failed: " + why);
    all_quarantined_since_.reset();
  }

  // Has `worker` answered a job of this campaign (then it is off probation)?
  bool answered(const std::string& worker) const {
    return successes_of_.count(worker) > 0 || failures_of_.count(worker) > 0;
  }

  // May `worker` run `job`? Not if it failed it before, nor while quarantined.
  bool may_run(const std::string& worker, std::uint64_t job) const {
    if (quarantined_.count(worker)) return false;
    const auto it = failed_on_.find(job);
    return it == failed_on_.end() || it->second.count(worker) == 0;
  }

  bool eligible_worker_for(std::uint64_t job) const {
    for (const auto& [id, w] : workers_)
      if (w.alive && may_run(id, job)) return true;
    return false;
  }

  void quarantine_if_failing(const std::string& worker) {
    const std::uint64_t failures = failures_of_[worker];
    if (quarantined_.count(worker) || failures < options_.quarantine_after || failures <= successes_of_[worker]) return;
    quarantined_.insert(worker);
    log("worker " + worker + " quarantined for this campaign: " + std::to_string(failures) + " of its jobs failed, " +
        std::to_string(successes_of_[worker]) + " succeeded");
  }

  // The next job for `worker`: re-issued ones first (those it may run), then new ones.
  bool next_pending(std::uint64_t& job, const std::string& worker) {
    for (auto it = retry_.begin(); it != retry_.end();) {
      if (states_[*it] != kPending) {
        it = retry_.erase(it);
        continue;
      }
      if (may_run(worker, *it)) {
        job = *it;
        retry_.erase(it);
        return true;
      }
      ++it;
    }
    while (cursor_ < states_.size()) {
      job = cursor_++;
      if (states_[job] == kPending) return true;
    }
    return false;
  }

  std::size_t alive_workers() const {
    std::size_t n = 0;
    for (const auto& [id, w] : workers_) n += w.alive ? 1 : 0;
    return n;
  }

  std::uint64_t pending_count() const {
    return total_ - done_ - leases_.size();
  }

  void assign() {
    std::vector<std::string> ready;
    for (auto& [id, w] : workers_)
      // Never a worker that works for another campaign (WorkerStatus::campaign).
      if (w.alive && w.expired_leases.empty() && w.status.capacity > 0 && w.status.state != bus::WorkerState::stopping &&
          quarantined_.count(id) == 0 && (w.status.campaign.empty() || w.status.campaign == campaign_.token))
        ready.push_back(id);
    if (ready.empty()) return;
    // Batch size: about target_batch_s of work, small enough to share the tail among all workers.
    // The observed cost of the jobs about to go out (JobCostModel::observed_s:
    // their own (condition, logic)'s mean), so batches follow the cheap and
    // the dear groups alike; one job per batch of a group not measured yet.
    // A batch also ends where its next job's group would take it past
    // target_batch_s, or is not measured yet (below): batches sized for cheap
    // jobs that ran on into a dear group left one worker with seconds of work
    // queued at the end of a campaign while the others stood idle.
    const double per_job = next_job_cost_s().value_or(options_.target_batch_s);
    std::uint64_t size = static_cast<std::uint64_t>(std::max(1.0, std::floor(options_.target_batch_s / std::max(per_job, 1e-7))));
    size = std::min<std::uint64_t>(size, options_.max_batch);
    const std::uint64_t share =
        (pending_count() + ready.size() * options_.batches_in_flight - 1) / (ready.size() * options_.batches_in_flight);
    size = std::max<std::uint64_t>(1, std::min(size, share));
    bool progress = true;
    // Round-robin, one batch per worker per pass, so no worker starves the others.
    while (progress) {
      progress = false;
      for (const std::string& id : ready) {
        WorkerInfo& w = workers_[id];
        // On probation until it has answered: one batch of one job (issue 13: 50 silent
        // "workers" held 339 of 400 jobs).
        const bool proven = answered(id);
        if (!w.alive || w.batches.size() >= (proven ? options_.batches_in_flight : 1u)) continue;
        if (!endpoint_.ready_for(id)) continue;  // its job reader is not matched yet
        const std::uint64_t limit = proven ? std::min<std::uint64_t>(size, w.status.capacity) : 1;
        bus::JobBatch batch;
        batch.worker_id = id;
        batch.campaign = campaign_.token;
        batch.lease_id = leases_.new_lease_id();
        std::uint64_t job = 0;
        if (w.held() > 0 && holds_isolated(w)) continue;  // an isolated job runs alone
        std::vector<std::uint64_t> batch_groups;  // the group of each of batch.specs
        double batch_cost_s = 0.0;                // the observed cost of the jobs in it
        while (batch.jobs.size() < limit && next_pending(job, id)) {
          // A job of a lost worker goes out alone (lost_holder), so a crash names it.
          if (isolated_.count(job) > 0 && (!batch.jobs.empty() || w.held() > 0)) {
            retry_.push_front(job);
            break;
          }
          const std::uint64_t group = cost_.group_of(job);
          const std::optional<double> job_cost_s = cost_.observed_s(group);
          if (!batch.jobs.empty() && (!job_cost_s || batch_cost_s + *job_cost_s > options_.target_batch_s)) {
            retry_.push_front(job);  // the next batch's first job
            break;
          }
          batch_cost_s += job_cost_s.value_or(0.0);
          // Each group's spec goes once into the batch; a job names its entry.
          auto spec = std::find(batch_groups.begin(), batch_groups.end(), group);
          if (spec == batch_groups.end()) {
            batch.specs.push_back(group_spec(group));
            spec = batch_groups.insert(batch_groups.end(), group);
          }
          batch.jobs.push_back({job, campaign_.sweep.numbering().encounter(job),
                                static_cast<std::uint32_t>(spec - batch_groups.begin())});
          if (isolated_.count(job) > 0) break;
        }
        if (batch.jobs.empty()) continue;  // nothing this worker may run (another may)
        batch.job_time_limit_s = 0.0;
        for (std::uint64_t group : batch_groups) batch.job_time_limit_s = std::max(batch.job_time_limit_s, job_time_limit_s(group));
        const auto now = Clock::now();
        std::set<std::uint64_t>& outstanding = w.batches[batch.lease_id];
        for (const bus::Job& j : batch.jobs) {
          states_[j.job_number] = kLeased;
          leases_.hand_out(j.job_number, Lease{id, batch.lease_id, now, batch.job_time_limit_s});
          outstanding.insert(j.job_number);
          pending_write_.assignments.push_back({j.job_number, id});
        }
        endpoint_.send_jobs(batch);
        progress = true;
      }
    }
  }

  void check_leases() {
    const auto now = Clock::now();
    std::vector<std::uint64_t> expired;
    // The worker's queue counts too: a job behind others in its batches starts later.
    std::map<std::string, double> queued_s;
    for (const auto& [id, w] : workers_) {
      double total = 0.0;
      for (const auto& [batch, jobs] : w.batches)
        for (std::uint64_t j : jobs) total += cost_.expected_s(cost_.group_of(j)).value_or(0.0);
      queued_s[id] = total;
    }
    for (const auto& [job, lease] : leases_) {
      double limit = std::min(options_.lease_s, lease_for(job) + queued_s[lease.worker_id]);
      // A worker off probation stops a job at its time limit and answers it "timed out":
      // that answer must find the lease still held, so the timeout counts as an attempt.
      if (answered(lease.worker_id))
        limit = std::max(limit, lease.time_limit_s + queued_s[lease.worker_id] + kTimedOutAnswerS);
      if (std::chrono::duration<double>(now - lease.leased_at).count() > limit) expired.push_back(job);
    }
    if (expired.empty()) return;
    for (std::uint64_t job : expired) {
      const Lease lease = *leases_.find(job);
      if (auto w = workers_.find(lease.worker_id); w != workers_.end()) w->second.expired_leases.insert(lease.lease_id);
      expired_holders_[job].insert({lease.worker_id, lease.lease_id});  // count_late_failure
      unbatch(job, lease);
      // A hung worker is not counted against the job (lost_holder): a silent
      // stranger holding its probation job must not be able to fail it.
      requeue(job);
    }
    log("lease expired on " + std::to_string(expired.size()) + " jobs: re-issuing them");
  }

  void flush() {
    for (auto& [id, r] : worker_rows_) pending_write_.workers.push_back(r);
    worker_rows_.clear();
    if (pending_write_.empty()) return;
    // Written on the writer's thread while this one goes on (StoreWriter).
    writer_.submit(std::move(pending_write_));
    pending_write_ = store::WriteBatch{};
  }

  // The remaining time from the observed cost of each (condition, logic)
  // (JobCostModel), so it does not swing when cheap jobs end and dear ones begin.
  std::string eta_text(std::uint64_t remaining, double elapsed_s) const {
    if (remaining == 0) return "0 s";
    const std::optional<double> eta = cost_.eta_s(elapsed_s);
    return eta ? duration_text(*eta) : "?";
  }

  void print_progress(bool final_line) {
    const double elapsed = since(start_);
    const std::uint64_t done_now = done_ - done_at_start_;
    const double rate = elapsed > 0 ? static_cast<double>(done_now) / elapsed : 0.0;
    const std::uint64_t remaining = total_ - done_;
    const std::size_t alive = alive_workers();
    std::ostringstream line;
    const double pct = total_ == 0 ? 100.0 : 100.0 * static_cast<double>(done_) / static_cast<double>(total_);
    line << "done " << done_ << "/" << total_ << " (" << std::fixed << std::setprecision(1) << pct
         << "%), running " << leases_.size() << ", pending " << pending_count() << ", failed " << failed_ << " | "
         << std::setprecision(1) << rate << " jobs/s | ETA " << eta_text(remaining, elapsed)
         << " | workers " << alive;
    if (duplicates_ > 0) line << " | duplicates " << duplicates_;
    if (status_refused_ > 0) line << " | status samples refused " << status_refused_;
    if (style_ == ProgressStyle::tty) {
      out_ << "\r\033[K" << line.str();
      if (final_line) out_ << "\n";
      out_ << std::flush;
    } else {
      out_ << "cafarm: " << line.str() << std::endl;
    }
  }

  store::Store& store_;
  std::int64_t id_;
  CoordinatorOptions options_;
  std::ostream& out_;
  ProgressStyle style_;
  store::CampaignInfo campaign_;
  JobCostModel cost_;
  std::map<std::uint64_t, std::uint32_t> lost_holders_;  // job -> times its worker was lost holding it alone
  // A job that failed or whose worker was lost, and that no live worker may
  // run, waits this long for one before it is recorded as failed for want of
  // one (a restarted worker has a new id and announces itself within a few seconds) [s].
  static constexpr double kRejoinGraceS = 10.0;
  // How long after a job's time limit its worker's "timed out" answer may take to arrive [s].
  static constexpr double kTimedOutAnswerS = 5.0;
  std::unordered_map<std::uint64_t, Clock::time_point> rejoin_grace_until_;
  // job -> (worker, lease id) of its leases that expired: a failure they report late is an attempt.
  std::unordered_map<std::uint64_t, std::set<std::pair<std::string, std::uint64_t>>> expired_holders_;
  std::map<std::string, std::string> last_error_of_;  // worker -> the error of its last failed job
  std::optional<Clock::time_point> all_quarantined_since_;  // record_jobs_nobody_may_run
  std::set<std::uint64_t> isolated_;                     // jobs of lost batches: handed out one at a time
  std::map<std::string, Clock::time_point> last_restart_;  // worker id -> its last accepted pid change
  std::set<std::string> flap_logged_;
  bus::CoordinatorEndpoint endpoint_{options_.bus};
  std::vector<std::uint8_t> states_;  // per job number of the whole campaign
  std::uint64_t total_ = 0;           // the jobs this campaign (or part) runs: those not kOutside
  std::deque<std::uint64_t> retry_;
  std::uint64_t cursor_ = 0;
  LeaseTable leases_;
  std::map<std::string, WorkerInfo> workers_;
  std::map<std::string, store::WorkerRow> worker_rows_;
  std::set<std::string> ignored_;
  // Failed jobs and failing workers of this campaign (CoordinatorOptions::max_attempts, quarantine_after).
  std::unordered_map<std::uint64_t, std::set<std::string>> failed_on_;
  std::map<std::string, std::uint64_t> failures_of_, successes_of_;
  std::set<std::string> quarantined_;
  std::unordered_map<std::uint64_t, store::StoredResult> last_failure_;  // re-issued failed jobs: their latest error
  store::WriteBatch pending_write_;
  StoreWriter writer_{store_, id_};  // from here on the store is written through it (drain() before other calls)
  std::uint64_t done_ = 0, done_at_start_ = 0, failed_ = 0, reissued_ = 0, duplicates_ = 0;
  std::uint64_t rejected_logged_ = 0, foreign_logged_ = 0, failed_logged_ = 0, impostors_logged_ = 0;
  std::uint64_t status_refused_ = 0;  // status samples with a bad number (bus::status_problems)
  bool hinted_ = false;
  bool warned_unsecured_hosts_ = false;  // the unsecured-farm-across-hosts warning, once
  std::vector<std::string> group_specs_;  // group_spec(): empty until first needed
  std::map<std::string, Clock::time_point> last_result_at_;  // worker -> its latest result batch (CampaignSummary::tail_s)
  Clock::time_point start_;
};

}  // namespace

CampaignSummary run_coordinator(store::Store& store, std::int64_t campaign_id, const CoordinatorOptions& options) {
  Coordinator c(store, campaign_id, options);
  return c.run();
}

}  // namespace cafarm::farm
