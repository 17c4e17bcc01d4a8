#pragma once
// The progress line of the commands a user waits for (`simulate --sweep`,
// `bench planner`) on stderr, so stdout stays the result: on a terminal one
// line rewritten in place (at most 4 times a second), otherwise a plain line
// every 10 s and a last one (for logs and CI; a run shorter than 10 s prints
// none); nothing with --quiet. The farm's coordinator
// has its own (coordinator.hpp, ETA from the observed cost per condition and logic).
#include <chrono>
#include <cstdint>
#include <string>

namespace cafarm::cli {

class ProgressLine {
 public:
  // `what` names the units ("jobs", "cases"); `label` starts the line.
  ProgressLine(std::string label, std::string what, bool quiet);
  // done of total so far; prints when due.
  void update(std::uint64_t done, std::uint64_t total);
  // The last line (done == total), always printed unless quiet.
  void finish(std::uint64_t total);
  // A line of its own on stderr (even with quiet): on a terminal the progress
  // line is cleared first and drawn again by the next update.
  void message(const std::string& text);

 private:
  void print(std::uint64_t done, std::uint64_t total, bool last);
  std::string label_, what_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace cafarm::cli
