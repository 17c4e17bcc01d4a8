/* cafarm/logic_plugin_parameters.h: the parameters of a plug-in logic without
 * a JSON parser.
 *
 * create() receives the sweep's [logics.parameters] table as a JSON object
 * ("{}" without one; cafarm writes it compactly, e.g. {"gain":2.0,"on":true}).
 * For the common case of a flat table of numbers and booleans these two
 * functions are all a C plug-in needs:
 *
 *   double gain = 1.0;   (the default)
 *   const char* allowed[] = {"gain", "on"};
 *   char unknown[64];
 *   if (cafarm_parameters_unknown_key(json, allowed, 2, unknown, sizeof unknown) != CAFARM_PARAMETER_OK)
 *     ... refuse: unknown key `unknown`, or CAFARM_PARAMETER_MALFORMED
 *   if (cafarm_parameter_number(json, "gain", &gain) > CAFARM_PARAMETER_ABSENT)
 *     ... refuse: "gain" is not a number
 *
 * A number is read with strtod in the C locale's notation (cafarm never
 * changes the locale of the process); true and false read as 1 and 0. A
 * value of another type (a string, an array, a nested table) is
 * CAFARM_PARAMETER_NOT_A_NUMBER for cafarm_parameter_number and skipped by
 * cafarm_parameters_unknown_key. Header only, C99, no allocation,
 * thread-safe (no state). examples/plugins/vertical-only/ uses it.
 */
#ifndef CAFARM_LOGIC_PLUGIN_PARAMETERS_H
#define CAFARM_LOGIC_PLUGIN_PARAMETERS_H

#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CAFARM_PARAMETER_OK 0           /* found (a number), or every key allowed */
#define CAFARM_PARAMETER_ABSENT 1       /* the key is not in the object: keep the default */
#define CAFARM_PARAMETER_NOT_A_NUMBER 2 /* the key's value is not a number, true or false */
#define CAFARM_PARAMETER_UNKNOWN_KEY 3  /* a key outside the allowed list (copied out) */
#define CAFARM_PARAMETER_MALFORMED 4    /* not a JSON object */

/* Internal: past white space. */
static inline const char* cafarm_parameters_skip_space_(const char* p) {
  while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
  return p;
}

/* Internal: past a JSON string starting at its opening quote, or NULL. */
static inline const char* cafarm_parameters_skip_string_(const char* p) {
  if (*p != '"') return NULL;
  for (++p; *p != '\0'; ++p) {
    if (*p == '\\') {
      if (*++p == '\0') return NULL;
    } else if (*p == '"') {
      return p + 1;
    }
  }
  return NULL;
}

