#!/usr/bin/env bash
# Slurm batch script: one coordinator on the first task's node, one worker per
# allocated CPU on every node, DDS unicast between the allocated nodes only.
#   sbatch --nodes=4 --ntasks-per-node=16 deploy/slurm/cafarm.sbatch sweep.toml campaign.db
# The store (campaign.db) must be on a file system the first node can write.
# A job cut short by its time limit resumes with the same command: the script
# resumes the store's unfinished campaign when the store already has one.
# DDS Security is on: the job makes a campaign CA of its own with one identity
# per allocated node (deploy/security/make-certs.sh, found as $CAFARM_MAKE_CERTS
# or in the submit directory's deploy/security/) in a private directory of the
# submit directory, removed at the end. CAFARM_CERTS=DIR uses identities made
# beforehand (DIR/coordinator, DIR/<node>); CAFARM_CERTS=none runs unsecured on
# a trusted network (anyone on it can forge results; said loudly).
# CAFARM_PLUGIN_DIR=DIR lets the workers load plug-in logics from DIR (docs/plugins.md).
#SBATCH --job-name=cafarm
#SBATCH --output=cafarm-%j.log
#SBATCH --time=04:00:00
set -euo pipefail
sweep=${1:?usage: sbatch cafarm.sbatch SWEEP DB}
db=${2:?usage: sbatch cafarm.sbatch SWEEP DB}
cafarm=${CAFARM:-cafarm}
domain=$(( SLURM_JOB_ID % 200 + 1 ))   # a domain of its own per job
config="$PWD/cafarm-dds-$SLURM_JOB_ID.xml"
certs=${CAFARM_CERTS:-}
job_certs=""   # the campaign CA this job made (removed at the end)
workers=""
# On every exit path (done, failed, cancelled, time limit): stop the workers, remove the DDS file and the job's CA.
cleanup() {
  if [ -n "$workers" ]; then
    scancel --signal=TERM "$SLURM_JOB_ID.0" 2>/dev/null || kill -TERM "$workers" 2>/dev/null || true
    wait "$workers" 2>/dev/null || true
  fi
  rm -f "$config"
  if [ -n "$job_certs" ]; then rm -rf "$job_certs"; fi
}
trap cleanup EXIT
trap 'exit 143' TERM INT

nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST")
# One Cyclone configuration listing every allocated node as a unicast peer.
{
  echo "<CycloneDDS><Domain id=\"any\"><General><AllowMulticast>false</AllowMulticast></General>"
  echo "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>$(( ${SLURM_NTASKS_PER_NODE:-64} + 4 ))</MaxAutoParticipantIndex><Peers>"
  for node in $nodes; do
    echo "<Peer address=\"$(getent hosts "$node" | awk '{print $1; exit}')\"/>"
  done
  echo "</Peers></Discovery></Domain></CycloneDDS>"
} > "$config"
export CYCLONEDDS_URI="file://$config"

if [ -z "$certs" ]; then
  make_certs=${CAFARM_MAKE_CERTS:-${SLURM_SUBMIT_DIR:-$PWD}/deploy/security/make-certs.sh}
  [ -x "$make_certs" ] || { echo "cafarm.sbatch: error: $make_certs not found: set CAFARM_MAKE_CERTS (or CAFARM_CERTS)" >&2; exit 2; }
  job_certs="$PWD/cafarm-certs-$SLURM_JOB_ID"
  # shellcheck disable=SC2086 # one identity per node name
  "$make_certs" "$job_certs" $nodes
  certs=$job_certs
fi
if [ "$certs" = none ]; then
  echo "cafarm.sbatch: WARNING: DDS Security is OFF (CAFARM_CERTS=none): anyone on this network can read every job" \
       "and forge results. Use it only on a trusted lab network." >&2
  coordinator_security=none worker_security=none
else
  coordinator_security="$certs/coordinator"
  # Every task picks its node's identity (Slurm sets SLURMD_NODENAME in each task).
  worker_security="$certs/\$SLURMD_NODENAME"
fi

# Workers: every task; they stop when the job step is cancelled below.
# CAFARM_PLUGIN_DIR: the one directory the workers may load plug-in logics from (docs/plugins.md; none if unset).
plugin_flag=""
[ -n "${CAFARM_PLUGIN_DIR:-}" ] && plugin_flag=" --plugin-dir \"$CAFARM_PLUGIN_DIR\""
srun --kill-on-bad-exit=0 bash -c "exec \"\$0\" worker --quiet --domain $domain --security \"$worker_security\"$plugin_flag" "$cafarm" &
workers=$!

status=0
if "$cafarm" query --db "$db" "SELECT campaign_id FROM campaigns WHERE finished_at IS NULL" 2>/dev/null | grep -q '^[0-9]'; then
  "$cafarm" resume --db "$db" --domain "$domain" --progress log --security "$coordinator_security" || status=$?
else
  "$cafarm" coordinator "$sweep" --db "$db" --domain "$domain" --progress log --security "$coordinator_security" || status=$?
fi
exit $status   # the EXIT trap stops the workers and removes the DDS file
