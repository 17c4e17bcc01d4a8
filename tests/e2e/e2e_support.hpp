#pragma once
// Helpers for the farm's end-to-end tests: start `cafarm` processes, wait for
// them, read files. Every DDS process uses the project's loopback configuration
// (CYCLONEDDS_URI is set by the test environment) and its test's own domain id.
#include <sched.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace cafarm::e2e {

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

struct Process {
  pid_t pid = -1;
  std::string out_path, err_path;
  std::string out() const { return read_file(out_path); }
  std::string err() const { return read_file(err_path); }
};

// Starts argv[0..] with stdout/stderr into files under dir.
inline Process spawn(const std::vector<std::string>& args, const std::string& dir, const std::string& tag) {
  static int counter = 0;
  Process p;
  p.out_path = dir + "/" + tag + "-" + std::to_string(counter) + ".out";
  p.err_path = dir + "/" + tag + "-" + std::to_string(counter++) + ".err";
  p.pid = fork();
  if (p.pid == 0) {
    FILE* out = std::freopen(p.out_path.c_str(), "w", stdout);
    FILE* err = std::freopen(p.err_path.c_str(), "w", stderr);
    (void)out;
    (void)err;
    std::vector<char*> argv;
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  return p;
}

// Waits for exit; returns the exit status, or -signal, or -1000 on timeout (then kills it).
inline int wait_exit(Process& p, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(p.pid, &status, WNOHANG);
    if (r == p.pid) {
      p.pid = -1;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return -WTERMSIG(status);
      return -999;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(p.pid, SIGKILL);
      waitpid(p.pid, &status, 0);
      p.pid = -1;
      return -1000;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

inline void stop(Process& p) {
  if (p.pid <= 0) return;
  kill(p.pid, SIGTERM);
  if (wait_exit(p, 10.0) == -1000) ADD_FAILURE() << "process did not stop on SIGTERM";
}

struct Outcome {
  int status = 0;
  std::string out, err;
};

// A command line through the shell, its stdout and stderr together (for the CLI tests).
struct CliRun {
  int exit_code = -1;
  std::string out;
};
inline CliRun shell(const std::string& command_line) {
  FILE* pipe = popen((command_line + " 2>&1").c_str(), "r");
  CliRun run;
  if (pipe == nullptr) return run;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) run.out.append(buffer, n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

inline Outcome run(const std::vector<std::string>& args, const std::string& dir, double timeout_s = 120.0) {
  Process p = spawn(args, dir, "cmd");
  Outcome o;
  o.status = wait_exit(p, timeout_s);
  o.out = p.out();
  o.err = p.err();
  return o;
}

// Polls until pred() or timeout; returns pred().
inline bool eventually(const std::function<bool()>& pred, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return pred();
}

// The DDS domains of the end-to-end tests, one per test so that tests run in
// parallel (ctest -j) never meet, also outside a private network namespace:
//   1..kMaxTestDomain  the gtest tests of cafarm_e2e_tests: 1 + the test's index
//                      among all tests of the binary (test_domain())
//   kSecondSiteDomain  the second site of the one test that runs two (farm_e2e_test.cpp)
//   191                deploy_scripts_test.sh's Slurm job (SLURM_JOB_ID 4390: 4390 % 200 + 1)
//   221, 222           install_test.sh, plugin_example_test.sh
//   0                  deploy_scripts_test.sh's launch-hosts.sh (the configuration's default)
// (A hash of the test's name put four tests on domain 51.)
constexpr int kMaxTestDomain = 180;
constexpr int kSecondSiteDomain = 200;

// 1 + the running test's index in gtest's registration order over the whole
// binary: the same in every process of one binary (ctest runs each test in a
// process of its own, with --gtest_filter, which leaves the registry whole), so
// no two tests share a domain. Fails the test when the binary outgrows the range.
inline int test_domain() {
  const ::testing::UnitTest& all = *::testing::UnitTest::GetInstance();
  const ::testing::TestInfo* current = all.current_test_info();
  int index = 0;
  for (int s = 0; s < all.total_test_suite_count(); ++s) {
    const ::testing::TestSuite& suite = *all.GetTestSuite(s);
    for (int t = 0; t < suite.total_test_count(); ++t, ++index) {
      if (suite.GetTestInfo(t) != current) continue;
      const int domain = 1 + index;
      if (domain > kMaxTestDomain)
        ADD_FAILURE() << "test " << index << " of this binary: more tests than e2e domains 1.." << kMaxTestDomain
                      << " (tests/e2e/e2e_support.hpp)";
      return domain;
    }
  }
  ADD_FAILURE() << "test_domain() outside a test";
  return 0;
}

inline std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace cafarm::e2e
