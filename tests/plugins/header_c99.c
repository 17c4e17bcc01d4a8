/* cafarm/logic_plugin.h compiles as strict C99 (-std=c99 -pedantic-errors):
 * every type and constant a plug-in uses, in a translation unit of its own. */
#include <cafarm/logic_plugin.h>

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
  return (int)table.abi_version + in.track.status + out.mode;
}
