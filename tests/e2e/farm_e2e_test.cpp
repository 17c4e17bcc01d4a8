// End-to-end tests of the farm with real processes: `cafarm run`, `coordinator`,
// `worker`, `resume`, `status`, `query`, `digest` started from the built binary,
// DDS on loopback (or between network namespaces created here), a real SQLite file.
#include <sched.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <deque>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "bus.hpp"
#include "e2e_support.hpp"
#include "rogue_participant.hpp"
#include "evaluation/digest.hpp"
#include "sim/job.hpp"

namespace cafarm::e2e {
namespace {

bool g_private_network = false;

// Every DDS process of these tests uses the loopback configuration; as root the
// whole test process (and so every child) moves into a fresh network namespace
// with only `lo`, so nothing can leave the machine even if a configuration were wrong.
class FarmEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    setenv("CYCLONEDDS_URI", "file://" CAFARM_LOOPBACK_XML, 1);
    if (geteuid() == 0 && unshare(CLONE_NEWNET) == 0) {
      g_private_network = std::system("ip link set lo up") == 0;
    }
  }
};
const auto* const g_environment = ::testing::AddGlobalTestEnvironment(new FarmEnvironment);

class FarmE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = "/tmp/cafarm-e2e-" + std::to_string(getpid()) + "-" + info->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // A domain of its own per test, so parallel tests never meet (also outside a namespace).
    domain_ = std::to_string(test_domain());
  }
  void TearDown() override {
    for (Process& p : background_) {
      if (p.pid > 0) {
        kill(p.pid, SIGKILL);
        wait_exit(p, 5.0);
      }
    }
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  std::string path(const std::string& name) const { return dir_ + "/" + name; }

  std::string sweep(const std::string& name, int encounters, const std::string& logics, const std::string& extra = "") {
    const std::string file = path(name + ".toml");
    write_file(file, "name = \"" + name + "\"\nlogics = [" + logics + "]\n[encounters]\ncount = " +
                         std::to_string(encounters) + "\nseed = 11\n[[conditions]]\nname = \"cooperative-0\"\n" + extra);
    return file;
  }

  std::vector<std::string> cafarm(std::vector<std::string> args, bool dds = false) const {
    args.insert(args.begin(), CAFARM_BIN);
    if (dds) {
      args.push_back("--domain");
      args.push_back(domain_);
    }
    return args;
  }

  // The bus of this test's DDS domain, for endpoints made in the test itself.
  bus::BusOptions test_bus() const {
    bus::BusOptions options;
    options.domain = static_cast<std::uint32_t>(std::stoi(domain_));
    return options;
  }
  // What a worker made in the test announces (this build's, room for 1024 jobs).
  static bus::WorkerStatus announced(const std::string& worker_id, const std::string& host, std::int32_t pid) {
    bus::WorkerStatus status;
    status.worker_id = worker_id;
    status.host = host;
    status.pid = pid;
    status.capacity = 1024;
    return status;
  }

  // A forger's answer to `batch` under `worker_id` and `lease_id`: for every
  // job, a consistent correct rejection (JobResult{}) taking `elapsed_s`.
  static bus::ResultBatch answer_to(const bus::JobBatch& batch, const std::string& worker_id, std::uint64_t lease_id,
                                    double elapsed_s) {
    bus::ResultBatch answer;
    answer.worker_id = worker_id;
    answer.campaign = batch.campaign;
    answer.lease_id = lease_id;
    answer.specs_run = batch.specs;
    for (const bus::Job& job : batch.jobs) {
      bus::Result r;
      r.job_number = job.job_number;
      r.encounter_index = job.encounter_index;
      r.spec = job.spec;
      r.ok = true;
      r.result = JobResult{};
      r.elapsed_s = elapsed_s;
      answer.results.push_back(r);
    }
    return answer;
  }

  Process& start(std::vector<std::string> args, const std::string& tag) {
    background_.push_back(spawn(cafarm(std::move(args), true), dir_, tag));
    return background_.back();
  }

  Outcome cmd(std::vector<std::string> args, bool dds = false, double timeout_s = 120.0) {
    return run(cafarm(std::move(args), dds), dir_, timeout_s);
  }

  // First value of a one-column query through `cafarm query` (-1 on error).
  long long value(const std::string& db, const std::string& sql) {
    const Outcome o = cmd({"query", "--db", db, sql});
    if (o.status != 0) return -1;
    const auto nl = o.out.find('\n');
    if (nl == std::string::npos) return -1;
    try {
      return std::stoll(o.out.substr(nl + 1));
    } catch (...) {
      return -1;
    }
  }

  std::string sim_digest(const std::string& sweep_file) {
    const Outcome o = cmd({"simulate", "--sweep", sweep_file, "--digest"});
    EXPECT_EQ(o.status, 0) << o.err;
    return trim(o.out);
  }

  std::string digest(const std::string& db) {
    const Outcome o = cmd({"digest", "--db", db});
    EXPECT_EQ(o.status, 0) << o.err;
    return trim(o.out);
  }

  void expect_exactly_one_result_per_job(const std::string& db, long long jobs) {
    EXPECT_EQ(value(db, "SELECT count(*) FROM results"), jobs);
    EXPECT_EQ(value(db, "SELECT count(DISTINCT job) FROM results"), jobs);
    EXPECT_EQ(value(db, "SELECT count(*) FROM jobs WHERE state NOT IN ('done', 'failed')"), 0);
    EXPECT_EQ(value(db, "SELECT count(*) FROM jobs j LEFT JOIN results r USING (campaign_id, job) WHERE r.job IS NULL"), 0);
  }

  std::string dir_;
  std::string domain_;
  std::deque<Process> background_;
};

TEST_F(FarmE2E, OneAndThreeWorkersGiveTheInProcessDigest) {
  const std::string s = sweep("digest", 30, "\"none\", \"CAS-30-500\"");
  const std::string expected = sim_digest(s);
  ASSERT_EQ(expected.size(), 64u);
  for (const std::string workers : {"1", "3"}) {
    const std::string db = path("w" + workers + ".db");
    const Outcome o = cmd({"run", s, "--db", db, "--workers", workers, "--progress", "log"}, true, 150.0);
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_NE(o.out.find("CAS-30-500"), std::string::npos) << "metric table expected on stdout:\n" << o.out;
    // Workers of this host only: no warning about an unsecured farm across hosts.
    EXPECT_EQ(o.err.find("without DDS Security"), std::string::npos) << o.err;
    EXPECT_EQ(digest(db), expected) << workers << " workers";
    expect_exactly_one_result_per_job(db, 60);
    EXPECT_EQ(value(db, "SELECT count(*) FROM encounters WHERE campaign_id = 1"), 30);
    EXPECT_EQ(value(db, "SELECT count(*) FROM metrics WHERE n = 30"), 2);
  }
}

