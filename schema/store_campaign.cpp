// Campaigns: creating one from a sweep (its encounter, condition, logic and job
// rows), finding the latest or an unfinished one, reading one back, its job states.
#include "store_internal.hpp"

#include <algorithm>

#include "core/build_info.hpp"

namespace cafarm::store {

using detail::state_from;
using detail::Stmt;
using detail::random_token;
using detail::kLockWaitMs;
using detail::kCreateLockWaitMs;

std::int64_t Store::create_campaign(const Sweep& sweep, const EncounterSampler& sampler,
                                    std::optional<int> local_workers, std::optional<CampaignPart> part,
                                    bool refuse_unfinished) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  std::int64_t id = 0;
  // Another creator's transaction holds the write lock while it expands its
  // sweep (36.7 s at 10^7 encounters, docs/farm.md): wait for it, so that this
  // one then finds its campaign and refuses with the resume hint instead of
  // "database is locked" after the usual 10 s.
  sqlite3_busy_timeout(db_, kCreateLockWaitMs);
  struct RestoreTimeout {
    sqlite3* db;
    ~RestoreTimeout() { sqlite3_busy_timeout(db, kLockWaitMs); }
  } restore{db_};
  in_transaction([&] {
    // Under the write lock: a look before it would let two creators both see none.
    if (const auto open = refuse_unfinished ? unfinished_campaign_of(sweep, part) : std::nullopt)
      throw UnfinishedCampaignError(path_ + " already holds campaign " + std::to_string(*open) + " of this sweep" +
                                        (part ? " (part " + part->text() + ")" : std::string()) + ", unfinished",
                                    *open);
    id = insert_campaign(sweep, sampler, local_workers, part);
  });
  return id;
}

std::int64_t Store::insert_campaign(const Sweep& sweep, const EncounterSampler& sampler,
                                    std::optional<int> local_workers, std::optional<CampaignPart> part, bool job_rows) {
  if (part && !part->valid_for(sweep.encounter_count))
    throw StoreError(path_ + ": part " + part->text() + " of a sweep of " + std::to_string(sweep.encounter_count) +
                     " encounters: allowed K/N with 1 <= K <= N <= the encounter count");
  std::int64_t id = 0;
  {
    Stmt c(db_,
           "INSERT INTO campaigns (name, token, sweep_json, seed, encounter_count, job_count, step_s, local_workers, "
           "cafarm_version, part, parts) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    c.bind(1, sweep.name).bind(2, random_token()).bind(3, sweep_to_json(sweep)).bind(4, sweep.seed);
    c.bind(5, sweep.encounter_count).bind(6, sweep.job_count()).bind(7, sweep.step_s);
    if (local_workers) c.bind(8, static_cast<std::int64_t>(*local_workers));
    c.bind(9, cafarm_build());  // campaigns.cafarm_version: as `cafarm --version` prints it
    if (part) c.bind(10, part->index).bind(11, part->count);
    c.run();
    id = sqlite3_last_insert_rowid(db_);

    Stmt cond(db_,
              "INSERT INTO conditions (campaign_id, condition_id, name, field_of_regard, noise, noise_level, "
              "roll_stabilised_for, intruder_disturbance, parameters_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < sweep.conditions.size(); ++i) {
      const ConditionSpec& s = sweep.conditions[i];
      cond.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, s.name).bind(4, s.field_of_regard);
      cond.bind(5, s.noise).bind(6, s.noise_level).bind(7, s.roll_stabilised_for).bind(8, s.intruder_disturbance);
      cond.bind(9, s.resolved_parameters().dump());
      cond.run();
    }
    Stmt logic(db_, "INSERT INTO logics (campaign_id, logic_id, name, kind, parameters_json) VALUES (?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < sweep.logics.size(); ++i) {
      const nlohmann::json resolved = sweep.resolved_logic(i);
      logic.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, sweep.logics[i].name);
      logic.bind(4, resolved.at("kind").get<std::string>()).bind(5, resolved.at("parameters").dump());
      logic.run();
    }
    // Every group's totals start at zero (schema_v4.sql); write() adds to them.
    Stmt totals(db_,
                "INSERT INTO result_totals (campaign_id, condition_id, logic_id) SELECT c.campaign_id, c.condition_id, "
                "l.logic_id FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id WHERE c.campaign_id = ?");
    totals.bind(1, id);
    totals.run();
    Stmt emergency_totals(db_,
                          "INSERT INTO emergency_totals (campaign_id, condition_id, logic_id, emergency_id) "
                          "SELECT c.campaign_id, c.condition_id, l.logic_id, e.emergency_id FROM conditions AS c "
                          "JOIN logics AS l ON l.campaign_id = c.campaign_id CROSS JOIN emergency_conditions AS e "
                          "WHERE c.campaign_id = ?");
    emergency_totals.bind(1, id);
    emergency_totals.run();
    // A part has rows for its own encounters and jobs only (schema_v7.sql).
    const CampaignPart whole;
    const std::uint64_t first = part.value_or(whole).first_encounter(sweep.encounter_count);
    const std::uint64_t end = part.value_or(whole).end_encounter(sweep.encounter_count);
    Stmt enc(db_,
             "INSERT INTO encounters (campaign_id, encounter_index, encounter_class, vmd_bin, hmd_m, vmd_m, "
             "approach_angle_rad, altitude_m, tca_s, variables_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::uint64_t i = first; i < end; ++i) {
      enc.bind(1, id).bind(2, i);
      std::optional<EncounterRow> row;
      if (sampler) row = sampler(sweep.seed, i);
      if (row) {
        enc.bind(3, row->encounter_class).bind(4, row->vmd_bin).bind(5, row->hmd_m).bind(6, row->vmd_m);
        enc.bind(7, row->approach_angle_rad).bind(8, row->altitude_m).bind(9, row->tca_s).bind(10, row->variables_json);
      }
      enc.run();
    }
    if (job_rows) insert_job_rows(id, sweep, first, end);
  }
  return id;
}

