#!/usr/bin/env bash
# The launchers of deploy/ end to end (issue 12, item 10; issue 13, item 2),
# with stand-ins for ssh and Slurm's commands that run everything on this machine:
#   1. deploy/launch-hosts.sh refuses to start without identities (-k), and
#      with -k none passes its -s ssh options to every ssh call and its -P
#      plug-in directory to every worker, says loudly
#      that DDS Security is off and runs a campaign to the in-process digest;
#   2. as root: launch-hosts.sh secured (the default), the coordinator and two
#      worker hosts in network namespaces of their own joined by a bridge (ssh
#      HOST runs in HOST's namespace), every worker with its host's identity of
#      deploy/security/make-certs.sh: the in-process digest;
#   3. deploy/slurm/cafarm.sbatch, secured by default with a campaign CA of the
#      job's own, removes its temporary DDS file and CA and stops its workers on
#      every exit path: a finished campaign (exit 0) and a failing coordinator.
# Not root, part 2 cannot run: exit 77 after parts 1 and 3 (ctest: skipped, not passed).
# Usage: deploy_scripts_test.sh BUILD_DIR SOURCE_DIR (ctest passes both).
set -euo pipefail
build=$(readlink -f "$1")
source=$(readlink -f "$2")
# As root: a network namespace with only `lo`, so no DDS packet can leave the machine.
. "$(dirname "$0")/private_net.sh"
work=$(mktemp -d /tmp/cafarm-deploy-test.XXXXXX)
namespaces=()
cleanup() {
  pkill -TERM -f "$work/bin" 2>/dev/null || true
  for ns in "${namespaces[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "deploy_scripts_test: FAIL: $*" >&2; exit 1; }
skipped=""
cafarm="$build/bin/cafarm"
mkdir -p "$work/bin"

# ssh HOST... : drop ssh's options (recording them), run the command here, or in
# the network namespace $SSH_HOST_NAMESPACE_PREFIX$HOST$SSH_HOST_NAMESPACE_SUFFIX when set.
cat > "$work/bin/ssh" <<'SH'
#!/usr/bin/env bash
echo "ssh $*" >> "$SSH_LOG"
while [ $# -gt 0 ]; do
  case $1 in
    -o|-p|-l|-i) shift 2 ;;
    -*) shift ;;
    *) break ;;
  esac
done
host=$1
shift
if [ -n "${SSH_HOST_NAMESPACE_PREFIX:-}" ]; then
  exec ip netns exec "$SSH_HOST_NAMESPACE_PREFIX$host${SSH_HOST_NAMESPACE_SUFFIX:-}" bash -c "$*"
