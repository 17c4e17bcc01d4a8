// The store at scale (issue 14, deliverable 4): fills a campaign of N results
// (4 logics x 7 conditions, a realistic mix of outcomes, 0.1% failed jobs)
// through Store::write in the coordinator's batches (its flush_results, each
// write also leasing the next batch), then times what the read-only commands
// run on it. Target: `outcome_counts` and `metrics` under 1 s at 10^6 results.
//   farm_store_scale [results=1000000] [--db FILE] [--parts N]
// --db FILE keeps the store there; a FILE that already holds a campaign is not
// filled again but opened for writing (which upgrades an older schema, timed)
// and queried. --parts N also fills N part stores of the same sweep (`run
// --part K/N`, the same results), times `cafarm merge` of them
// (Store::merge_parts) and checks the merged digest against the whole store's.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "coordinator.hpp"
#include "evaluation/digest.hpp"
#include "farm_support.hpp"
#include "store.hpp"

namespace {

using namespace cafarm;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The thesis's seven conditions of Table 4.3 (FOR and tracker noise) and four logics.
Sweep scale_sweep(std::uint64_t results) {
  Sweep sweep;
  sweep.name = "store-scale";
  sweep.seed = 11;
  const char* names[] = {"cooperative-0", "cooperative-1", "cooperative-3", "cooperative-5",
                         "non-cooperative-0", "non-cooperative-1", "non-cooperative-3"};
  const double noise[] = {0, 1, 3, 5, 0, 1, 3};
  for (int c = 0; c < 7; ++c) {
    ConditionSpec s;
    s.name = names[c];
    s.field_of_regard = c >= 4;
    s.noise = noise[c] > 0;
    s.noise_level = noise[c];
    sweep.conditions.push_back(s);
  }
  for (const char* name : {"none", "CAS-30-500", "CAS-30-500@2Hz", "CAS-30-500-TP"}) sweep.logics.push_back({name, "", {}});
  const std::uint64_t groups = sweep.conditions.size() * sweep.logics.size();
  sweep.encounter_count = (results + groups - 1) / groups;
  return sweep;
}

// A self-consistent result (Table 4.1, result_problems) with roughly the
// thesis's proportions: 2% necessary alerts, most of them resolved; the logic
// "none" never alerts; noisier conditions alert more often.
JobResult realistic_result(std::mt19937_64& g, bool equipped, double noise_level) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  JobResult r;
  r.nmac_unequipped = unit(g) < 0.02;
  r.alert = equipped && unit(g) < (r.nmac_unequipped ? 0.95 : 0.08 + 0.02 * noise_level);
  r.nmac = r.alert ? unit(g) < (r.nmac_unequipped ? 0.1 : 0.003) : r.nmac_unequipped;
  r.outcome = classify_outcome(r.nmac_unequipped, r.alert, r.nmac);
  r.min_horizontal_unequipped_m = 1500.0 * unit(g);
  r.min_vertical_unequipped_m = 300.0 * unit(g);
  r.min_horizontal_m = r.alert ? r.min_horizontal_unequipped_m + 200.0 * unit(g) : r.min_horizontal_unequipped_m;
  r.min_vertical_m = r.alert ? r.min_vertical_unequipped_m + 50.0 * unit(g) : r.min_vertical_unequipped_m;
  if (r.alert) {
    r.conflicts = unit(g) < 0.15 ? 2 : 1;
    r.clear_of_conflict = unit(g) < 0.9;
    r.feedback_availability = 0.5 + 0.5 * unit(g);
    r.feedback_error = 0.3 * unit(g);
    r.first_alert_s = 40.0 * unit(g);
    r.first_alert_tcpa_s = 30.0 * unit(g);
    r.first_alert_range_h_m = 2000.0 * unit(g);
    r.first_alert_range_v_m = 500.0 * unit(g);
  }
  r.host_turning = unit(g) < 0.3;
  r.intruder_turning = unit(g) < 0.3;
  r.host_vertically_accelerating = unit(g) < 0.2;
  return r;
}

