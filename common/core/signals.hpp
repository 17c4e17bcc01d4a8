#pragma once
// The signals that flow between the models of the thesis's Figure 3.1:
//   encounter model --ManoeuvreCommand--> host aircraft / intruder
//   host aircraft  --HostNavigation-->   surveillance, logic
//   intruder       --IntruderTruth-->    surveillance, outcome evaluation
//   surveillance   --Track-->            logic
//   logic          --ManoeuvreCommand--> host aircraft
// Like PX4 messages: plain structs, every field with its unit and frame.
// All frames are the navigation frame N (north-east-down) unless a field says otherwise.
#include <cstdint>

#include "core/frames.hpp"

namespace cafarm {

// Manoeuvre command c = [Vg, chi, Vv]^T (eq. 3.2.3-3.2.4).
struct ManoeuvreCommand {
  double ground_speed_mps = 0.0;    // Vg [m/s]
  double track_rad = 0.0;           // chi [rad], ground track angle from north, clockwise
  double vertical_speed_mps = 0.0;  // Vv [m/s], positive up (= -v_D)
};

// Host navigation state x_nav = x_H + epsilon (eq. 3.4.12-3.4.14).
struct HostNavigation {
  Vec3 position_m = Vec3::Zero();      // p_H [m] @frame N
  Vec3 velocity_mps = Vec3::Zero();    // v_H [m/s] @frame N (inertial)
  double roll_rad = 0.0;               // phi = mu (bank angle)
  double pitch_rad = 0.0;              // theta = alpha + gamma_a
  double yaw_rad = 0.0;                // psi = chi_a
  double airspeed_mps = 0.0;           // V_a [m/s] true airspeed
  double flight_path_rad = 0.0;        // gamma_a [rad]
};

// True intruder state x_I (eq. 3.3.5).
struct IntruderTruth {
  Vec3 position_m = Vec3::Zero();    // p_I [m] @frame N
  Vec3 velocity_mps = Vec3::Zero();  // v_I [m/s] @frame N
};

// Track status of the tracker's state machine (Figure 3.17).
enum class TrackStatus : std::uint8_t { no_track = 0, new_track = 1, updated_track = 2, predicted_track = 3 };

// The tracker's output: what the host knows of the intruder (§3.5.5).
// When status == no_track, position and velocity carry no information.
struct Track {
  TrackStatus status = TrackStatus::no_track;
  bool in_field_of_regard = false;   // delta_FOR of the current step (eq. 3.5.12); for lambda_ava
  Vec3 position_m = Vec3::Zero();    // estimated intruder position [m] @frame N
  Vec3 velocity_mps = Vec3::Zero();  // estimated intruder velocity [m/s] @frame N
  // The accuracy the tracker reports with its estimate, as a real sensor does
  // (ADS-B NACp / NACv, a radar track's covariance): the 1-sigma error per
  // N, E, D axis of the position [m] and velocity [m/s]; zero when the
  // estimate is exact (no measurement noise). Not part of the thesis's model.
  Vec3 position_sigma_m = Vec3::Zero();
  Vec3 velocity_sigma_mps = Vec3::Zero();
};

}  // namespace cafarm
