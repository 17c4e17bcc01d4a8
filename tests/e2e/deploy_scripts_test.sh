#!/usr/bin/env bash
# The launchers of deploy/ end to end (issue 12, item 10), with stand-ins for
# ssh and Slurm's commands that run everything on this machine:
#   1. deploy/launch-hosts.sh passes its -s ssh options to every ssh call and
#      runs a campaign to the in-process digest;
#   2. deploy/slurm/cafarm.sbatch removes its temporary DDS file and stops its
#      workers on every exit path: a finished campaign (exit 0) and a failing
#      coordinator (non-zero exit).
# Usage: deploy_scripts_test.sh BUILD_DIR SOURCE_DIR (ctest passes both).
set -euo pipefail
build=$(readlink -f "$1")
source=$(readlink -f "$2")
# As root: a network namespace with only `lo`, so no DDS packet can leave the machine.
if [ "$(id -u)" -eq 0 ] && [ -z "${CAFARM_IN_PRIVATE_NET:-}" ] && unshare -n true 2>/dev/null; then
  exec env CAFARM_IN_PRIVATE_NET=1 unshare -n bash -c 'ip link set lo up && exec bash "$0" "$@"' "$0" "$@"
fi
work=$(mktemp -d /tmp/cafarm-deploy-test.XXXXXX)
trap 'pkill -TERM -f "$work/bin" 2>/dev/null || true; rm -rf "$work"' EXIT
fail() { echo "deploy_scripts_test: FAIL: $*" >&2; exit 1; }
cafarm="$build/bin/cafarm"
mkdir -p "$work/bin"

# ssh HOST... : drop ssh's options (recording them), run the command here.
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
shift   # the host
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

# 1. launch-hosts.sh with ssh options.
(cd "$work" && "$source/deploy/launch-hosts.sh" -c "$source/deploy/dds/loopback.xml" -H "hostA" -n 2 -b "$cafarm" \
   -s "-p 2222 -l tester" sweep.toml ssh.db > ssh.out 2> ssh.err) || { cat "$work/ssh.err"; fail "launch-hosts.sh"; }
grep -q -- "-o BatchMode=yes -p 2222 -l tester hostA" "$work/ssh.log" || { cat "$work/ssh.log"; fail "the -s options did not reach ssh"; }
[ "$(grep -c . "$work/ssh.log")" -ge 2 ] || fail "expected ssh calls to start and to stop the workers"
got=$("$cafarm" digest --db "$work/ssh.db")
[ "$got" = "$expected" ] || fail "launch-hosts.sh digest $got, in-process $expected"
echo "launch-hosts.sh: -s options passed to ssh, digest = in-process"

# 2. The Slurm script, finished and failing.
export SLURM_JOB_ID=4242 SLURM_JOB_NODELIST=localhost SLURM_NTASKS_PER_NODE=2 CAFARM="$cafarm"
(cd "$work" && bash "$source/deploy/slurm/cafarm.sbatch" sweep.toml slurm.db > slurm.out 2>&1) ||
  { cat "$work/slurm.out"; fail "the Slurm script on a good sweep"; }
[ ! -e "$work/cafarm-dds-4242.xml" ] || fail "the DDS file is left after a finished campaign"
[ "$("$cafarm" digest --db "$work/slurm.db")" = "$expected" ] || fail "Slurm digest differs from in-process"
if (cd "$work" && bash "$source/deploy/slurm/cafarm.sbatch" missing.toml bad.db > bad.out 2>&1); then
  fail "the Slurm script exited 0 with a missing sweep"
fi
[ ! -e "$work/cafarm-dds-4242.xml" ] || fail "the DDS file is left after a failing coordinator"
sleep 1
if pgrep -f "$cafarm worker --quiet --domain" > /dev/null; then fail "a worker of the Slurm script is still running"; fi
echo "cafarm.sbatch: DDS file removed and workers stopped on success and on failure"
echo "deploy_scripts_test: ok"
