#include "planner/cases.hpp"

#include "core/json_integer.hpp"

#include "core/data_dir.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "core/random.hpp"

namespace cafarm::planner {

using nlohmann::json;

bool is_critical(double tcpa_s, double range_h_ft, double range_v_ft) {
  return tcpa_s < 3.0 || (range_h_ft < 710.0 && range_v_ft < 140.0);
}

void compute_case_geometry(PlannerCase& c) {
  const Vec3 r = c.inputs.intruder.position_m - c.inputs.host.position_m;
  const Vec3 v = c.inputs.intruder.velocity_mps - c.inputs.host.velocity_mps;
  const double v2 = v.squaredNorm();
  c.tcpa_s = v2 > 1e-9 ? -r.dot(v) / v2 : 0.0;  // eq. 3.6.6
  const double t = std::max(0.0, c.tcpa_s);
  const Vec3 m = r + v * t;
  c.hmd_ft = std::hypot(m.x(), m.y()) / units::ft;
  c.vmd_ft = std::fabs(m.z()) / units::ft;
  c.range_h_ft = std::hypot(r.x(), r.y()) / units::ft;
  c.range_v_ft = std::fabs(r.z()) / units::ft;
  c.critical = is_critical(c.tcpa_s, c.range_h_ft, c.range_v_ft);
}

// Initial feasibility of the planning model at t = 0 (§5.5.1 removes it): the
// elements of the first collocation point that do not depend on the variables.
bool initially_feasible(const PlanningInputs& in, const PlannerParams& p) {
  const PlanningProblem pb(in, p);
  const Eigen::VectorXd c = pb.constraints(pb.initial_guess());
  for (int k = 0; k < kConstraintsPerPoint; ++k) {
    if (k == kBankRateMax || k == kBankRateMin || k == kObstacle) continue;
    if (c[k] > 0.0) return false;
  }
  return true;
}

bool remove_initial_infeasibility(PlanningInputs& in, const PlannerParams& p) {
  if (initially_feasible(in, p)) return false;
  // Level and wings level at the same track (§5.5.1), the speed brought into
  // the planning envelope [V_min, V_max] if it was outside.
  const Vec3& v = in.host.velocity_mps;
  const double speed = std::clamp(v.norm(), p.speed_min_mps, p.speed_max_mps);
  const Vec3 level = ned_velocity(speed, std::atan2(v.y(), v.x()), 0.0);
  in.host = steady_host_state(in.host.position_m, level, 0.0);
  return true;
}

namespace {

// The case rule (docs/planner.md): case i uses RandomStream(seed, i, "planner-cases").
// kind = i mod 5 (head_on, crossing, overtaking, converging_climb, random); every
// 20th case (i mod 20 == 19) has tcpa in [0.5, 3) s and is critical by eq. 5.5.1.
PlannerCase make_case(std::uint64_t seed, int i, const PlannerParams& p) {
  static const char* kinds[] = {"head_on", "crossing", "overtaking", "converging_climb", "random"};
  RandomStream rs(seed, static_cast<std::uint64_t>(i), "planner-cases");
  PlannerCase c;
  c.id = i;
  c.kind = kinds[i % 5];
  const double alt = rs.uniform(5000.0, 10000.0) * units::ft;
  const double speed = rs.uniform(85.0, 115.0);
  const double track = rs.uniform(0.0, 2.0 * std::numbers::pi);
  double vs_host = 0.0;  // up positive
  double bank = 0.0;
  if (c.kind == "random") {
    vs_host = rs.uniform(-1000.0, 1000.0) * units::ft_per_min;
    bank = rs.uniform(-15.0, 15.0) * units::deg;
  }
  const double tcpa = (i % 20 == 19) ? rs.uniform(0.5, 3.0) : rs.uniform(10.0, 30.0);
  const double hmd = rs.uniform(0.0, 500.0) * units::ft;
  const double vmd = rs.uniform(-100.0, 100.0) * units::ft;
  double it = 0.0, ispeed = 0.0, ivs = 0.0;
  if (c.kind == "head_on") {
    it = track + std::numbers::pi + rs.uniform(-15.0, 15.0) * units::deg;
    ispeed = rs.uniform(60.0, 130.0);
  } else if (c.kind == "crossing") {
    const double side = rs.bernoulli(0.5) ? 1.0 : -1.0;
    it = track + side * rs.uniform(45.0, 135.0) * units::deg;
    ispeed = rs.uniform(50.0, 130.0);
  } else if (c.kind == "overtaking") {
    it = track + rs.uniform(-10.0, 10.0) * units::deg;
    ispeed = rs.uniform(30.0, speed - 25.0);
  } else if (c.kind == "converging_climb") {
    it = track + rs.uniform(-150.0, 150.0) * units::deg;
    ispeed = rs.uniform(50.0, 120.0);
    ivs = (rs.bernoulli(0.5) ? 1.0 : -1.0) * rs.uniform(500.0, 2000.0) * units::ft_per_min;
  } else {
    it = rs.uniform(0.0, 2.0 * std::numbers::pi);
    ispeed = rs.uniform(35.0, 250.0) * units::kt;
    ivs = rs.uniform(-1500.0, 1500.0) * units::ft_per_min;
  }
  const Vec3 hp(0.0, 0.0, -alt);
  Vec3 hv = ned_velocity(speed * std::cos(std::asin(vs_host / speed)), track, vs_host);
  PlanningInputs in;
  in.host = steady_host_state(hp, hv, bank);
  if (!initially_feasible(in, p)) {  // remove initial infeasibility: level, wings level
    hv = ned_velocity(speed, track, 0.0);
    in.host = steady_host_state(hp, hv, 0.0);
  }
  const Vec3 iv = ned_velocity(ispeed, it, ivs);
  // Offset at CPA: horizontal miss perpendicular to the horizontal relative velocity.
  const Vec3 vr = iv - in.host.velocity_mps;
  Vec3 perp(-vr.y(), vr.x(), 0.0);
  if (perp.norm() < 1e-6) perp = Vec3(-std::sin(track), std::cos(track), 0.0);
  perp.normalize();
  const Vec3 host_cpa = hp + in.host.velocity_mps * tcpa;
  const Vec3 intr_cpa = host_cpa + perp * hmd + Vec3(0.0, 0.0, -vmd);
  in.intruder.position_m = intr_cpa - iv * tcpa;
  in.intruder.velocity_mps = iv;
  in.route = straight_route(in.host);
  c.inputs = in;
  compute_case_geometry(c);
  return c;
}

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

// The magnitude a planner input may have: positions within 1000 km, speeds
// below 1000 m/s, accelerations below 100 m/s^2 (a JSON number can be 1e308).
double magnitude_limit(const std::string& what) {
  if (what.find("position") != std::string::npos || what.find("point") != std::string::npos) return 1e6;
  if (what.find("acceleration") != std::string::npos) return 100.0;
  return 1000.0;
}

Vec3 json_vec(const json& j, const char* what) {
  if (!j.is_array() || j.size() != 3) throw std::invalid_argument(std::string("planner: '") + what + "' must be [n, e, d]");
  const Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  const double limit = magnitude_limit(what);
  if (!v.allFinite() || v.cwiseAbs().maxCoeff() > limit) {
    std::ostringstream m;
    m << "planner: '" << what << "' = [" << v.x() << ", " << v.y() << ", " << v.z() << "]: allowed finite, each |component| <= "
      << limit;
    throw std::invalid_argument(m.str());
  }
  return v;
}

// `cafarm plan` refuses keys it does not know, as sweep files do: a typo must not pass silently.
void require_known_keys(const json& object, std::initializer_list<const char*> allowed, const std::string& where) {
  if (!object.is_object()) throw std::invalid_argument("planner: '" + where + "' must be a JSON object");
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (known) continue;
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    throw std::invalid_argument("planner: unknown key '" + (where.empty() ? "" : where + ".") + it.key() +
                                "'; allowed: " + list);
  }
}

json inputs_json(const PlanningInputs& in) {
  return json{{"host",
               {{"position_m", vec_json(in.host.position_m)},
                {"velocity_mps", vec_json(in.host.velocity_mps)},
                {"acceleration_mps2", vec_json(in.host.acceleration_mps2)},
                {"airspeed_mps", in.host.airspeed_mps}}},
              {"intruder",
               {{"position_m", vec_json(in.intruder.position_m)}, {"velocity_mps", vec_json(in.intruder.velocity_mps)}}},
              {"route", {{"point_m", vec_json(in.route.point_m)}, {"velocity_mps", vec_json(in.route.velocity_mps)}}}};
}

PlanningInputs inputs_from_json(const json& j) {
  if (!j.contains("host") || !j.contains("intruder"))
    throw std::invalid_argument("planner: input needs 'host' and 'intruder'");
  const json& h = j.at("host");
  PlanningInputs in;
  const Vec3 pos = json_vec(h.at("position_m"), "host.position_m");
  const Vec3 vel = json_vec(h.at("velocity_mps"), "host.velocity_mps");
  in.host = steady_host_state(pos, vel, h.value("bank_deg", 0.0) * units::deg);
  if (h.contains("acceleration_mps2")) in.host.acceleration_mps2 = json_vec(h.at("acceleration_mps2"), "host.acceleration_mps2");
  in.host.airspeed_mps = h.value("airspeed_mps", vel.norm());
  if (!(in.host.airspeed_mps > 1.0) || vel.norm() < 1.0)
    throw std::invalid_argument("planner: host speed and airspeed must be > 1 m/s");
  const json& i = j.at("intruder");
  in.intruder.position_m = json_vec(i.at("position_m"), "intruder.position_m");
  in.intruder.velocity_mps = json_vec(i.at("velocity_mps"), "intruder.velocity_mps");
  if (j.contains("route")) {
    in.route.point_m = json_vec(j.at("route").at("point_m"), "route.point_m");
    in.route.velocity_mps = json_vec(j.at("route").at("velocity_mps"), "route.velocity_mps");
  } else {
    in.route = straight_route(in.host);
  }
  return in;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

}  // namespace

std::vector<PlannerCase> generate_case_set(std::uint64_t seed, int count, const PlannerParams& params) {
  std::vector<PlannerCase> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) out.push_back(make_case(seed, i, params));
  return out;
}

