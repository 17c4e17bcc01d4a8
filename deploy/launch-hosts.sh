#!/usr/bin/env bash
# Runs a campaign across several hosts over ssh (docs/deploy.md):
# starts N workers on every host listed, runs the coordinator here, then stops
# the workers. The cafarm binary and the DDS configuration must be at the same
# paths on every host (shared file system or copied beforehand).
#
#   deploy/launch-hosts.sh -c /etc/cafarm/lan.xml -H "node1 node2 node3" -n 8 \
#       sweep.toml campaign.db
#
# Options: -c DDS config (required), -H hosts (required, space separated),
#          -n workers per host (default: that host's core count),
#          -b cafarm binary (default: the one on PATH here),
#          -s ssh options, one word list (e.g. -s "-p 2222 -i ~/.ssh/farm -l cafarm").
# Interrupted? The store keeps every recorded result: run the same command
# with -r to resume instead of starting a new campaign.
set -euo pipefail
config="" hosts="" per_host="" binary="$(command -v cafarm || true)" resume=0 ssh_options=""
while getopts "c:H:n:b:s:rh" opt; do
  case $opt in
    c) config=$OPTARG ;;
    H) hosts=$OPTARG ;;
    n) per_host=$OPTARG ;;
    b) binary=$OPTARG ;;
    s) ssh_options=$OPTARG ;;
    r) resume=1 ;;
    h) sed -n '2,17p' "$0"; exit 0 ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ -z "$config" ] || [ -z "$hosts" ] || [ -z "$binary" ]; then
  echo "launch-hosts.sh: error: -c CONFIG, -H HOSTS and a cafarm binary (-b or PATH) are required" >&2; exit 2
fi
if [ "$resume" -eq 0 ] && [ $# -ne 2 ]; then echo "launch-hosts.sh: error: give SWEEP and DB" >&2; exit 2; fi
if [ "$resume" -eq 1 ] && [ $# -lt 1 ]; then echo "launch-hosts.sh: error: give DB (with -r)" >&2; exit 2; fi
read -r -a ssh_extra <<<"$ssh_options"
remote() { ssh -o BatchMode=yes "${ssh_extra[@]}" "$@"; }
config=$(readlink -f "$config")
export CYCLONEDDS_URI="file://$config"

declare -A pids=()   # host -> the worker pids started there
cleanup() {
  for h in "${!pids[@]}"; do
    # SIGTERM: each worker finishes its job in hand and leaves cleanly.
    remote "$h" "kill -TERM ${pids[$h]}" || true
  done
}
trap cleanup EXIT INT TERM

for h in $hosts; do
  n=${per_host:-$(remote "$h" nproc)}
  echo "launch-hosts.sh: starting $n workers on $h" >&2
  pids[$h]=$(remote "$h" "for i in \$(seq 1 $n); do CYCLONEDDS_URI=file://$config nohup $binary worker --quiet --id $h-w\$i-$$ >/dev/null 2>&1 & echo -n \"\$! \"; done")
done

if [ "$resume" -eq 1 ]; then
  "$binary" resume --db "$1"
else
  "$binary" coordinator "$1" --db "$2"
fi
