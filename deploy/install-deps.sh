#!/usr/bin/env bash
# Installs every Debian package cafarm's build, tests, plots and farm need.
# Idempotent: apt-get skips what is already installed.
#   deploy/install-deps.sh          what building, testing and running cafarm need
#   deploy/install-deps.sh --fuzz   and clang with libFuzzer for deploy/fuzz.sh (CI)
set -euo pipefail
packages=(
  build-essential cmake pkg-config git
  libeigen3-dev                      # numerics (vectors, DCMs, planner linear algebra)
  coinor-libipopt-dev                # gradient-based NLP solver for the planner
  libnlopt-cxx-dev                   # SLSQP beside Ipopt
  cyclonedds-dev cyclonedds-tools    # DDS bus (C API) and idlc
  libssl-dev                         # SHA-256 of the results digest and of plug-in logic files
  libsqlite3-dev sqlite3             # campaign store and the sqlite3 shell for users
  nlohmann-json3-dev                 # JSON in and out of the command line
  libcli11-dev                       # command-line parsing
  libtomlplusplus-dev                # sweep files
  libgtest-dev libgmock-dev          # unit, functional and end-to-end tests
  libbenchmark-dev                   # bench/
  iproute2 util-linux                # network namespaces for the farm tests (ip, unshare)
  openssl                            # deploy/security/make-certs.sh (DDS Security CAs, certificates; farm e2e test)
  python3-matplotlib                 # every figure: cafarm report --figures/--html, tools/trace/plot.py
  chromium                           # the test that opens the HTML report in headless Chromium
)
case "${1:-}" in
  "") ;;
  --fuzz) packages+=(clang libclang-rt-14-dev) ;;   # deploy/fuzz.sh: libFuzzer, ASan, UBSan
  *) echo "install-deps.sh: unknown option '$1' (allowed: --fuzz)" >&2; exit 2 ;;
esac
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
echo "deploy/install-deps.sh: all ${#packages[@]} packages present"