// `cafarm trace --db` re-runs a stored job: for a job of each of the six
// outcome classes of Table 4.1 (the first 350 encounters of seed 1 hold them
// all under cooperative-1 and non-cooperative-1) and of the planning logic,
// the trace reproduces the stored result byte for byte and says so; a store
// whose result was altered is refused loudly.
TEST_F(FarmE2E, TraceOfAStoredJobOfEveryOutcomeClassReproducesItAndAnAlteredResultIsRefused) {
  const std::string s = path("trace.toml");
  write_file(s, "name = \"trace\"\nlogics = [\"CAS-30-500\", \"CAS-30-500-TP\"]\n[encounters]\ncount = 350\nseed = 1\n"
                "[[conditions]]\nname = \"cooperative-1\"\nnoise_level = 1.0\n"
                "[[conditions]]\nname = \"non-cooperative-1\"\nfield_of_regard = true\nnoise_level = 1.0\n");
  const std::string db = path("trace.db");
  const Outcome run = cmd({"run", s, "--db", db, "--workers", "2", "--progress", "log"}, true, 170.0);
  ASSERT_EQ(run.status, 0) << run.err;
  std::vector<long long> jobs;
  for (const char* outcome : {"CR", "CD", "FA", "MD", "IN", "LA"}) {
    const long long job = value(db, std::string("SELECT min(job) FROM results WHERE outcome = '") + outcome + "'");
    ASSERT_GE(job, 0) << "no " << outcome << " in the campaign";
    jobs.push_back(job);
  }
  jobs.push_back(value(db, "SELECT min(r.job) FROM results r JOIN jobs j USING (campaign_id, job) JOIN logics l "
                           "ON l.campaign_id = j.campaign_id AND l.logic_id = j.logic_id "
                           "WHERE l.name = 'CAS-30-500-TP' AND r.alert = 1"));
  for (const long long job : jobs) {
    const std::string out = path("job" + std::to_string(job) + ".json");
    const Outcome t = cmd({"trace", "--db", db, "--job", std::to_string(job), "--format", "json", "--output", out});
    ASSERT_EQ(t.status, 0) << t.err;
    EXPECT_NE(t.err.find("identical to the stored result"), std::string::npos) << t.err;
    const nlohmann::json j = nlohmann::json::parse(read_file(out));
    const Outcome stored = cmd({"query", "--db", db, "SELECT outcome FROM results WHERE job = " + std::to_string(job)});
    EXPECT_EQ(trim(stored.out), "outcome\n" + j.at("result").at("outcome").get<std::string>()) << job;
  }
  const Outcome beyond = cmd({"trace", "--db", db, "--job", "1400"});
  EXPECT_NE(beyond.status, 0);
  EXPECT_NE(beyond.err.find("allowed 0..1399"), std::string::npos) << beyond.err;

  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(h, "UPDATE results SET conflicts = conflicts + 9 WHERE job = 7",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(h);
  const Outcome altered = cmd({"trace", "--db", db, "--job", "7", "--output", path("altered.csv")});
  EXPECT_EQ(altered.status, 1);
  EXPECT_NE(altered.err.find("does not reproduce its stored result"), std::string::npos) << altered.err;
}

// A result is a function of its spec and of the code that ran it: a worker
// of another cafarm build (WorkerStatus.build, protocol 5) gets no job, the
// coordinator says why, and the campaign completes on the worker of its own
// build with the in-process digest.
TEST_F(FarmE2E, AWorkerOfAnotherBuildGetsNoJobAndTheCampaignEndsWithTheInProcessDigest) {
  const std::string s = sweep("other-build", 40, "\"CAS-30-500\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("other-build.db");
  const bus::BusOptions options = test_bus();
  const std::string other_build = "0.0.1 (git 000000000000)";
  bus::WorkerEndpoint stranger("other-build-worker", options);
  bus::WorkerStatus status = announced("other-build-worker", "elsewhere", 4242);
  status.build = other_build;
  stranger.publish_status(status);
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  // Only once the coordinator has said why it leaves the stranger alone does a worker of its own build start.
  const std::string said = "runs cafarm " + other_build;
  ASSERT_TRUE(eventually([&] { return coordinator.err().find(said) != std::string::npos; }, 30.0)) << coordinator.err();
  start({"worker", "--idle-exit", "5"}, "worker");
  ASSERT_EQ(wait_exit(coordinator, 120.0), 0) << coordinator.err();
  EXPECT_NE(coordinator.err().find("a campaign's results come from one build"), std::string::npos) << coordinator.err();
  EXPECT_EQ(digest(db), expected);
  EXPECT_TRUE(stranger.wait_jobs(0.5).empty()) << "a worker of another build was handed jobs";
  EXPECT_EQ(value(db, "SELECT count(*) FROM workers WHERE worker_id = 'other-build-worker'"), 0);
  EXPECT_EQ(value(db, "SELECT count(*) FROM workers"), 1);
}

// A worker host whose data is missing refuses to join instead of taking jobs
// and failing them: the campaign completes on the healthy worker, nothing failed.
TEST_F(FarmE2E, AWorkerWithoutItsDataRefusesToJoinAndTheCampaignCompletesOnTheHealthyOne) {
  const std::string s = sweep("no-data", 40, "\"CAS-30-500\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("no-data.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  background_.push_back(spawn({"env", "CAFARM_DATA_DIR=" + path("nowhere"), CAFARM_BIN, "worker", "--domain", domain_},
                              dir_, "broken-worker"));
  Process& broken = background_.back();
  EXPECT_EQ(wait_exit(broken, 30.0), 1) << "a worker without data must exit 1 at start";
  EXPECT_NE(broken.err().find("CAFARM_DATA_DIR"), std::string::npos) << broken.err();
  start({"worker", "--idle-exit", "5"}, "worker");
  ASSERT_EQ(wait_exit(coordinator, 120.0), 0) << coordinator.err();
  EXPECT_EQ(digest(db), expected);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE error IS NOT NULL"), 0);
  EXPECT_EQ(value(db, "SELECT count(*) FROM workers"), 1) << "the broken worker never announced itself";
}

// Failures are loud: a campaign that ends with failed jobs exits 3 from the
// coordinator and from `report`, and `status` lists the jobs with their errors.
TEST_F(FarmE2E, ACampaignWithFailedJobsExitsThreeAndStatusListsThem) {
  const std::string s = sweep("failing", 20, "\"CAS-30-500\"");
  const std::string db = path("failing.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  Process& failing = start({"worker", "--fail-every", "4", "--idle-exit", "5"}, "worker");
  EXPECT_EQ(wait_exit(coordinator, 120.0), 3) << coordinator.err();
  EXPECT_NE(coordinator.err().find("finished with 5 failed job(s) of 20"), std::string::npos) << coordinator.err();
  const Outcome report = cmd({"report", "--db", db, "--html", path("failing.html")});
  EXPECT_EQ(report.status, 3) << report.err;
  EXPECT_NE(report.out.find("CAS-30-500"), std::string::npos) << "the table is still printed:\n" << report.out;
  // The HTML report is written all the same and lists the failed jobs with their errors.
  const std::string html = read_file(path("failing.html"));
  EXPECT_NE(html.find("5 jobs failed"), std::string::npos);
  EXPECT_NE(html.find("deliberate failure"), std::string::npos);
  const Outcome status = cmd({"status", "--db", db});
  EXPECT_EQ(status.status, 0) << status.err;
  EXPECT_NE(status.out.find("deliberate failure"), std::string::npos) << status.out;
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE error IS NOT NULL"), 5);

  // resume --retry-failed runs them again on a healthy worker: complete, nothing failed.
  kill(failing.pid, SIGTERM);
  EXPECT_EQ(wait_exit(failing, 10.0), 0);
  const Outcome retried = cmd({"resume", "--db", db, "--retry-failed", "--workers", "1"}, true, 120.0);
  ASSERT_EQ(retried.status, 0) << retried.err;
  EXPECT_NE(retried.err.find("5 failed job(s) to run again"), std::string::npos) << retried.err;
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE error IS NOT NULL"), 0);
  EXPECT_EQ(digest(db), sim_digest(s));
}

// `report --html` writes one self-contained file (no external resource) with
// the provenance (the digest equal to `cafarm digest`), the metric table and
// the figures the sweep supports; `--figures` the same figures as PNG and SVG;
// headless Chromium opens the HTML with no console message and draws a
// non-blank page. For the default campaign (examples/default.toml, the README's
// first command) and for a sweep with several logics and noise levels plus the
// planner's case statistics (every figure). Chromium's part is skipped, saying
// so, where Chromium is not installed.
TEST_F(FarmE2E, HtmlReportIsSelfContainedAndOpensInChromium) {
  const std::string several = sweep("report", 40, "\"none\", \"CAS-30-500\", \"CAS-15-500\"",
                                    "[[conditions]]\nname = \"cooperative-2\"\nnoise_level = 2.0\n"
                                    "[[conditions]]\nname = \"cooperative-4\"\nnoise_level = 4.0\n");
  const Outcome cases = cmd({"bench", "planner", "--solver", "sqp", "--cold-only", "--quiet", "--per-case", path("cases.csv")});
  ASSERT_EQ(cases.status, 0) << cases.err;
  const bool chromium = shell("command -v chromium").exit_code == 0;
  struct Case {
    std::string name, sweep_file;
    std::vector<std::string> figures;
  };
  const std::vector<Case> runs = {
      {"default", std::string(CAFARM_SOURCE_DIR) + "/examples/default.toml", {"nmac-composition", "feedback", "coc-sc"}},
      {"several", several, {"nmac-composition", "soc", "noise", "feedback", "coc-sc", "planner"}}};
  for (const Case& c : runs) {
    const std::string db = path(c.name + ".db"), html_file = path(c.name + ".html"), figures = path(c.name + "-figures");
    const Outcome run = cmd({"run", c.sweep_file, "--db", db, "--workers", "2", "--progress", "none"}, true, 150.0);
    ASSERT_EQ(run.status, 0) << c.name << ": " << run.err;
    std::vector<std::string> report_args = {"report", "--db", db, "--html", html_file, "--figures", figures};
    if (c.name == "several") report_args.insert(report_args.end(), {"--planner-cases", path("cases.csv")});
    const Outcome report = cmd(report_args);
    ASSERT_EQ(report.status, 0) << c.name << ": " << report.err << report.out;
    const std::string html = read_file(html_file);
    for (const char* part : {"<!DOCTYPE html>", "id=\"provenance\"", "id=\"metric-table\"", "No job failed.", "created by"})
      EXPECT_NE(html.find(part), std::string::npos) << c.name << ": " << part;
    // The emergencies come after the figures, folded (issue 27 item 4: 8 rows per configuration pushed them down).
    const std::size_t emergencies = html.find("<h2>Emergencies");
    EXPECT_LT(html.find("id=\"figure-nmac-composition\""), emergencies) << c.name;
    EXPECT_NE(html.find("<details><summary>Pr(NM | E)", emergencies), std::string::npos) << c.name;
    EXPECT_NE(html.find(digest(db)), std::string::npos) << c.name << ": the results digest is in the provenance";
    // Self-contained: every src is inline data, nothing refers to the network.
    for (std::size_t at = html.find("src=\""); at != std::string::npos; at = html.find("src=\"", at + 1))
      EXPECT_EQ(html.compare(at, 10, "src=\"data:"), 0) << html.substr(at, 60);
    EXPECT_EQ(html.find("http://"), std::string::npos) << c.name;
    EXPECT_EQ(html.find("https://"), std::string::npos) << c.name;
    for (const std::string& f : c.figures) {
      EXPECT_NE(html.find("id=\"figure-" + f + "\""), std::string::npos) << c.name << ": " << f;
      for (const char* ext : {".png", ".svg"}) {
        struct stat st {};
        EXPECT_EQ(stat((figures + "/" + f + ext).c_str(), &st), 0) << c.name << ": " << f << ext;
        EXPECT_GT(st.st_size, 1000) << c.name << ": " << f << ext;
      }
    }
    if (!chromium) continue;
    const std::string shot = path(c.name + ".png");
    // Networking disabled: as root the whole test runs in a network namespace with only `lo`
    // (FarmEnvironment); otherwise Chromium gets one of its own (an unprivileged user and network
    // namespace) where the kernel allows it. Always: no proxy, no name resolves, no background
    // networking, so the report cannot fetch anything even in the host's namespace.
    const std::string private_net =
        g_private_network || shell("unshare -r -n true").exit_code != 0 ? "" : "unshare -r -n ";
    const CliRun browser = shell(private_net + "chromium --headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 "
                                 "--no-proxy-server --host-resolver-rules='MAP * ~NOTFOUND' "
                                 "--disable-background-networking --disable-component-update --disable-sync "
                                 "--window-size=1280,1600 --screenshot=" + shot + " file://" + html_file);
    ASSERT_EQ(browser.exit_code, 0) << browser.out;
    // No console message from the report. Chromium's own pages (source
    // chrome://...) may log under load ("Slow network is detected"); those are not the report's.
    std::istringstream log(browser.out);
    for (std::string line; std::getline(log, line);)
      if (line.find(":CONSOLE") != std::string::npos && line.find("source: chrome://") == std::string::npos)
        ADD_FAILURE() << c.name << ": console message: " << line;
    // Non-blank: the screenshot has more than one colour.
    const CliRun pixels = shell("/usr/bin/python3 -c \"import matplotlib.image as m, sys; a = m.imread(sys.argv[1]); "
                                "print(float(a[..., :3].std()))\" " + shot);
    ASSERT_EQ(pixels.exit_code, 0) << pixels.out;
    EXPECT_GT(std::stod(pixels.out), 0.05) << c.name << ": the screenshot is blank";
    // Issue 27 item 4: at 1400 px the metric table fits the page (no column
    // behind a scrollbar): a copy of the report with a probe script that
    // records the table box's widths, read back from the DOM Chromium dumps.
    const std::string probe_file = path(c.name + "-probe.html");
    std::string probe = html;
    probe.insert(probe.rfind("</body>"),
                 "<script>const box = document.getElementById('metric-table').parentElement;"
                 "document.body.setAttribute('data-widths', box.scrollWidth + ' ' + box.clientWidth);</script>");
    write_file(probe_file, probe);
    const CliRun dom = shell("chromium --headless --no-sandbox --disable-gpu --window-size=1400,900 --dump-dom file://" +
                             probe_file + " 2>/dev/null");
    ASSERT_EQ(dom.exit_code, 0) << dom.out.substr(0, 500);
    const std::size_t at = dom.out.find("data-widths=\"");
    ASSERT_NE(at, std::string::npos) << c.name << ": no probe result in " << dom.out.substr(0, 300);
    std::istringstream widths(dom.out.substr(at + 13));
    int scroll_width = 0, client_width = 0;
    widths >> scroll_width >> client_width;
    EXPECT_GT(client_width, 1000) << c.name;
    EXPECT_LE(scroll_width, client_width) << c.name << ": the metric table is wider than the page at 1400 px";
  }
  if (!chromium) GTEST_SKIP() << "chromium is not installed (deploy/install-deps.sh installs it): the report was checked, not opened";
}

// Issue 12, item 2: two `cafarm run` on one machine and one domain each get a
// farm of their own (BusOptions::farm, from the campaign token): neither sees
// the other's workers or results, both give the in-process digest.
TEST_F(FarmE2E, TwoRunsOnOneDomainNeverShareWorkers) {
  const std::string a = sweep("run-a", 60, "\"CAS-30-500\", \"none\"");
  const std::string b = sweep("run-b", 60, "\"CAS-30-500@2Hz\", \"none\"");
  Process& run_a = start({"run", a, "--db", path("a.db"), "--workers", "1", "--progress", "log"}, "run-a");
  Process& run_b = start({"run", b, "--db", path("b.db"), "--workers", "1", "--progress", "log"}, "run-b");
  ASSERT_EQ(wait_exit(run_a, 120.0), 0) << run_a.err();
  ASSERT_EQ(wait_exit(run_b, 120.0), 0) << run_b.err();
  for (const auto& [db, file, run] : {std::tuple{path("a.db"), a, &run_a}, std::tuple{path("b.db"), b, &run_b}}) {
    EXPECT_EQ(run->err().find("another campaign"), std::string::npos) << run->err();
    EXPECT_EQ(value(db, "SELECT count(*) FROM workers"), 1) << "only its own worker: " << db;
    EXPECT_EQ(value(db, "SELECT rejected FROM campaigns"), 0) << db;
    EXPECT_EQ(digest(db), sim_digest(file));
  }
  // Both on one new store at once: each adds its campaign, none sees the other's results.
  const std::string shared = path("shared.db");
  Process& first = start({"run", a, "--db", shared, "--workers", "1", "--progress", "log"}, "shared-a");
  Process& second = start({"run", b, "--db", shared, "--workers", "1", "--progress", "log"}, "shared-b");
  ASSERT_EQ(wait_exit(first, 120.0), 0) << first.err();
  ASSERT_EQ(wait_exit(second, 120.0), 0) << second.err();
  EXPECT_EQ(value(shared, "SELECT count(*) FROM campaigns"), 2);
  EXPECT_EQ(value(shared, "SELECT sum(rejected) FROM campaigns"), 0);
  for (const std::string& name : {std::string("run-a"), std::string("run-b")}) {
    const long long id = value(shared, "SELECT campaign_id FROM campaigns WHERE name = '" + name + "'");
    const Outcome d = cmd({"digest", "--db", shared, "--campaign", std::to_string(id)});
    ASSERT_EQ(d.status, 0) << d.err;
    EXPECT_EQ(trim(d.out), sim_digest(name == "run-a" ? a : b)) << name;
  }
}

// Issue 26, item 6: coordinators creating one new store at once make one
// campaign of their sweep: the look for an unfinished campaign of it is made
// inside the write transaction that creates, so one wins and every other
// refuses with the `resume` hint (before: two campaigns in 1 of 8 trials).
TEST_F(FarmE2E, ConcurrentCreatorsOfOneNewStoreMakeOneCampaign) {
  // Enough encounters that the creating transaction (their rows and the job rows) takes a while.
  const std::string s = sweep("race", 5000, "\"none\"");
  constexpr int kCreators = 8;
  for (int trial = 0; trial < 6; ++trial) {
    const std::string db = path("race-" + std::to_string(trial) + ".db");
    std::vector<Process*> creators;
    // Standalone coordinators with no worker on the domain: the winner waits, the others exit.
    for (int k = 0; k < kCreators; ++k)
      creators.push_back(&start({"coordinator", s, "--db", db, "--progress", "log"}, "creator"));
    std::vector<int> status(kCreators, -1000);
    int exited = 0;
    eventually(
        [&] {
          for (int k = 0; k < kCreators; ++k) {
            int raw = 0;
            if (creators[k]->pid > 0 && waitpid(creators[k]->pid, &raw, WNOHANG) == creators[k]->pid) {
              creators[k]->pid = -1;
              status[k] = WIFEXITED(raw) ? WEXITSTATUS(raw) : -WTERMSIG(raw);
              ++exited;
            }
          }
          return exited >= kCreators - 1;
        },
        60.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // time for a second winner to show
    int running = 0;
    for (int k = 0; k < kCreators; ++k) {
      if (creators[k]->pid > 0) {
        ++running;
        stop(*creators[k]);
        continue;
      }
      EXPECT_NE(status[k], 0) << "trial " << trial << ": a second creator made a campaign";
      EXPECT_NE(creators[k]->err().find("unfinished (0 of 5000 jobs): continue it with `cafarm resume --db " + db),
                std::string::npos)
          << "trial " << trial << ": " << creators[k]->err();
    }
    EXPECT_EQ(running, 1) << "trial " << trial;
    EXPECT_EQ(value(db, "SELECT count(*) FROM campaigns"), 1) << "trial " << trial;
  }
}

// Issue 26, item 8: names with terminal escape sequences are printed escaped
// by `run`, `report` and `status` (one helper, core/printable.hpp), never
// raw; the store and `query` keep them as they are.
TEST_F(FarmE2E, ControlCharactersInNamesAreEscapedInHumanOutput) {
  const std::string s = path("escape.toml");
  write_file(s, "name = \"esc\\u001b[2J\"\nlogics = [\"none\", {name = \"l\\u001b]0;title\\u0007\", kind = \"none\"}]\n"
                "[encounters]\ncount = 3\nseed = 11\n[[conditions]]\nname = \"c\\u001b[31m\\u009b2J\"\n");
  const std::string db = path("escape.db");
  const Outcome ran = cmd({"run", s, "--db", db, "--workers", "1", "--progress", "log"}, true);
  ASSERT_EQ(ran.status, 0) << ran.err;
  const Outcome report = cmd({"report", "--db", db});
  ASSERT_EQ(report.status, 0) << report.err;
  const Outcome status = cmd({"status", "--db", db});
  ASSERT_EQ(status.status, 0) << status.err;
  for (const auto& [what, text] : {std::pair{"run", ran.out + ran.err}, std::pair{"report", report.out},
                                   std::pair{"status", status.out}}) {
    EXPECT_EQ(text.find('\x1b'), std::string::npos) << what << ":\n" << text;
    EXPECT_EQ(text.find("\xc2\x9b"), std::string::npos) << what << ":\n" << text;
    EXPECT_EQ(text.find('\x07'), std::string::npos) << what << ":\n" << text;
  }
  EXPECT_NE(report.out.find("c\\e[31m\\u009b2J"), std::string::npos) << report.out;
  EXPECT_NE(report.out.find("l\\e]0;title\\x07"), std::string::npos) << report.out;
  EXPECT_NE(status.out.find("'esc\\e[2J'"), std::string::npos) << status.out;
  EXPECT_EQ(value(db, "SELECT count(*) FROM conditions WHERE name = 'c' || char(27) || '[31m' || char(155) || '2J'"), 1);
}

// Issue 14, item 3: a campaign bigger than one coordinator runs as parts,
// each with a coordinator, workers and a store of its own (here two at once on
// one domain), and `cafarm merge` joins their stores into the whole campaign:
// the in-process digest. A missing part's jobs are pending in the merged store
// and `cafarm resume` runs them; bad --part values and bad merges change nothing.
TEST_F(FarmE2E, ACampaignRunAsPartsByTwoCoordinatorsMergesIntoTheInProcessDigest) {
  const std::string s = sweep("parts", 60, "\"CAS-30-500\", \"none\"");
  const std::string expected = sim_digest(s);
  for (const std::string bad : {"3/2", "0/2", "1/61", "half"}) {
    const Outcome o = cmd({"run", s, "--db", path("bad.db"), "--part", bad, "--workers", "1"}, true);
    EXPECT_NE(o.status, 0) << bad;
    EXPECT_NE(o.err.find("--part: '" + bad + "'"), std::string::npos) << o.err;
    EXPECT_FALSE(std::filesystem::exists(path("bad.db"))) << bad;
  }
  Process& one = start({"run", s, "--db", path("part1.db"), "--part", "1/2", "--workers", "1", "--progress", "log"}, "part1");
  Process& two = start({"run", s, "--db", path("part2.db"), "--part", "2/2", "--workers", "1", "--progress", "log"}, "part2");
  ASSERT_EQ(wait_exit(one, 150.0), 0) << one.err();
  ASSERT_EQ(wait_exit(two, 150.0), 0) << two.err();
  EXPECT_NE(one.err().find("part 1/2: encounters 0..29"), std::string::npos) << one.err();
  for (const std::string& db : {path("part1.db"), path("part2.db")}) {
    expect_exactly_one_result_per_job(db, 60);
    EXPECT_EQ(value(db, "SELECT count(*) FROM encounters"), 30);
    EXPECT_EQ(value(db, "SELECT count(*) FROM metrics WHERE n = 30"), 2);
    const Outcome status = cmd({"status", "--db", db});
    ASSERT_EQ(status.status, 0) << status.err;
    EXPECT_NE(status.out.find("of every (condition, logic), 60 of 120 jobs"), std::string::npos) << status.out;
    const Outcome d = cmd({"digest", "--db", db});
    ASSERT_EQ(d.status, 0) << d.err;
    EXPECT_NE(trim(d.out), expected);
    EXPECT_NE(d.err.find("covers that part's jobs only"), std::string::npos) << d.err;
  }
  EXPECT_EQ(value(path("part2.db"), "SELECT min(encounter_index) FROM jobs"), 30);
  // A job of the other part is traced from its spec, and says there is nothing stored to compare.
  const Outcome other = cmd({"trace", "--db", path("part1.db"), "--job", "45", "--output", path("j45.csv")});
  EXPECT_EQ(other.status, 0) << other.err;
  EXPECT_NE(other.err.find("job 45 is not in part 1/2"), std::string::npos) << other.err;

  const Outcome merged = cmd({"merge", "--db", path("whole.db"), path("part2.db"), path("part1.db")});
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_NE(merged.err.find("120 of 120 jobs recorded"), std::string::npos) << merged.err;
  EXPECT_EQ(digest(path("whole.db")), expected);
  expect_exactly_one_result_per_job(path("whole.db"), 120);
  EXPECT_EQ(value(path("whole.db"), "SELECT count(*) FROM metrics WHERE n = 60"), 2);
  EXPECT_EQ(value(path("whole.db"), "SELECT count(*) FROM encounters"), 60);
  EXPECT_EQ(value(path("whole.db"), "SELECT count(*) FROM campaigns WHERE part IS NULL AND finished_at IS NOT NULL"), 1);
  const Outcome report = cmd({"report", "--db", path("whole.db")});
  EXPECT_EQ(report.status, 0) << report.err;

  // Only part 2: part 1's jobs wait, and resume runs them.
  const Outcome half = cmd({"merge", "--db", path("half.db"), path("part2.db")});
  ASSERT_EQ(half.status, 0) << half.err;
  EXPECT_NE(half.err.find("missing part(s) 1/2"), std::string::npos) << half.err;
  EXPECT_EQ(value(path("half.db"), "SELECT count(*) FROM jobs WHERE state = 'pending'"), 60);
  const Outcome resumed = cmd({"resume", "--db", path("half.db"), "--workers", "1", "--progress", "log"}, true, 150.0);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(digest(path("half.db")), expected);
  expect_exactly_one_result_per_job(path("half.db"), 120);

  // A part twice, and the merged store as its own input: refused, nothing written.
  const Outcome twice = cmd({"merge", "--db", path("twice.db"), path("part1.db"), path("part1.db")});
  EXPECT_NE(twice.status, 0);
  EXPECT_NE(twice.err.find("part 1/2 is in both"), std::string::npos) << twice.err;
  EXPECT_FALSE(std::filesystem::exists(path("twice.db")));
  const Outcome itself = cmd({"merge", "--db", path("whole.db"), path("whole.db")});
  EXPECT_NE(itself.status, 0);
  EXPECT_NE(itself.err.find("is the store merged into"), std::string::npos) << itself.err;
  EXPECT_EQ(value(path("whole.db"), "SELECT count(*) FROM campaigns"), 1);
}

// The parts of a campaign at two sites that share nothing but the sweep file:
// each a standalone `cafarm coordinator --part K/N` with a worker of its own
// on its own DDS domain, merged into the in-process digest. A bad --part is
// refused before any store exists.
TEST_F(FarmE2E, StandaloneCoordinatorsOfTwoPartsOnTheirOwnDomainsMergeIntoTheInProcessDigest) {
  const std::string s = sweep("site-parts", 40, "\"CAS-30-500\", \"none\"");
  const std::string expected = sim_digest(s);
  const Outcome bad = cmd({"coordinator", s, "--db", path("bad.db"), "--part", "2/1"}, true);
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("--part: '2/1'"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(path("bad.db")));
  // The second site's domain: outside the range the tests' own domains come from (e2e_support.hpp).
  const std::string site2_domain = std::to_string(kSecondSiteDomain);
  const std::vector<std::pair<std::string, std::string>> sites = {{"1/2", domain_}, {"2/2", site2_domain}};
  std::vector<Process*> coordinators;
  for (const auto& [part, domain] : sites) {
    const std::string tag = "site" + part.substr(0, 1);
    background_.push_back(spawn({CAFARM_BIN, "coordinator", s, "--db", path(tag + ".db"), "--part", part, "--domain",
                                 domain, "--progress", "log"},
                                dir_, tag + "-coordinator"));
    coordinators.push_back(&background_.back());
    background_.push_back(spawn({CAFARM_BIN, "worker", "--domain", domain, "--idle-exit", "5"}, dir_, tag + "-worker"));
  }
  for (Process* c : coordinators) ASSERT_EQ(wait_exit(*c, 150.0), 0) << c->err();
  EXPECT_NE(coordinators[1]->err().find("part 2/2"), std::string::npos) << coordinators[1]->err();
  for (const std::string& db : {path("site1.db"), path("site2.db")}) {
    expect_exactly_one_result_per_job(db, 40);
    EXPECT_EQ(value(db, "SELECT count(*) FROM workers"), 1) << db << ": each site's own worker only";
  }
  const Outcome merged = cmd({"merge", "--db", path("whole.db"), path("site1.db"), path("site2.db")});
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(digest(path("whole.db")), expected);
  expect_exactly_one_result_per_job(path("whole.db"), 80);
  EXPECT_EQ(value(path("whole.db"), "SELECT count(*) FROM workers"), 2);
}

// Two standalone coordinators on the shared farm and one worker: the worker
// announces the campaign it works for (WorkerStatus::campaign), and the
// second coordinator hands it nothing until the first is done with it.
TEST_F(FarmE2E, ACoordinatorNeverUsesAWorkerOfAnotherCampaign) {
  const std::string a = sweep("busy-a", 300, "\"CAS-30-500\"");
  const std::string b = sweep("busy-b", 20, "\"none\"");
  Process& coordinator_a = start({"coordinator", a, "--db", path("a.db"), "--progress", "none"}, "coord-a");
  Process& worker = start({"worker", "--idle-exit", "30"}, "worker");
  // Once the worker works for A, B starts on its own store.
  ASSERT_TRUE(eventually([&] { return value(path("a.db"), "SELECT count(*) FROM results") > 0; }, 60.0));
  Process& coordinator_b = start({"coordinator", b, "--db", path("b.db"), "--progress", "none"}, "coord-b");
  ASSERT_EQ(wait_exit(coordinator_a, 120.0), 0) << coordinator_a.err();
  ASSERT_EQ(wait_exit(coordinator_b, 120.0), 0) << coordinator_b.err();
  // Every result of B came after A's last one (the same worker, only once it was free).
  const Outcome a_last = cmd({"query", "--db", path("a.db"), "SELECT max(finished_at) FROM results"});
  const Outcome b_first = cmd({"query", "--db", path("b.db"), "SELECT min(finished_at) FROM results"});
  ASSERT_EQ(a_last.status, 0);
  ASSERT_EQ(b_first.status, 0);
  const double a_done = std::stod(a_last.out.substr(a_last.out.find('\n') + 1));
  const double b_start = std::stod(b_first.out.substr(b_first.out.find('\n') + 1));
  EXPECT_GT(b_start, a_done) << "B got the worker while it worked for A";
  EXPECT_EQ(digest(path("a.db")), sim_digest(a));
  EXPECT_EQ(digest(path("b.db")), sim_digest(b));
  stop(worker);
}

// Issue 12, item 6: a coordinator stalled (SIGSTOP: Ctrl-Z, a VM pause) for
// longer than the workers' liveliness lease declares them lost; their
// heartbeats bring them back, and the campaign finishes with the in-process
// digest. Five stalls of each length (the hang was intermittent).
class CoordinatorStall : public FarmE2E, public ::testing::WithParamInterface<int> {};

TEST_P(CoordinatorStall, FinishesWithTheInProcessDigest) {
  const int stall_s = GetParam();
  const std::string s = sweep("stall", 120, "\"CAS-30-500-TP\"");
  const std::string expected = sim_digest(s);
  int losses = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const std::string db = path("stall-" + std::to_string(attempt) + ".db");
    Process& run = start({"run", s, "--db", db, "--workers", "2", "--progress", "log"}, "run");
    ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") > 0; }, 60.0)) << run.err();
    kill(run.pid, SIGSTOP);
    std::this_thread::sleep_for(std::chrono::seconds(stall_s));
    kill(run.pid, SIGCONT);
    ASSERT_EQ(wait_exit(run, 120.0), 0) << "stall of " << stall_s << " s, attempt " << attempt << ":\n" << run.err();
    EXPECT_EQ(digest(db), expected) << "attempt " << attempt;
    // The property named: a worker the stalled coordinator declared lost came back (joined again).
    const std::string log = run.err();
    const std::string lost = " lost (no liveliness)";
    for (std::size_t at = log.find(lost); at != std::string::npos; at = log.find(lost, at + 1)) {
      const std::size_t name = log.rfind("worker ", at);
      ASSERT_NE(name, std::string::npos) << log;
      const std::string id = log.substr(name + 7, at - name - 7);
      ++losses;
      EXPECT_NE(log.find("worker " + id + " joined", at), std::string::npos)
          << "attempt " << attempt << ": " << id << " lost and never re-admitted:\n" << log;
    }
  }
  // The stalls outlast the workers' 1 s liveliness lease: the loss happened (else the test shows nothing).
  EXPECT_GT(losses, 0) << "no stall of " << stall_s << " s made the coordinator declare a worker lost";
}

INSTANTIATE_TEST_SUITE_P(Seconds, CoordinatorStall, ::testing::Values(2, 5, 12));

// Issue 13, item 3: a job with a 100 kB logic name published into a worker's
// partition (a stranger playing coordinator) gets an error result naming the
// limit, and the worker lives on to run a real campaign.
TEST_F(FarmE2E, AnOversizedJobGetsAnErrorResultAndTheWorkerSurvives) {
  const bus::BusOptions options = test_bus();
  Process& worker = start({"worker", "--id", "target-worker"}, "worker");
  bus::CoordinatorEndpoint rogue(options);
  ASSERT_TRUE(eventually([&] {
    rogue.wait(0.1);
    rogue.take_status();
    return rogue.ready_for("target-worker");
  }, 30.0)) << worker.err();
  JobSpec spec;
  spec.logic = "CAS-" + std::string(100000, '1') + "-500";
  bus::JobBatch batch;
  batch.worker_id = "target-worker";
  batch.campaign = "rogue-campaign";
  batch.lease_id = 1;
  batch.specs.push_back(nlohmann::json(spec).dump());
  batch.jobs.push_back({0, 0, 0});
  rogue.send_jobs(batch);
  std::vector<bus::ResultBatch> answers;
  ASSERT_TRUE(eventually([&] {
    rogue.wait(0.1);
    for (auto& b : rogue.take_results()) answers.push_back(std::move(b));
    return !answers.empty();
  }, 30.0)) << worker.err();
  ASSERT_EQ(answers.front().results.size(), 1u);
  EXPECT_FALSE(answers.front().results.front().ok);
  EXPECT_NE(answers.front().results.front().error.find("allowed at most " + std::to_string(bus::kMaxSpecText)), std::string::npos)
      << answers.front().results.front().error;
  // Still serving: a real campaign completes on it.
  const std::string s = sweep("after-rogue", 20, "\"CAS-30-500\"");
  const Outcome run = cmd({"coordinator", s, "--db", path("after.db"), "--progress", "none"}, true, 60.0);
  EXPECT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(digest(path("after.db")), sim_digest(s));
  stop(worker);
}

// Issue 13, item 4: silent "workers" (announced, never answering) get one job
// each on probation and lose it after the cost-based lease; the real worker
// runs the campaign to the in-process digest, far sooner than the 600 s lease.
TEST_F(FarmE2E, SilentWorkersCannotHoldTheCampaign) {
  const std::string s = sweep("silent", 200, "\"CAS-30-500\"");
  const std::string db = path("silent.db");
  const bus::BusOptions options = test_bus();
  std::vector<std::unique_ptr<bus::WorkerEndpoint>> rogues;
  for (int i = 0; i < 12; ++i) {
    const std::string rid = "silent-" + std::to_string(i);
    rogues.push_back(std::make_unique<bus::WorkerEndpoint>(rid, options));
    rogues.back()->publish_status(announced(rid, "rogue", 1000 + i));
  }
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  Process& honest = start({"worker", "--id", "honest-worker"}, "honest");
  ASSERT_EQ(wait_exit(coordinator, 120.0), 0) << coordinator.err();
  // Counts, not wall time (ctest -j on 2 cores): each silent worker held one job on probation
  // at most, and lost it to its lease; every other job was handed out once.
  const long long reissues = value(db, "SELECT sum(attempts) - count(*) FROM jobs");
  EXPECT_GE(reissues, 1) << "no silent worker was given a job: the test shows nothing";
  EXPECT_LE(reissues, 12) << "the silent workers held more than one probation job each";
  EXPECT_EQ(value(db, "SELECT count(*) FROM jobs WHERE attempts > 2"), 0);
  EXPECT_NE(coordinator.err().find("lease expired"), std::string::npos) << coordinator.err();
  EXPECT_EQ(value(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 0);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id LIKE 'silent-%'"), 0);
  EXPECT_EQ(digest(db), sim_digest(s));
  stop(honest);
}

// Issue 13, item 4: a job that kills every worker it is given (a poison job)
// is recorded as failed after max_lost_holders (3) lost workers, with the
// reason; the rest of the campaign completes on the surviving worker.
TEST_F(FarmE2E, APoisonJobIsRecordedAsFailedAfterThreeLostWorkers) {
  const std::string s = sweep("poison", 30, "\"none\"");
  const std::string db = path("poison.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  for (int i = 0; i < 4; ++i) start({"worker", "--id", "w" + std::to_string(i), "--crash-on-encounter", "7"}, "w");
  EXPECT_EQ(wait_exit(coordinator, 120.0), 3) << coordinator.err();
  EXPECT_EQ(value(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 1);
  EXPECT_EQ(value(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 29);
  const Outcome status = cmd({"status", "--db", db});
  EXPECT_NE(status.out.find("was lost 3 times"), std::string::npos) << status.out;
}

// `run` interrupted by Ctrl-C exits 130 with a hint; a second `run` of the same
// sweep refuses and points to resume; the hint's command, as printed, starts
// the local workers `run` had and completes with the in-process digest.
TEST_F(FarmE2E, RunInterruptedThenResumedAsItsHintSaysCompletes) {
  const std::string s = sweep("hint", 60, "\"CAS-30-500-TP\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("hint.db");
  Process& run = start({"run", s, "--db", db, "--workers", "2", "--progress", "log"}, "run");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") >= 5; }, 60.0)) << run.err();
  ASSERT_LT(value(db, "SELECT count(*) FROM results"), 60) << "the campaign ended before the interrupt";
  kill(run.pid, SIGINT);
  ASSERT_EQ(wait_exit(run, 30.0), 130) << run.err();
  const std::string hint = "cafarm resume --db " + db;
  EXPECT_NE(run.err().find("continue with: " + hint), std::string::npos) << run.err();

  // status tells the truth: no coordinator, nothing running, the workers gone.
  const Outcome status = cmd({"status", "--db", db});
  ASSERT_EQ(status.status, 0) << status.err;
  EXPECT_NE(status.out.find("coordinator: none running (continue with: " + hint + ")"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find(" 0 running, "), std::string::npos) << status.out;
  EXPECT_EQ(status.out.find("  idle  "), std::string::npos) << "an exited worker shown as idle:\n" << status.out;
  EXPECT_EQ(status.out.find("  busy  "), std::string::npos) << "an exited worker shown as busy:\n" << status.out;

  const Outcome again = cmd({"run", s, "--db", db, "--workers", "2"}, true);
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.err.find("already holds campaign 1 of this sweep, unfinished"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find(hint), std::string::npos) << again.err;

  const Outcome resumed = cmd({"resume", "--db", db}, true, 150.0);  // the hint, on this test's domain
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("starting 2 local worker(s) as it did"), std::string::npos) << resumed.err;
  EXPECT_EQ(digest(db), expected);
  expect_exactly_one_result_per_job(db, 60);
}

// One live coordinator per campaign: `resume` while a coordinator runs the
// campaign refuses, naming it (it used to double the work); once that
// coordinator is killed, resume takes over at once and completes.
TEST_F(FarmE2E, ASecondCoordinatorOnALiveCampaignRefusesAndTakesOverWhenItIsGone) {
  const std::string s = sweep("lock", 30, "\"CAS-30-500\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("lock.db");
  Process& first = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM coordinator_locks") == 1; }, 30.0)) << first.err();
  const Outcome second = cmd({"resume", "--db", db, "--workers", "1"}, true, 60.0);
  EXPECT_EQ(second.status, 1) << second.err;
  EXPECT_NE(second.err.find("is being coordinated by"), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("pid " + std::to_string(first.pid)), std::string::npos) << second.err;
  EXPECT_EQ(value(db, "SELECT count(*) FROM results"), 0) << "the refused coordinator ran nothing";
  const Outcome status = cmd({"status", "--db", db});
  EXPECT_NE(status.out.find("coordinator: "), std::string::npos) << status.out;
  EXPECT_NE(status.out.find(" pid " + std::to_string(first.pid) + " (heard from"), std::string::npos) << status.out;
  kill(first.pid, SIGKILL);
  ASSERT_EQ(wait_exit(first, 10.0), -SIGKILL);
  const Outcome takeover = cmd({"resume", "--db", db, "--workers", "1"}, true, 120.0);
  ASSERT_EQ(takeover.status, 0) << takeover.err;
  EXPECT_EQ(digest(db), expected);
  EXPECT_EQ(value(db, "SELECT count(*) FROM coordinator_locks"), 0) << "the lock is released at the end";
}

// A worker whose every job fails cannot fail the campaign: its failed jobs go
// to the healthy worker, it is quarantined, and the campaign completes with
// nothing failed and the in-process digest.
TEST_F(FarmE2E, FailedJobsGoToAnotherWorkerAndAFailingWorkerIsQuarantined) {
  const std::string s = sweep("quarantine", 40, "\"CAS-30-500\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("quarantine.db");
  start({"worker", "--fail-every", "1", "--idle-exit", "8"}, "broken-worker");
  start({"worker", "--idle-exit", "8", "--throttle", "0.02"}, "worker");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  ASSERT_EQ(wait_exit(coordinator, 120.0), 0) << coordinator.err();
  const std::string log = coordinator.err();
  EXPECT_NE(log.find("re-issuing it to another worker"), std::string::npos) << log;
  EXPECT_NE(log.find("quarantined for this campaign"), std::string::npos) << log;
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE error IS NOT NULL"), 0);
  EXPECT_EQ(digest(db), expected);
}

TEST_F(FarmE2E, WorkerKilledMidCampaignStillCompletesWithTheSameDigest) {
  const std::string s = sweep("kill-worker", 60, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("kill-worker.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  std::vector<Process*> workers;
  for (int i = 0; i < 3; ++i) workers.push_back(&start({"worker", "--throttle", "0.1"}, "worker"));
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") >= 10; }, 60.0))
      << read_file(coordinator.err_path);
  ASSERT_LT(value(db, "SELECT count(*) FROM results"), 60) << "the campaign ended before the kill";
  kill(workers[0]->pid, SIGKILL);
  ASSERT_EQ(wait_exit(*workers[0], 5.0), -SIGKILL);
  const int status = wait_exit(coordinator, 90.0);
  const std::string log = coordinator.err();
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("lost"), std::string::npos) << "the coordinator should report the lost worker:\n" << log;
  expect_exactly_one_result_per_job(db, 60);
  EXPECT_EQ(digest(db), expected);
  for (int i = 1; i < 3; ++i) {
    kill(workers[i]->pid, SIGTERM);
    EXPECT_EQ(wait_exit(*workers[i], 10.0), 0) << "a worker stops cleanly on SIGTERM";
  }
}

TEST_F(FarmE2E, CoordinatorKilledThenResumedLosesAndDoublesNothing) {
  const std::string s = sweep("kill-coordinator", 60, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("kill-coordinator.db");
  std::vector<Process*> workers;
  for (int i = 0; i < 2; ++i) workers.push_back(&start({"worker", "--throttle", "0.08"}, "worker"));
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") >= 12; }, 60.0)) << coordinator.err();
  kill(coordinator.pid, SIGKILL);
  ASSERT_EQ(wait_exit(coordinator, 5.0), -SIGKILL);
  const long long before = value(db, "SELECT count(*) FROM results");
  ASSERT_LT(before, 60) << "the campaign ended before the kill";
  EXPECT_EQ(value(db, "SELECT count(*) FROM campaigns WHERE finished_at IS NULL"), 1);
  const Outcome resumed = cmd({"resume", "--db", db, "--progress", "log"}, true, 90.0);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  expect_exactly_one_result_per_job(db, 60);
  EXPECT_EQ(value(db, "SELECT count(*) FROM campaigns WHERE finished_at IS NULL"), 0);
  EXPECT_EQ(digest(db), expected);
  for (Process* w : workers) {
    kill(w->pid, SIGTERM);
    EXPECT_EQ(wait_exit(*w, 10.0), 0);
  }
}

TEST_F(FarmE2E, WorkersStartedBeforeTheCoordinatorAndJoiningLateBothTakeWork) {
  const std::string s = sweep("late", 60, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("late.db");
  Process& early = start({"worker", "--throttle", "0.1", "--id", "early-worker"}, "early");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") >= 8; }, 60.0)) << coordinator.err();
  ASSERT_LT(value(db, "SELECT count(*) FROM results"), 40) << "the campaign ran too far before the late worker";
  Process& late = start({"worker", "--throttle", "0.1", "--id", "late-worker"}, "late");
  ASSERT_EQ(wait_exit(coordinator, 90.0), 0) << coordinator.err();
  expect_exactly_one_result_per_job(db, 60);
  EXPECT_GT(value(db, "SELECT count(*) FROM results WHERE worker_id = 'early-worker'"), 0);
  EXPECT_GT(value(db, "SELECT count(*) FROM results WHERE worker_id = 'late-worker'"), 0);
  EXPECT_EQ(digest(db), expected);
  const Outcome status = cmd({"status", "--db", db});
  EXPECT_EQ(status.status, 0) << status.err;
  EXPECT_NE(status.out.find("late-worker"), std::string::npos) << status.out;
  stop(early);
  stop(late);
}

// A service restarted under the same worker id (SIGKILL, then at once a new
// process): the coordinator notices the new pid and re-issues the old
// process's jobs without waiting for the (600 s) job lease.
TEST_F(FarmE2E, WorkerRestartedUnderTheSameIdGetsItsJobsReissued) {
  const std::string s = sweep("restart", 40, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("restart.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log", "--lease", "600"}, "coordinator");
  Process& first = start({"worker", "--throttle", "0.1", "--id", "service-1"}, "first");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results") >= 5; }, 60.0)) << coordinator.err();
  kill(first.pid, SIGKILL);
  wait_exit(first, 5.0);
  Process& second = start({"worker", "--throttle", "0.01", "--id", "service-1"}, "second");
  ASSERT_EQ(wait_exit(coordinator, 60.0), 0) << coordinator.err();
  expect_exactly_one_result_per_job(db, 40);
  EXPECT_EQ(digest(db), expected);
  stop(second);
}

// A hung worker (alive on the bus, but each job takes far longer than the job
// lease): its jobs are re-issued when the lease expires, another worker
// finishes the campaign, and its late results count as duplicates only.
TEST_F(FarmE2E, ExpiredLeasesOfAHungWorkerAreReissued) {
  const std::string s = sweep("hung", 20, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("hung.db");
  Process& hung = start({"worker", "--throttle", "8", "--id", "hung-worker"}, "hung");
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log", "--lease", "2"}, "coordinator");
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM jobs WHERE state = 'leased'") > 0; }, 30.0))
      << coordinator.err();
  Process& healthy = start({"worker", "--id", "healthy-worker"}, "healthy");
  ASSERT_EQ(wait_exit(coordinator, 60.0), 0) << coordinator.err();
  EXPECT_NE(coordinator.err().find("lease expired"), std::string::npos) << coordinator.err();
  expect_exactly_one_result_per_job(db, 20);
  EXPECT_GT(value(db, "SELECT count(*) FROM jobs WHERE attempts > 1"), 0);
  EXPECT_EQ(digest(db), expected);
  stop(healthy);
  kill(hung.pid, SIGKILL);
}

// A worker that answers with results that do not match its jobs (another
// encounter, another campaign): the coordinator rejects and counts them, stores
// none, re-issues the jobs, and the campaign still ends with the right digest.
TEST_F(FarmE2E, MismatchedResultsAreRejectedAndTheJobsReissued) {
  const std::string s = sweep("rogue", 30, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("rogue.db");
  const bus::BusOptions options = test_bus();
  // Three rogue workers (each gets one job on probation), each answering with one forgery:
  // 0 another campaign's token; 1 another encounter's spec; 2 the right job with an
  // impossible result (issue 13: a CR with an NMAC and an alert, -5 conflicts, availability 7.5).
  std::vector<std::unique_ptr<bus::WorkerEndpoint>> rogues;
  std::vector<bus::WorkerStatus> statuses;
  for (int k = 0; k < 3; ++k) {
    rogues.push_back(std::make_unique<bus::WorkerEndpoint>("rogue-worker-" + std::to_string(k), options));
    const bus::WorkerStatus status = announced("rogue-worker-" + std::to_string(k), "test", getpid());
    rogues.back()->publish_status(status);
    statuses.push_back(status);
  }
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  std::size_t sent = 0;
  for (std::size_t k = 0; k < rogues.size(); ++k) {
    std::vector<bus::JobBatch> batches;
    ASSERT_TRUE(eventually([&] {
      for (auto& b : rogues[k]->wait_jobs(0.1)) batches.push_back(std::move(b));
      return !batches.empty();
    }, 30.0)) << coordinator.err();
    for (const bus::JobBatch& batch : batches) {
      bus::ResultBatch answer;
      answer.worker_id = statuses[k].worker_id;
      answer.campaign = k == 0 ? std::string("not-the-campaign") : batch.campaign;
      answer.lease_id = batch.lease_id;  // the lease holder, answering nonsense
      answer.specs_run = batch.specs;
      for (const bus::Job& job : batch.jobs) {
        bus::Result r;
        r.job_number = job.job_number;
        r.spec = job.spec;
        // k == 1: a result for another encounter than the job's
        r.encounter_index = k == 1 ? job.encounter_index + 1 : job.encounter_index;
        r.ok = true;
        if (k == 2) {
          r.result.nmac = r.result.alert = true;
          r.result.conflicts = -5;
          r.result.feedback_availability = 7.5;
        }
        answer.results.push_back(r);
        ++sent;
      }
      rogues[k]->publish_results(answer);
    }
  }
  for (std::size_t k = 0; k < rogues.size(); ++k) {
    rogues[k]->flush(2.0);
    rogues[k]->leave(statuses[k]);
  }
  Process& honest = start({"worker", "--id", "honest-worker"}, "honest");
  ASSERT_EQ(wait_exit(coordinator, 90.0), 0) << coordinator.err();
  expect_exactly_one_result_per_job(db, 30);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id LIKE 'rogue-worker%'"), 0);
  EXPECT_EQ(value(db, "SELECT rejected FROM campaigns"), static_cast<long long>(sent));
  EXPECT_NE(coordinator.err().find("rejected a result from rogue-worker"), std::string::npos) << coordinator.err();
  EXPECT_NE(coordinator.err().find("impossible result"), std::string::npos) << coordinator.err();
  // The rogues announce host "test", not this one: an unsecured farm across hosts is said loudly, once.
  const std::string warning = "of host test joined a farm without DDS Security";
  const std::size_t first = coordinator.err().find(warning);
  EXPECT_NE(first, std::string::npos) << coordinator.err();
  EXPECT_EQ(coordinator.err().find(warning, first + 1), std::string::npos) << coordinator.err();
  EXPECT_EQ(digest(db), expected);
  stop(honest);
}

// Issue 13, item 1: a participant that reads every job batch (partition "*")
// races each job with forged, plausible results: under its own worker id,
// with no lease and with the job's lease copied, and under the real worker's
// id with no lease and with a wrong one. A result counts only from the worker
// holding the job's lease, under that lease: nothing forged is stored, and
// the campaign finishes with the in-process digest.
TEST_F(FarmE2E, ForgedResultsRacingEveryJobAreNotStored) {
  const std::string s = sweep("race", 40, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("race.db");
  const bus::BusOptions options = test_bus();
  JobBatchSpy spy(options.domain);
  bus::WorkerEndpoint rogue("rogue-racer", options);  // never announced: it only answers other workers' jobs
  constexpr double kForgedElapsedS = 12345.0;         // marks a forged result in results.elapsed_s
  std::set<std::uint64_t> raced;
  std::string racer_error;
  std::atomic<bool> finished{false};
  // Answers every batch at once; the real worker takes 50 ms a job, so the forgeries arrive first.
  std::thread racer([&] {
    try {
      auto forge = [&](const bus::JobBatch& batch, const std::string& worker_id, std::uint64_t lease_id) {
        rogue.publish_results(answer_to(batch, worker_id, lease_id, kForgedElapsedS));
      };
      while (!finished.load()) {
        for (const bus::JobBatch& batch : spy.take(0.05)) {
          forge(batch, "rogue-racer", 0);
          forge(batch, "rogue-racer", batch.lease_id);
          forge(batch, batch.worker_id, 0);
          forge(batch, batch.worker_id, batch.lease_id + 1);
          for (const bus::Job& job : batch.jobs) raced.insert(job.job_number);
        }
      }
    } catch (const std::exception& e) {
      racer_error = e.what();
    }
  });
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  Process& honest = start({"worker", "--id", "honest-worker", "--throttle", "0.05"}, "honest");
  const int status = wait_exit(coordinator, 90.0);
  finished = true;
  racer.join();
  ASSERT_EQ(racer_error, "");
  ASSERT_EQ(status, 0) << coordinator.err();
  EXPECT_EQ(raced.size(), 40u) << "the rogue did not see every job";
  expect_exactly_one_result_per_job(db, 40);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE elapsed_s = 12345"), 0) << "forged results were stored";
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id <> 'honest-worker'"), 0);
  EXPECT_GT(value(db, "SELECT rejected FROM campaigns"), 0);
  EXPECT_NE(coordinator.err().find("rejected a result from rogue-racer: job"), std::string::npos) << coordinator.err();
  EXPECT_NE(coordinator.err().find("rejected a result from honest-worker: job"), std::string::npos) << coordinator.err();
  EXPECT_EQ(digest(db), expected);
  kill(honest.pid, SIGTERM);
  EXPECT_EQ(wait_exit(honest, 10.0), 0) << "the worker survives the race";
}

// --- DDS Security with roles (issue 13, item 2) ----------------------------------

bool have_openssl() { return std::system("command -v openssl >/dev/null 2>&1") == 0; }

// A campaign CA with the coordinator identity and `workers` (deploy/security/make-certs.sh).
bool make_identities(const std::string& dir, const std::string& workers) {
  return std::system((std::string(CAFARM_MAKE_CERTS) + " " + dir + " " + workers + " >/dev/null 2>&1").c_str()) == 0;
}

// Bad security settings are refused, naming the flag, before any store or DDS is touched.
TEST_F(FarmE2E, SecuritySettingsAreCheckedBeforeAnythingStarts) {
  if (!have_openssl()) GTEST_SKIP() << "openssl is not installed; skipped";
  const std::string certs = path("certs");
  ASSERT_TRUE(make_identities(certs, "worker1"));
  const std::string s = sweep("checked", 4, "\"none\"");
  const std::string db = path("checked.db");
  struct Case {
    std::vector<std::string> args;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {{"worker", "--security", path("missing")},
       "--security: security directory " + path("missing") + ": not a directory"},
      {{"worker", "--security", certs}, "name is missing"},
      {{"worker", "--security", certs + "/worker1", "--id", "worker2.x"},
       "--id: worker id \"worker2.x\" does not speak for the DDS Security identity \"worker1\""},
      {{"worker", "--security", certs + "/worker1", "--id", "worker1"}, "a worker of it is worker1.SUFFIX"},
      {{"coordinator", s, "--db", db, "--security", certs + "/worker1"},
       "--security: a coordinator runs with the coordinator identity"},
      {{"run", s, "--db", db, "--workers", "1", "--security", certs + "/coordinator"},
       "--security: local workers (--workers 1) run unsecured on loopback"},
  };
  for (const Case& c : cases) {
    const Outcome o = cmd(c.args, true, 30.0);
    EXPECT_NE(o.status, 0) << c.args.front();
    EXPECT_NE(o.err.find(c.needle), std::string::npos) << "expected '" << c.needle << "' in: " << o.err;
  }
  EXPECT_FALSE(std::filesystem::exists(db)) << "a refused coordinator must not create the store";
  std::filesystem::remove(certs + "/worker1/identity.key");
  const Outcome o = cmd({"worker", "--security", certs + "/worker1"}, true, 30.0);
  EXPECT_NE(o.err.find("identity.key is missing"), std::string::npos) << o.err;
}

// Only participants with certificates of the campaign's CA take part: a worker
// without security and a worker holding another CA's identity of the same
// name get no job, and participants of either kind read nothing, not even in
// the partitions the other CA's permissions would allow; the campaign's own
// worker does all the work.
TEST_F(FarmE2E, SecurityClosesTheFarmToStrangers) {
  if (!have_openssl()) GTEST_SKIP() << "openssl is not installed; skipped";
  const std::string certs = path("certs"), other = path("other-ca");
  ASSERT_TRUE(make_identities(certs, "worker1"));
  ASSERT_TRUE(make_identities(other, "worker1"));
  const std::string s = sweep("secure", 20, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("secure.db");
  // Rogue readers in processes of their own (Cyclone 0.10.2 crashed deleting a
  // secured participant of the test process whose handshakes had all failed).
  background_.push_back(spawn({CAFARM_ROGUE_BIN, "spy", domain_, "*"}, dir_, "open-spy"));
  const Process& open_spy = background_.back();
  background_.push_back(
      spawn({CAFARM_ROGUE_BIN, "spy", domain_, "cafarm.jobs.worker1.*", other + "/worker1"}, dir_, "foreign-spy"));
  const Process& foreign_spy = background_.back();
  start({"worker", "--id", "stranger"}, "stranger");
  start({"worker", "--security", other + "/worker1", "--id", "worker1.impostor"}, "impostor");
  Process& coordinator =
      start({"coordinator", s, "--db", db, "--progress", "log", "--security", certs + "/coordinator"}, "coordinator");
  std::this_thread::sleep_for(std::chrono::seconds(4));
  EXPECT_EQ(value(db, "SELECT count(*) FROM results"), 0) << "a stranger took work:\n" << coordinator.err();
  EXPECT_EQ(coordinator.err().find("joined"), std::string::npos) << coordinator.err();
  start({"worker", "--security", certs + "/worker1", "--id", "worker1.member"}, "member");
  ASSERT_EQ(wait_exit(coordinator, 60.0), 0) << coordinator.err();
  expect_exactly_one_result_per_job(db, 20);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id <> 'worker1.member'"), 0);
  EXPECT_EQ(value(db, "SELECT count(*) FROM workers WHERE worker_id IN ('stranger', 'worker1.impostor')"), 0);
  EXPECT_EQ(digest(db), expected);
  for (const Process* spy : {&open_spy, &foreign_spy}) {
    EXPECT_NE(spy->err().find("spying on"), std::string::npos) << spy->err();
    EXPECT_EQ(spy->out(), "") << "a stranger read job batches (" << spy->err_path << ")";
  }
}

// A worker identity of the campaign's own CA cannot answer for another's
// worker (issue 13: a second identity of the CA forged 385 of 400). worker2
// learns every batch leased to worker1.honest (through a spy holding
// worker1's identity, in a process of its own) and answers each at once, from
// its own partition, with a plausible result under worker1.honest's id and
// the batch's lease id, and announces worker1.honest with another pid; a
// writer of its own into worker1's partition is refused. Nothing forged is
// stored and the campaign finishes with the in-process digest.
TEST_F(FarmE2E, AWorkerIdentityCannotAnswerForAnother) {
  if (!have_openssl()) GTEST_SKIP() << "openssl is not installed; skipped";
  const std::string certs = path("certs");
  ASSERT_TRUE(make_identities(certs, "worker1 worker2"));
  const std::string s = sweep("impersonation", 12, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("impersonation.db");
  bus::BusOptions options = test_bus();
  options.security = bus::load_security(certs + "/worker2");
  bus::WorkerEndpoint forger("worker2.forger", options);
  bus::BusOptions claiming = options;  // worker2's certificate claiming worker1's partition
  claiming.security.identity = "worker1";
  try {
    bus::WorkerEndpoint refused("worker1.forger", claiming);
    ADD_FAILURE() << "worker2's identity created writers in worker1's partition";
  } catch (const bus::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("refused by DDS Security"), std::string::npos) << e.what();
  }
  Process& coordinator =
      start({"coordinator", s, "--db", db, "--progress", "log", "--security", certs + "/coordinator"}, "coordinator");
  Process& honest =
      start({"worker", "--security", certs + "/worker1", "--id", "worker1.honest", "--throttle", "0.3"}, "honest");
  background_.push_back(
      spawn({CAFARM_ROGUE_BIN, "spy", domain_, "cafarm.jobs.worker1.*", certs + "/worker1"}, dir_, "spy"));
  const Process& spy = background_.back();
  constexpr double kForgedElapsedS = 12345.0;  // marks a forged result in results.elapsed_s
  std::size_t forged_batches = 0;
  std::string forger_error;
  std::atomic<bool> finished{false};
  std::thread forging([&] {
    try {
      std::size_t lines_read = 0;
      while (!finished.load()) {
        std::istringstream lines(spy.out());
        std::string line;
        for (std::size_t n = 0; std::getline(lines, line); ++n) {
          if (n < lines_read || line.empty()) continue;
          lines_read = n + 1;
          const nlohmann::json batch = nlohmann::json::parse(line);
          bus::ResultBatch answer;
          answer.worker_id = batch.at("worker_id").get<std::string>();
          answer.campaign = batch.at("campaign").get<std::string>();
          answer.lease_id = batch.at("lease_id").get<std::uint64_t>();
          answer.specs_run = batch.at("specs").get<std::vector<std::string>>();
          for (const auto& job : batch.at("jobs")) {
            bus::Result r;
            r.job_number = job.at(0).get<std::uint64_t>();
            r.encounter_index = job.at(1).get<std::uint64_t>();
            r.spec = job.at(2).get<std::uint32_t>();
            r.ok = true;
            r.result = JobResult{};  // a consistent correct rejection
            r.elapsed_s = kForgedElapsedS;
            answer.results.push_back(r);
          }
          forger.publish_results(answer);
          forger.publish_status(announced(answer.worker_id, "forger", getpid()));  // the same worker id "restarted" elsewhere
          ++forged_batches;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    } catch (const std::exception& e) {
      forger_error = e.what();
    }
  });
  const int status = wait_exit(coordinator, 90.0);
  finished = true;
  forging.join();
  ASSERT_EQ(forger_error, "");
  const std::string log = coordinator.err();
  ASSERT_EQ(status, 0) << log;
  EXPECT_GT(forged_batches, 0u) << "the spy read no batch of worker1:\n" << spy.err();
  expect_exactly_one_result_per_job(db, 12);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE elapsed_s = 12345"), 0) << "forged results were stored";
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id <> 'worker1.honest'"), 0);
  EXPECT_GT(value(db, "SELECT rejected FROM campaigns"), 0);
  EXPECT_NE(log.find("results under worker id worker1.honest from the DDS Security identity worker2"), std::string::npos)
      << log;
  EXPECT_NE(log.find("ignored worker worker1.honest announced by the DDS Security identity worker2"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("restarted"), std::string::npos) << log;
  EXPECT_EQ(digest(db), expected);
  kill(honest.pid, SIGTERM);
  EXPECT_EQ(wait_exit(honest, 10.0), 0) << "the worker survives";
}

// --- Every number of every sample checked (issue 26) --------------------------

// The farm of the issue 26 tests, with or without DDS Security: the
// coordinator's and the honest worker's command lines and the rogue's bus
// (with security the rogue is the campaign CA's second worker identity,
// authenticated, speaking for its own ids "worker2.*").
struct RogueFarm {
  std::vector<std::string> coordinator, honest;
  bus::BusOptions rogue_bus;
  std::string rogue_prefix;  // of the rogue's worker ids
};

class SampleChecks : public FarmE2E, public ::testing::WithParamInterface<bool> {
 protected:
  bool secured() const { return GetParam(); }
  // Skips the secured variant without openssl (GTEST_SKIP from SetUp).
  void SetUp() override {
    FarmE2E::SetUp();
    if (secured() && !have_openssl()) GTEST_SKIP() << "openssl is not installed; skipped";
  }
  RogueFarm farm(const std::string& s, const std::string& db) {
    RogueFarm f;
    f.coordinator = {"coordinator", s, "--db", db, "--progress", "log"};
    f.honest = {"worker", "--id", secured() ? "worker1.honest" : "honest-worker"};
    f.rogue_bus = test_bus();
    f.rogue_prefix = "bad-";
    if (secured()) {
      const std::string certs = path("certs");
      EXPECT_TRUE(make_identities(certs, "worker1 worker2"));
      for (auto* args : {&f.coordinator, &f.honest}) args->push_back("--security");
      f.coordinator.push_back(certs + "/coordinator");
      f.honest.push_back(certs + "/worker1");
      f.rogue_bus.security = bus::load_security(certs + "/worker2");
      f.rogue_prefix = "worker2.bad-";
    }
    return f;
  }
};

// Item 1: status samples whose busy time is NaN, infinite or negative, whose
// job counters disagree or whose state is no state, from announced workers
// (with security, an authenticated identity of the campaign's CA): each is
// refused and counted, none reaches the store, the coordinator lives on and
// the campaign ends with the in-process digest. (A NaN busy time stopped the
// coordinator on the store's NOT NULL, rc 1, with 0 results.)
TEST_P(SampleChecks, StatusSamplesWithBadNumbersAreRefusedAndTheCampaignCompletes) {
  const std::string s = sweep("bad-status", 30, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("bad-status.db");
  const RogueFarm f = farm(s, db);
  std::vector<std::unique_ptr<bus::WorkerEndpoint>> rogues;
  auto announce = [&](const std::string& name, const std::function<void(bus::WorkerStatus&)>& spoil) {
    const std::string id = f.rogue_prefix + name;
    rogues.push_back(std::make_unique<bus::WorkerEndpoint>(id, f.rogue_bus));
    bus::WorkerStatus status = announced(id, bus::this_host_name(), 4000 + static_cast<int>(rogues.size()));
    spoil(status);
    rogues.back()->publish_status(status);
  };
  announce("nan", [](bus::WorkerStatus& w) { w.busy_s = std::nan(""); });
  announce("inf", [](bus::WorkerStatus& w) { w.busy_s = HUGE_VAL; });
  announce("negative", [](bus::WorkerStatus& w) { w.busy_s = -1e308; });
  announce("counts", [](bus::WorkerStatus& w) {
    w.jobs_done = 1;
    w.jobs_failed = 2;
  });
  announce("state", [](bus::WorkerStatus& w) { w.state = static_cast<bus::WorkerState>(7); });
  Process& coordinator = start(f.coordinator, "coordinator");
  start(f.honest, "honest");
  ASSERT_EQ(wait_exit(coordinator, 90.0), 0) << coordinator.err();
  const std::string log = coordinator.err();
  for (const char* field : {"nan: busy_s = nan s", "inf: busy_s = inf s", "negative: busy_s = -1e+308 s",
                            "counts: jobs_failed = 2", "state: state = 7"})
    EXPECT_NE(log.find("refused a status sample of worker " + f.rogue_prefix + field), std::string::npos)
        << field << " in:\n" << log;
  EXPECT_NE(log.find("5 status samples refused"), std::string::npos) << log;
  EXPECT_NE(log.find("| status samples refused 5"), std::string::npos) << "the progress line counts them:\n" << log;
  EXPECT_EQ(value(db, "SELECT count(*) FROM workers WHERE worker_id LIKE '%bad-%'"), 0);
  expect_exactly_one_result_per_job(db, 30);
  EXPECT_EQ(digest(db), expected);
}

// Item 2: an announced worker (with security, an authenticated identity of
// the campaign's CA) answers each job it is leased with a plausible result
// whose time inside run_job is NaN, infinite, -1e308 or longer than its lease
// has existed, or with an error result without a message: every one is
// rejected and counted, its job goes back and gets a real answer from the
// honest worker, and the campaign is finished only with one result per job
// and the in-process digest. (NaN results were dropped as "duplicates" and
// the campaign marked finished; inf and -1e308 were stored.)
TEST_P(SampleChecks, ResultsWithBadTimesAreRejectedAndTheirJobsGetARealAnswer) {
  const std::string s = sweep("bad-times", 30, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("bad-times.db");
  const RogueFarm f = farm(s, db);
  const std::string rogue_id = f.rogue_prefix + "answers";
  bus::WorkerEndpoint rogue(rogue_id, f.rogue_bus);
  const bus::WorkerStatus status = announced(rogue_id, bus::this_host_name(), 4242);
  rogue.publish_status(status);
  Process& coordinator = start(f.coordinator, "coordinator");
  const std::vector<double> bad_times = {std::nan(""), HUGE_VAL, -1e308, 1e300, 0.0};  // 0.0: with an empty error
  std::size_t answered = 0;
  ASSERT_TRUE(eventually([&] {
    for (const bus::JobBatch& batch : rogue.wait_jobs(0.1)) {
      bus::ResultBatch answer =
          answer_to(batch, rogue_id, batch.lease_id, bad_times[std::min(answered, bad_times.size() - 1)]);
      if (answered + 1 == bad_times.size())
        for (bus::Result& r : answer.results) r.ok = false;  // the last: an error result without its message
      rogue.publish_results(answer);
      ++answered;
    }
    return answered >= bad_times.size();
  }, 60.0)) << coordinator.err();
  rogue.flush(2.0);
  rogue.leave(status);
  start(f.honest, "honest");
  ASSERT_EQ(wait_exit(coordinator, 90.0), 0) << coordinator.err();
  const std::string log = coordinator.err();
  EXPECT_NE(log.find("rejected a result from " + rogue_id + ": job"), std::string::npos) << log;
  for (const char* needle : {"elapsed_s = nan s: allowed [0, ", "elapsed_s = inf s: allowed [0, ",
                             "elapsed_s = -1e+308 s: allowed [0, ", "elapsed_s = 1e+300 s: allowed [0, ",
                             "an error result without its message"})
    EXPECT_NE(log.find(needle), std::string::npos) << needle << " in:\n" << log;
  expect_exactly_one_result_per_job(db, 30);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE worker_id = '" + rogue_id + "'"), 0);
  EXPECT_EQ(value(db, "SELECT count(*) FROM results WHERE NOT (elapsed_s >= 0 AND elapsed_s < 60)"), 0);
  EXPECT_GE(value(db, "SELECT rejected FROM campaigns"), static_cast<long long>(bad_times.size()));
  EXPECT_EQ(value(db, "SELECT duplicates FROM campaigns"), 0);
  EXPECT_EQ(digest(db), expected);
}

INSTANTIATE_TEST_SUITE_P(Bus, SampleChecks, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& info) { return info.param ? "Secured" : "Unsecured"; });

// Item 4: a participant playing coordinator sends the two real workers empty
// job batches of a campaign "hijack" every 0.2 s from before the real
// coordinator starts, and, once they work for it, batches of "hijack" with a
// real job: neither changes the campaign a worker works for (the empty ones
// are ignored, the foreign ones answered with no result, handing their jobs
// back), and the real campaign completes with the in-process digest. (The
// empty batches kept the coordinator at 0 of 400 jobs for 60 s.)
TEST_F(FarmE2E, EmptyAndForeignJobBatchesDoNotTakeWorkersFromTheirCampaign) {
  const std::string s = sweep("hijacked", 60, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("hijacked.db");
  const std::vector<std::string> ids = {"target-1", "target-2"};
  for (const std::string& id : ids) start({"worker", "--id", id, "--throttle", "0.1"}, id);
  bus::CoordinatorEndpoint rogue(test_bus());
  ASSERT_TRUE(eventually([&] {
    rogue.wait(0.1);
    rogue.take_status();
    return rogue.ready_for(ids[0]) && rogue.ready_for(ids[1]);
  }, 30.0));
  std::atomic<bool> finished{false};
  std::atomic<bool> working{false};  // the workers have answered the real campaign
  std::vector<bus::ResultBatch> answers;
  std::size_t foreign_sent = 0;
  std::string rogue_error;
  std::thread hijacker([&] {
    try {
      JobSpec spec;
      spec.logic = "none";
      while (!finished.load()) {
        for (const std::string& id : ids) {
          bus::JobBatch batch;
          batch.worker_id = id;
          batch.campaign = "hijack";
          batch.lease_id = 99;
          if (working.load()) {
            batch.specs.push_back(nlohmann::json(spec).dump());
            batch.jobs.push_back({0, 3, 0});
            ++foreign_sent;
          }
          rogue.send_jobs(batch);
        }
        rogue.wait(0.2);
        for (auto& b : rogue.take_results())  // it reads the real campaign's results too
          if (b.campaign == "hijack") answers.push_back(std::move(b));
        rogue.take_status();
      }
    } catch (const std::exception& e) {
      rogue_error = e.what();
    }
  });
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the empty batches reach the free workers first
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  const bool started = eventually([&] { return value(db, "SELECT count(*) FROM results") >= 4; }, 30.0);
  working = true;
  const int status = started ? wait_exit(coordinator, 60.0) : -1;
  finished = true;
  hijacker.join();
  ASSERT_EQ(rogue_error, "");
  ASSERT_TRUE(started) << "the empty batches kept the workers from the campaign:\n" << coordinator.err();
  ASSERT_EQ(status, 0) << coordinator.err();
  EXPECT_GT(foreign_sent, 0u);
  EXPECT_FALSE(answers.empty()) << "the foreign batches were not answered";
  for (const bus::ResultBatch& b : answers)
    EXPECT_TRUE(b.results.empty()) << b.worker_id << " ran a job of the foreign campaign " << b.campaign;
  expect_exactly_one_result_per_job(db, 60);
  EXPECT_EQ(digest(db), expected);
  for (const std::string& id : ids) {
    Process* w = nullptr;
    for (Process& p : background_)
      if (p.err_path.find("/" + id + "-") != std::string::npos) w = &p;
    ASSERT_NE(w, nullptr);
    EXPECT_NE(w->err().find("ignored a job batch of campaign hijack: it has no job"), std::string::npos) << w->err();
    EXPECT_NE(w->err().find("refused a job batch of campaign hijack: this worker works for campaign "), std::string::npos)
        << w->err();
  }
}

// A small finished store to refuse things against.
class FarmBadInput : public FarmE2E {
 protected:
  void SetUp() override {
    FarmE2E::SetUp();
    good_ = sweep("good", 40, "\"none\"");
    db_ = path("good.db");
    const Outcome o = cmd({"run", good_, "--db", db_, "--workers", "1", "--progress", "none"}, true, 120.0);
    ASSERT_EQ(o.status, 0) << o.err;
    bytes_ = read_file(db_);
    ASSERT_GT(bytes_.size(), 4096u * 4);
  }
  void expect_refused(const Outcome& o, const std::string& needle) {
    EXPECT_NE(o.status, 0);
    EXPECT_EQ(o.err.rfind("cafarm: error: ", 0), 0u) << o.err;
    EXPECT_NE(o.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << o.err;
  }
  std::string good_, db_, bytes_;
};

TEST_F(FarmBadInput, MalformedSweepsAreRefusedAndChangeNothing) {
  struct Case {
    std::string text, needle;
  };
  const std::vector<Case> cases = {
      {"name = \"x\"\nlogics = [\"none\"\n", "not valid TOML"},
      {"name = \"x\"\nlogics = [\"none\"]\n[encounters]\ncount = 0\nseed = 1\n[[conditions]]\nname = \"c\"\n", "encounters.count"},
      {"name = \"x\"\nlogics = [\"NO-SUCH-LOGIC\"]\n[encounters]\ncount = 5\nseed = 1\n[[conditions]]\nname = \"c\"\n", "logics[0]"},
      {"name = \"x\"\nlogics = [\"none\"]\n[encounters]\ncount = 5\nseed = 1\ncolour = 3\n[[conditions]]\nname = \"c\"\n", "colour"},
      {"name = \"x\"\nlogics = [\"none\"]\n[encounters]\ncount = 5\nseed = 1\n[[conditions]]\nname = \"c\"\nnoise_level = -1\n", "noise_level"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string file = path("bad" + std::to_string(i++) + ".toml");
    write_file(file, c.text);
    expect_refused(cmd({"run", file, "--db", db_, "--workers", "1"}, true), c.needle);
    expect_refused(cmd({"coordinator", file, "--db", db_}, true), c.needle);
    EXPECT_TRUE(read_file(db_) == bytes_) << "the store changed after refusing " << file;
    const std::string fresh = path("fresh" + std::to_string(i) + ".db");
    expect_refused(cmd({"run", file, "--db", fresh, "--workers", "1"}, true), c.needle);
    EXPECT_FALSE(std::filesystem::exists(fresh)) << "a refused sweep must not create " << fresh;
  }
  // A missing sweep is a usage error as in every command (exit 2, README "Exit status"), naming the file.
  const Outcome missing = cmd({"run", path("missing.toml"), "--db", db_}, true);
  EXPECT_EQ(missing.status, 2) << missing.err;
  EXPECT_NE(missing.err.find("File does not exist: " + path("missing.toml")), std::string::npos) << missing.err;
  EXPECT_TRUE(read_file(db_) == bytes_);
}

void set_user_version(const std::string& db, int version) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  const std::string sql = "PRAGMA user_version = " + std::to_string(version);
  ASSERT_EQ(sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
}

TEST_F(FarmBadInput, OtherSchemaVersionTruncatedAndForeignFilesAreRefusedUnchanged) {
  const std::string other = path("other.db");
  std::filesystem::copy_file(db_, other);
  set_user_version(other, 1000);  // a version from the future
  const std::string truncated = path("truncated.db");
  write_file(truncated, bytes_.substr(0, bytes_.size() / 2));
  const std::string foreign = path("foreign.db");
  write_file(foreign, "this is not a database\n");
  struct Case {
    std::string db, needle;
  };
  for (const Case& c : std::vector<Case>{{other, "schema version 1000"}, {truncated, "corrupt"}, {foreign, "not a cafarm database"}}) {
    const std::string before = read_file(c.db);
    expect_refused(cmd({"status", "--db", c.db}), c.needle);
    expect_refused(cmd({"digest", "--db", c.db}), c.needle);
    expect_refused(cmd({"report", "--db", c.db}), c.needle);
    expect_refused(cmd({"query", "--db", c.db, "SELECT 1"}), c.needle);
    expect_refused(cmd({"resume", "--db", c.db}, true), c.needle);
    expect_refused(cmd({"run", good_, "--db", c.db, "--workers", "1"}, true), c.needle);
    EXPECT_TRUE(read_file(c.db) == before) << c.db << " changed";
    EXPECT_FALSE(std::filesystem::exists(c.db + "-journal"));
  }
}

TEST_F(FarmBadInput, QueryIsReadOnly) {
  const Outcome ok = cmd({"query", "--db", db_, "SELECT count(*) AS n, sum(outcome = 'CR') AS cr FROM results"});
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(ok.out.substr(0, 7), "n,cr\n40") << ok.out;
  for (const std::string sql : {"DELETE FROM results", "UPDATE jobs SET state = 'pending'", "DROP TABLE results",
                                "SELECT 1; DELETE FROM results", "INSERT INTO workers (worker_id, state, first_seen, last_seen) VALUES ('x', 'idle', 0, 0)"}) {
    const Outcome o = cmd({"query", "--db", db_, sql});
    EXPECT_NE(o.status, 0) << sql;
    EXPECT_EQ(o.err.rfind("cafarm: error: ", 0), 0u) << o.err;
  }
  EXPECT_TRUE(read_file(db_) == bytes_);
  EXPECT_EQ(value(db_, "SELECT count(*) FROM results"), 40);
}

// --- several hosts: network namespaces joined through a bridge -------------------

int sh(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()); }

class Hosts {
 public:
  explicit Hosts(const std::string& tag) : tag_(tag) {}
  ~Hosts() {
    for (const auto& ns : created_) sh("ip netns del " + ns);
  }
  // Creates a hub namespace with a bridge and `count` host namespaces with
  // veth0 = 10.251.7.<i+1>/24 attached to it. Returns false if unsupported.
  bool create(int count) {
    const std::string hub = "cfhub-" + tag_;
    if (sh("ip netns add " + hub) != 0) return false;
    created_.push_back(hub);
    if (sh("ip -n " + hub + " link add br0 type bridge") != 0 || sh("ip -n " + hub + " link set br0 up") != 0) return false;
    for (int i = 0; i < count; ++i) {
      const std::string ns = "cfh" + std::to_string(i) + "-" + tag_;
      const std::string a = "cfa" + std::to_string(i) + tag_, b = "cfb" + std::to_string(i) + tag_;
      if (sh("ip netns add " + ns) != 0) return false;
      created_.push_back(ns);
      const std::string address = "10.251.7." + std::to_string(i + 1);
      const std::vector<std::string> steps = {
          "ip -n " + ns + " link add " + a + " type veth peer name " + b + " netns " + hub,
          "ip -n " + ns + " link set " + a + " name veth0",
          "ip -n " + ns + " addr add " + address + "/24 dev veth0",
          "ip -n " + ns + " link set veth0 up",
          "ip -n " + ns + " link set lo up",
          "ip -n " + hub + " link set " + b + " master br0",
          "ip -n " + hub + " link set " + b + " up",
      };
      for (const auto& step : steps)
        if (sh(step) != 0) return false;
      hosts_.push_back(ns);
      addresses_.push_back(address);
    }
    return true;
  }
  const std::vector<std::string>& hosts() const { return hosts_; }
  const std::vector<std::string>& addresses() const { return addresses_; }
  bool set_link(int host, bool up) {
    return sh("ip -n " + hosts_[host] + " link set veth0 " + (up ? "up" : "down")) == 0;
  }

 private:
  std::string tag_;
  std::vector<std::string> created_, hosts_, addresses_;
};

TEST_F(FarmE2E, SeveralHostsInNetworkNamespacesSurviveALinkCut) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces (ip netns); skipped";
  if (sh("ip netns list") != 0) GTEST_SKIP() << "`ip netns` is unavailable; skipped";
  Hosts net(std::to_string(getpid() % 100000));
  if (!net.create(3)) GTEST_SKIP() << "cannot create network namespaces with veth pairs and a bridge here; skipped";
  // One configuration for every host: unicast to the three private addresses only.
  std::string peers;
  for (const auto& a : net.addresses()) peers += "<Peer address=\"" + a + "\"/>";
  const std::string config = path("hosts.xml");
  write_file(config,
             "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"veth0\"/></Interfaces>"
             "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
             "<MaxAutoParticipantIndex>10</MaxAutoParticipantIndex><Peers>" + peers +
             "</Peers></Discovery></Domain></CycloneDDS>");
  const std::string s = sweep("hosts", 60, "\"none\"");
  const std::string expected = sim_digest(s);
  const std::string db = path("hosts.db");
  auto in_host = [&](int host, std::vector<std::string> args) {
    args.insert(args.begin(), CAFARM_BIN);
    args.insert(args.end(), {"--dds-config", config, "--domain", domain_});
    args.insert(args.begin(), {"ip", "netns", "exec", net.hosts()[host]});
    return args;
  };
  background_.push_back(spawn(in_host(0, {"coordinator", s, "--db", db, "--progress", "log"}), dir_, "coordinator"));
  Process* coordinator = &background_.back();
  background_.push_back(spawn(in_host(1, {"worker", "--throttle", "0.1", "--id", "host1-worker"}), dir_, "w1"));
  background_.push_back(spawn(in_host(2, {"worker", "--throttle", "0.1", "--id", "host2-worker"}), dir_, "w2"));
  coordinator = &background_[background_.size() - 3];
  ASSERT_TRUE(eventually([&] { return value(db, "SELECT count(*) FROM results WHERE worker_id = 'host1-worker'") >= 3; }, 60.0))
      << coordinator->err();
  ASSERT_LT(value(db, "SELECT count(*) FROM results"), 60) << "the campaign ended before the cut";
  ASSERT_TRUE(net.set_link(1, false));
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ASSERT_TRUE(net.set_link(1, true));
  const int status = wait_exit(*coordinator, 90.0);
  const std::string log = coordinator->err();
  ASSERT_EQ(status, 0) << log;
  expect_exactly_one_result_per_job(db, 60);
  EXPECT_EQ(digest(db), expected);
  EXPECT_GT(value(db, "SELECT count(*) FROM results WHERE worker_id = 'host2-worker'"), 0);
  EXPECT_NE(log.find("worker host1-worker lost"), std::string::npos) << "the cut link should be noticed:\n" << log;
}

}  // namespace
}  // namespace cafarm::e2e

namespace cafarm::e2e {
namespace {

void sql(const std::string& db, const std::string& statement) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* error = nullptr;
  ASSERT_EQ(sqlite3_exec(h, statement.c_str(), nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
  sqlite3_close(h);
}

// Issue 12, item 8: a store that was tampered with says so. With results
// deleted, digest used to hash what was left as if complete; rows breaking
// Table 4.1 passed report.
TEST_F(FarmBadInput, DigestAndReportRefuseAStoreWithMissingOrInconsistentResults) {
  ASSERT_EQ(cmd({"digest", "--db", db_}).status, 0);
  const std::string deleted = path("deleted.db");
  std::filesystem::copy_file(db_, deleted);
  sql(deleted, "DELETE FROM results WHERE job IN (3, 4, 5)");
  const Outcome d = cmd({"digest", "--db", deleted});
  expect_refused(d, "3 job(s) recorded as done or failed have no result (first: job 3)");
  EXPECT_TRUE(d.out.empty()) << "no digest of an incomplete store: " << d.out;
  expect_refused(cmd({"report", "--db", deleted}), "have no result");

  const std::string forged = path("forged.db");
  std::filesystem::copy_file(db_, forged);
  sql(forged, "UPDATE results SET outcome = 'CR', nmac = 1, alert = 1 WHERE job = 7; "
              "UPDATE results SET feedback_availability = 7.5 WHERE job = 9");
  const Outcome r = cmd({"report", "--db", forged});
  expect_refused(r, "outcome disagrees with their NMAC and alert flags (first: job 7)");
  EXPECT_NE(r.err.find("values out of their range"), std::string::npos) << r.err;
}

// Issue 26, item 7: the two logics' names swapped in a finished farm store
// (every metric then shown against the other logic) made neither `digest`
// nor `report` say anything. Now, swapped in the logics table alone, both
// refuse naming it; swapped in the stored sweep too (the store agrees with
// itself), the digest is no longer the in-process one: a digest kept
// elsewhere shows the change.
TEST_F(FarmE2E, SwappedLogicNamesAreNamedOrChangeTheDigest) {
  const std::string s = sweep("labels", 30, "\"none\", \"CAS-30-500\"");
  const std::string db = path("labels.db");
  const Outcome ran = cmd({"run", s, "--db", db, "--workers", "1", "--progress", "none"}, true);
  ASSERT_EQ(ran.status, 0) << ran.err;
  const std::string expected = sim_digest(s);
  ASSERT_EQ(digest(db), expected);
  ASSERT_NO_FATAL_FAILURE(sql(db, "UPDATE logics SET name = 'x' WHERE logic_id = 0; "
                                  "UPDATE logics SET name = 'none' WHERE logic_id = 1; "
                                  "UPDATE logics SET name = 'CAS-30-500' WHERE logic_id = 0"));
  for (const char* command : {"digest", "report"}) {
    const Outcome o = cmd({command, "--db", db});
    EXPECT_EQ(o.status, 1) << command << ": " << o.out;
    EXPECT_NE(o.err.find("logic 0 is 'CAS-30-500' in the logics table and 'none' in the stored sweep"), std::string::npos)
        << command << ": " << o.err;
  }
  ASSERT_NO_FATAL_FAILURE(sql(db, "UPDATE campaigns SET sweep_json = replace(sweep_json, "
                                  "'[\"none\",\"CAS-30-500\"]', '[\"CAS-30-500\",\"none\"]')"));
  ASSERT_EQ(value(db, "SELECT instr(sweep_json, '[\"CAS-30-500\",\"none\"]') > 0 FROM campaigns"), 1);
  const Outcome swapped = cmd({"digest", "--db", db});
  ASSERT_EQ(swapped.status, 0) << swapped.err;
  EXPECT_NE(trim(swapped.out), expected);
  EXPECT_EQ(cmd({"report", "--db", db}).status, 0);
}

// Issue 26: finished means every job done with its result or failed with its
// reason, whatever the counters or finished_at say. A store as a coordinator
// before the fix left it (a result lost, its job still leased, the campaign
// marked finished): `status` says it is not finished and how to continue, and
// plain `resume` picks it up and runs the job again. A job counted done whose
// result is missing: the coordinator does not mark the campaign finished and
// exits 1 naming it.
TEST_F(FarmBadInput, ACampaignIsFinishedOnlyWhenEveryJobHasItsResult) {
  const std::string lost = path("lost.db");
  std::filesystem::copy_file(db_, lost);
  sql(lost, "DELETE FROM results WHERE job = 3; UPDATE jobs SET state = 'leased' WHERE job = 3");
  const Outcome status = cmd({"status", "--db", lost});
  ASSERT_EQ(status.status, 0) << status.err;
  EXPECT_NE(status.out.find("marked finished, but not finished"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("1 job(s) neither done nor failed (first: job 3)"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("continue with: cafarm resume --db " + lost + " --campaign 1"), std::string::npos) << status.out;
  const Outcome resumed = cmd({"resume", "--db", lost, "--workers", "1", "--progress", "log"}, true, 120.0);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("40 jobs, 39 already recorded"), std::string::npos) << resumed.err;
  EXPECT_EQ(value(lost, "SELECT count(*) FROM results"), 40);

  const std::string counted = path("counted.db");
  std::filesystem::copy_file(db_, counted);
  sql(counted, "DELETE FROM results WHERE job = 5; UPDATE campaigns SET finished_at = NULL");
  const Outcome refused = cmd({"resume", "--db", counted, "--workers", "1"}, true, 120.0);
  EXPECT_EQ(refused.status, 1) << refused.err;
  EXPECT_NE(refused.err.find("campaign 1 is not finished: every job was counted, but the store has\n"
                             "  1 job(s) recorded as done or failed have no result (first: job 5)\n"
                             "continue with: cafarm resume --db " + counted + " --campaign 1"),
            std::string::npos)
      << refused.err;
  EXPECT_EQ(value(counted, "SELECT count(*) FROM campaigns WHERE finished_at IS NULL"), 1);
}

}  // namespace
}  // namespace cafarm::e2e
