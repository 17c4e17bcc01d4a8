/* The plug-in ABI's layout pinned (issue 32, item 5): the size and every
 * field's offset of the structs of cafarm/logic_plugin.h, as a C11 compiler
 * lays them out on an LP64 target (x86-64, aarch64). A change that moves one
 * breaks every plug-in built against the old header without a word, so this
 * translation unit stops the build (tests/CMakeLists.txt builds it with the
 * test plug-ins). A change MEANT to move them raises
 * CAFARM_LOGIC_PLUGIN_ABI_VERSION (cafarm then refuses the old plug-ins) and
 * updates the numbers here in the same commit. */
#include <cafarm/logic_plugin.h>

#include <stddef.h>

#if !defined(__LP64__)
#error "abi_layout.c pins the LP64 layout"
#endif

#define PIN_SIZE(type, size) _Static_assert(sizeof(type) == (size), "sizeof(" #type ") moved")
#define PIN(type, field, offset) _Static_assert(offsetof(type, field) == (offset), #type "." #field " moved")

_Static_assert(CAFARM_LOGIC_PLUGIN_ABI_VERSION == 1u, "a new ABI version: pin its layout here");

PIN_SIZE(cafarm_manoeuvre_command, 24);
PIN(cafarm_manoeuvre_command, ground_speed_mps, 0);
PIN(cafarm_manoeuvre_command, track_rad, 8);
PIN(cafarm_manoeuvre_command, vertical_speed_mps, 16);

PIN_SIZE(cafarm_host_navigation, 88);
PIN(cafarm_host_navigation, position_north_m, 0);
PIN(cafarm_host_navigation, position_east_m, 8);
PIN(cafarm_host_navigation, position_down_m, 16);
PIN(cafarm_host_navigation, velocity_north_mps, 24);
PIN(cafarm_host_navigation, velocity_east_mps, 32);
PIN(cafarm_host_navigation, velocity_down_mps, 40);
PIN(cafarm_host_navigation, roll_rad, 48);
PIN(cafarm_host_navigation, pitch_rad, 56);
PIN(cafarm_host_navigation, yaw_rad, 64);
PIN(cafarm_host_navigation, airspeed_mps, 72);
PIN(cafarm_host_navigation, flight_path_rad, 80);

PIN_SIZE(cafarm_track, 104);
PIN(cafarm_track, status, 0);
PIN(cafarm_track, in_field_of_regard, 4);
PIN(cafarm_track, position_north_m, 8);
PIN(cafarm_track, position_east_m, 16);
PIN(cafarm_track, position_down_m, 24);
PIN(cafarm_track, velocity_north_mps, 32);
PIN(cafarm_track, velocity_east_mps, 40);
PIN(cafarm_track, velocity_down_mps, 48);
PIN(cafarm_track, position_sigma_north_m, 56);
PIN(cafarm_track, position_sigma_east_m, 64);
PIN(cafarm_track, position_sigma_down_m, 72);
PIN(cafarm_track, velocity_sigma_north_mps, 80);
PIN(cafarm_track, velocity_sigma_east_mps, 88);
PIN(cafarm_track, velocity_sigma_down_mps, 96);

PIN_SIZE(cafarm_logic_input, 224);
PIN(cafarm_logic_input, time_s, 0);
PIN(cafarm_logic_input, host, 8);
PIN(cafarm_logic_input, track, 96);
PIN(cafarm_logic_input, nominal, 200);

PIN_SIZE(cafarm_logic_output, 96);
PIN(cafarm_logic_output, command, 0);
PIN(cafarm_logic_output, mode, 24);
PIN(cafarm_logic_output, alert, 28);
PIN(cafarm_logic_output, resolving, 32);
PIN(cafarm_logic_output, conflicts_detected, 36);
PIN(cafarm_logic_output, all_cleared, 40);
PIN(cafarm_logic_output, has_intruder_estimate, 44);
PIN(cafarm_logic_output, intruder_position_north_m, 48);
PIN(cafarm_logic_output, intruder_position_east_m, 56);
PIN(cafarm_logic_output, intruder_position_down_m, 64);
PIN(cafarm_logic_output, intruder_velocity_north_mps, 72);
PIN(cafarm_logic_output, intruder_velocity_east_mps, 80);
PIN(cafarm_logic_output, intruder_velocity_down_mps, 88);

PIN_SIZE(cafarm_logic_plugin, 56);
PIN(cafarm_logic_plugin, abi_version, 0);
PIN(cafarm_logic_plugin, struct_size, 4);
PIN(cafarm_logic_plugin, name, 8);
PIN(cafarm_logic_plugin, create, 16);
PIN(cafarm_logic_plugin, update_period_s, 24);
PIN(cafarm_logic_plugin, update, 32);
PIN(cafarm_logic_plugin, destroy, 40);
PIN(cafarm_logic_plugin, last_error, 48);

/* The constants a plug-in compiles in. */
_Static_assert(CAFARM_TRACK_NONE == 0 && CAFARM_TRACK_NEW == 1 && CAFARM_TRACK_UPDATED == 2 &&
                   CAFARM_TRACK_PREDICTED == 3,
               "track status values moved");
_Static_assert(CAFARM_MODE_CONFLICT_DETECTION == 0 && CAFARM_MODE_CONFLICT_RESOLUTION == 1 &&
                   CAFARM_MODE_CONFLICT_CLEARANCE == 2 && CAFARM_MODE_ESTIMATED_CONFLICT_RESOLUTION == 3,
               "mode values moved");

int cafarm_abi_layout_pinned(void);
int cafarm_abi_layout_pinned(void) { return 1; }
