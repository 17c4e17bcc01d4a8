#!/usr/bin/env bash
# False worker losses under CPU load (issue 12, item 4; docs/farm.md): runs a
# planning campaign through the farm (`cafarm run`, local workers) while HOGS
# busy loops load the machine, for each liveliness lease given, and prints per
# run the workers declared lost, the re-issues and the duplicates. A lost
# worker here is a false loss: every worker lives throughout.
# Usage: bench/liveliness_load.sh [HOGS=4*cores] [WORKERS=cores] [LEASES="1 0.5"] [REPEATS=3]
# DDS on loopback only; as root inside a network namespace with only lo.
set -euo pipefail
cd "$(dirname "$0")/.."
hogs=${1:-$((4 * $(nproc)))}
workers=${2:-$(nproc)}
leases=${3:-"1 0.5"}
repeats=${4:-3}
cafarm=$PWD/build/bin/cafarm
work=$(mktemp -d /tmp/cafarm-liveliness.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
cat > "$work/sweep.toml" <<'TOML'
name = "liveliness-load"
logics = ["CAS-30-500-TP"]
[encounters]
count = 1200
seed = 3
[[conditions]]
name = "non-cooperative-1"
field_of_regard = true
noise_level = 1.0
TOML
net=()
if [ "$(id -u)" -eq 0 ] && unshare -n true 2>/dev/null; then net=(unshare -n sh -c 'ip link set lo up && exec "$@"' sh); fi
for i in $(seq "$hogs"); do (while :; do :; done) & done
echo "load: $hogs busy loops on $(nproc) cores; $workers local workers; planning jobs (CAS-30-500-TP)"
for lease in $leases; do
  for r in $(seq "$repeats"); do
    rm -f "$work"/c.db*
    CYCLONEDDS_URI="file://$PWD/deploy/dds/loopback.xml" "${net[@]}" "$cafarm" run "$work/sweep.toml" --db "$work/c.db" \
      --workers "$workers" --liveliness "$lease" --progress log > "$work/out" 2> "$work/err" || { cat "$work/err"; exit 1; }
    lost=$(grep -c "lost (no liveliness)" "$work/err" || true)
    line=$(grep "jobs recorded" "$work/err")
    reissued=$(sed -E 's/.* ([0-9]+) re-issued.*/\1/' <<<"$line")
    duplicates=$(sed -E 's/.* ([0-9]+) duplicates.*/\1/' <<<"$line")
    wall=$(sed -E 's/.* re-issued, ([0-9.]+) s.*/\1/' <<<"$line")
    printf 'lease %4s s  run %d  false losses %3d  re-issued %4d  duplicates %4d  wall %6.1f s\n' \
      "$lease" "$r" "$lost" "$reissued" "$duplicates" "$wall"
  done
done
