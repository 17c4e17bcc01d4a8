#!/usr/bin/env bash
# Runs a campaign across several hosts over ssh (docs/deploy.md):
# starts N workers on every host listed, runs the coordinator here, then stops
# the workers. The cafarm binary, the DDS configuration and the identities
# must be at the same paths on every host (shared file system or copied beforehand).
#
#   deploy/launch-hosts.sh -c /etc/cafarm/lan.xml -k /etc/cafarm/certs -H "node1 node2 node3" -n 8 \
#       sweep.toml campaign.db
#
# Options: -c DDS config (required), -H hosts (required, space separated),
#          -k the campaign's identities (required): the directory of
#             deploy/security/make-certs.sh DIR node1 node2 node3; the
#             coordinator here uses DIR/coordinator, the workers of host H
#             DIR/H (H: a host name of -H, also the identity's name; each host
#             needs only its own DIR/H); -k none: no DDS Security (a trusted
#             lab network only: anyone on it can forge results; said loudly),
#          -n workers per host (default: that host's core count),
#          -b cafarm binary (default: the one on PATH here),
#          -s ssh options, one word list (e.g. -s "-p 2222 -i ~/.ssh/farm -l cafarm"),
#          -P a directory the workers may load plug-in logics from (repeatable; the same
#             path on every host; without it they load none: docs/plugins.md).
# Interrupted? The store keeps every recorded result: run the same command
# with -r to resume instead of starting a new campaign.
set -euo pipefail
config="" hosts="" certs="" per_host="" binary="$(command -v cafarm || true)" resume=0 ssh_options=""
plugin_dirs=""   # the workers' --plugin-dir arguments, each quoted for the remote shell
while getopts "c:H:k:n:b:s:P:rh" opt; do
  case $opt in
    c) config=$OPTARG ;;
    H) hosts=$OPTARG ;;
    k) certs=$OPTARG ;;
    n) per_host=$OPTARG ;;
    b) binary=$OPTARG ;;
    s) ssh_options=$OPTARG ;;
    P) plugin_dirs+=" --plugin-dir $(printf '%q' "$OPTARG")" ;;
    r) resume=1 ;;
    h) sed -n '2,26p' "$0"; exit 0 ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ -z "$config" ] || [ -z "$hosts" ] || [ -z "$binary" ]; then
  echo "launch-hosts.sh: error: -c CONFIG, -H HOSTS and a cafarm binary (-b or PATH) are required" >&2; exit 2
fi
if [ -z "$certs" ]; then
  echo "launch-hosts.sh: error: -k CERTS is required: the identities of deploy/security/make-certs.sh CERTS $hosts" \
       "(or -k none for an unsecured farm on a trusted lab network)" >&2; exit 2
fi
if [ "$certs" = none ]; then
  echo "launch-hosts.sh: WARNING: DDS Security is OFF (-k none): anyone on this network can read every job and" \
       "forge results. Use it only on a trusted lab network." >&2
else
  certs=$(readlink -f "$certs")
  for h in coordinator $hosts; do
    if ! [[ $h =~ ^[A-Za-z0-9_-]{1,40}$ ]]; then
      echo "launch-hosts.sh: error: -H host \"$h\" cannot name an identity (1 to 40 of A-Z a-z 0-9 _ -; an ssh alias" \
           "in ~/.ssh/config can name the host)" >&2; exit 2
    fi
  done
  [ -f "$certs/coordinator/name" ] || { echo "launch-hosts.sh: error: -k $certs: no coordinator identity ($certs/coordinator)" >&2; exit 2; }
fi
# The --security argument of the coordinator (coordinator) or of host H's workers.
security_of() { if [ "$certs" = none ]; then echo none; else echo "$certs/$1"; fi; }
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
  # Ids <host>.w<i>-<launcher pid>: a worker speaks for its host's identity only.
  pids[$h]=$(remote "$h" "for i in \$(seq 1 $n); do CYCLONEDDS_URI=file://$config nohup $binary worker --quiet --security $(security_of "$h")$plugin_dirs --id $h.w\$i-$$ >/dev/null 2>&1 & echo -n \"\$! \"; done")
done

if [ "$resume" -eq 1 ]; then
  "$binary" resume --db "$1" --security "$(security_of coordinator)"
else
  "$binary" coordinator "$1" --db "$2" --security "$(security_of coordinator)"
fi
