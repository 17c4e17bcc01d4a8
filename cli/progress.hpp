#pragma once
// The progress line of the commands a user waits for (`simulate --sweep`,
// `bench planner`) on stderr, so stdout stays the result: on a terminal one
// line rewritten in place (at most 4 times a second), otherwise a plain line
// every 10 s and a last one (for logs and CI; a run shorter than 10 s prints
// none); nothing with --quiet. The ETA is the caller's when it gives one
// (`simulate --sweep`: the observed cost per condition and logic and the jobs
// left of each, sweep/job_cost.hpp, as the farm's coordinator's), else the
// mean rate so far (`bench planner`, whose cases cost about the same).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace cafarm::cli {

class ProgressLine {
 public:
  // `what` names the units ("jobs", "cases"); `label` starts the line.
  ProgressLine(std::string label, std::string what, bool quiet);
  // done of total so far, and the remaining time [s] if the caller knows it; prints when due.
  void update(std::uint64_t done, std::uint64_t total, std::optional<double> eta_s = std::nullopt);
  // The last line (done == total), always printed unless quiet.
  void finish(std::uint64_t total);
  // A line of its own on stderr (even with quiet): on a terminal the progress
  // line is cleared first and drawn again by the next update.
  void message(const std::string& text);

 private:
  void print(std::uint64_t done, std::uint64_t total, bool last, std::optional<double> eta_s);
  std::string label_, what_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace cafarm::cli
