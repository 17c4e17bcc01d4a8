#!/bin/sh
# Writes the fixture in DIR (tests/data/stores/v<N>: its sweep.toml) with the old
# build BIN, in a private network namespace (only lo):
#   unshare -n tests/data/stores/write.sh tests/data/stores/v<N> /path/to/old/build/bin/cafarm
set -eu
dir=$1
bin=$2
root=$(cd "$(dirname "$0")/../../.." && pwd)
cd "$dir"
rm -f campaign.db campaign.db-wal campaign.db-shm
ip link set lo up
export CYCLONEDDS_URI="file://$root/deploy/dds/loopback.xml"
"$bin" run sweep.toml --db campaign.db --workers 1 --domain 7 --progress none
"$bin" digest --db campaign.db > digest.txt
"$bin" query --db campaign.db "SELECT * FROM metrics" > metrics.csv
"$bin" --version >&2   # the build, for the README
