// Unit tests of the foundations: units, ISA, frames, random streams.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <set>

#include <Eigen/Dense>

#include "core/build_info.hpp"
#include "core/duration_text.hpp"
#include "core/frames.hpp"
#include "core/isa.hpp"
#include "core/random.hpp"
#include "core/units.hpp"

namespace cafarm {
namespace {

TEST(Units, ConversionFactorsOfThesisMap) {
  EXPECT_DOUBLE_EQ(units::ft, 0.3048);
  EXPECT_NEAR(units::kt, 0.514444, 1e-6);
  EXPECT_DOUBLE_EQ(units::nm, 1852.0);
  EXPECT_NEAR(units::ft_per_min, 0.00508, 1e-12);
  EXPECT_NEAR(180.0 * units::deg, M_PI, 1e-15);
}

TEST(Isa, SeaLevelIsStandard) {
  const IsaState s = isa(0.0);
  EXPECT_DOUBLE_EQ(s.temperature_K, 288.15);
  EXPECT_DOUBLE_EQ(s.pressure_Pa, 101325.0);
  EXPECT_DOUBLE_EQ(s.density_kg_m3, 1.225);
  EXPECT_NEAR(s.speed_of_sound_mps, 340.29, 0.01);
}

TEST(Isa, CheckValuesAt10000ft) {
  // ../shared/reference/js31.md: T = 268.34 K, p = 69 682 Pa, rho = 0.9046, a = 328.39 m/s.
  const IsaState s = isa(10000.0 * units::ft);
  EXPECT_NEAR(s.temperature_K, 268.34, 0.01);
  EXPECT_NEAR(s.pressure_Pa, 69682.0, 2.0);
  EXPECT_NEAR(s.density_kg_m3, 0.9046, 1e-4);
  EXPECT_NEAR(s.speed_of_sound_mps, 328.39, 0.01);
  EXPECT_DOUBLE_EQ(isa_density(10000.0 * units::ft), s.density_kg_m3);
}

TEST(Isa, DensityFallsWithAltitude) {
  double previous = isa_density(0.0);
  for (double h = 500.0; h <= 11000.0; h += 500.0) {
    const double rho = isa_density(h);
    EXPECT_LT(rho, previous) << "at h = " << h;
    previous = rho;
  }
}

TEST(Frames, WrapPi) {
  EXPECT_NEAR(wrap_pi(3.0 * M_PI / 2.0), -M_PI / 2.0, 1e-12);
  EXPECT_NEAR(wrap_pi(-3.0 * M_PI / 2.0), M_PI / 2.0, 1e-12);
  EXPECT_NEAR(wrap_pi(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_pi(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_two_pi(-0.5), 2.0 * M_PI - 0.5, 1e-12);
}

TEST(Frames, DcmIsOrthonormalAndMapsAxes) {
  const Mat3 c = dcm_nav_to_body(0.3, -0.2, 1.1);
  EXPECT_TRUE((c * c.transpose()).isApprox(Mat3::Identity(), 1e-12));
  EXPECT_NEAR(c.determinant(), 1.0, 1e-12);
  // Pure yaw of 90 deg: north in N is -y (left wing) in B; east is +x (nose).
  const Mat3 yaw90 = dcm_nav_to_body(0.0, 0.0, M_PI / 2.0);
  EXPECT_TRUE((yaw90 * Vec3(0, 1, 0)).isApprox(Vec3(1, 0, 0), 1e-12));
  EXPECT_TRUE((yaw90 * Vec3(1, 0, 0)).isApprox(Vec3(0, -1, 0), 1e-12));
  // Pitch up 90 deg: the nose points up (-z in N).
  const Mat3 pitch90 = dcm_nav_to_body(0.0, M_PI / 2.0, 0.0);
  EXPECT_TRUE((pitch90 * Vec3(0, 0, -1)).isApprox(Vec3(1, 0, 0), 1e-12));
}

TEST(Frames, NedVelocityInvertsCommand) {
  const Vec3 v = ned_velocity(100.0, 0.5, 5.0);
  EXPECT_NEAR(std::hypot(v.x(), v.y()), 100.0, 1e-12);
  EXPECT_NEAR(std::atan2(v.y(), v.x()), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(v.z(), -5.0);
}

TEST(RandomStream, SameKeySameNumbers) {
  RandomStream a(42, 7, streams::encounter), b(42, 7, streams::encounter);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(RandomStream, KeysAreIndependent) {
  std::set<std::uint64_t> first;
  for (std::uint64_t index = 0; index < 200; ++index) {
    first.insert(RandomStream(42, index, streams::encounter).next_u64());
    first.insert(RandomStream(43, index, streams::encounter).next_u64());
    first.insert(RandomStream(42, index, streams::surveillance).next_u64());
    first.insert(RandomStream(42, index, streams::surveillance, 1).next_u64());
  }
  EXPECT_EQ(first.size(), 800u);
}

TEST(RandomStream, UniformAndNormalMoments) {
  RandomStream rng(1, 2, "moments");
  const int n = 200000;
  double su = 0, suu = 0, sn = 0, snn = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    suu += u * u;
    const double z = rng.normal();
    sn += z;
    snn += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(suu / n - 0.25, 1.0 / 12.0, 0.002);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(snn / n, 1.0, 0.01);
}

TEST(RandomStream, BelowIsUniform) {
  RandomStream rng(9, 9, "below");
  int counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 50000; ++i) ++counts[rng.below(5)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(DurationText, ReadsInTheLargestUnitAndRefusesNonsense) {
  EXPECT_EQ(duration_text(0.0), "0.0 s");
  EXPECT_EQ(duration_text(59.94), "59.9 s");
  EXPECT_EQ(duration_text(250.0), "4 min 10 s");
  EXPECT_EQ(duration_text(7500.0), "2 h 5 min");
  EXPECT_EQ(duration_text(-1.0), "?");
  EXPECT_EQ(duration_text(std::nan("")), "?");
  EXPECT_EQ(duration_text(INFINITY), "?");
}

}  // namespace
}  // namespace cafarm

// The build id names the version, the commit, the compiler and a hash of the
// flags, so builds that give other bits (another compiler, -march) differ.
TEST(BuildInfo, TheBuildNamesVersionCommitCompilerAndFlags) {
  const std::string build = cafarm::cafarm_build();
  const std::regex form(R"(\S+ \(git (unknown|[0-9a-f]{12}(\+dirty\.[0-9a-f]{8})?), .+, flags [0-9a-f]{8}\))");
  EXPECT_TRUE(std::regex_match(build, form)) << build;
  EXPECT_EQ(build.rfind(std::string(cafarm::cafarm_version()) + " (git " + cafarm::cafarm_git_commit() + ", " +
                            cafarm::cafarm_compiler() + ", flags ",
                        0),
            0u)
      << build;
  // Warning options change no code and are left out of the flags.
  EXPECT_EQ(std::string(cafarm::cafarm_code_flags()).find("-W"), std::string::npos) << cafarm::cafarm_code_flags();
  EXPECT_NE(std::string(cafarm::cafarm_code_flags()).find("-ffp-contract=off"), std::string::npos)
      << cafarm::cafarm_code_flags();
}
