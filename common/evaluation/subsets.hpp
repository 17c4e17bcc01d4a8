#pragma once
// Error bars of the thesis's sensitivity curves (§4.4.2): "each point ... was
// estimated using 4 independent sets of 950 simulated encounters (i.e.
// randomly divide 3800 simulated encounters into 4 sets). The error bars
// indicate the standard deviation of the estimates over the four sets."
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "evaluation/metrics.hpp"

namespace cafarm {

// A random partition of encounter indices 0..n-1 into `subsets` sets of equal
// size (the last ones one smaller when n is not a multiple): entry i is the set
// of encounter i. Drawn from RandomStream(seed, 0, streams::subsets), so every
// condition and logic of a campaign uses the same partition.
std::vector<int> random_subsets(std::uint64_t seed, std::uint64_t n, int subsets = 4);

// Sample standard deviation (n - 1) over the subsets of each metric.
// Sample SD over the subsets where the metric is defined; NaN (to_json: null)
// with fewer than two such subsets.
struct SubsetSpread {
  double rr = 0.0, pr_nmac = 0.0, pr_ua = 0.0, pr_sc = 0.0, pr_coc = 0.0, e_ava = 0.0, e_err = 0.0;
};

SubsetSpread subset_spread(const std::vector<OutcomeCounts>& per_subset);

nlohmann::json to_json(const SubsetSpread& spread);

}  // namespace cafarm
