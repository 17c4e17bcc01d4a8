#!/bin/sh
# cmake/build_id.cmake on a throw-away git repository: a clean tree gives the
# commit's 12 hex digits; an edit of a tracked file adds "+dirty.<8 hex>",
# another edit another hash; an untouched tree leaves the header's mtime alone
# (no recompilation); outside git the commit is "unknown".
#   build_id_test.sh <path of cmake/build_id.cmake>
set -eu
script=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "build_id_test: $*" >&2; exit 1; }
commit_of() { sed -n 's/^#define CAFARM_GIT_COMMIT "\(.*\)"$/\1/p' "$1"; }
run() { cmake -DSOURCE_DIR="$work/repo" -DOUTPUT="$work/id.h" -P "$script"; }

mkdir "$work/repo"
git -C "$work/repo" init -q
git -C "$work/repo" -c user.name=t -c user.email=t@example.org commit -q --allow-empty -m empty
echo one > "$work/repo/a.txt"
git -C "$work/repo" add a.txt
git -C "$work/repo" -c user.name=t -c user.email=t@example.org commit -q -m a
head=$(git -C "$work/repo" rev-parse --short=12 HEAD)

run
[ "$(commit_of "$work/id.h")" = "$head" ] || fail "clean tree: '$(commit_of "$work/id.h")', expected '$head'"
touch -d '2000-01-01' "$work/id.h"
run
[ "$(stat -c %Y "$work/id.h")" = "$(date -d '2000-01-01' +%s)" ] || fail "an unchanged tree rewrote the header"

echo two > "$work/repo/a.txt"
run
first=$(commit_of "$work/id.h")
echo "$first" | grep -Eq "^$head\+dirty\.[0-9a-f]{8}$" || fail "edited tree: '$first', expected '$head+dirty.<8 hex>'"
echo three > "$work/repo/a.txt"
run
second=$(commit_of "$work/id.h")
[ "$second" != "$first" ] || fail "two different edits gave one build id '$first'"
echo untracked > "$work/repo/b.txt"
run
[ "$(commit_of "$work/id.h")" = "$second" ] || fail "an untracked file changed the build id"

git -C "$work/repo" checkout -q a.txt
run
[ "$(commit_of "$work/id.h")" = "$head" ] || fail "restored tree: '$(commit_of "$work/id.h")', expected '$head'"

rm -rf "$work/repo/.git"
run
[ "$(commit_of "$work/id.h")" = "unknown" ] || fail "outside git: '$(commit_of "$work/id.h")', expected 'unknown'"
echo "build_id_test: passed"
