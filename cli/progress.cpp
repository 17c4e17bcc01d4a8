#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

#include "core/duration_text.hpp"

namespace cafarm::cli {

ProgressLine::ProgressLine(std::string label, std::string what, bool quiet)
    : label_(std::move(label)),
      what_(std::move(what)),
      quiet_(quiet),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void ProgressLine::update(std::uint64_t done, std::uint64_t total, std::optional<double> eta_s) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (since_last < (tty_ ? 0.25 : 10.0)) return;
  last_ = now;
  print(done, total, false, eta_s);
}

void ProgressLine::finish(std::uint64_t total) {
  // Off a terminal a run shorter than one interval prints nothing at all.
  if (quiet_ || (!tty_ && !printed_)) return;
  print(total, total, true, std::nullopt);
}

void ProgressLine::message(const std::string& text) {
  std::fprintf(stderr, "%s%s\n", tty_ && printed_ && !quiet_ ? "\r\033[K" : "", text.c_str());
  std::fflush(stderr);
}

void ProgressLine::print(std::uint64_t done, std::uint64_t total, bool last, std::optional<double> eta_s) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double pct = total > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0;
  if (!eta_s && !last && rate > 0) eta_s = static_cast<double>(total - done) / rate;
  const std::string eta = last ? "done in " + duration_text(elapsed) : eta_s ? "ETA " + duration_text(*eta_s) : "ETA ?";
  char line[256];
  std::snprintf(line, sizeof line, "%s: %llu / %llu %s (%.1f%%), %.1f %s/s, %s", label_.c_str(),
                static_cast<unsigned long long>(done), static_cast<unsigned long long>(total), what_.c_str(), pct, rate,
                what_.c_str(), eta.c_str());
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s%s", line, last ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line);
  }
  std::fflush(stderr);
  printed_ = true;
}

}  // namespace cafarm::cli
