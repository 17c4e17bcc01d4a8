#include "sweep/job_cost.hpp"

#include <stdexcept>

namespace cafarm {

JobCostModel::JobCostModel(const Sweep& sweep) : numbering_(sweep.numbering()), groups_(sweep.group_count()) {
  if (sweep.conditions.empty() || sweep.logics.empty() || sweep.encounter_count == 0)
    throw std::invalid_argument("JobCostModel: conditions, logics and encounters must be > 0");
}

void JobCostModel::add_remaining(std::uint64_t job) { ++groups_.at(group_of(job)).remaining; }

void JobCostModel::observe(std::uint64_t job, double elapsed_s) {
  Group& g = groups_.at(group_of(job));
  if (g.remaining > 0) --g.remaining;
  if (!(elapsed_s >= 0.0)) return;  // a cost that cannot be one (NaN, negative) is not learnt from
  ++g.observed;
  g.busy_s += elapsed_s;
  ++observed_;
  busy_s_ += elapsed_s;
}

void JobCostModel::forget(std::uint64_t job) {
  Group& g = groups_.at(group_of(job));
  if (g.remaining > 0) --g.remaining;
}

std::optional<double> JobCostModel::expected_s(std::uint64_t group) const {
  const Group& g = groups_.at(group);
  if (g.observed > 0) return g.busy_s / static_cast<double>(g.observed);
  // The same logic under the other conditions.
  const std::uint64_t logic = group % numbering_.logics;
  std::uint64_t n = 0;
  double busy = 0.0;
  for (std::uint64_t k = logic; k < groups_.size(); k += numbering_.logics) {
    n += groups_[k].observed;
    busy += groups_[k].busy_s;
  }
  if (n > 0) return busy / static_cast<double>(n);
  if (observed_ > 0) return busy_s_ / static_cast<double>(observed_);
  return std::nullopt;
}

std::optional<double> JobCostModel::observed_s(std::uint64_t group) const {
  const Group& g = groups_.at(group);
  if (g.observed == 0) return std::nullopt;
  return g.busy_s / static_cast<double>(g.observed);
}

std::optional<double> JobCostModel::remaining_busy_s() const {
  if (observed_ == 0) return std::nullopt;
  double total = 0.0;
  for (std::uint64_t k = 0; k < groups_.size(); ++k)
    if (groups_[k].remaining > 0) total += static_cast<double>(groups_[k].remaining) * *expected_s(k);
  return total;
}

std::optional<double> JobCostModel::eta_s(double wall_elapsed_s) const {
  const std::optional<double> remaining = remaining_busy_s();
  if (!remaining || busy_s_ <= 0.0) return std::nullopt;
  return *remaining * wall_elapsed_s / busy_s_;
}

}  // namespace cafarm
