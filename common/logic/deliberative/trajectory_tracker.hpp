#pragma once
// Trajectory Tracker of the deliberative logic (thesis §6.2.3, Figures
// 6.6-6.8, Table 6.1): a two-degree-of-freedom controller that makes the host
// fly the execution trajectory selected by the Trajectory Manager.
//
// In:  the execution trajectory (absolute simulation time, positions and
//      velocities @frame N), the current time t [s], the host navigation state
//      (position, inertial velocity @frame N).
// Out: the manoeuvre command [V_H, chi, V_V] (ground speed, track, vertical
//      speed up) = feedforward u_d (eq. 6.2.1) + PID feedback.
// State: the three PID integrals.
//
// Frames: the thesis's resolution frame R is N translated to the planning
// origin; a translation changes neither p_D - p_H nor the rotation to D, so
// everything here is @frame N. D has its origin at the desired point, x along
// the desired horizontal velocity, z down (eq. 6.2.2-6.2.5).
// No wind in the farm's conditions: the inertial command is the command
// (eq. 6.2.6 with a zero wind estimate).
#include <vector>

#include "core/frames.hpp"
#include "core/signals.hpp"
#include "logic/deliberative/deliberative_params.hpp"
#include "logic/deliberative/pid.hpp"

namespace cafarm {

// One sample of a planned trajectory at absolute simulation time t_s.
struct TrajectoryPoint {
  double t_s = 0.0;
  Vec3 position_m = Vec3::Zero();        // @frame N
  Vec3 velocity_mps = Vec3::Zero();      // @frame N
  Vec3 acceleration_mps2 = Vec3::Zero(); // @frame N
};

// A trajectory as samples increasing in time. at(t) interpolates (cubic
// Hermite in position, linear in velocity and acceleration) and continues
// the end samples at constant velocity outside [start_s, end_s].
class PlannedTrajectory {
 public:
  PlannedTrajectory() = default;
  // Throws std::invalid_argument when empty or the times do not increase.
  explicit PlannedTrajectory(std::vector<TrajectoryPoint> points);
  // p(t) = p0 + v (t - t0) over [t0, t0 + duration], sampled every dt.
  static PlannedTrajectory straight_line(double t0_s, const Vec3& position_m, const Vec3& velocity_mps,
                                         double duration_s, double dt_s);

  TrajectoryPoint at(double t_s) const;
  double start_s() const { return points_.front().t_s; }
  double end_s() const { return points_.back().t_s; }
  bool empty() const { return points_.empty(); }
  const std::vector<TrajectoryPoint>& points() const { return points_; }

 private:
  std::vector<TrajectoryPoint> points_;
};

// The desired state at one instant: u_d of eq. 6.2.1 and what the feedback needs.
struct DesiredState {
  Vec3 position_m = Vec3::Zero();    // p_D @frame N
  Vec3 velocity_mps = Vec3::Zero();  // v_D @frame N
  double horizontal_speed_mps = 0.0; // V_H,d
  double track_rad = 0.0;            // chi_d
  double vertical_speed_mps = 0.0;   // V_V,d (up)
  double track_rate_rad_s = 0.0;     // chi-dot_d, from the horizontal acceleration
};
DesiredState desired_state(const TrajectoryPoint& point);

// Errors in the desired-path frame D: e = C_R^D (p_D - p_H) (eq. 6.2.2) and
// e-dot = C_R^D (v_D - v_H) + C-dot_R^D (p_D - p_H) (eq. 6.2.3-6.2.5).
struct TrackingError {
  Vec3 error_m = Vec3::Zero();         // [e_x along, e_y right, e_z down]
  Vec3 error_rate_mps = Vec3::Zero();
};
TrackingError tracking_error(const DesiredState& desired, const Vec3& host_position_m,
                             const Vec3& host_velocity_mps);

struct TrackerState {
  PidState along, cross, vertical;
};

struct TrackerOutput {
  ManoeuvreCommand command;      // feedforward + feedback
  ManoeuvreCommand feedforward;  // u_d
  TrackingError error;
};

struct TrackerStep {
  TrackerState state;
  TrackerOutput output;
};

// One tracker update at time t: interpolate, feedforward, three PIDs
// (e_x -> V_H,fb; e_y -> chi_fb; e_z -> -V_V,fb), dt = params.period_s().
TrackerStep tracker_step(const TrackerParams& params, const TrackerState& state,
                         const PlannedTrajectory& execution, double time_s, const HostNavigation& host);

}  // namespace cafarm