store::StoredResult realistic_stored_result(const Sweep& sweep, std::uint64_t job) {
  std::mt19937_64 g(job * 0x9E3779B97F4A7C15ull + 1);
  const JobSpec spec = sweep.job(job);
  store::StoredResult r;
  r.job = job;
  r.worker_id = "worker-" + std::to_string(job % 2);
  r.elapsed_s = 0.002 + 0.03 * std::uniform_real_distribution<double>(0.0, 1.0)(g);
  if (job % 1000 == 999) {
    r.error = "planner failed: no feasible trajectory";
    return r;
  }
  r.ok = true;
  r.result = realistic_result(g, spec.logic != "none", spec.condition.noise_level);
  return r;
}

// Writes every result as the coordinator does: one transaction per
// flush_results results, which also leases the next batch. Returns the time
// inside Store::write per result [s] (making up the results not counted).
double fill(store::Store& s, std::int64_t id, const Sweep& sweep) {
  const std::uint64_t batch_size = farm::CoordinatorOptions{}.flush_results;
  // The campaign's jobs (a part's: its own), in job order.
  std::vector<std::uint64_t> held;
  const std::vector<store::JobState> states = s.job_states(id);
  for (std::uint64_t j = 0; j < states.size(); ++j)
    if (states[j] != store::JobState::outside) held.push_back(j);
  const std::uint64_t jobs = held.size();
  double write_s = 0.0;
  auto write = [&](const store::WriteBatch& w) {
    const auto start = Clock::now();
    s.write(id, w);
    write_s += seconds_since(start);
  };
  auto lease = [&](store::WriteBatch& w, std::uint64_t first) {
    for (std::uint64_t k = first; k < std::min(jobs, first + batch_size); ++k)
      w.assignments.push_back({held[k], "worker-" + std::to_string(held[k] % 2)});
  };
  store::WriteBatch first;
  lease(first, 0);
  write(first);
  for (std::uint64_t begin = 0; begin < jobs; begin += batch_size) {
    store::WriteBatch w;
    lease(w, begin + batch_size);
    for (std::uint64_t k = begin; k < std::min(jobs, begin + batch_size); ++k)
      w.results.push_back(realistic_stored_result(sweep, held[k]));
    write(w);
  }
  s.mark_finished(id);
  return write_s / static_cast<double>(jobs);
}