fi
exec bash -c "$*"
SH
# srun OPTIONS... COMMAND: run the command here; scontrol: this host; scancel: not in a job step.
cat > "$work/bin/srun" <<'SH'
#!/usr/bin/env bash
while [ $# -gt 0 ] && [ "${1#--}" != "$1" ]; do shift; done
exec "$@"
SH
printf '#!/usr/bin/env bash\necho localhost\n' > "$work/bin/scontrol"
printf '#!/usr/bin/env bash\nexit 1\n' > "$work/bin/scancel"
chmod +x "$work/bin/"*
export PATH="$work/bin:$PATH" SSH_LOG="$work/ssh.log"

cat > "$work/sweep.toml" <<'TOML'
name = "deploy-test"
logics = ["CAS-30-500"]
[encounters]
count = 40
seed = 5
[[conditions]]
name = "cooperative-0"
TOML
expected=$("$cafarm" simulate --sweep "$work/sweep.toml" --digest)

# 1. launch-hosts.sh: no identities, no farm; -k none with ssh options.
if (cd "$work" && "$source/deploy/launch-hosts.sh" -c "$source/deploy/dds/loopback.xml" -H "hostA" -b "$cafarm" \
      sweep.toml refused.db > refused.out 2>&1); then
  fail "launch-hosts.sh started a farm without -k"
fi
grep -q -- "-k CERTS is required" "$work/refused.out" || { cat "$work/refused.out"; fail "no word of the missing -k"; }
mkdir -p "$work/plug ins"
(cd "$work" && "$source/deploy/launch-hosts.sh" -c "$source/deploy/dds/loopback.xml" -k none -H "hostA" -n 2 -b "$cafarm" \
   -s "-p 2222 -l tester" -P "$work/plug ins" sweep.toml ssh.db > ssh.out 2> ssh.err) || { cat "$work/ssh.err"; fail "launch-hosts.sh"; }
grep -q -- "-o BatchMode=yes -p 2222 -l tester hostA" "$work/ssh.log" || { cat "$work/ssh.log"; fail "the -s options did not reach ssh"; }
# -P: every worker's --plugin-dir, quoted for the remote shell (issue 26, item 3).
grep -qF -- "--plugin-dir $(printf '%q' "$work/plug ins") --id hostA.w" "$work/ssh.log" ||
  { cat "$work/ssh.log"; fail "-P did not reach the workers as --plugin-dir"; }
[ "$(grep -c . "$work/ssh.log")" -ge 2 ] || fail "expected ssh calls to start and to stop the workers"
grep -q "WARNING: DDS Security is OFF" "$work/ssh.err" || { cat "$work/ssh.err"; fail "-k none did not say security is off"; }
got=$("$cafarm" digest --db "$work/ssh.db")
[ "$got" = "$expected" ] || fail "launch-hosts.sh digest $got, in-process $expected"
echo "launch-hosts.sh: refuses without -k; -k none warns, -s options passed to ssh, -P to the workers, digest = in-process"

# 2. launch-hosts.sh secured, three hosts in network namespaces (root only).
if [ "$(id -u)" -eq 0 ] && ip netns list > /dev/null 2>&1; then
  tag=$$
  hub="cfdhub-$tag"
  ip netns add "$hub" && namespaces+=("$hub")
  ip -n "$hub" link add br0 type bridge && ip -n "$hub" link set br0 up
  peers=""
  i=0
  for host in coordinator hostA hostB; do
    ns="cfd-$host-$tag" a="cfda$i$tag" b="cfdb$i$tag" address="10.251.9.$((i + 1))"
    ip netns add "$ns" && namespaces+=("$ns")
    ip -n "$ns" link add "$a" type veth peer name "$b" netns "$hub"
    ip -n "$ns" link set "$a" name veth0
    ip -n "$ns" addr add "$address/24" dev veth0
    ip -n "$ns" link set veth0 up && ip -n "$ns" link set lo up
    ip -n "$hub" link set "$b" master br0 && ip -n "$hub" link set "$b" up
    peers="$peers<Peer address=\"$address\"/>"
    i=$((i + 1))
  done
  echo "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"veth0\"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>10</MaxAutoParticipantIndex><Peers>$peers</Peers></Discovery></Domain></CycloneDDS>" > "$work/hosts.xml"
  "$source/deploy/security/make-certs.sh" "$work/certs" hostA hostB 2> /dev/null
  cat > "$work/hosts.toml" <<'TOML'
name = "deploy-hosts-test"
logics = ["CAS-30-500"]
[encounters]
count = 200
seed = 6
[[conditions]]
name = "cooperative-0"
TOML
  expected_hosts=$("$cafarm" simulate --sweep "$work/hosts.toml" --digest --quiet)
  # The launcher runs in the coordinator's namespace; its ssh runs HOST in cfd-HOST-<tag>.
  (cd "$work" && SSH_HOST_NAMESPACE_PREFIX="cfd-" SSH_HOST_NAMESPACE_SUFFIX="-$tag" ip netns exec "cfd-coordinator-$tag" \
     "$source/deploy/launch-hosts.sh" -c "$work/hosts.xml" -k "$work/certs" -H "hostA hostB" -n 1 -b "$cafarm" \
     hosts.toml hosts.db > hosts.out 2> hosts.err) || { cat "$work/hosts.err"; fail "launch-hosts.sh across namespaces"; }
  got=$("$cafarm" digest --db "$work/hosts.db")
  [ "$got" = "$expected_hosts" ] || fail "secured launch-hosts.sh digest $got, in-process $expected_hosts"
  for host in hostA hostB; do
    grep -q "worker $host.w1-" "$work/hosts.err" || { cat "$work/hosts.err"; fail "the worker of $host never joined"; }
  done
  others=$("$cafarm" query --db "$work/hosts.db" \
             "SELECT count(*) FROM results WHERE worker_id NOT LIKE 'hostA.w1-%' AND worker_id NOT LIKE 'hostB.w1-%'" | tail -1)
  [ "$others" = 0 ] || fail "$others results under worker ids of no host identity"
  ! grep -q "WARNING: DDS Security is OFF" "$work/hosts.err" || fail "the secured launch warned that security is off"
  echo "launch-hosts.sh: secured across three network namespaces, both identities joined, digest = in-process"
else
  echo "launch-hosts.sh across network namespaces: skipped (needs root and ip netns)"
  skipped="part 2, launch-hosts.sh secured across network namespaces (needs root and ip netns)"
fi

# 3. The Slurm script (secured: a CA of the job's own), finished and failing.
export SLURM_JOB_ID=4390 SLURM_JOB_NODELIST=localhost SLURM_NTASKS_PER_NODE=2 CAFARM="$cafarm"
export SLURMD_NODENAME=localhost SLURM_SUBMIT_DIR="$source"
(cd "$work" && bash "$source/deploy/slurm/cafarm.sbatch" sweep.toml slurm.db > slurm.out 2>&1) ||
  { cat "$work/slurm.out"; fail "the Slurm script on a good sweep"; }
[ ! -e "$work/cafarm-dds-4390.xml" ] || fail "the DDS file is left after a finished campaign"
[ ! -e "$work/cafarm-certs-4390" ] || fail "the job's CA is left after a finished campaign"
[ "$("$cafarm" digest --db "$work/slurm.db")" = "$expected" ] || fail "Slurm digest differs from in-process"
others=$("$cafarm" query --db "$work/slurm.db" "SELECT count(*) FROM results WHERE worker_id NOT LIKE 'localhost.%'" | tail -1)
[ "$others" = 0 ] || fail "$others Slurm results under worker ids of no node identity"
! grep -q "DDS Security is OFF" "$work/slurm.out" || fail "the Slurm script ran unsecured by default"
if (cd "$work" && bash "$source/deploy/slurm/cafarm.sbatch" missing.toml bad.db > bad.out 2>&1); then
  fail "the Slurm script exited 0 with a missing sweep"
fi
[ ! -e "$work/cafarm-dds-4390.xml" ] || fail "the DDS file is left after a failing coordinator"
[ ! -e "$work/cafarm-certs-4390" ] || fail "the job's CA is left after a failing coordinator"
sleep 1
if pgrep -f "$cafarm worker --quiet --domain" > /dev/null; then fail "a worker of the Slurm script is still running"; fi
echo "cafarm.sbatch: secured by default; DDS file and CA removed, workers stopped on success and on failure"
if [ -n "${skipped:-}" ]; then
  # ctest's SKIP_RETURN_CODE (tests/e2e/CMakeLists.txt): parts 1 and 3 passed, but the test as a
  # whole did not run, and says so instead of passing.
  echo "deploy_scripts_test: parts 1 and 3 ok; SKIPPED $skipped"
  exit 77
fi
echo "deploy_scripts_test: ok"
