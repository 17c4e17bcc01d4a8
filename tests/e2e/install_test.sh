#!/usr/bin/env bash
# `cmake --install` end to end (issue 12): install into a prefix, move the
# prefix elsewhere, and run from the installed binary, which must find its data
# beside itself (never the source tree, core/data_dir.hpp):
#   1. --version names <moved prefix>/share/cafarm (installed);
#   2. a campaign through the farm (coordinator and 2 worker processes over
#      loopback DDS, a real SQLite store) gives the in-process digest of the
#      build tree's binary;
#   3. a program built out of tree against the installed package
#      (find_package(cafarm), examples/out-of-tree/) computes the same result
#      for a job as the farm stored;
#   4. a CAFARM_DATA_DIR without data is refused naming the variable;
#   and the installed `cafarm report --html` runs its installed script.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR (ctest passes both).
set -euo pipefail
build=$1
source=$2
# As root: a network namespace with only `lo`, so no DDS packet can leave the machine.
. "$(dirname "$0")/private_net.sh"
work=$(mktemp -d /tmp/cafarm-install-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || { cat "$work/install.log"; fail "cmake --install"; }
mv "$work/prefix" "$work/moved"
cafarm="$work/moved/bin/cafarm"
unset CAFARM_DATA_DIR

version=$("$cafarm" --version)
echo "$version"
grep -qF "data: $work/moved/share/cafarm (installed)" <<<"$version" || fail "the installed binary does not use its own data: $version"

cat > "$work/sweep.toml" <<'TOML'
name = "install-test"
logics = ["CAS-30-500", "CAS-30-500-TP"]
[encounters]
count = 12
seed = 1
[[conditions]]
name = "cooperative-0"
TOML
export CYCLONEDDS_URI="file://$work/moved/share/cafarm/dds/loopback.xml"
expected=$("$build/bin/cafarm" simulate --sweep "$work/sweep.toml" --digest)
(cd "$work" && "$cafarm" run sweep.toml --db campaign.db --workers 2 --domain 221 --progress log > run.out 2> run.err) ||
  { cat "$work/run.err"; fail "cafarm run from the installed binary"; }
got=$("$cafarm" digest --db "$work/campaign.db")
[ "$got" = "$expected" ] || fail "installed farm digest $got, in-process digest $expected"
echo "digest $got: installed farm = in-process"
# The report's script is installed beside the data (share/cafarm/tools), not read from the source tree.
"$cafarm" report --db "$work/campaign.db" --html "$work/report.html" > "$work/report.out" 2>&1 ||
  { cat "$work/report.out"; fail "cafarm report --html from the installed binary"; }
grep -qF "$got" "$work/report.html" || fail "the installed binary's HTML report lacks the digest"
echo "installed report: $work/report.html"

cmake -S "$source/examples/out-of-tree" -B "$work/oot" -DCMAKE_PREFIX_PATH="$work/moved" > "$work/oot.log" 2>&1 &&
  cmake --build "$work/oot" >> "$work/oot.log" 2>&1 || { cat "$work/oot.log"; fail "building against the installed package"; }
mine=$(CAFARM_DATA_DIR="$work/moved/share/cafarm" "$work/oot/one_job" 5 CAS-30-500)
# The stored result of job 5 (its typed columns, schema_v8.sql), as `trace` reads it back and checks
# it against its own run: the out-of-tree program's result must be that one, value for value.
"$cafarm" trace --db "$work/campaign.db" --job 5 --format json --output "$work/job5.json" 2> "$work/trace5.err" ||
  { cat "$work/trace5.err"; fail "cafarm trace --db of job 5"; }
grep -q "identical to the stored result" "$work/trace5.err" || { cat "$work/trace5.err"; fail "trace did not compare job 5 with the store"; }
python3 -c 'import json, sys; sys.exit(json.loads(sys.argv[1]) != json.load(open(sys.argv[2]))["result"])' "$mine" "$work/job5.json" ||
  fail "out-of-tree result $mine differs from the stored result of job 5 ($work/job5.json)"
echo "out-of-tree program: job 5 = stored result"

if CAFARM_DATA_DIR="$work/nowhere" "$cafarm" simulate --encounters 1 > "$work/bad.out" 2> "$work/bad.err"; then
  fail "a CAFARM_DATA_DIR without data was accepted"
fi
grep -q "CAFARM_DATA_DIR = $work/nowhere" "$work/bad.err" || { cat "$work/bad.err"; fail "the error does not name CAFARM_DATA_DIR"; }
echo "install_test: ok"
