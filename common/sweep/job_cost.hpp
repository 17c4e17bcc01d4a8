#pragma once
// The observed cost of the jobs of a campaign, per (condition, logic) group,
// for the coordinator's ETA. The jobs of one group cost about the same (the
// planning logic's ~30 ms against the reactive logic's ~1 ms), so the
// remaining time is the sum over groups of (remaining jobs x the group's mean
// busy time), divided by the busy time the farm completes per second of wall
// time. A group not observed yet takes its logic's mean over the conditions
// observed, else the mean of every observed job: the estimate does not swing
// when the cheap groups end and the expensive ones begin.
//
// A group is JobNumbering::group of the job (sweep/sweep.hpp).
#include <cstdint>
#include <optional>
#include <vector>

#include "sweep/sweep.hpp"

namespace cafarm {

class JobCostModel {
 public:
  explicit JobCostModel(const Sweep& sweep);

  std::uint64_t group_of(std::uint64_t job) const { return numbering_.group(job); }
  // A job still to run (at start, for every job not recorded yet).
  void add_remaining(std::uint64_t job);
  // A job recorded after elapsed_s of busy time on its worker.
  void observe(std::uint64_t job, double elapsed_s);
  // A job recorded without a cost measured here (e.g. recorded as failed without running).
  void forget(std::uint64_t job);

  // The expected busy time of a job of `group` [s]; nothing before the first observation.
  std::optional<double> expected_s(std::uint64_t group) const;
  // The mean busy time of the observed jobs of `group` itself [s]; nothing
  // before its first (no stand-in from other groups: what batch sizes follow).
  std::optional<double> observed_s(std::uint64_t group) const;
  // Expected busy time of every remaining job [s]; nothing before the first observation.
  std::optional<double> remaining_busy_s() const;
  // Remaining wall time [s] at the observed parallelism: remaining busy time x
  // wall_elapsed_s / busy time observed; nothing without an observation.
  std::optional<double> eta_s(double wall_elapsed_s) const;
  // Busy time of every job observed so far [s].
  double observed_busy_s() const { return busy_s_; }

 private:
  struct Group {
    std::uint64_t remaining = 0;
    std::uint64_t observed = 0;
    double busy_s = 0.0;
  };
  JobNumbering numbering_;
  std::vector<Group> groups_;
  std::uint64_t observed_ = 0;
  double busy_s_ = 0.0;
};

}  // namespace cafarm
