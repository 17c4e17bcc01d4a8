#pragma once
// A digest of campaign results that depends on their values only: SHA-256
// over the canonical lines "<job number>\t<result JSON>\n" in job order,
// after the sweep's parameter lines (Sweep::digest_parameter_lines: the
// resolved parameters of [[logics]] tables and of conditions with model
// parameters; none for shorthands and plain conditions). The
// farm's store and the in-process run compute it the same way, so equal
// digests prove byte-identical results whatever ran them.
#include <cstdint>
#include <memory>
#include <string>

#include "sim/job.hpp"

namespace cafarm {

// The canonical text of one result (compact JSON, fixed key order).
std::string canonical_result(const JobResult& result);

// Lower-case hexadecimal text of `length` bytes (a message digest's output).
std::string hex_text(const unsigned char* bytes, unsigned int length);

class ResultsDigest {
 public:
  ResultsDigest();
  ~ResultsDigest();
  ResultsDigest(const ResultsDigest&) = delete;
  ResultsDigest& operator=(const ResultsDigest&) = delete;
  // Parameter lines come first, each hashed as "<line>\n".
  void add_parameter_line(const std::string& line);
  // Results must be added in increasing job order.
  void add(std::uint64_t job, const std::string& canonical_result_text);
  void add(std::uint64_t job, const JobResult& result) { add(job, canonical_result(result)); }
  std::string hex();  // finishes the digest

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cafarm
