/* cafarm/logic_plugin.h and cafarm/logic_plugin_parameters.h compile as
 * strict C99 (-std=c99 -pedantic-errors): every type, constant and function a
 * plug-in uses, in a translation unit of its own. */
#include <cafarm/logic_plugin.h>
#include <cafarm/logic_plugin_parameters.h>

#include <string.h>

int cafarm_header_c99_check(void);
int cafarm_header_c99_check(void) {
  cafarm_logic_input in;
  cafarm_logic_output out;
  cafarm_logic_plugin table;
  memset(&in, 0, sizeof in);
  memset(&out, 0, sizeof out);
  memset(&table, 0, sizeof table);
  table.abi_version = CAFARM_LOGIC_PLUGIN_ABI_VERSION;
  table.struct_size = sizeof(cafarm_logic_plugin);
  table.name = "c99";
  in.track.status = CAFARM_TRACK_PREDICTED;
  out.mode = CAFARM_MODE_ESTIMATED_CONFLICT_RESOLUTION;
  {
    const char* allowed[] = {"gain"};
    char unknown[16];
    double gain = 1.0;
    const int found = cafarm_parameter_number("{\"gain\":2}", "gain", &gain);
    const int keys = cafarm_parameters_unknown_key("{\"gain\":2}", allowed, 1, unknown, sizeof unknown);
    return (int)table.abi_version + in.track.status + out.mode + found + keys + (int)gain;
  }
}