/* Internal: past one JSON value (nested objects and arrays included), or NULL. */
static inline const char* cafarm_parameters_skip_value_(const char* p) {
  int depth = 0;
  p = cafarm_parameters_skip_space_(p);
  do {
    if (*p == '"') {
      p = cafarm_parameters_skip_string_(p);
      if (p == NULL) return NULL;
    } else if (*p == '{' || *p == '[') {
      ++depth;
      ++p;
    } else if (*p == '}' || *p == ']') {
      if (--depth < 0) return NULL;
      ++p;
    } else if (*p == '\0') {
      return NULL;
    } else if (depth == 0) {
      /* A number, true, false or null: up to the next delimiter. */
      const char* start = p;
      while (*p != '\0' && *p != ',' && *p != '}' && *p != ']' && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r')
        ++p;
      if (p == start) return NULL;
    } else {
      ++p; /* inside a nested value: any other character */
    }
  } while (depth > 0);
  return p;
}

/* Internal: calls visit(key, key_length, value, context) for each member of
 * the top-level object; stops when visit returns non-zero and returns that
 * (then the rest of the text is not checked).
 * CAFARM_PARAMETER_MALFORMED when `json` is not an object. A key is compared
 * as written (cafarm writes keys without escapes). */
static inline int cafarm_parameters_each_(const char* json, int (*visit)(const char*, size_t, const char*, void*),
                                          void* context) {
  const char* p = cafarm_parameters_skip_space_(json != NULL ? json : "");
  if (*p++ != '{') return CAFARM_PARAMETER_MALFORMED;
  p = cafarm_parameters_skip_space_(p);
  if (*p == '}') return cafarm_parameters_skip_space_(p + 1)[0] == '\0' ? CAFARM_PARAMETER_OK : CAFARM_PARAMETER_MALFORMED;
  for (;;) {
    const char* key = p + 1;
    const char* after_key = cafarm_parameters_skip_string_(p);
    if (after_key == NULL) return CAFARM_PARAMETER_MALFORMED;
    p = cafarm_parameters_skip_space_(after_key);
    if (*p++ != ':') return CAFARM_PARAMETER_MALFORMED;
    const char* value = cafarm_parameters_skip_space_(p);
    p = cafarm_parameters_skip_value_(value);
    if (p == NULL) return CAFARM_PARAMETER_MALFORMED;
    const int stop = visit(key, (size_t)(after_key - 1 - key), value, context);
    if (stop != 0) return stop;
    p = cafarm_parameters_skip_space_(p);
    if (*p == '}') return cafarm_parameters_skip_space_(p + 1)[0] == '\0' ? CAFARM_PARAMETER_OK : CAFARM_PARAMETER_MALFORMED;
    if (*p++ != ',') return CAFARM_PARAMETER_MALFORMED;
    p = cafarm_parameters_skip_space_(p);
  }
}

struct cafarm_parameters_find_ {
  const char* key;
  double* value;
  int status;
};

static inline int cafarm_parameters_find_visit_(const char* key, size_t length, const char* value, void* context) {
  struct cafarm_parameters_find_* f = (struct cafarm_parameters_find_*)context;
  if (strlen(f->key) != length || strncmp(f->key, key, length) != 0) return 0;
  if (strncmp(value, "true", 4) == 0) {
    *f->value = 1.0;
  } else if (strncmp(value, "false", 5) == 0) {
    *f->value = 0.0;
  } else {
    char* end = NULL;
    const double v = strtod(value, &end);
    const char* rest = cafarm_parameters_skip_space_(end);
    if (end == value || (*rest != ',' && *rest != '}') || *value == '"') {
      f->status = CAFARM_PARAMETER_NOT_A_NUMBER;
      return 0;
    }
    *f->value = v;
  }
  f->status = CAFARM_PARAMETER_OK;
  return 0; /* on to the end: the whole text must be an object */
}

/* The number (or boolean as 1 / 0) of top-level key `key` into *value:
 * CAFARM_PARAMETER_OK, or ABSENT (then *value is unchanged: the default),
 * NOT_A_NUMBER or MALFORMED. */
static inline int cafarm_parameter_number(const char* json, const char* key, double* value) {
  struct cafarm_parameters_find_ f;
  int walk;
  f.key = key;
  f.value = value;
  f.status = CAFARM_PARAMETER_ABSENT;
  walk = cafarm_parameters_each_(json, cafarm_parameters_find_visit_, &f);
  return walk == CAFARM_PARAMETER_MALFORMED ? walk : f.status;
}

struct cafarm_parameters_keys_ {
  const char* const* allowed;
  size_t count;
  char* unknown;
  size_t unknown_size;
};

static inline int cafarm_parameters_keys_visit_(const char* key, size_t length, const char* value, void* context) {
  struct cafarm_parameters_keys_* k = (struct cafarm_parameters_keys_*)context;
  size_t i;
  (void)value;
  for (i = 0; i < k->count; ++i)
    if (strlen(k->allowed[i]) == length && strncmp(k->allowed[i], key, length) == 0) return 0;
  if (k->unknown != NULL && k->unknown_size > 0) {
    const size_t n = length < k->unknown_size - 1 ? length : k->unknown_size - 1;
    memcpy(k->unknown, key, n);
    k->unknown[n] = '\0';
  }
  return CAFARM_PARAMETER_UNKNOWN_KEY;
}

/* CAFARM_PARAMETER_OK when every top-level key of `json` is one of the
 * `count` names of `allowed`; otherwise UNKNOWN_KEY with the first other key
 * copied into `unknown` (truncated to unknown_size - 1 characters), or MALFORMED. */
static inline int cafarm_parameters_unknown_key(const char* json, const char* const* allowed, size_t count,
                                                char* unknown, size_t unknown_size) {
  struct cafarm_parameters_keys_ k;
  k.allowed = allowed;
  k.count = count;
  k.unknown = unknown;
  k.unknown_size = unknown_size;
  if (unknown != NULL && unknown_size > 0) unknown[0] = '\0';
  return cafarm_parameters_each_(json, cafarm_parameters_keys_visit_, &k);
}

#ifdef __cplusplus
}
#endif

#endif /* CAFARM_LOGIC_PLUGIN_PARAMETERS_H */
