#pragma once
// The ICAO Standard Encounter Model (thesis §3.2; ICAO Annex 10 Vol IV §4.4.2.6),
// restricted as in the thesis: one altitude layer (5000-10000 ft, ICAO layer 3),
// the 19 encounter classes, two vmd bins, 100 encounters per set -> 38 sets, 3800.
//
// In:  the probability tables (a data file, see docs/encounter-tables.md), the
//      parameters (window, rejection limits of Table 3.7), a campaign seed and an
//      encounter index.
// Out: one Encounter: the sampled model variables of §3.2.2 and the two nominal
//      trajectories (positions and velocities NED [m], [m/s], 501 samples at 0.1 s,
//      eq. 3.2.2). The host is at the origin flying north at tca (§3.2.3 step 1).
//
// Index -> set: set = index % 38; encounter_class = set % 19 + 1;
// vmd_bin = set / 19 (0 risk ratio, 1 unnecessary alert). Any 38 consecutive
// indices therefore cover every set once, indices 0..3799 hold exactly 100
// encounters of each set (the standard set), and a larger set of N x 3800
// encounters holds N x 100 of each. Encounter i is a pure function of
// (tables, params, campaign_seed, i): all its draws come from
// RandomStream(campaign_seed, i, streams::encounter, sub) with fixed sub-streams.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/param_registry.hpp"
#include "core/random.hpp"
#include "encounter/encounter.hpp"

namespace cafarm {

// Parameters of the generator (not of the probability tables).
struct EncounterModelParams {
  // Encounter window and sampling (eq. 3.2.1-3.2.2).
  double window_start_s = 0.0;  // t_s
  double tca_s = 40.0;          // tca, the reference time of the encounter characteristics
  double window_end_s = 50.0;   // t_e
  double dt_s = 0.1;            // sample period of the nominal trajectories

  // Rejection-sampling limits (thesis Table 3.7), checked at every sample.
  double host_vertical_speed_min_ft_min = -2300.0;
  double host_vertical_speed_max_ft_min = 1800.0;
  double host_ground_speed_min_kt = 150.0;
  double host_ground_speed_max_kt = 240.0;
  double intruder_ground_speed_min_kt = 35.0;
  double intruder_ground_speed_max_kt = 250.0;

  // ICAO vertical-profile timing (icao-sem.md): the acceleration starts no
  // earlier than tca - 35 s, no later than tca - 5 s, and the final rate is
  // reached no later than tca + 5 s.
  double accel_start_earliest_rel_tca_s = -35.0;
  double accel_start_latest_rel_tca_s = -5.0;
  double accel_end_latest_rel_tca_s = 5.0;

  // ICAO crossing definition: more than this vertical separation at both ends of
  // the window, with the vertical order reversed.
  double crossing_separation_ft = 100.0;

  // Rejection sampling gives up (std::runtime_error naming the encounter) after
  // this many redraws of one characteristic; with the default tables the mean
  // is 26 per encounter and the maximum seen in 38000 encounters 2715 (class 15).
  int max_redraws = 100000;

  int samples() const;  // (window_end - window_start) / dt + 1 (501)
  // Readable errors naming the field and its allowed range; empty when valid.
  std::vector<std::string> validate() const;
};

// The declaration of the generator's options (docs/parameters.md; not settable
// from a sweep: the standard set is the thesis's, and its digests pin it).
const params::Registry<EncounterModelParams>& encounter_model_registry();

// A piecewise-linear cumulative distribution F(x) given at knots:
// F(x[i]) = cdf[i], linear in between, so a bin [x[i], x[i+1]] carries
// probability cdf[i+1] - cdf[i] spread uniformly (the ICAO tables give bins or
// cumulative values; both map to this). A repeated knot x[i] == x[i+1] is a point
// mass. cdf starts at 0, ends at 1 and never decreases.
struct PiecewiseCdf {
  std::vector<double> x;
  std::vector<double> cdf;