std::string case_set_to_json(const std::vector<PlannerCase>& cases) {
  json arr = json::array();
  for (const PlannerCase& c : cases) {
    json j = inputs_json(c.inputs);
    j["id"] = c.id;
    j["kind"] = c.kind;
    j["tcpa_s"] = c.tcpa_s;
    j["hmd_ft"] = c.hmd_ft;
    j["vmd_ft"] = c.vmd_ft;
    j["range_h_ft"] = c.range_h_ft;
    j["range_v_ft"] = c.range_v_ft;
    j["critical"] = c.critical;
    arr.push_back(j);
  }
  json root{{"description",
             "TPA stand-alone case set: generate_case_set(seed, count) in common/planner/cases.cpp; "
             "rule in docs/planner.md. SI units, NED frame."},
            {"seed", kCaseSetSeed},
            {"count", cases.size()},
            {"cases", arr}};
  return root.dump(1);
}

std::vector<PlannerCase> case_set_from_json(const std::string& text) {
  const json root = json::parse(text);
  std::vector<PlannerCase> out;
  for (const json& j : root.at("cases")) {
    PlannerCase c;
    c.id = json_integer<int>(j, "id");
    c.kind = j.at("kind").get<std::string>();
    c.inputs = inputs_from_json(j);
    compute_case_geometry(c);
    out.push_back(c);
  }
  return out;
}

