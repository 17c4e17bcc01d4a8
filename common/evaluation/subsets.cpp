#include "evaluation/subsets.hpp"

#include <cmath>
#include <limits>
#include <numeric>

#include "core/random.hpp"

namespace cafarm {

std::vector<int> random_subsets(std::uint64_t seed, std::uint64_t n, int subsets) {
  std::vector<std::uint64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  RandomStream rng(seed, 0, streams::subsets);
  for (std::uint64_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);  // Fisher-Yates
  std::vector<int> subset_of(n);
  for (std::uint64_t position = 0; position < n; ++position)
    subset_of[order[position]] = static_cast<int>(position * static_cast<std::uint64_t>(subsets) / n);
  return subset_of;
}

namespace {
// NaN (written as null) with fewer than two defined values: no spread was measured.
double sample_sd(const std::vector<double>& values) {
  if (values.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += (v - mean) * (v - mean);
  return std::sqrt(sum / static_cast<double>(values.size() - 1));
}
}  // namespace

SubsetSpread subset_spread(const std::vector<OutcomeCounts>& per_subset) {
  std::vector<double> rr, nmac, ua, sc, coc, ava, err;
  for (const auto& counts : per_subset) {
    const Metrics m = compute_metrics(counts);
    // A subset where a proportion has no denominator contributes nothing to its spread.
    auto add = [](std::vector<double>& to, const Proportion& p) {
      if (p.defined()) to.push_back(p.value);
    };
    add(rr, m.rr);
    add(nmac, m.pr_nmac);
    add(ua, m.pr_ua);
    add(sc, m.pr_sc);
    add(coc, m.pr_coc);
    if (counts.alerts() > 0) {
      ava.push_back(m.e_ava);
      err.push_back(m.e_err);
    }
  }
  return {sample_sd(rr), sample_sd(nmac), sample_sd(ua), sample_sd(sc), sample_sd(coc), sample_sd(ava), sample_sd(err)};
}

nlohmann::json to_json(const SubsetSpread& s) {
  auto v = [](double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); };
  return {{"rr", v(s.rr)},       {"pr_nmac", v(s.pr_nmac)}, {"pr_ua", v(s.pr_ua)}, {"pr_sc", v(s.pr_sc)},
          {"pr_coc", v(s.pr_coc)}, {"e_ava", v(s.e_ava)},     {"e_err", v(s.e_err)}};
}

}  // namespace cafarm