void Store::insert_job_rows(std::int64_t id, const Sweep& sweep, std::uint64_t first, std::uint64_t end) {
  Stmt job(db_, "INSERT INTO jobs (campaign_id, job, encounter_index, condition_id, logic_id) VALUES (?, ?, ?, ?, ?)");
  const JobNumbering numbering = sweep.numbering();
  for (std::uint64_t group = 0; group < sweep.group_count(); ++group) {
    for (std::uint64_t e = first; e < end; ++e) {
      const std::uint64_t j = numbering.job(group, e);
      job.bind(1, id).bind(2, j).bind(3, e).bind(4, numbering.condition(j)).bind(5, numbering.logic(j));
      job.run();
    }
  }
}

std::optional<std::int64_t> Store::latest_campaign() const {
  Stmt s(db_, "SELECT max(campaign_id) FROM campaigns");
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}

std::uint64_t Store::campaign_count() const {
  Stmt s(db_, "SELECT count(*) FROM campaigns");
  s.step();
  return static_cast<std::uint64_t>(s.i64(0));
}

std::optional<std::int64_t> Store::latest_unfinished_campaign() const {
  // Also one marked finished with jobs neither done nor failed (completion_problems: a store
  // written before issue 26 could be marked finished with results lost).
  Stmt s(db_,
         "SELECT max(campaign_id) FROM campaigns AS c WHERE finished_at IS NULL OR EXISTS (SELECT 1 FROM jobs AS j "
         "WHERE j.campaign_id = c.campaign_id AND j.state NOT IN ('done', 'failed'))");
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}
std::optional<std::int64_t> Store::unfinished_campaign_of(const Sweep& sweep, std::optional<CampaignPart> part) const {
  Stmt s(db_,
         "SELECT max(campaign_id) FROM campaigns WHERE finished_at IS NULL AND sweep_json = ? AND part IS ? AND parts IS ?");
  s.bind(1, sweep_to_json(sweep));
  if (part) s.bind(2, part->index).bind(3, part->count);
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}

CampaignInfo Store::campaign(std::int64_t id) const {
  Stmt s(db_,
         "SELECT name, token, sweep_json, job_count, finished_at IS NOT NULL, duplicates, rejected, created_at, "
         "local_workers, cafarm_version, part, parts FROM campaigns WHERE campaign_id = ?");
  s.bind(1, id);
  if (!s.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
  CampaignInfo c;
  c.id = id;
  c.name = s.text(0);
  c.token = s.text(1);
  c.sweep_json = s.text(2);
  c.job_count = static_cast<std::uint64_t>(s.i64(3));
  c.finished = s.i64(4) != 0;
  c.duplicates = static_cast<std::uint64_t>(s.i64(5));
  c.rejected = static_cast<std::uint64_t>(s.i64(6));
  c.created_at = s.text(7);
  if (!s.null(8)) c.local_workers = static_cast<int>(s.i64(8));
  if (!s.null(9)) c.cafarm_version = s.text(9);
  try {
    c.sweep = sweep_from_json(c.sweep_json);
  } catch (const std::exception& e) {
    throw StoreError(path_ + ": campaign " + std::to_string(id) + " has an unreadable sweep: " + e.what());
  }
  if (c.sweep.job_count() != c.job_count)
    throw StoreError(path_ + ": campaign " + std::to_string(id) + ": job count does not match its sweep");
  if (!s.null(10) || !s.null(11)) {
    const std::int64_t index = s.i64(10), count = s.i64(11);
    const CampaignPart part{static_cast<std::uint64_t>(std::max<std::int64_t>(0, index)),
                            static_cast<std::uint64_t>(std::max<std::int64_t>(0, count))};
    if (s.null(10) || s.null(11) || !part.valid_for(c.sweep.encounter_count))
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": part " + s.text(10) + "/" + s.text(11) +
                       " is not one of its sweep (allowed K/N with 1 <= K <= N <= " +
                       std::to_string(c.sweep.encounter_count) + ")");
    c.part = part;
  }
  return c;
}

std::vector<JobState> Store::job_states(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  std::vector<JobState> states(c.job_count, c.part ? JobState::outside : JobState::pending);
  Stmt s(db_, "SELECT job, state FROM jobs WHERE campaign_id = ?");
  s.bind(1, id);
  std::uint64_t rows = 0;
  while (s.step()) {
    const auto job = static_cast<std::uint64_t>(s.i64(0));
    if (!c.holds_job(job))
      throw StoreError(path_ + ": job " + std::to_string(job) + " is out of range" +
                       (c.part ? " of part " + c.part->text() : std::string()));
    states[job] = state_from(s.text(1));
    ++rows;
  }
  if (rows != c.jobs_held())
    throw StoreError(path_ + ": campaign " + std::to_string(id) + " has " + std::to_string(rows) + " jobs, expected " +
                     std::to_string(c.jobs_held()));
  return states;
}

}  // namespace cafarm::store