std::vector<PlannerCase> load_case_set(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("planner: cannot open case set '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return case_set_from_json(ss.str());
}

std::string default_case_set_path() { return data_path("planner/cases.json"); }

std::string SolverStats::per_case_csv() const {
  std::ostringstream os;
  os << "solver,id,critical,class,evaluations,stage1_evaluations,wall_ms,cpu_ms,warm_class,warm_evaluations,warm_wall_ms,warm_cpu_ms,status\n";
  for (const CaseRecord& r : per_case) {
    os << solver << ',' << r.id << ',' << (r.critical ? 1 : 0) << ',' << to_string(r.result_class) << ','
       << r.evaluations << ',' << r.stage1_evaluations << ',' << r.wall_ms << ',' << r.cpu_ms << ',';
    if (r.warm_run)
      os << to_string(r.warm_class) << ',' << r.warm_evaluations << ',' << r.warm_wall_ms << ',' << r.warm_cpu_ms;
    else
      os << ",,,";
    std::string status = r.status;
    std::replace(status.begin(), status.end(), '"', '\'');
    os << ",\"" << status << "\"\n";
  }
  return os.str();
}

std::string SolverStats::to_json() const {
  json cc;
  for (int k = 0; k < 5; ++k) cc[to_string(static_cast<ResultClass>(k))] = class_counts[k];
  return json{{"solver", solver},
              {"cases", cases},
              {"noncritical_cases", noncritical_cases},
              {"feasible_rate", feasible_rate},
              {"feasible_rate_noncritical", feasible_rate_noncritical},
              {"p50_ms", p50_ms},
              {"p95_ms", p95_ms},
              {"max_ms", max_ms},
              {"mean_evaluations", mean_evaluations},
              {"mean_stage1_evaluations", mean_stage1_evaluations},
              {"mean_stage2_evaluations", mean_stage2_evaluations},
              {"mean_ms", mean_ms},
              {"warm_p50_ms", warm_p50_ms},
              {"warm_max_ms", warm_max_ms},
              {"warm_feasible_rate", warm_feasible_rate},
              {"cpu_p50_ms", cpu_p50_ms},
              {"cpu_p95_ms", cpu_p95_ms},
              {"cpu_max_ms", cpu_max_ms},
              {"warm_cpu_p50_ms", warm_cpu_p50_ms},
              {"warm_cpu_max_ms", warm_cpu_max_ms},
              {"class_counts", cc}}
      .dump();
}

SolverStats run_case_set(const std::vector<PlannerCase>& cases, const Solver& solver, const PlannerParams& params,
                         const SolverBudget& budget, bool warm, double warm_dt_s,
                         const std::function<void(std::size_t, std::size_t)>& on_case) {
  SolverStats s;
  s.solver = solver.name();
  std::vector<double> ms, warm_ms, cpu, warm_cpu;
  int feasible = 0, feasible_nc = 0, warm_feasible = 0;
  double evals = 0.0, stage1 = 0.0;
  for (const PlannerCase& c : cases) {
    const PlanningProblem pb(c.inputs, params);
    const PlanResult r = solver.solve(pb, budget, std::nullopt);
    CaseRecord rec;
    rec.id = c.id;
    rec.critical = c.critical;
    rec.result_class = r.result_class;
    rec.evaluations = r.evaluations;
    rec.stage1_evaluations = r.stage1_evaluations;
    rec.wall_ms = r.wall_ms;
    rec.cpu_ms = r.cpu_ms;
    rec.status = r.status;
    ++s.cases;
    if (!c.critical) ++s.noncritical_cases;
    ms.push_back(r.wall_ms);
    cpu.push_back(r.cpu_ms);
    evals += r.evaluations;
    stage1 += r.stage1_evaluations;
    ++s.class_counts[static_cast<int>(r.result_class)];
    if (r.feasible()) {
      ++feasible;
      if (!c.critical) ++feasible_nc;
    }
    if (warm) {
      const PlanningProblem next(advance_inputs(r, pb, warm_dt_s), params);
      const Eigen::VectorXd guess = shift_plan(r, pb, next, warm_dt_s);
      const PlanResult w = solver.solve(next, budget, guess);
      warm_ms.push_back(w.wall_ms);
      warm_cpu.push_back(w.cpu_ms);
      if (w.feasible()) ++warm_feasible;
      rec.warm_run = true;
      rec.warm_class = w.result_class;
      rec.warm_evaluations = w.evaluations;
      rec.warm_wall_ms = w.wall_ms;
      rec.warm_cpu_ms = w.cpu_ms;
    }
    s.per_case.push_back(rec);
    if (on_case) on_case(s.per_case.size(), cases.size());
  }
  if (s.cases > 0) {
    s.feasible_rate = static_cast<double>(feasible) / s.cases;
    s.mean_evaluations = evals / s.cases;
    s.mean_stage1_evaluations = stage1 / s.cases;
    s.mean_stage2_evaluations = (evals - stage1) / s.cases;
    double total_ms = 0.0;
    for (double t : ms) total_ms += t;
    s.mean_ms = total_ms / s.cases;
  }
  if (s.noncritical_cases > 0) s.feasible_rate_noncritical = static_cast<double>(feasible_nc) / s.noncritical_cases;
  s.p50_ms = percentile(ms, 0.5);
  s.p95_ms = percentile(ms, 0.95);
  s.max_ms = ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end());
  s.cpu_p50_ms = percentile(cpu, 0.5);
  s.cpu_p95_ms = percentile(cpu, 0.95);
  s.cpu_max_ms = cpu.empty() ? 0.0 : *std::max_element(cpu.begin(), cpu.end());
  if (!warm_cpu.empty()) {
    s.warm_cpu_p50_ms = percentile(warm_cpu, 0.5);
    s.warm_cpu_max_ms = *std::max_element(warm_cpu.begin(), warm_cpu.end());
  }
  if (!warm_ms.empty()) {
    s.warm_p50_ms = percentile(warm_ms, 0.5);
    s.warm_max_ms = *std::max_element(warm_ms.begin(), warm_ms.end());
    s.warm_feasible_rate = static_cast<double>(warm_feasible) / warm_ms.size();
  }
  return s;
}

