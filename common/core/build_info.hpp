#pragma once
// Which cafarm this binary is: its version and the commit it was built from,
// as `cafarm --version` prints them ("cafarm 0.9.0 (git 0123456789ab)").
//
// A result is a function of its job spec and of the code that ran it, so a
// campaign's results must come from one build: each campaign records the
// build that made it (campaigns.cafarm_version), each worker announces its
// build (farm.idl WorkerStatus.build) and a coordinator hands jobs only to
// workers of its own build (docs/farm.md, "Guarantees").
#include <string>

namespace cafarm {

const char* cafarm_version();     // the project version, e.g. "0.9.0"
const char* cafarm_git_commit();  // the commit at configure time (12 hex digits), "unknown" outside git
// "<version> (git <commit>)": what campaigns.cafarm_version and WorkerStatus.build hold.
const std::string& cafarm_build();

}  // namespace cafarm