  // Inverse transform: the x with F(x) = u, u in [0, 1).
  double sample(double u) const;
  double sample(RandomStream& rng) const { return sample(rng.uniform()); }
  // F(x), right-continuous.
  double cdf_at(double value) const;
  double min() const { return x.front(); }
  double max() const { return x.back(); }
  // Errors naming `name`; empty when valid.
  std::vector<std::string> validate(const std::string& name) const;
};

// Tables of one aircraft of the pair. ICAO gives them per layer, the same for
// both aircraft; the file may override any of them per aircraft (see
// docs/encounter-tables.md). Units are those of the tables (ft, ft/min, kt, deg).
struct AircraftTables {
  // Vertical (§3.2.2 item 1).
  double level_rate_limit_ft_min = 400.0;  // |rate| below this is "level" (L)
  PiecewiseCdf level_rate_ft_min;          // Z' of a level end, every |x| < limit
  PiecewiseCdf transition_rate_ft_min;     // Z' of a transitioning end, no mass with |x| < limit
  double tt_same_rate_probability = 0.0;   // TT: Pr(Z'_f = Z'_0) (no vertical acceleration)
  // Nominal |Z''| per case [ft/s^2]; the ICAO error term N(0, sigma) is added, a
  // draw that flips the sign is redrawn.
  double vertical_accel_lt_ft_s2 = 0.0;  // level start, transitioning end
  double vertical_accel_tl_ft_s2 = 0.0;  // transitioning start, level end
  double vertical_accel_tt_ft_s2 = 0.0;  // both ends transitioning, different rates
  double vertical_accel_ll_ft_s2 = 0.0;  // both ends level, different rates
  double vertical_accel_error_sigma_ft_s2 = 0.3;

  // Horizontal (§3.2.2 item 2).
  PiecewiseCdf speed_at_tca_kt;        // V_CPA, ground speed at tca
  double turn_probability = 0.0;       // Pr(delta_turn), Table 3.2
  PiecewiseCdf turn_extent_deg;        // |Theta_turn|, sign +/- with probability 1/2
  PiecewiseCdf bank_deg;               // Theta_bank
  PiecewiseCdf turn_end_rel_tca_s;     // T_turnEnd - tca
  // Pr(delta_acc | turn, vertical manoeuvre): [turn][vertically accelerating].
  // Table 3.2 conditions on the turn only (both columns equal).
  std::array<std::array<double, 2>, 2> speed_change_probability{{{0.0, 0.0}, {0.0, 0.0}}};
  PiecewiseCdf speed_change_rate_kt_s;  // |A_H|, sign +/- with probability 1/2

  std::vector<std::string> validate(const std::string& prefix) const;
};

// Every probability table of the model (one layer).
struct EncounterTables {
  std::string name;         // from the file
  std::string source_path;  // the file it was loaded from
  double altitude_min_ft = 5000.0;  // H_enc ~ U(min, max) (Table 3.1)
  double altitude_max_ft = 10000.0;
  std::array<PiecewiseCdf, 2> vmd_ft;  // |VMD| per VmdBin (Table 3.1); sign +/- 1/2
  std::array<PiecewiseCdf, 2> hmd_ft;  // HMD per VmdBin (Table 3.1)
  std::array<PiecewiseCdf, 2> approach_angle_deg;  // Theta_app in [0, 180] per VmdBin
  std::array<AircraftTables, 2> aircraft;  // [0] aircraft 1 = host, [1] aircraft 2 = intruder

  std::vector<std::string> validate() const;
};

// Parses a table file (TOML, format in docs/encounter-tables.md). Throws
// std::runtime_error naming the file, the key and the allowed range/shape.
EncounterTables load_encounter_tables(const std::string& path);
// encounter/icao-sem-default.toml in the data directory (core/data_dir.hpp).
std::string default_encounter_tables_path();

// One of the 19 ICAO classes: L/T of each aircraft at the window start and end,
// and whether the vertical order reverses. Classes (aircraft 1 = host, 2 = intruder):
//   1: LL/LL;  then for the pairs LL/LT, LL/TL, LL/TT, LT/LT, LT/TL, LT/TT, TL/TL,
//   TL/TT, TT/TT the non-crossing class followed by the crossing one (2,3; 4,5; ... 18,19).
struct EncounterClass {
  bool host_level_start, host_level_end;
  bool intruder_level_start, intruder_level_end;
  bool crossing;
};
EncounterClass encounter_class_definition(int encounter_class);  // 1..19, throws otherwise

class EncounterModel {
 public:
  static constexpr int kSets = 38;
  static constexpr int kPerSet = 100;
  static constexpr int kStandardSetSize = 3800;

