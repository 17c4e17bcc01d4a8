#!/bin/sh
# Writes the fixture with the old build, in a private network namespace (only lo).
set -eu
bin=$1
cd "$(dirname "$0")"
rm -f campaign.db campaign.db-wal campaign.db-shm
ip link set lo up
export CYCLONEDDS_URI="file://$(cd ../../../.. && pwd)/deploy/dds/loopback.xml"
"$bin" run sweep.toml --db campaign.db --workers 1 --domain 7 --progress none
"$bin" digest --db campaign.db > digest.txt
"$bin" query --db campaign.db "SELECT * FROM metrics" > metrics.csv
"$bin" --version >&2   # the build, for the README
