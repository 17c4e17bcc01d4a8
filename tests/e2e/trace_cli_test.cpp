// End-to-end tests of `cafarm trace` from a sweep and of the encounter picture
// (tools/trace/plot.py) as a user runs them: the real binary and script, their
// files and exit codes. The trace of a stored job is tested with the farm
// (farm_e2e_test.cpp, TraceOfAStoredJob...).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "e2e_support.hpp"

namespace {

using cafarm::e2e::CliRun;
using cafarm::e2e::shell;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kSweep = std::string(CAFARM_SOURCE_DIR) + "/examples/deliberative/compare.toml";

class TraceCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/cafarm-trace-" + std::to_string(getpid()) + "-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  CliRun trace(const std::string& arguments) { return shell(std::string(CAFARM_BIN) + " trace " + arguments); }
  std::string dir_;
};

TEST_F(TraceCli, JsonOfAPlanningJobThenItsPictureAsPngAndSvg) {
  const std::string json = dir_ + "/t.json";
  const CliRun t = trace("--sweep " + kSweep +
                         " --encounter 17 --condition cooperative-0 --logic CAS-30-500-TPX --format json --output " + json);
  ASSERT_EQ(t.exit_code, 0) << t.out;
  EXPECT_NE(t.out.find("outcome CD"), std::string::npos) << t.out;
  const nlohmann::json j = nlohmann::json::parse(read(json));
  EXPECT_EQ(j.at("spec").at("encounter_index"), 17);
  EXPECT_EQ(j.at("result").at("outcome"), "CD");
  EXPECT_GT(j.at("plans").size(), 0u);
  EXPECT_EQ(j.at("equipped").at("time_s").size(), j.at("unequipped").at("time_s").size());

  const CliRun plot = shell("/usr/bin/python3 " + std::string(CAFARM_SOURCE_DIR) + "/tools/trace/plot.py " + json +
                            " --output " + dir_ + "/picture");
  ASSERT_EQ(plot.exit_code, 0) << plot.out;
  const std::string png = read(dir_ + "/picture.png");
  ASSERT_GT(png.size(), 20000u) << "a picture of two panels is more than a few bytes";
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_NE(read(dir_ + "/picture.svg").find("<svg"), std::string::npos);
}

TEST_F(TraceCli, CsvToStdoutAndDaaToAFile) {
  const CliRun csv = trace("--sweep " + kSweep + " --encounter 3 --condition cooperative-1 --logic CAS-30-500 --run equipped");
  ASSERT_EQ(csv.exit_code, 0) << csv.out.substr(0, 2000);
  EXPECT_EQ(csv.out.rfind("run,time_s,host_n_m", 0), 0u) << csv.out.substr(0, 300);
  EXPECT_EQ(csv.out.find("unequipped,"), std::string::npos) << "--run equipped wrote the unequipped run";
  const std::string daa = dir_ + "/t.daa";
  const CliRun d = trace("--sweep " + kSweep + " --encounter 3 --condition cooperative-1 --logic CAS-30-500 --format daa --daa-step 0.5 --output " + daa);
  ASSERT_EQ(d.exit_code, 0) << d.out;
  const std::string text = read(daa);
  EXPECT_EQ(text.rfind("NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\nOwnship, ", 0), 0u)
      << text.substr(0, 300);
  EXPECT_NE(text.find("Intruder, "), std::string::npos);
  EXPECT_NE(text.find(", 0.5\n"), std::string::npos) << "rows every 0.5 s";

  // The daa rows are the CSV's states at those times, in x east, y north, z up.
  std::map<std::string, std::vector<std::string>> csv_at;  // time -> equipped CSV row
  std::istringstream rows(csv.out);
  std::string line;
  std::getline(rows, line);
  const std::vector<std::string> header = split(line);
  auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  while (std::getline(rows, line)) {
    const std::vector<std::string> f = split(line);
    if (f.size() == header.size()) csv_at[f[column("time_s")]] = f;
  }
  std::istringstream daa_rows(text);
  std::getline(daa_rows, line);
  std::getline(daa_rows, line);
  int compared = 0;
  while (std::getline(daa_rows, line)) {
    std::vector<std::string> f = split(line);
    ASSERT_EQ(f.size(), 8u) << line;
    for (auto& x : f) x.erase(0, x.find_first_not_of(' '));
    ASSERT_TRUE(csv_at.count(f[7])) << "no CSV row at t = " << f[7];
    const auto& c = csv_at[f[7]];
    const std::string who = f[0] == "Ownship" ? "host" : "intruder";
    ASSERT_TRUE(f[0] == "Ownship" || f[0] == "Intruder") << line;
    EXPECT_EQ(f[0] == "Ownship", compared % 2 == 0) << "ownship first at each time: " << line;
    EXPECT_EQ(std::stod(f[1]), std::stod(c[column(who + "_e_m")])) << line;
    EXPECT_EQ(std::stod(f[2]), std::stod(c[column(who + "_n_m")])) << line;
    EXPECT_EQ(std::stod(f[3]), -std::stod(c[column(who + "_d_m")])) << line;
    EXPECT_EQ(std::stod(f[4]), std::stod(c[column(who + "_ve_mps")])) << line;
    EXPECT_EQ(std::stod(f[6]), -std::stod(c[column(who + "_vd_mps")])) << line;
    ++compared;
  }
  EXPECT_EQ(compared, 2 * 101) << "50 s every 0.5 s, two aircraft";
}

TEST_F(TraceCli, BadSelectionsNameTheFlagAndTheAllowedValues) {
  const CliRun condition = trace("--sweep " + kSweep + " --encounter 1 --condition ideal --logic CAS-30-500");
  EXPECT_NE(condition.exit_code, 0);
  EXPECT_NE(condition.out.find("--condition"), std::string::npos) << condition.out;
  EXPECT_NE(condition.out.find("cooperative-0, cooperative-1"), std::string::npos) << condition.out;
  const CliRun logic = trace("--sweep " + kSweep + " --encounter 1 --condition cooperative-0 --logic CAS-15-500");
  EXPECT_NE(logic.exit_code, 0);
  EXPECT_NE(logic.out.find("CAS-30-500-TPX"), std::string::npos) << logic.out;
  const CliRun encounter = trace("--sweep " + kSweep + " --encounter 3800 --condition cooperative-0 --logic none");
  EXPECT_NE(encounter.exit_code, 0);
  EXPECT_NE(encounter.out.find("allowed 0..3799"), std::string::npos) << encounter.out;
  const CliRun both = trace("--sweep " + kSweep + " --db " + kSweep + " --job 1");
  EXPECT_NE(both.exit_code, 0);
  EXPECT_NE(both.out.find("exactly one"), std::string::npos) << both.out;
  const CliRun missing = trace("--sweep " + kSweep + " --encounter 1");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.out.find("--condition"), std::string::npos) << missing.out;
}

}  // namespace
