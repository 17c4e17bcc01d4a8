#pragma once
// Which cafarm this binary is: its version, the commit it was built from and
// how it was compiled, as `cafarm --version` prints them
// ("cafarm 0.9.0 (git 0123456789ab, GNU 12.2.0, flags 1a2b3c4d)").
//
// A result is a function of its job spec and of the code that ran it, so a
// campaign's results must come from one build: each campaign records the
// build that made it (campaigns.cafarm_version), each worker announces its
// build (farm.idl WorkerStatus.build) and a coordinator hands jobs only to
// workers of its own build (docs/farm.md, "Guarantees"). The same source
// compiled with other flags (e.g. -march=x86-64-v3) or by another compiler
// gives other bits (docs/deliberative.md), hence both are part of the build.
#include <string>

namespace cafarm {

const char* cafarm_version();     // the project version, e.g. "0.9.0"
// The commit of the source tree at build time (12 hex digits), with
// "+dirty.<8 hex>" when tracked files differ from it (a hash of the
// difference); "unknown" outside git.
const char* cafarm_git_commit();
const char* cafarm_compiler();    // e.g. "GNU 12.2.0"
const char* cafarm_code_flags();  // the flags that decide the code (warning options left out)
// "<version> (git <commit>, <compiler>, flags <8 hex of compiler and flags>)":
// what campaigns.cafarm_version and WorkerStatus.build hold.
const std::string& cafarm_build();

}  // namespace cafarm