  // Throws std::invalid_argument listing the tables' or params' errors.
  explicit EncounterModel(EncounterTables tables, EncounterModelParams params = {});

  // Encounter `index` of the campaign: deterministic in (seed, index).
  Encounter generate(std::uint64_t campaign_seed, std::uint64_t index) const;
  // Same, reusing the trajectories' storage of `out` (no allocation once sized).
  void generate_into(std::uint64_t campaign_seed, std::uint64_t index, Encounter& out) const;

  static int set_of(std::uint64_t index) { return static_cast<int>(index % kSets); }
  static int class_of(std::uint64_t index) { return set_of(index) % 19 + 1; }
  static VmdBin vmd_bin_of(std::uint64_t index) {
    return set_of(index) < 19 ? VmdBin::risk_ratio : VmdBin::unnecessary_alert;
  }

  // The thesis's encounter address (Table 3.7: encounter ID 1..100, class
  // 1..19, type 1..2 = vmd bin) <-> index; `repeat` selects the copy in sets
  // larger than 3800 (index + repeat * 3800).
  static std::uint64_t index_of(int encounter_class, VmdBin bin, int id_in_set, std::uint64_t repeat = 0);
  static int id_in_set(std::uint64_t index) { return static_cast<int>((index / kSets) % kPerSet) + 1; }

  const EncounterTables& tables() const { return tables_; }
  const EncounterModelParams& params() const { return params_; }

 private:
  EncounterTables tables_;
  EncounterModelParams params_;
};

// ---- Statistics of nominal trajectories (thesis Table 4.2) ----

// Thresholds of the manoeuvre classification, applied at every sample to the
// rates computed from the trajectory's velocities by central differences.
struct ManoeuvreThresholds {
  double turn_rate_deg_s = 1.0;                // |d chi/dt| above this: turning
  double ground_speed_rate_ft_s2 = 0.25;       // |d Vg/dt| above this: horizontally accelerating
  double vertical_accel_ft_s2 = 0.25;          // |d Vv/dt| above this: vertically accelerating
};

struct ManoeuvreFlags {
  bool turning = false;
  bool horizontally_accelerating = false;
  bool vertically_accelerating = false;
  bool manoeuvring() const { return turning || horizontally_accelerating || vertically_accelerating; }
};

ManoeuvreFlags classify_manoeuvres(const NominalTrajectory& trajectory, const ManoeuvreThresholds& thresholds = {});

// NMAC on two trajectories sampled at the same times: horizontal < 500 ft and
// vertical < 100 ft at one sample (thesis §4.2.1).
bool nominal_nmac(const NominalTrajectory& host, const NominalTrajectory& intruder);

// Counts of Table 4.2 over a set of encounters.
struct ManoeuvreStatistics {
  std::uint64_t encounters = 0;
  std::uint64_t host_turning = 0, host_horizontal = 0, host_vertical = 0, host_manoeuvring = 0;
  std::uint64_t intruder_turning = 0, intruder_horizontal = 0, intruder_vertical = 0, intruder_manoeuvring = 0;
  std::uint64_t neither_manoeuvring = 0;
  std::uint64_t nominal_nmac = 0;
  std::uint64_t redraws = 0;
  void add(const Encounter& encounter, const ManoeuvreThresholds& thresholds = {});
};

// Encounters first_index .. first_index + count - 1 of a campaign.
ManoeuvreStatistics standard_set_statistics(const EncounterModel& model, std::uint64_t campaign_seed,
                                            std::uint64_t count, std::uint64_t first_index = 0,
                                            const ManoeuvreThresholds& thresholds = {});

}  // namespace cafarm