// Runs `what` three times; prints the first (just after the open) and the fastest wall time.
void time_it(const char* name, const std::function<void()>& what) {
  double first_s = 0, best_s = 1e300;
  for (int run = 0; run < 3; ++run) {
    const auto start = Clock::now();
    what();
    const double s = seconds_since(start);
    if (run == 0) first_s = s;
    best_s = std::min(best_s, s);
  }
  std::printf("  %-44s first %8.3f s, best %8.3f s%s\n", name, first_s, best_s, best_s < 1.0 ? "" : "  (over 1 s)");
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t results = 1'000'000;
  std::string kept;
  std::uint64_t parts = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--db") == 0 && i + 1 < argc) {
      kept = argv[++i];
    } else if (std::strcmp(argv[i], "--parts") == 0 && i + 1 < argc) {
      parts = std::strtoull(argv[++i], nullptr, 10);
    } else {
      results = std::strtoull(argv[i], nullptr, 10);
    }
  }
  const std::string path = kept.empty() ? bench::temp_db("store-scale") : kept;
  std::int64_t id = 0;
  const bool reuse = !kept.empty() && std::filesystem::exists(path);
  {
    const auto open_start = Clock::now();
    store::Store s(path, reuse ? store::Store::Mode::read_write : store::Store::Mode::create);
    const double open_s = seconds_since(open_start);
    if (reuse) {
      id = *s.latest_campaign();
      std::printf("farm_store_scale: %s: campaign %lld, opened for writing in %.2f s%s\n", path.c_str(),
                  static_cast<long long>(id), open_s, s.migrated() ? " (upgraded to this schema version)" : "");
    } else {
      const Sweep sweep = scale_sweep(results);
      const auto expand_start = Clock::now();
      id = s.create_campaign(sweep, {});
      const double expand_s = seconds_since(expand_start);
      const double write_s = fill(s, id, sweep);
      std::printf("farm_store_scale: %llu results (%zu conditions x %zu logics x %llu encounters): expansion %.1f s, "
                  "Store::write %.1f us per result (%.0f results/s)\n",
                  static_cast<unsigned long long>(sweep.job_count()), sweep.conditions.size(), sweep.logics.size(),
                  static_cast<unsigned long long>(sweep.encounter_count), expand_s, 1e6 * write_s, 1.0 / write_s);
    }
  }
  std::printf("farm_store_scale: store %.0f MB; read-only, as status / query / report open it:\n",
              static_cast<double>(std::filesystem::file_size(path)) / 1e6);
  const auto open_start = Clock::now();
  const store::Store s(path, store::Store::Mode::read_only);
  std::printf("  %-44s %8.3f s\n", "open (header and quick_check)", seconds_since(open_start));
  auto query = [&](const std::string& sql) {
    return [&s, sql] {
      std::ostringstream csv;
      s.query_csv(sql, csv);
    };
  };
  const std::string campaign = std::to_string(id);
  time_it("SELECT * FROM outcome_counts", query("SELECT * FROM outcome_counts"));
  time_it("SELECT * FROM metrics", query("SELECT * FROM metrics"));
  time_it("SELECT * FROM emergencies", query("SELECT * FROM emergencies WHERE campaign_id = " + campaign));
  time_it("Store::metrics (report)", [&] { (void)s.metrics(id); });
  time_it("Store::progress (status, report)", [&] { (void)s.progress(id); });
  time_it("Store::failed_jobs 50 (status)", [&] { (void)s.failed_jobs(id, 50); });
  time_it("Store::inconsistencies (report, digest)", [&] { (void)s.inconsistencies(id); });
  time_it("Store::digest (digest, report --html)", [&] { (void)s.digest(id); });
  if (parts > 0) {
    // The same campaign as N parts, each filled as its coordinator would, then merged.
    const store::CampaignInfo whole = s.campaign(id);
    std::vector<std::string> part_paths;
    for (std::uint64_t k = 1; k <= parts; ++k) {
      part_paths.push_back(bench::temp_db("store-scale-part" + std::to_string(k)));
      store::Store part(part_paths.back(), store::Store::Mode::create);
      const std::int64_t part_id = part.create_campaign(whole.sweep, {}, std::nullopt, CampaignPart{k, parts});
      fill(part, part_id, whole.sweep);
    }
    const std::string merged_path = bench::temp_db("store-scale-merged");
    const auto merge_start = Clock::now();
    store::MergeSummary m;
    {
      store::Store merged(merged_path, store::Store::Mode::create);
      m = merged.merge_parts(part_paths, {});
    }
    const double merge_s = seconds_since(merge_start);
    const store::Store merged(merged_path, store::Store::Mode::read_only);
    const bool same = merged.digest(m.campaign_id) == s.digest(id);
    std::printf("farm_store_scale: merge of %llu parts, %llu of %llu jobs recorded: %.2f s (%.1f us per result); "
                "digest %s the whole store's\n",
                static_cast<unsigned long long>(parts), static_cast<unsigned long long>(m.recorded),
                static_cast<unsigned long long>(m.jobs), merge_s, 1e6 * merge_s / static_cast<double>(m.jobs),
                same ? "equal to" : "DIFFERENT from");
    for (const std::string& p : part_paths) bench::remove_db(p);
    bench::remove_db(merged_path);
    if (!same) return 1;
  }
  if (kept.empty()) bench::remove_db(path);
  return 0;
}
