#include "farm_commands.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "coordinator.hpp"
#include "core/build_info.hpp"
#include "evaluation/metrics.hpp"
#include "evaluation/subsets.hpp"
#include "core/data_dir.hpp"
#include "core/validation.hpp"
#include "core/printable.hpp"
#include "logic/plugin/plugin_logic.hpp"
#include "store.hpp"
#include "sweep/sweep.hpp"
#include "worker.hpp"

namespace cafarm {

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

// SIGINT/SIGTERM only set a flag: the loops notice it within 0.1 s and return
// through their destructors (dds_delete), so peers see a clean exit.
void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

// Inline fallback when the project's loopback file is not found (core/data_dir.hpp).
constexpr const char* kInlineLoopback =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>50</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
    "</Discovery></Domain></CycloneDDS>";

// Every cafarm DDS process runs on loopback unless told otherwise: an explicit
// --dds-config wins, then CYCLONEDDS_URI, then the project's loopback.xml.
void ensure_dds_config(const std::string& explicit_config) {
  if (!explicit_config.empty()) {
    // Checked when parsed (BusFlags::add).
    const std::string uri = explicit_config.rfind("file://", 0) == 0 ? explicit_config : "file://" + explicit_config;
    setenv("CYCLONEDDS_URI", uri.c_str(), 1);
    return;
  }
  const char* current = std::getenv("CYCLONEDDS_URI");
  if (current != nullptr && *current != '\0') return;
  struct stat st {};
  const std::string& dds_dir = data_location().dds_dir;
  const std::string file = dds_dir.empty() ? std::string() : dds_dir + "/loopback.xml";
  if (!file.empty() && stat(file.c_str(), &st) == 0)
    setenv("CYCLONEDDS_URI", ("file://" + file).c_str(), 1);
  else
    setenv("CYCLONEDDS_URI", kInlineLoopback, 1);
}

// --security none: DDS Security off on purpose, said loudly (docs/deploy.md, section 5).
constexpr const char* kSecurityOff = "none";

struct BusFlags {
  int domain = -1;
  double liveliness_s = 1.0;
  std::string dds_config;
  std::string farm;      // BusOptions::farm
  std::string security;  // an identity directory, kSecurityOff, or empty (loopback)
  void add(CLI::App* app) {
    app->add_option("--security", security,
                    "DDS Security with roles: this process's identity directory (DIR/coordinator or DIR/WORKER of "
                    "deploy/security/make-certs.sh); `none` runs unsecured on a trusted network, with a warning "
                    "(default without it: unsecured, for loopback)")
        ->check([](const std::string& v) {
          if (v == kSecurityOff) return std::string();
          try {
            bus::load_security(v);
            return std::string();
          } catch (const std::exception& e) {
            return std::string(e.what());
          }
        });
    app->add_option("--domain", domain, "DDS domain id (default: the configuration's, else 0)")->check(CLI::Range(0, 230));
    app->add_option("--farm", farm,
                    "farm name: only coordinators and workers of the same farm meet (default: the shared farm; "
                    "`run` and `resume` with local workers use a farm of their own)")
        ->check([](const std::string& v) { return v.empty() ? std::string("farm name \"\": allowed 1 to 40 characters of A-Z a-z 0-9 _ -") : bus::farm_name_error(v); });
    app->add_option("--liveliness", liveliness_s, "worker liveliness lease [s]: a dead worker is noticed after about this long")
        ->check(CLI::Range(0.1, 600.0));
    // A missing file is a usage error (exit 2), as every command's (README, "Exit status").
    app->add_option("--dds-config", dds_config,
                    "Cyclone DDS configuration file (default: $CYCLONEDDS_URI, else deploy/dds/loopback.xml)")
        ->check([](const std::string& v) {
          struct stat st {};
          const std::string file = v.rfind("file://", 0) == 0 ? v.substr(7) : v;
          return stat(file.c_str(), &st) == 0 ? std::string() : v + ": no such DDS configuration file";
        });
  }
  bool secured() const { return !security.empty() && security != kSecurityOff; }
  bus::BusOptions options() const {
    bus::BusOptions o;
    if (domain >= 0) o.domain = static_cast<std::uint32_t>(domain);
    o.liveliness_lease_s = liveliness_s;
    o.farm = farm;
    if (security == kSecurityOff) {
      std::cerr << "cafarm: WARNING: DDS Security is OFF (--security none): anyone on this network can read every "
                   "job, announce workers and forge results. Use it only on a trusted lab network."
                << std::endl;
    } else if (secured()) {
      o.security = bus::load_security(security);  // checked when parsed
    }
    return o;
  }
  // A coordinator's security, checked before the store is touched: its
  // identity, and no local workers (they run unsecured on loopback, where a
  // secured coordinator could not reach them).
  void check_coordinator(int local_workers) const {
    if (!secured()) return;
    if (const std::string e = bus::coordinator_security_error(bus::load_security(security)); !e.empty())
      throw std::runtime_error("--security: " + e);
    if (local_workers > 0)
      throw std::runtime_error("--security: local workers (--workers " + std::to_string(local_workers) +
                               ") run unsecured on loopback; a secured coordinator serves the workers on the "
                               "network (--workers 0)");
  }
};

struct CoordinatorFlags {
  double lease_s = 600.0;
  double job_timeout_s = 0.0;  // 0: scaled from each group's cost (CoordinatorOptions::job_timeout_s)
  std::string progress = "auto";
  void add(CLI::App* app) {
    app->add_option("--lease", lease_s,
                    "re-issue a job not answered this long after hand-out [s] (the jobs of a worker that has answered "
                    "in the campaign wait at least their time limit, --job-timeout, and 5 s more: it stops a job there)")
        ->check(CLI::Range(0.5, 1e7));
    const farm::CoordinatorOptions defaults;
    app->add_option("--job-timeout", job_timeout_s,
                    "the longest a job may run: its worker then answers it \"timed out\" and stops itself (`run` "
                    "starts another), and after " + std::to_string(defaults.max_attempts) +
                    " attempts the job is recorded as failed [s] (default: " +
                    number_text(defaults.job_timeout_cost_factor) + " x its (condition, logic)'s mean job time, at least " +
                    number_text(defaults.min_job_timeout_s) + " s; " + number_text(defaults.unmeasured_job_timeout_s) +
                    " s before the first is measured)")
        ->check(CLI::Range(bus::kMinJobTimeLimitS, bus::kMaxJobTimeLimitS));
    app->add_option("--progress", progress, "progress display: auto (updating line on a terminal), line, log, none")
        ->check(CLI::IsMember({"auto", "line", "log", "none"}));
  }
  farm::CoordinatorOptions options(const BusFlags& bus) const {
    farm::CoordinatorOptions o;
    o.bus = bus.options();
    o.lease_s = lease_s;
    o.job_timeout_s = job_timeout_s;
    o.progress = progress == "line"  ? farm::ProgressStyle::tty
                 : progress == "log" ? farm::ProgressStyle::log
                 : progress == "none" ? farm::ProgressStyle::none
                                      : farm::ProgressStyle::automatic;
    o.stop = &g_stop;
    return o;
  }
};

// Local worker processes: `cafarm worker` children of this same binary. They
// get SIGTERM if this process dies, so a killed `run` leaves nothing behind.
// One that dies of a signal (a crash: a plug-in logic's segfault, an abort)
// is replaced by a new process, so the campaign goes on; the coordinator
// counts the crash against the job it ran (CoordinatorOptions::max_attempts).
// A worker that exits with a status (its start-up check failed) is not.
class LocalWorkers {
 public:
  // `plugin_dirs`: the directories of the campaign's plug-ins, the only ones its workers load from.
  LocalWorkers(int count, const BusFlags& bus, const std::vector<std::string>& plugin_dirs) : parent_(getpid()) {
    args_ = {"cafarm", "worker", "--quiet", "--liveliness", std::to_string(bus.liveliness_s)};
    for (const std::string& dir : plugin_dirs) {
      args_.push_back("--plugin-dir");
      args_.push_back(dir);
    }
    if (bus.domain >= 0) {
      args_.push_back("--domain");
      args_.push_back(std::to_string(bus.domain));
    }
    if (!bus.farm.empty()) {
      args_.push_back("--farm");
      args_.push_back(bus.farm);
    }
    for (int i = 0; i < count; ++i) slots_.push_back(Slot{start(), Clock::now()});
    if (count > 0) watcher_ = std::thread([this] { watch(); });
  }
  ~LocalWorkers() { stop(); }
  void stop() {
    stopping_.store(true);
    if (watcher_.joinable()) watcher_.join();
    for (const Slot& slot : slots_)
      if (slot.pid > 0) kill(slot.pid, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (const Slot& slot : slots_) {
      if (slot.pid <= 0) continue;
      int status = 0;
      while (waitpid(slot.pid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > deadline) {
          kill(slot.pid, SIGKILL);
          waitpid(slot.pid, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    slots_.clear();
  }

 private:
  using Clock = std::chrono::steady_clock;
  struct Slot {
    pid_t pid = -1;
    Clock::time_point started;
    int quick_deaths = 0;           // crashes in a row within kQuickDeathS of the start
    Clock::time_point restart_at{};  // when pid < 0 and restarting: not before
    bool restart = false;
  };
  // A worker that crashes this soon after its start is restarted after a
  // growing pause (0.5 s, 1 s, 2 s, ... at most kMaxRestartPauseS), so a
  // crash loop costs little; one that ran longer is replaced at once.
  static constexpr double kQuickDeathS = 5.0;
  static constexpr double kMaxRestartPauseS = 30.0;

  pid_t start() {
    // Everything the child needs is built before fork: after it, only exec.
    std::vector<std::string> copy = args_;
    std::vector<char*> argv;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("cannot start a worker process: fork failed");
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent_) _exit(1);
      execv("/proc/self/exe", argv.data());
      _exit(127);
    }
    return pid;
  }

  void watch() {
    while (!stopping_.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      for (Slot& slot : slots_) {
        if (stopping_.load()) return;
        if (slot.pid < 0) {
          if (slot.restart && Clock::now() >= slot.restart_at) {
            try {
              slot.pid = start();
              slot.started = Clock::now();
            } catch (const std::exception& e) {
              std::cerr << "cafarm: " << e.what() << std::endl;
              slot.restart_at = Clock::now() + std::chrono::seconds(5);
            }
          }
          continue;
        }
        int status = 0;
        if (waitpid(slot.pid, &status, WNOHANG) != slot.pid) continue;
        const pid_t dead = slot.pid;
        slot.pid = -1;
        if (WIFEXITED(status) && WEXITSTATUS(status) == farm::kExitJobTimedOut) {
          // It answered its job "timed out" and ended itself (worker.hpp): replaced at once.
          slot.restart = true;
          slot.restart_at = Clock::now();
          if (++restarts_ <= 20 || restarts_ % 100 == 0)
            std::cerr << "cafarm: local worker (pid " << dead << ") stopped itself: a job passed its time limit; "
                      << "starting another" << std::endl;
          continue;
        }
        if (!WIFSIGNALED(status)) {
          // Ctrl-C reaches the workers too: their clean exit then is no news.
          if (!g_stop.load())
            std::cerr << "cafarm: local worker (pid " << dead << ") exited with status "
                    << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << ": not restarted" << std::endl;
          continue;
        }
        const double lived_s = std::chrono::duration<double>(Clock::now() - slot.started).count();
        slot.quick_deaths = lived_s < kQuickDeathS ? slot.quick_deaths + 1 : 0;
        const double pause_s =
            slot.quick_deaths == 0 ? 0.0 : std::min(kMaxRestartPauseS, 0.25 * std::pow(2.0, slot.quick_deaths));
        slot.restart = true;
        slot.restart_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(pause_s));
        if (++restarts_ <= 20 || restarts_ % 100 == 0)
          std::cerr << "cafarm: local worker (pid " << dead << ") died of signal " << WTERMSIG(status) << " ("
                    << strsignal(WTERMSIG(status)) << "), a crash: starting another" << std::endl;
      }
    }
  }

  pid_t parent_;
  std::vector<std::string> args_;
  std::vector<Slot> slots_;  // touched by the watcher only, until stop() has joined it
  std::atomic<bool> stopping_{false};
  std::thread watcher_;
  std::uint64_t restarts_ = 0;
};

int default_worker_count() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

void print_report(const store::Store& s, std::int64_t id, bool json) {
  const auto rows = s.metrics(id);
  if (json) {
    for (const auto& r : rows) std::cout << r.dump() << "\n";
  } else {
    std::cout << format_metric_table(rows);  // evaluation/metrics.hpp, as `simulate` prints it
  }
}

// Exit statuses of the farm commands (README, "Exit status"): 0 done, 1 error,
// 2 usage, 3 the campaign finished with failed jobs, 4 `report` of an
// unfinished campaign, 130 interrupted (SIGINT / SIGTERM).
constexpr int kExitFailedJobs = 3;
constexpr int kExitIncomplete = 4;
constexpr int kExitInterrupted = 130;

// A store edited or damaged outside cafarm: say what is wrong, exit 1 (digest, report).
void fail_if_inconsistent(const store::Store& s, std::int64_t id) {
  const std::vector<std::string> problems = s.inconsistencies(id);
  if (problems.empty()) return;
  std::string message = s.path() + ": campaign " + std::to_string(id) + " is inconsistent:";
  for (const std::string& p : problems) message += "\n  " + p;
  throw std::runtime_error(message);
}

// A finished campaign with failed jobs is not a success: say so, exit 3.
// The thesis's 4 subsets of the encounters (§4.4.2), as `simulate --json` splits them.
constexpr int kReportSubsets = 4;

// Writes `value` to a new file under $TMPDIR (or /tmp) and returns its path.
std::string write_temporary_json(const nlohmann::json& value) {
  const char* tmp = std::getenv("TMPDIR");
  std::string path = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/cafarm-report-XXXXXX";
  const int fd = mkstemp(path.data());
  if (fd < 0) throw std::runtime_error("cannot create a temporary file in " + path.substr(0, path.rfind('/')));
  const std::string text = value.dump();
  const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  if (!ok) {
    std::remove(path.c_str());
    throw std::runtime_error("cannot write the temporary file " + path);
  }
  return path;
}

// Runs tools/report/report.py (the figures and the HTML report, docs/report.md)
// with python3 ($CAFARM_PYTHON, else Debian's /usr/bin/python3, which has
// python3-matplotlib); its messages go to the terminal. Throws when it cannot
// be run or fails.
void run_report_script(const std::vector<std::string>& args) {
  const std::string& tools = data_location().tools_dir;
  const std::string script = tools.empty() ? std::string() : tools + "/report/report.py";
  struct stat st {};
  if (script.empty() || stat(script.c_str(), &st) != 0)
    throw std::runtime_error("cannot find tools/report/report.py (" +
                             (tools.empty() ? std::string("no tools directory found") : "not in " + tools) +
                             "); install cafarm (cmake --install) or set CAFARM_DATA_DIR to a directory with tools/");
  const char* env = std::getenv("CAFARM_PYTHON");
  const std::string python = env != nullptr && *env != '\0' ? env
                             : stat("/usr/bin/python3", &st) == 0 ? "/usr/bin/python3"
                                                                  : "python3";
  std::vector<std::string> argv_text = {python, script};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot run " + script + ": fork failed");
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(python.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
    throw std::runtime_error("cannot run " + python + " (python3 with python3-matplotlib: deploy/install-deps.sh; or set CAFARM_PYTHON)");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(script + " " + args.front() + " failed (exit status " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status)) + ")");
}

void fail_if_jobs_failed(const store::Store& s, std::int64_t id) {
  const store::Progress p = s.progress(id);
  if (p.failed == 0) return;
  std::cerr << "cafarm: campaign " << id << " finished with " << p.failed << " failed job(s) of " << p.total
            << "; `cafarm status --db " << s.path() << "` lists them with their errors" << std::endl;
  throw CLI::RuntimeError(kExitFailedJobs);
}

// A number for people: `digits` decimals, never an exponent.
std::string fixed_text(double value, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << value;
  return o.str();
}

// Runs the coordinator on a campaign; returns normally only when complete.
void coordinate(store::Store& s, std::int64_t id, const farm::CoordinatorOptions& options) {
  const farm::CampaignSummary summary = farm::run_coordinator(s, id, options);
  std::cerr << "cafarm: campaign " << id << ": " << summary.done << "/" << summary.jobs << " jobs recorded ("
            << summary.failed << " failed), " << summary.duplicates << " duplicates ignored, " << summary.rejected
            << " results rejected, " << summary.status_refused << " status samples refused, " << summary.reissued << " re-issued, " << fixed_text(summary.wall_s, 1) << " s"
            << (summary.tail_s > 0 ? " (tail " + fixed_text(summary.tail_s, 2) + " s: the first worker done to the end)"
                                   : std::string())
            << std::endl;
  if (!summary.complete && g_stop.load()) {
    std::cerr << "cafarm: interrupted before the campaign finished; continue with: cafarm resume --db " << s.path()
              << std::endl;
    throw CLI::RuntimeError(kExitInterrupted);
  }
  if (!summary.store_problems.empty()) {
    std::string message = "campaign " + std::to_string(id) + " is not finished: every job was counted, but the store has";
    for (const std::string& p : summary.store_problems) message += "\n  " + p;
    throw std::runtime_error(message + "\ncontinue with: cafarm resume --db " + s.path() + " --campaign " + std::to_string(id));
  }
  if (!summary.complete)
    throw std::runtime_error("stopped before the campaign finished; continue with: cafarm resume --db " + s.path());
}

// The encounter model's sampler for the encounters table, or none with a
// warning (the campaign still runs; its rows keep only their index).
store::EncounterSampler encounter_sampler_or_warn() {
  try {
    return farm::default_encounter_sampler();
  } catch (const std::exception& e) {
    std::cerr << "cafarm: warning: encounter variables not stored (" << e.what() << ")" << std::endl;
    return {};
  }
}

// Validates the sweep first: a refused sweep never opens (or creates) the database.
// An unfinished campaign of the same sweep is resumed, not run twice, unless asked.
std::int64_t new_campaign(store::Store& s, const Sweep& sweep, std::optional<int> local_workers, bool force_new,
                          std::optional<CampaignPart> part) {
  std::int64_t id = 0;
  try {
    id = s.create_campaign(sweep, encounter_sampler_or_warn(), local_workers, part, !force_new);
  } catch (const store::UnfinishedCampaignError& e) {
    const store::Progress p = s.progress(e.campaign);
    throw std::runtime_error(std::string(e.what()) + " (" + std::to_string(p.done + p.failed) + " of " +
                             std::to_string(p.total) + " jobs): continue it with `cafarm resume --db " + s.path() +
                             "`, or start another with --new-campaign");
  }
  std::cerr << "cafarm: campaign " << id << " '" << printable(sweep.name) << "': " << sweep.encounter_count << " encounters x "
            << sweep.conditions.size() << " conditions x " << sweep.logics.size() << " logics = " << sweep.job_count()
            << " jobs" << std::endl;
  if (part)
    std::cerr << "cafarm: campaign " << id << " is part " << part->text() << ": "
              << part->encounters_text(sweep.encounter_count) << " of every (condition, logic), " << part->job_count(sweep)
              << " jobs; join the parts' stores with `cafarm merge`" << std::endl;
  return id;
}

constexpr const char* kPartHelp =
    "run only part K of N of the sweep (encounters [(K-1)E/N, KE/N) of every condition and logic, E the encounter "
    "count) as a campaign of its own; run each part with its own coordinator and store, then join them with "
    "`cafarm merge` (docs/farm.md)";

// --part K/N, read before any store is opened (a refused value changes nothing).
std::optional<CampaignPart> read_part(const std::string& text, const Sweep& sweep) {
  if (text.empty()) return std::nullopt;
  return parse_campaign_part(text, sweep.encounter_count, "--part");
}

// The folders of a sweep's plug-ins (each file's own, symbolic links
// followed, as a worker resolves them): what `run` and `resume` let their
// local workers load from.
std::vector<std::string> plugin_directories(const Sweep& sweep) {
  std::vector<std::string> dirs;
  for (const auto& [name, plugin] : sweep.plugins) {
    std::error_code error;
    std::filesystem::path file = std::filesystem::canonical(plugin.path, error);
    if (error) file = plugin.path;  // gone since the sweep was loaded: the worker's own check names it
    const std::string dir = file.parent_path().string();
    if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
  }
  return dirs;
}

// What a coordinator without local workers waits for (run --workers 0).
std::string external_workers_text(const BusFlags& bus) {
  std::string worker = "cafarm worker";
  if (!bus.farm.empty()) worker += " --farm " + bus.farm;
  if (bus.domain >= 0) worker += " --domain " + std::to_string(bus.domain);
  return "no local workers (--workers 0): waiting for workers on the DDS domain; start them with `" + worker +
         "` on this or other hosts";
}

// run and resume: coordinate with `local_workers` worker processes of this
// binary beside the coordinator (0: only the workers already on the domain),
// stop them when the campaign is done, then print the metric table.
void coordinate_and_report(store::Store& s, std::int64_t id, int local_workers, const BusFlags& shared_bus,
                           const CoordinatorFlags& coord) {
  // With local workers and no --farm: a farm of this campaign's own, so two
  // runs on one machine never use each other's workers (issue 12).
  BusFlags bus = shared_bus;
  if (local_workers > 0 && bus.farm.empty()) bus.farm = "run-" + s.campaign(id).token;
  {
    LocalWorkers local(local_workers, bus, plugin_directories(s.campaign(id).sweep));
    coordinate(s, id, coord.options(bus));
  }
  print_report(s, id, false);
  fail_if_jobs_failed(s, id);
}

}  // namespace

void add_farm_commands(CLI::App& app) {
  // ---------------------------------------------------------------- run
  {
    auto* cmd = app.add_subcommand("run", "Run a sweep on this machine: a coordinator plus N local worker processes over DDS on loopback, results into an SQLite store; prints the metric table");
    cmd->footer("Example:\n  cafarm run examples/default.toml --db campaign.db --workers 4\n"
                "Interrupted or killed runs continue with `cafarm resume --db campaign.db --workers 4`.");
    auto sweep_path = std::make_shared<std::string>();
    auto db = std::make_shared<std::string>();
    auto workers = std::make_shared<int>(default_worker_count());
    auto bus = std::make_shared<BusFlags>();
    auto coord = std::make_shared<CoordinatorFlags>();
    cmd->add_option("sweep", *sweep_path, "sweep file (TOML, docs/sweeps.md)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--db", *db, "SQLite store (created if missing; a new campaign is added)")->required();
    cmd->add_option("--workers", *workers,
                    "local worker processes (default: number of cores); 0 starts none: the coordinator then waits for "
                    "workers started separately (`cafarm worker`, with the same --farm and --domain) on the DDS domain")
        ->check(CLI::Range(0, 1024));
    auto force_new = std::make_shared<bool>(false);
    cmd->add_flag("--new-campaign", *force_new, "start a new campaign even if the store holds an unfinished one of this sweep");
    auto part = std::make_shared<std::string>();
    cmd->add_option("--part", *part, kPartHelp);
    bus->add(cmd);
    coord->add(cmd);
    cmd->callback([=] {
      const Sweep sweep = load_sweep(*sweep_path);
      const std::optional<CampaignPart> campaign_part = read_part(*part, sweep);
      bus->check_coordinator(*workers);
      data_location();  // every farm role reads the models' data: refuse to start without it
      ensure_dds_config(bus->dds_config);
      install_stop_handlers();
      store::Store s(*db, store::Store::Mode::create);
      const std::int64_t id = new_campaign(s, sweep, *workers, *force_new, campaign_part);
      if (*workers == 0) std::cerr << "cafarm: " << external_workers_text(*bus) << std::endl;
      coordinate_and_report(s, id, *workers, *bus, *coord);
    });
  }
  // ---------------------------------------------------------------- coordinator
  {
    auto* cmd = app.add_subcommand("coordinator", "Start a campaign from a sweep file and hand its jobs to the workers on the DDS domain (started separately with `cafarm worker`, on this or other hosts)");
    cmd->footer("Example:\n  CYCLONEDDS_URI=file://$PWD/deploy/dds/lan.xml cafarm coordinator examples/default.toml --db campaign.db");
    auto sweep_path = std::make_shared<std::string>();
    auto db = std::make_shared<std::string>();
    auto bus = std::make_shared<BusFlags>();
    auto coord = std::make_shared<CoordinatorFlags>();
    cmd->add_option("sweep", *sweep_path, "sweep file (TOML)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--db", *db, "SQLite store (created if missing; a new campaign is added)")->required();
    auto force_new = std::make_shared<bool>(false);
    cmd->add_flag("--new-campaign", *force_new, "start a new campaign even if the store holds an unfinished one of this sweep");
    auto part = std::make_shared<std::string>();
    cmd->add_option("--part", *part, kPartHelp);
    bus->add(cmd);
    coord->add(cmd);
    cmd->callback([=] {
      const Sweep sweep = load_sweep(*sweep_path);
      const std::optional<CampaignPart> campaign_part = read_part(*part, sweep);
      bus->check_coordinator(0);
      data_location();  // every farm role reads the models' data: refuse to start without it
      ensure_dds_config(bus->dds_config);
      install_stop_handlers();
      store::Store s(*db, store::Store::Mode::create);
      const std::int64_t id = new_campaign(s, sweep, std::nullopt, *force_new, campaign_part);
      coordinate(s, id, coord->options(*bus));
      print_report(s, id, false);
      fail_if_jobs_failed(s, id);
    });
  }
  // ---------------------------------------------------------------- worker
  {
    auto* cmd = app.add_subcommand("worker", "Serve jobs: join the DDS domain, announce this worker, run the jobs a coordinator gives it (one at a time) and publish the results; stops cleanly on SIGTERM/SIGINT");
    cmd->footer("Example:\n  CYCLONEDDS_URI=file://$PWD/deploy/dds/lan.xml cafarm worker\n"
                "Start one worker per core; see deploy/ for systemd, ssh and Slurm launchers.");
    auto bus = std::make_shared<BusFlags>();
    auto id = std::make_shared<std::string>();
    auto idle_exit = std::make_shared<double>(0.0);
    auto quiet = std::make_shared<bool>(false);
    auto throttle = std::make_shared<double>(0.0);
    bus->add(cmd);
    cmd->add_option("--throttle", *throttle, "sleep this long after each job [s] (tests and demos: results are unchanged)")
        ->check(CLI::Range(0.0, 60.0));
    auto fail_every = std::make_shared<int>(0);
    cmd->add_option("--fail-every", *fail_every, "fail every N-th job with an error (tests and demos of failure handling; 0: never)")
        ->check(CLI::Range(0, 1000000));
    auto crash_on = std::make_shared<std::int64_t>(-1);
    cmd->add_option("--crash-on-encounter", *crash_on,
                    "abort the process when given a job of this encounter index (tests of poison jobs; -1: never)")
        ->check(CLI::Range(std::int64_t{-1}, std::int64_t{10'000'000}));
    cmd->add_option("--id", *id,
                    "worker id (default: <host>-<pid>-<random>, with --security <identity>.<pid>-<random>; at most 63 "
                    "characters)");
    cmd->add_option("--idle-exit", *idle_exit, "exit after this many seconds without a job (0: never)")->check(CLI::Range(0.0, 1e9));
    cmd->add_flag("--quiet", *quiet, "no start/stop lines on stderr");
    auto plugin_dirs = std::make_shared<std::vector<std::string>>();
    cmd->add_option("--plugin-dir", *plugin_dirs,
                    "a directory this worker may load plug-in logics from (repeatable; a job naming a plug-in file "
                    "anywhere else, symbolic links and .. resolved, fails; none given: no plug-in; docs/plugins.md)")
        ->type_name("DIR")
        ->allow_extra_args(false);
    cmd->callback([=] {
      restrict_plugin_directories(*plugin_dirs);
      farm::WorkerOptions o;
      o.bus = bus->options();
      if (!id->empty())
        if (const std::string e = bus::worker_id_error(o.bus.security, *id); !e.empty())
          throw std::runtime_error("--id: " + e);
      data_location();  // every farm role reads the models' data: refuse to start without it
      ensure_dds_config(bus->dds_config);
      install_stop_handlers();
      o.worker_id = *id;
      o.idle_exit_s = *idle_exit;
      o.log = *quiet ? nullptr : &std::cerr;
      o.stop = &g_stop;
      farm::JobRunner runner = farm::default_job_runner();
      if (*fail_every > 0) {
        runner = [base = runner, every = *fail_every, count = std::make_shared<int>(0)](const JobSpec& spec) {
          if (++*count % every == 0) throw std::runtime_error("deliberate failure (worker --fail-every)");
          return base(spec);
        };
      }
      if (*crash_on >= 0) {
        runner = [base = runner, encounter = static_cast<std::uint64_t>(*crash_on)](const JobSpec& spec) {
          if (spec.encounter_index == encounter) std::abort();  // a job that kills its worker
          return base(spec);
        };
      }
      if (*throttle > 0) {
        const double pause = *throttle;
        runner = [base = runner, pause](const JobSpec& spec) {
          JobResult r = base(spec);
          std::this_thread::sleep_for(std::chrono::duration<double>(pause));
          return r;
        };
      }
      farm::check_can_run_jobs(farm::default_job_runner());
      farm::Worker w(o, runner);
      w.run();
    });
  }
  // ---------------------------------------------------------------- resume
  {
    auto* cmd = app.add_subcommand("resume", "Continue an interrupted campaign of a store (the latest unfinished one by default): jobs without a result are handed out again, nothing is counted twice");
    cmd->footer("Example:\n  cafarm resume --db campaign.db --workers 4");
    auto db = std::make_shared<std::string>();
    auto campaign = std::make_shared<std::int64_t>(0);
    auto workers = std::make_shared<int>(0);
    auto bus = std::make_shared<BusFlags>();
    auto coord = std::make_shared<CoordinatorFlags>();
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->add_option("--campaign", *campaign, "campaign id (default: the latest unfinished; with --retry-failed the latest)")
        ->check(CLI::PositiveNumber);
    auto retry = std::make_shared<bool>(false);
    cmd->add_flag("--retry-failed", *retry, "run the failed jobs of the campaign again (their errors are dropped)");
    cmd->add_option("--workers", *workers,
                    "also start this many local worker processes (default: as many as the `cafarm run` that started the "
                    "campaign did; 0 for a campaign of a standalone coordinator: the workers on the domain)")
        ->check(CLI::Range(0, 1024));
    bus->add(cmd);
    coord->add(cmd);
    cmd->callback([=] {
      store::Store s(*db, store::Store::Mode::read_write);
      const std::int64_t id = pick_campaign(s, *campaign, *campaign == 0 && !*retry);
      // Carry on the way the campaign was started: run's local workers, or the domain's.
      const int local = cmd->count("--workers") > 0 ? *workers : s.campaign(id).local_workers.value_or(0);
      bus->check_coordinator(local);
      if (*retry) {
        const std::uint64_t again = s.retry_failed(id);
        std::cerr << "cafarm: campaign " << id << ": " << again << " failed job(s) to run again" << std::endl;
      }
      data_location();  // every farm role reads the models' data: refuse to start without it
      ensure_dds_config(bus->dds_config);
      install_stop_handlers();
      if (local > 0 && cmd->count("--workers") == 0)
        std::cerr << "cafarm: campaign " << id << " was started by `cafarm run`: starting " << local
                  << " local worker(s) as it did (--workers N to change)" << std::endl;
      if (local == 0)
        std::cerr << "cafarm: campaign " << id << ": " << external_workers_text(*bus) << " (--workers N to start local ones)"
                  << std::endl;
      coordinate_and_report(s, id, local, *bus, *coord);
    });
  }
  // ---------------------------------------------------------------- status
  {
    auto* cmd = app.add_subcommand("status", "Show a campaign's progress, the workers seen and the failed jobs with their errors (read-only)");
    cmd->footer("Example:\n  cafarm status --db campaign.db");
    auto db = std::make_shared<std::string>();
    auto campaign = std::make_shared<std::int64_t>(0);
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->add_option("--campaign", *campaign, "campaign id (default: the latest)")->check(CLI::PositiveNumber);
    cmd->callback([=] {
      store::Store s(*db, store::Store::Mode::read_only);
      const std::int64_t id = pick_campaign(s, *campaign, false);
      const store::CampaignInfo c = s.campaign(id);
      const store::Progress p = s.progress(id);
      // Finished only when every job is done with its result or failed with its reason,
      // whatever finished_at says (a store written before issue 26 may say otherwise).
      const std::vector<std::string> unfinished = c.finished ? s.completion_problems(id) : std::vector<std::string>{};
      std::cout << "campaign " << id << " '" << printable(c.name) << "' created " << c.created_at
                << (c.cafarm_version.empty() ? std::string() : " by cafarm " + c.cafarm_version) << ": "
                << (!c.finished ? "not finished" : unfinished.empty() ? "finished" : "marked finished, but not finished")
                << "\n";
      for (const std::string& problem : unfinished) std::cout << "  " << problem << "\n";
      if (!unfinished.empty())
        std::cout << "continue with: cafarm resume --db " << *db << " --campaign " << id << "\n";
      if (c.part)
        std::cout << "part " << c.part->text() << " of its sweep: " << c.part->encounters_text(c.sweep.encounter_count)
                  << " of every (condition, logic), "
                  << c.jobs_held() << " of " << c.job_count << " jobs (join the parts with `cafarm merge`)\n";
      // Is a coordinator running it now? (its lock's heartbeat, coordinator.cpp: every 2 s)
      const auto lock = s.coordinator_lock(id);
      const bool live = lock && lock->live();
      if (live) {
        std::cout << "coordinator: " << printable(lock->host) << " pid " << lock->pid << " (heard from " << std::fixed
                  << std::setprecision(1) << lock->heartbeat_age_s << " s ago)\n";
        std::cout.unsetf(std::ios::fixed);
      } else if (!c.finished) {
        std::cout << "coordinator: none running (continue with: cafarm resume --db " << *db << ")\n";
      }
      // Without a live coordinator nothing runs: its leased jobs wait for resume.
      const std::uint64_t running = live ? p.leased : 0;
      const std::uint64_t pending = live ? p.pending : p.pending + p.leased;
      std::cout << "jobs: " << p.total << " total, " << p.done << " done, " << p.failed << " failed, " << running
                << " running, " << pending << " pending" << (live || p.leased == 0 ? "" : " (handed out again on resume)")
                << "; " << p.duplicates << " duplicates ignored, " << p.rejected << " results rejected; mean job time "
                << fixed_text(1000.0 * p.mean_elapsed_s, 2) << " ms\n";
      const auto workers = s.workers();
      const double now =
          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      // Each worker's jobs of this campaign, counted from the stored results (the
      // worker's own counters lag its last status message, lost to a SIGINT).
      auto counted = s.results_by_worker(id);
      std::cout << "workers: " << workers.size() << "\n";
      for (const auto& w : workers) {
        // A worker is only as current as the coordinator that heard it: without one, or unheard for a lease, it is gone.
        const bool active_state = w.state == "idle" || w.state == "busy";
        const std::string state = active_state && (!live || now - w.last_seen > 60.0) ? "gone (was " + w.state + ")" : w.state;
        const auto jobs = counted[w.worker_id];
        counted.erase(w.worker_id);
        std::cout << "  " << printable(w.worker_id) << "  host " << printable(w.host) << "  pid " << w.pid << "  " << state << "  jobs "
                  << jobs.first + jobs.second << " (" << jobs.second << " failed)  busy " << fixed_text(w.busy_s, 1)
                  << " s\n";
      }
      for (const auto& [worker, jobs] : counted)  // results of a worker the workers table does not hold
        std::cout << "  " << printable(worker) << "  (no worker row)  jobs " << jobs.first + jobs.second << " (" << jobs.second
                  << " failed)\n";
      const auto failed = s.failed_jobs(id, 50);
      std::cout << "failed jobs: " << p.failed << (p.failed > failed.size() ? " (first 50 shown)" : "") << "\n";
      for (const auto& f : failed)
        std::cout << "  job " << f.job << " on " << printable(f.worker_id) << ": " << printable(f.error) << "\n    spec "
                  << printable(f.spec_json) << "\n";
    });
  }
  // ---------------------------------------------------------------- query
  {
    // The significant digits of a REAL without --exact: 0.015, not 0.014999999999999999.
    constexpr int kQueryDigits = 10;
    auto* cmd = app.add_subcommand("query", "Run one read-only SQL statement on a store and print CSV (header first); writes are refused. Every table and view with a campaign_id column holds one campaign's rows only: the latest, or --campaign N; --all-campaigns for every campaign's");
    cmd->footer("Examples:\n  cafarm query --db campaign.db \"SELECT condition, logic, n, rr, pr_nmac FROM metrics\"\n"
                "  cafarm query --db campaign.db --all-campaigns \"SELECT campaign_id, condition, logic, rr FROM metrics\"");
    auto db = std::make_shared<std::string>();
    auto sql = std::make_shared<std::string>();
    auto campaign = std::make_shared<std::int64_t>(0);
    auto all = std::make_shared<bool>(false);
    auto exact = std::make_shared<bool>(false);
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->add_option("sql", *sql, "SQL statement (tables and views: docs/schema.md)")->required();
    auto* one = cmd->add_option("--campaign", *campaign, "only this campaign's rows (default: the latest campaign's)")
                    ->check(CLI::PositiveNumber);
    cmd->add_flag("--all-campaigns", *all, "every campaign's rows (tell them apart by campaign_id)")->excludes(one);
    cmd->add_flag("--exact", *exact,
                  "print every REAL with 17 significant digits, which read back to the same double (default: " +
                      std::to_string(kQueryDigits) + ")");
    cmd->callback([=] {
      store::Store s(*db, store::Store::Mode::read_only);
      store::Store::QueryOptions options;
      options.significant_digits = *exact ? 17 : kQueryDigits;
      // A store without campaigns has nothing to mix: the statement runs as it is.
      if (!*all && (*campaign > 0 || s.latest_campaign())) {
        options.campaign = pick_campaign(s, *campaign, false);
        if (*campaign == 0 && s.campaign_count() > 1)
          std::cerr << "cafarm: query: campaign " << *options.campaign
                    << " (the latest; --campaign N for another, --all-campaigns for every one)" << std::endl;
      }
      s.query_csv(*sql, std::cout, options);
    });
  }
  // ---------------------------------------------------------------- migrate
  {
    auto* cmd = app.add_subcommand("migrate", "Upgrade a store of an older schema version to this cafarm's (results kept; docs/schema.md)");
    cmd->footer("Example:\n  cafarm migrate --db campaign.db");
    auto db = std::make_shared<std::string>();
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->callback([=] {
      const store::Store s(*db, store::Store::Mode::read_write);
      std::cout << *db << (s.migrated() ? ": upgraded to schema version " : ": already at schema version ")
                << store::kSchemaVersion << "\n";
    });
  }
  // ---------------------------------------------------------------- merge
  {
    auto* cmd = app.add_subcommand("merge", "Join the stores of a campaign's parts (`cafarm run --part K/N`, each run by its own coordinator) into one whole campaign of a store; the parts' stores are only read");
    cmd->footer("Example:\n  cafarm run sweep.toml --db part1.db --part 1/2   # on one machine\n"
                "  cafarm run sweep.toml --db part2.db --part 2/2   # on another\n"
                "  cafarm merge --db campaign.db part1.db part2.db\n"
                "A missing part's jobs are pending in the merged campaign: `cafarm resume --db campaign.db` runs them.");
    auto db = std::make_shared<std::string>();
    auto inputs = std::make_shared<std::vector<std::string>>();
    cmd->add_option("--db", *db, "store to add the merged campaign to (created if missing)")->required();
    cmd->add_option("parts", *inputs,
                    "the parts' stores: FILE (every campaign part in it is merged: one sweep's) or FILE:ID (only "
                    "its campaign ID, for a file that holds a part twice)")
        ->required()
        ->check(CLI::Validator(
            [](std::string& entry) {
              try {
                store::parse_part_store(entry);
                return std::string();
              } catch (const store::StoreError& e) {
                return std::string(e.what());
              }
            },
            "FILE or FILE:ID", "part store"));
    cmd->callback([=] {
      const bool existed = std::filesystem::exists(*db);
      store::MergeSummary m;
      try {
        store::Store s(*db, store::Store::Mode::create);
        m = s.merge_parts(*inputs, encounter_sampler_or_warn());
      } catch (...) {
        // A store this command created holds nothing of value: it goes (an existing one is unchanged).
        if (!existed)
          for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(*db + suffix);
        throw;
      }
      std::cerr << "cafarm: merged into campaign " << m.campaign_id << " '" << printable(m.name) << "' of " << *db << ":\n";
      for (const std::string& part : m.merged) std::cerr << "  part " << part << "\n";
      std::cerr << "cafarm: " << m.recorded << " of " << m.jobs << " jobs recorded";
      if (!m.missing.empty()) {
        std::cerr << "; missing part(s)";
        for (std::uint64_t k : m.missing) std::cerr << " " << k << "/" << m.parts_count;
        std::cerr << " (their jobs are pending: cafarm resume --db " << *db << " --campaign " << m.campaign_id << ")";
      } else if (m.recorded < m.jobs) {
        std::cerr << " (the parts were unfinished: cafarm resume --db " << *db << " --campaign " << m.campaign_id << ")";
      }
      std::cerr << std::endl;
      std::cout << m.campaign_id << "\n";
    });
  }
  // ---------------------------------------------------------------- digest
  {
    auto* cmd = app.add_subcommand("digest", "Print the SHA-256 digest of a finished campaign's results (equal to `cafarm simulate --sweep FILE --digest` for the same sweep)");
    cmd->footer("Example:\n  cafarm digest --db campaign.db");
    auto db = std::make_shared<std::string>();
    auto campaign = std::make_shared<std::int64_t>(0);
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->add_option("--campaign", *campaign, "campaign id (default: the latest)")->check(CLI::PositiveNumber);
    cmd->callback([=] {
      store::Store s(*db, store::Store::Mode::read_only);
      const std::int64_t id = pick_campaign(s, *campaign, false);
      const store::Progress p = s.progress(id);
      if (const auto part = s.campaign(id).part)
        std::cerr << "cafarm: campaign " << id << " is part " << part->text()
                  << " of its sweep: the digest covers that part's jobs only (`cafarm merge` the parts for the whole "
                     "campaign's)"
                  << std::endl;
      if (p.done + p.failed != p.total)
        throw std::runtime_error("campaign " + std::to_string(id) + " is incomplete: " + std::to_string(p.done + p.failed) +
                                 " of " + std::to_string(p.total) + " jobs recorded (cafarm resume --db " + *db + ")");
      fail_if_inconsistent(s, id);
      std::cout << s.digest(id) << "\n";
    });
  }
  // ---------------------------------------------------------------- report
  {
    auto* cmd = app.add_subcommand("report", "Print a campaign's metric table (outcome counts, RR, Pr(NMAC), Pr(UA), Pr(SC), Pr(CoC), E(ava), E(err) with Wilson 95% intervals); --html writes the whole report, --figures the thesis's figures");
    cmd->footer("Examples:\n  cafarm report --db campaign.db --json\n  cafarm report --db campaign.db --html report.html --figures plots/\n"
                "The figures and the HTML: tools/report/report.py (python3-matplotlib; docs/report.md).");
    auto db = std::make_shared<std::string>();
    auto campaign = std::make_shared<std::int64_t>(0);
    auto json = std::make_shared<bool>(false);
    auto html = std::make_shared<std::string>();
    auto figures = std::make_shared<std::string>();
    auto planner_cases = std::make_shared<std::string>();
    cmd->add_option("--db", *db, "SQLite store")->required()->check(CLI::ExistingFile);
    cmd->add_option("--campaign", *campaign, "campaign id (default: the latest)")->check(CLI::PositiveNumber);
    cmd->add_flag("--json", *json, "one JSON object per (condition, logic) row, the columns of the view `metrics`");
    cmd->add_option("--html", *html, "also write one self-contained HTML report (provenance, metrics, figures, failed jobs) to FILE");
    cmd->add_option("--figures", *figures, "also write the figures the campaign supports as PNG and SVG into DIR");
    cmd->add_option("--planner-cases", *planner_cases,
                    "CSV of `cafarm bench planner --per-case`: add the planner's histograms to the figures")
        ->check(CLI::ExistingFile);
    cmd->callback([=] {
      store::Store s(*db, store::Store::Mode::read_only);
      const std::int64_t id = pick_campaign(s, *campaign, false);
      const store::Progress p = s.progress(id);
      print_report(s, id, *json);
      fail_if_inconsistent(s, id);
      const bool complete = p.done + p.failed == p.total;
      if (!html->empty() || !figures->empty()) {
        // The thesis's error bars (SD over 4 random subsets of the encounters,
        // evaluation/subsets.hpp): the campaign's partition, as simulate --json uses it.
        const store::CampaignInfo info = s.campaign(id);
        const std::string subsets_file = write_temporary_json(
            nlohmann::json(random_subsets(info.sweep.seed, info.sweep.encounter_count, kReportSubsets)));
        struct Remove {
          std::string path;
          ~Remove() { std::remove(path.c_str()); }
        } remove_subsets{subsets_file};
        std::vector<std::string> common = {"--db", *db, "--campaign", std::to_string(id), "--subsets", subsets_file};
        if (!planner_cases->empty()) common.insert(common.end(), {"--planner-cases", *planner_cases});
        if (!figures->empty()) {
          std::vector<std::string> args = {"figures", "--out", *figures};
          args.insert(args.end(), common.begin(), common.end());
          run_report_script(args);
        }
        if (!html->empty()) {
          const nlohmann::json provenance = {{"build", cafarm_build()},
                                             {"digest", complete ? nlohmann::json(s.digest(id)) : nlohmann::json()}};
          std::vector<std::string> args = {"html", "--out", *html, "--provenance", provenance.dump()};
          args.insert(args.end(), common.begin(), common.end());
          run_report_script(args);
        }
      }
      if (!complete) {
        std::cerr << "cafarm: campaign " << id << " is incomplete (" << p.done + p.failed << " of " << p.total
                  << " jobs): the table covers the recorded ones; cafarm resume --db " << *db << std::endl;
        throw CLI::RuntimeError(kExitIncomplete);
      }
      fail_if_jobs_failed(s, id);
    });
  }
}

std::int64_t pick_campaign(const store::Store& s, std::int64_t requested, bool unfinished_only) {
  if (requested > 0) {
    s.campaign(requested);  // throws if absent
    return requested;
  }
  const auto id = unfinished_only ? s.latest_unfinished_campaign() : s.latest_campaign();
  if (!id) throw std::runtime_error(s.path() + (unfinished_only ? ": no unfinished campaign to resume" : ": no campaign in this database"));
  return *id;
}

}  // namespace cafarm
