/* cafarm/logic_plugin.h: the C ABI of a collision avoidance logic plug-in.
 *
 * A plug-in is a shared object (.so) exporting one function,
 * cafarm_logic_plugin_entry(), that returns a table of functions. cafarm's
 * worker and `cafarm simulate` load it with dlopen, check abi_version and
 * struct_size, make one logic instance per encounter run with create() from
 * the sweep's [logics.parameters] table (as a JSON object; a C plug-in reads
 * a flat one with cafarm/logic_plugin_parameters.h), call update()
 * every update_period_s() of simulation time, and destroy() it after the run.
 * The same inputs and outputs as cafarm's C++ CollisionAvoidanceLogic
 * (common/logic/logic.hpp), as plain C structs. docs/plugins.md walks through
 * an example (examples/plugins/vertical-only/).
 *
 * Frames and units: every vector is in the navigation frame N (north, east,
 * down) in SI units; the unit of each field ends its name (_m, _mps, _rad, _s).
 *
 * Rules a plug-in must keep:
 *   - Deterministic: the same parameters and the same input sequence give the
 *     same outputs, bit for bit (results are compared by digest). No clocks,
 *     no unseeded randomness, no state shared between instances.
 *   - Reentrant across instances: `cafarm simulate --threads N` runs
 *     instances on several threads at once (one instance is only ever used
 *     by one thread at a time).
 *   - Errors are returned, never printed: create() returns NULL and update()
 *     a non-zero value, with the reason in last_error().
 * The header is C99 and includes only <stddef.h> and <stdint.h>.
 */
#ifndef CAFARM_LOGIC_PLUGIN_H
#define CAFARM_LOGIC_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Raised whenever a struct or function below changes incompatibly; cafarm
 * refuses a plug-in built against another version. */
#define CAFARM_LOGIC_PLUGIN_ABI_VERSION 1u

/* The one symbol cafarm looks up (dlsym). */
#define CAFARM_LOGIC_PLUGIN_ENTRY_SYMBOL "cafarm_logic_plugin_entry"

/* Track status (Figure 3.17 of the thesis). */
#define CAFARM_TRACK_NONE 0      /* nothing is known: position and velocity carry no information */
#define CAFARM_TRACK_NEW 1
#define CAFARM_TRACK_UPDATED 2
#define CAFARM_TRACK_PREDICTED 3 /* no measurement this step: the tracker's prediction */

/* Logic modes (the baseline's state machine, Figure 3.18); other logics map theirs onto these. */
#define CAFARM_MODE_CONFLICT_DETECTION 0
#define CAFARM_MODE_CONFLICT_RESOLUTION 1
#define CAFARM_MODE_CONFLICT_CLEARANCE 2
#define CAFARM_MODE_ESTIMATED_CONFLICT_RESOLUTION 3

/* A manoeuvre command c = [Vg, chi, Vv] (eq. 3.2.3-3.2.4). */
typedef struct cafarm_manoeuvre_command {
  double ground_speed_mps;   /* Vg [m/s] */
  double track_rad;          /* chi [rad], ground track from north, clockwise */
  double vertical_speed_mps; /* Vv [m/s], positive up */
} cafarm_manoeuvre_command;

/* What the host knows of itself (x_nav, eq. 3.4.12). */
typedef struct cafarm_host_navigation {
  double position_north_m, position_east_m, position_down_m;          /* p_H [m] */
  double velocity_north_mps, velocity_east_mps, velocity_down_mps;    /* v_H [m/s], inertial */
  double roll_rad, pitch_rad, yaw_rad;                                /* phi, theta, psi [rad] */
  double airspeed_mps;                                                /* true airspeed V_a [m/s] */
  double flight_path_rad;                                             /* gamma_a [rad] */
} cafarm_host_navigation;

/* What the host knows of the intruder: the tracker's output (§3.5.5). */
typedef struct cafarm_track {
  int32_t status;             /* CAFARM_TRACK_* */
  int32_t in_field_of_regard; /* 1 when the intruder is inside the field of regard this step, else 0 */
  double position_north_m, position_east_m, position_down_m;       /* estimated intruder position [m] */
  double velocity_north_mps, velocity_east_mps, velocity_down_mps; /* estimated intruder velocity [m/s] */
  /* 1-sigma error the tracker reports per axis (0: exact) */
  double position_sigma_north_m, position_sigma_east_m, position_sigma_down_m;
  double velocity_sigma_north_mps, velocity_sigma_east_mps, velocity_sigma_down_mps;
} cafarm_track;

