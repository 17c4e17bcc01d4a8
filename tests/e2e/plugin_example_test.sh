#!/usr/bin/env bash
# The example plug-in end to end (issue 11, item 3; docs/plugins.md):
#   1. `cmake --install` puts cafarm/logic_plugin.h and the CMake package
#      target cafarm::logic_plugin into a prefix;
#   2. examples/plugins/vertical-only builds out of tree against it
#      (find_package(cafarm), -DCMAKE_PREFIX_PATH=PREFIX);
#   3. a small sweep with it runs through the farm twice (the installed
#      `cafarm run`: a coordinator and 2 worker processes over loopback DDS, a
#      real SQLite store): the same digest both times, equal to the in-process
#      one, with alerts, and different from the baseline's (CAS-30-500) and the
#      unequipped run's on the same encounters;
#   4. the campaign records the plug-in's SHA-256;
#   and docs/plugins.md's CMake snippet, copied from the page, builds the
#   example with find_package(cafarm COMPONENTS logic_plugin) while every
#   package of the simulation library is hidden from CMake.
# Usage: plugin_example_test.sh BUILD_DIR SOURCE_DIR (ctest passes both).
set -euo pipefail
build=$1
source=$2
# As root: a network namespace with only `lo`, so no DDS packet can leave the machine.
. "$(dirname "$0")/private_net.sh"
work=$(mktemp -d /tmp/cafarm-plugin-example.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "plugin_example_test: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || { cat "$work/install.log"; fail "cmake --install"; }
[ -f "$work/prefix/include/cafarm/logic_plugin.h" ] || fail "the plug-in header is not installed"
[ -f "$work/prefix/include/cafarm/logic_plugin_parameters.h" ] || fail "the plug-in parameter reader is not installed"
grep -q "cafarm::logic_plugin" "$work/prefix"/lib*/cmake/cafarm/cafarmLogicPluginTargets.cmake || fail "no cafarm::logic_plugin in the CMake package"
cafarm="$work/prefix/bin/cafarm"
unset CAFARM_DATA_DIR

cmake -S "$source/examples/plugins/vertical-only" -B "$work/B" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/B.log" 2>&1 &&
  cmake --build "$work/B" >> "$work/B.log" 2>&1 || { cat "$work/B.log"; fail "building the example against the installed package"; }
plugin="$work/B/vertical_only.so"
[ -f "$plugin" ] || fail "no $plugin"

# docs/plugins.md's CMake snippet, as printed, builds the example with nothing
# but the plug-in headers: every package cafarm::sim needs is hidden from CMake.
mkdir -p "$work/snippet"
awk '/^```cmake$/ { inside = 1; next } inside && /^```$/ { exit } inside' "$source/docs/plugins.md" > "$work/snippet/CMakeLists.txt"
grep -q "COMPONENTS logic_plugin" "$work/snippet/CMakeLists.txt" || fail "docs/plugins.md's first cmake block is not the plug-in snippet"
cp "$source/examples/plugins/vertical-only/vertical_only.cpp" "$work/snippet/"
hidden=""
for package in Eigen3 nlohmann_json OpenSSL NLopt PkgConfig; do hidden="$hidden -DCMAKE_DISABLE_FIND_PACKAGE_$package=ON"; done
# shellcheck disable=SC2086
cmake -S "$work/snippet" -B "$work/snippet/B" -DCMAKE_PREFIX_PATH="$work/prefix" $hidden > "$work/snippet.log" 2>&1 &&
  cmake --build "$work/snippet/B" >> "$work/snippet.log" 2>&1 || { cat "$work/snippet.log"; fail "docs/plugins.md's snippet with only the plug-in component"; }
[ -f "$work/snippet/B/vertical_only.so" ] || fail "the snippet built no vertical_only.so"
# Without the component the package finds the simulation library's dependencies: hidden, it must fail.
mkdir -p "$work/whole"
printf 'cmake_minimum_required(VERSION 3.25)\nproject(whole LANGUAGES CXX)\nfind_package(cafarm 0.1 REQUIRED)\n' > "$work/whole/CMakeLists.txt"
# shellcheck disable=SC2086
if cmake -S "$work/whole" -B "$work/whole/B" -DCMAKE_PREFIX_PATH="$work/prefix" $hidden > "$work/whole.log" 2>&1; then
  fail "find_package(cafarm) without components did not need the simulation library's packages"
fi
echo "plug-in snippet: built with the logic_plugin component alone"

common='[encounters]
count = 40
seed = 3
[[conditions]]
name = "cooperative-0"
[[conditions]]
name = "cooperative-1"
noise_level = 1.0'
cat > "$work/plugin.toml" <<TOML
name = "vertical-only-example"
$common
[[logics]]
name = "vertical-only"
kind = "plugin"
path = "B/vertical_only.so"
[logics.parameters]
vertical_speed_mps = 6.0
TOML
for logic in CAS-30-500 none; do
  printf 'name = "%s"\nlogics = ["%s"]\n%s\n' "$logic" "$logic" "$common" > "$work/$logic.toml"
done

export CYCLONEDDS_URI="file://$work/prefix/share/cafarm/dds/loopback.xml"
digests=()
for i in 1 2; do
  (cd "$work" && "$cafarm" run plugin.toml --db "run$i.db" --workers 2 --domain 222 --progress log > "run$i.out" 2> "run$i.err") ||
    { cat "$work/run$i.err"; fail "cafarm run $i of the plug-in sweep"; }
  digests+=("$("$cafarm" digest --db "$work/run$i.db")")
done
[ "${digests[0]}" = "${digests[1]}" ] || fail "two farm runs of the plug-in gave ${digests[0]} and ${digests[1]}"
echo "plug-in: two farm runs, digest ${digests[0]}"
in_process=$("$cafarm" simulate --sweep "$work/plugin.toml" --digest --quiet)
[ "$in_process" = "${digests[0]}" ] || fail "farm digest ${digests[0]}, in-process $in_process"
alerts=$("$cafarm" query --db "$work/run1.db" "SELECT count(*) FROM results WHERE alert = 1" | tail -n 1)
[ "$alerts" -gt 0 ] || fail "the plug-in never alerted"
failed=$("$cafarm" query --db "$work/run1.db" "SELECT count(*) FROM results WHERE error IS NOT NULL" | tail -n 1)
[ "$failed" -eq 0 ] || fail "$failed plug-in jobs failed"
for logic in CAS-30-500 none; do
  other=$("$cafarm" simulate --sweep "$work/$logic.toml" --digest --quiet)
  [ "$other" != "${digests[0]}" ] || fail "the plug-in's results equal $logic's"
done
echo "plug-in results ($alerts alerts of 80 jobs) differ from CAS-30-500's and the unequipped run's"
sha=$(sha256sum "$plugin" | cut -d' ' -f1)
"$cafarm" query --db "$work/run1.db" "SELECT sweep_json FROM campaigns" | grep -q "$sha" ||
  fail "the campaign does not record the plug-in's SHA-256 $sha"
echo "plugin_example_test: ok"
