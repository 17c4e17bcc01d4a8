#!/usr/bin/env bash
# The README's first command: installs the Debian packages cafarm needs, builds
# it, and runs the default campaign (examples/default.toml) on the embedded
# local setup: one coordinator and local worker processes over DDS on
# loopback, results in ./cafarm-default.db, the metric table on the terminal,
# the HTML report in ./cafarm-report.html and the figures in ./cafarm-plots/.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
deploy/build.sh
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$PWD/deploy/dds/loopback.xml}"
db=cafarm-default.db
if [ -f "$db" ]; then
  # A second run finishes an interrupted campaign, or reports a finished one
  # (a store of an older schema version is upgraded first).
  build/bin/cafarm migrate --db "$db" || exit 1
  status=$(build/bin/cafarm status --db "$db") || exit 1   # the store was refused: cafarm said why
  if printf '%s\n' "$status" | head -n 1 | grep -q ': finished$'; then
    build/bin/cafarm report --db "$db"
  else
    echo "deploy/setup-and-run.sh: $db holds an unfinished campaign: resuming it"
    build/bin/cafarm resume --db "$db" --workers "$(nproc)"
  fi
else
  build/bin/cafarm run examples/default.toml --db "$db"
fi
# The campaign's HTML report and its figures (PNG and SVG; docs/report.md).
build/bin/cafarm report --db "$db" --html cafarm-report.html --figures cafarm-plots > /dev/null
echo "deploy/setup-and-run.sh: the report is $PWD/cafarm-report.html, the figures are in $PWD/cafarm-plots/"
