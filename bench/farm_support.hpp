#pragma once
// Shared by the farm_ benchmarks: loopback DDS, forked worker processes, a temporary store.
#include <sys/resource.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/data_dir.hpp"
#include "worker.hpp"

namespace cafarm::bench {

// Never Cyclone's default configuration: loopback unless the caller set one.
inline void use_loopback_dds() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return;
  const std::string& dir = data_location().dds_dir;
  if (dir.empty()) throw std::runtime_error("no DDS loopback configuration found (core/data_dir.hpp): set CYCLONEDDS_URI");
  setenv("CYCLONEDDS_URI", ("file://" + dir + "/loopback.xml").c_str(), 1);
}

// Forks `count` worker processes running `runner`; call before creating any DDS entity here.
inline std::vector<pid_t> fork_workers(int count, const farm::JobRunner& runner, std::uint32_t domain) {
  std::vector<pid_t> pids;
  for (int i = 0; i < count; ++i) {
    const pid_t pid = fork();
    if (pid == 0) {
      static std::atomic<bool> stop{false};
      signal(SIGTERM, [](int) { stop.store(true); });
      farm::WorkerOptions o;
      o.bus.domain = domain;
      o.stop = &stop;
      farm::Worker w(o, runner);
      w.run();
      _exit(0);
    }
    pids.push_back(pid);
  }
  return pids;
}

inline void stop_workers(const std::vector<pid_t>& pids) {
  for (pid_t p : pids) kill(p, SIGTERM);
  for (pid_t p : pids) waitpid(p, nullptr, 0);
}

// CPU time of this process, every thread, user and system [s].
inline double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Peak resident memory of this process [MB].
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

inline std::string temp_db(const std::string& name) {
  const std::string path = "/tmp/cafarm-bench-" + std::to_string(getpid()) + "-" + name + ".db";
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path + s);
  return path;
}

inline void remove_db(const std::string& path) {
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path + s);
}

}  // namespace cafarm::bench