typedef struct cafarm_logic_input {
  double time_s;                    /* simulation time in the encounter window [s] */
  cafarm_host_navigation host;
  cafarm_track track;
  cafarm_manoeuvre_command nominal; /* the encounter model's command for this instant */
} cafarm_logic_input;

/* Filled by update(); cafarm zeroes it before each call. What is read when:
 *   mode      at every update; it decides what the host flies from this update
 *             until the next one:
 *             CAFARM_MODE_CONFLICT_DETECTION: the live nominal command of every
 *               simulation step (input.nominal as it changes); `command` is not
 *               flown (it must still be finite);
 *             any other mode: `command`, held until the next update. Its
 *               ground speed must give an airspeed sqrt(Vg^2 + Vv^2) within
 *               the host's envelope and its vertical speed the host's
 *               vertical-speed limits (Table 3.7: 137-290 kt within the
 *               aircraft's 70-150 m/s, +-2000 ft/min), unless the field equals
 *               the nominal command's; otherwise the job fails naming the field
 *               (a zeroed command is never flown). Any finite track angle.
 *   alert, conflicts_detected, all_cleared: at every update, for the outcome
 *             (Table 4.1) and the features N_con and CoC (§4.3.1).
 *   resolving at every update: the steps from one with resolving = 1 to the
 *             next update are the ones the feedback features lambda_ava and
 *             lambda_err cover (eq. 4.3.1-4.3.4); it does not decide what is flown.
 *   has_intruder_estimate and the intruder fields: while resolving = 1, the
 *             state the logic used, compared with the truth for lambda_err. */
typedef struct cafarm_logic_output {
  cafarm_manoeuvre_command command; /* flown while mode is not CONFLICT_DETECTION (above); always finite */
  int32_t mode;                     /* CAFARM_MODE_* */
  int32_t alert;                    /* 1: an alert is active at this update */
  int32_t resolving;                /* 1: between conflict detection and clearance (feedback features only) */
  int32_t conflicts_detected;       /* conflicts detected so far in this run (>= 0, never decreasing) */
  int32_t all_cleared;              /* 1: every detected conflict has been cleared */
  int32_t has_intruder_estimate;    /* 1: the intruder fields below are the state the logic used */
  double intruder_position_north_m, intruder_position_east_m, intruder_position_down_m;
  double intruder_velocity_north_mps, intruder_velocity_east_mps, intruder_velocity_down_mps;
} cafarm_logic_output;

/* One logic instance (one encounter run); its layout is the plug-in's own. */
typedef struct cafarm_logic cafarm_logic;

typedef struct cafarm_logic_plugin {
  uint32_t abi_version; /* CAFARM_LOGIC_PLUGIN_ABI_VERSION of the header the plug-in was built with */
  uint32_t struct_size; /* sizeof(cafarm_logic_plugin) */
  const char* name;     /* for messages, e.g. "vertical-only" */
  /* A new instance from the parameters: a JSON object as UTF-8 text ("{}"
   * when the sweep gives none). NULL on error (unknown key, bad value): then
   * last_error(NULL) on the same thread says why. */
  cafarm_logic* (*create)(const char* parameters_json);
  /* Update interval of the instance [s], > 0; constant for its life. */
  double (*update_period_s)(const cafarm_logic* logic);
  /* One update; 0 on success, otherwise an error (the job fails with last_error(logic)). */
  int (*update)(cafarm_logic* logic, const cafarm_logic_input* input, cafarm_logic_output* output);
  void (*destroy)(cafarm_logic* logic);
  /* The last error of `logic`, or of the last failed create() on this thread
   * when `logic` is NULL; valid until the next call on the same instance
   * (or thread). Never NULL: "" when there was none. */
  const char* (*last_error)(const cafarm_logic* logic);
} cafarm_logic_plugin;

/* Exported by the plug-in: its table, static for the life of the library. */
#if defined(__GNUC__)
#define CAFARM_PLUGIN_EXPORT __attribute__((visibility("default")))
#else
#define CAFARM_PLUGIN_EXPORT
#endif
typedef const cafarm_logic_plugin* (*cafarm_logic_plugin_entry_fn)(void);
CAFARM_PLUGIN_EXPORT const cafarm_logic_plugin* cafarm_logic_plugin_entry(void);

#ifdef __cplusplus
}
#endif

#endif /* CAFARM_LOGIC_PLUGIN_H */
