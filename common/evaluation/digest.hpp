#pragma once
// A digest of a campaign's results and of what labels them: SHA-256 over the
// version line "cafarm results digest 2", the label lines (DigestLabels) and
// then the canonical lines "<job number>\t<result JSON>\n" in job order. The
// farm's store (from its rows) and the in-process run (from the sweep)
// compute it the same way, so equal digests prove byte-identical results
// under the same names whatever ran them (docs/schema.md, "Digest").
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"

namespace cafarm {

// The digest text's version: 1 hashed the results and only the parameters
// of [[logics]] tables and of conditions with model parameters; 2 (issue 26,
// item 7) also the campaign's seed, encounter count and step, and every
// condition's and logic's name and resolved parameters, so swapping two
// logics' names or renaming a condition changes the digest.
inline constexpr int kDigestVersion = 2;

// What the digest covers beside the results: the values of the store's
// campaigns, conditions and logics rows (docs/schema.md), which the report
// labels its rows with. Sweep::digest_labels() gives them for a sweep.
struct DigestLabels {
  std::uint64_t seed = 0;
  std::uint64_t encounter_count = 0;
  double step_s = 0.0;
  struct Condition {
    std::string name;
    bool field_of_regard = false, noise = false;
    double noise_level = 0.0;
    bool roll_stabilised_for = false, intruder_disturbance = false;
    nlohmann::json parameters;  // conditions.parameters_json (null if the row has none)
  };
  struct Logic {
    std::string name;
    nlohmann::json kind;        // logics.kind (null if the row has none)
    nlohmann::json parameters;  // logics.parameters_json; a plug-in's without its "path" (the file is its sha256)
  };
  std::vector<Condition> conditions;
  std::vector<Logic> logics;
  // A logic's label from its row's values: a plug-in's file path left out
  // (where it is installed changes no result; its sha256 and parameters stay).
  static Logic logic(std::string name, nlohmann::json kind, nlohmann::json parameters);
};

// The canonical text of one result (compact JSON, fixed key order).
std::string canonical_result(const JobResult& result);

// Lower-case hexadecimal text of `length` bytes (a message digest's output).
std::string hex_text(const unsigned char* bytes, unsigned int length);

class ResultsDigest {
 public:
  // Hashes the version line and one JSON line per label first.
  explicit ResultsDigest(const DigestLabels& labels);
  ~ResultsDigest();
  ResultsDigest(const ResultsDigest&) = delete;
  ResultsDigest& operator=(const ResultsDigest&) = delete;
  // Results must be added in increasing job order.
  void add(std::uint64_t job, const std::string& canonical_result_text);
  void add(std::uint64_t job, const JobResult& result) { add(job, canonical_result(result)); }
  std::string hex();  // finishes the digest

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cafarm