std::string plan_case_json(const std::string& json_in) {
  json j;
  try {
    j = json::parse(json_in);
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("planner: input is not JSON: ") + e.what());
  }
  try {
    require_known_keys(j, {"host", "intruder", "route", "solver", "budget", "initial_guess", "params"}, "");
    require_known_keys(j.value("host", json::object()),
                       {"position_m", "velocity_mps", "acceleration_mps2", "bank_deg", "airspeed_mps"}, "host");
    require_known_keys(j.value("intruder", json::object()), {"position_m", "velocity_mps"}, "intruder");
    if (j.contains("route")) require_known_keys(j.at("route"), {"point_m", "velocity_mps"}, "route");
    if (j.contains("budget")) require_known_keys(j.at("budget"), {"max_evaluations", "max_iterations"}, "budget");
    if (j.contains("params")) require_known_keys(j.at("params"), {"horizon_s", "collocation_points"}, "params");
    PlannerCase c;
    c.inputs = inputs_from_json(j);
    compute_case_geometry(c);
    PlannerParams params;
    if (j.contains("params")) {
      const json& p = j.at("params");
      params.horizon_s = p.value("horizon_s", params.horizon_s);
      params.collocation_points = p.value("collocation_points", params.collocation_points);
    }
    const std::vector<std::string> errors = params.validate();
    if (!errors.empty()) throw std::invalid_argument("planner: " + errors.front());
    SolverBudget budget;
    if (j.contains("budget")) {
      budget.max_evaluations = j.at("budget").value("max_evaluations", 0);
      budget.max_iterations = j.at("budget").value("max_iterations", 0);
    }
    std::optional<Eigen::VectorXd> guess;
    if (j.contains("initial_guess")) {
      const std::vector<double> g = j.at("initial_guess").get<std::vector<double>>();
      if (g.size() != kNumVariables) throw std::invalid_argument("planner: initial_guess needs 15 values (eq. 5.3.19)");
      guess = Eigen::Map<const Eigen::VectorXd>(g.data(), kNumVariables);
    }
    const std::unique_ptr<Solver> solver = make_solver(j.value("solver", std::string("sqp")));
    const PlanningProblem pb(c.inputs, params);
    const PlanResult r = solver->solve(pb, budget, guess);
    json traj = json::array();
    // The plan sampled every 0.5 s (the deliberative logic samples what it needs itself).
    for (const TrajectorySample& s : pb.sample(r.zbar, 0.5))
      traj.push_back({{"t_s", s.t_s}, {"position_m", vec_json(s.position_m)}, {"velocity_mps", vec_json(s.velocity_mps)}});
    json out{{"solver", r.solver},
             {"class", to_string(r.result_class)},
             {"feasible", r.feasible()},
             {"max_violation_pct", r.constraints.max_violation_pct},
             {"max_obstacle_violation_pct", r.constraints.max_obstacle_violation_pct},
             {"max_performance_violation_pct", r.constraints.max_performance_violation_pct},
             {"cost", r.cost},
             {"min_volume_ratio", r.min_volume_ratio},
             {"evaluations", r.evaluations},
             {"gradient_evaluations", r.gradient_evaluations},
             {"stage1_evaluations", r.stage1_evaluations},
             {"iterations", r.iterations},
             {"wall_ms", r.wall_ms},
             {"cpu_ms", r.cpu_ms},
             {"critical", c.critical},
             {"worst_constraint",
              {{"row", r.constraints.worst_index},
               {"name", pb.row_name(r.constraints.worst_index)},
               {"t_s", r.constraints.worst_index >= 0
                           ? pb.collocation_time_s(std::min(r.constraints.worst_index / kConstraintsPerPoint,
                                                            pb.num_points() - 1))
                           : 0.0}}},
             {"status", r.status},
             {"constraint_vector_pct",
              std::vector<double>(r.constraint_vector.data(), r.constraint_vector.data() + r.constraint_vector.size())},
             {"xi", std::vector<double>(r.xi.data(), r.xi.data() + r.xi.size())},
             {"trajectory", traj}};
    return out.dump();
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("planner: bad input: ") + e.what());
  }
}

}  // namespace cafarm::planner
