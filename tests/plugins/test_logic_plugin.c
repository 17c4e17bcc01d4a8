/* A plug-in for the tests, written in C (so it also compile-tests
 * cafarm/logic_plugin.h as C99). Its parameters pick a behaviour:
 *   {}                                  passes the nominal command through, never alerts
 *   {"period_s": 0.5}                   ... at another update period
 *   {"refuse": true}                    create() fails with a message
 *   {"crash_modulus": M, "crash_residue": R}
 *                                       segfaults in the first update of the encounters whose
 *                                       first input hashes to R modulo M (a deterministic subset)
 *   ... with "crash_as_error": true     returns an error there instead ("would crash"), to list them
 *   ... with "crash_as_hang": true      spins there for ever instead (a job that never returns)
 *   {"bad_mode": true}                  returns mode 7 (out of range)
 *   {"zero_command_s": T}               from time T resolves (mode 1) with a zeroed command
 *                                       (0 m/s ground speed: outside the host's envelope)
 *   {"fail_slowly_s": T}                fails its first update after sleeping T seconds (jobs that fail, slowly)
 *   {"climb_mps": C}                    alerts from its first update on and commands the nominal with C m/s
 *                                       more vertical speed (up): a command the host must fly (its
 *                                       altitude leaves the unequipped run's at C m/s)
 * Built with -DTEST_PLUGIN_ABI=N it claims ABI version N; with
 * -DTEST_PLUGIN_STRUCT_SIZE=N a function table of N bytes; with
 * -DTEST_PLUGIN_NO_ENTRY it exports no entry symbol. */
#define _POSIX_C_SOURCE 200809L /* nanosleep */
#include <cafarm/logic_plugin.h>
#include <cafarm/logic_plugin_parameters.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef TEST_PLUGIN_ABI
#define TEST_PLUGIN_ABI CAFARM_LOGIC_PLUGIN_ABI_VERSION
#endif
#ifndef TEST_PLUGIN_STRUCT_SIZE
#define TEST_PLUGIN_STRUCT_SIZE sizeof(cafarm_logic_plugin)
#endif

struct cafarm_logic {
  double period_s;
  int crash_as_error, crash_as_hang, bad_mode;
  double fail_slowly_s, zero_command_s;
  double climb_mps;
  long crash_modulus, crash_residue;
  int updates;
  char error[128];
};

static _Thread_local char create_error[128];

/* The value of `key` (cafarm/logic_plugin_parameters.h), `fallback` without it. */
static double number_of(const char* json, const char* key, double fallback) {
  double v = fallback;
  cafarm_parameter_number(json, key, &v);
  return v;
}

static int flag_of(const char* json, const char* key) { return number_of(json, key, 0.0) != 0.0; }

static cafarm_logic* create(const char* parameters_json) {
  if (flag_of(parameters_json, "refuse")) {
    snprintf(create_error, sizeof create_error, "parameter 'refuse' is true: refused as asked");
    return NULL;
  }
  cafarm_logic* l = calloc(1, sizeof *l);
  if (l == NULL) {
    snprintf(create_error, sizeof create_error, "out of memory");
    return NULL;
  }
  l->period_s = number_of(parameters_json, "period_s", 0.1);
  l->crash_modulus = (long)number_of(parameters_json, "crash_modulus", 0);
  l->crash_residue = (long)number_of(parameters_json, "crash_residue", 0);
  l->crash_as_error = flag_of(parameters_json, "crash_as_error");
  l->crash_as_hang = flag_of(parameters_json, "crash_as_hang");
  l->bad_mode = flag_of(parameters_json, "bad_mode");
  l->fail_slowly_s = number_of(parameters_json, "fail_slowly_s", 0.0);
  l->climb_mps = number_of(parameters_json, "climb_mps", 0.0);
  l->zero_command_s = number_of(parameters_json, "zero_command_s", -1.0);
  return l;
}

static double update_period_s(const cafarm_logic* l) { return l->period_s; }

/* FNV-1a over the bytes of the first input: the same encounter gives the same value in every process. */
static unsigned long long input_hash(const cafarm_logic_input* in) {
  const unsigned char* p = (const unsigned char*)&in->host;
  unsigned long long h = 1469598103934665603ULL;
  for (size_t i = 0; i < sizeof in->host; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

static int update(cafarm_logic* l, const cafarm_logic_input* in, cafarm_logic_output* out) {
  if (l->updates++ == 0 && l->crash_modulus > 0 && (long)(input_hash(in) % (unsigned long long)l->crash_modulus) == l->crash_residue) {
    if (l->crash_as_error) {
      snprintf(l->error, sizeof l->error, "would crash");
      return 1;
    }
    if (l->crash_as_hang) {
      volatile unsigned long spins = 0;
      for (;;) ++spins; /* the deliberate endless loop, at 100 % of a core */
    }
    volatile int* nowhere = NULL;
    *nowhere = 1; /* the deliberate segfault */
  }
  if (l->fail_slowly_s > 0.0) {
    struct timespec pause;
    pause.tv_sec = (time_t)l->fail_slowly_s;
    pause.tv_nsec = (long)((l->fail_slowly_s - (double)pause.tv_sec) * 1e9);
    nanosleep(&pause, NULL);
    snprintf(l->error, sizeof l->error, "failing slowly as asked");
    return 1;
  }
  out->command = in->nominal;
  out->mode = l->bad_mode ? 7 : CAFARM_MODE_CONFLICT_DETECTION;
  out->all_cleared = 1;
  if (l->climb_mps != 0.0) {
    out->command.vertical_speed_mps += l->climb_mps;
    out->mode = CAFARM_MODE_CONFLICT_RESOLUTION;
    out->alert = 1;
    out->resolving = 1;
    out->conflicts_detected = 1;
    out->all_cleared = 0;
  }
  if (l->zero_command_s >= 0.0 && in->time_s >= l->zero_command_s) {
    memset(&out->command, 0, sizeof out->command);
    out->mode = CAFARM_MODE_CONFLICT_RESOLUTION;
    out->alert = out->resolving = 1;
    out->conflicts_detected = 1;
    out->all_cleared = 0;
  }
  return 0;
}

static void destroy(cafarm_logic* l) { free(l); }

static const char* last_error(const cafarm_logic* l) { return l != NULL ? l->error : create_error; }

#ifndef TEST_PLUGIN_NO_ENTRY
const cafarm_logic_plugin* cafarm_logic_plugin_entry(void) {
  static const cafarm_logic_plugin table = {TEST_PLUGIN_ABI, TEST_PLUGIN_STRUCT_SIZE, "test",
                                            create,          update_period_s,             update,
                                            destroy,         last_error};
  return &table;
}
#endif
