#!/usr/bin/env bash
# Slurm batch script: one coordinator on the first task's node, one worker per
# allocated CPU on every node, DDS unicast between the allocated nodes only.
#   sbatch --nodes=4 --ntasks-per-node=16 deploy/slurm/cafarm.sbatch sweep.toml campaign.db
# The store (campaign.db) must be on a file system the first node can write.
# A job cut short by its time limit resumes with the same command: the script
# resumes the store's unfinished campaign when the store already has one.
#SBATCH --job-name=cafarm
#SBATCH --output=cafarm-%j.log
#SBATCH --time=04:00:00
set -euo pipefail
sweep=${1:?usage: sbatch cafarm.sbatch SWEEP DB}
db=${2:?usage: sbatch cafarm.sbatch SWEEP DB}
cafarm=${CAFARM:-cafarm}
domain=$(( SLURM_JOB_ID % 200 + 1 ))   # a domain of its own per job
config="$PWD/cafarm-dds-$SLURM_JOB_ID.xml"
workers=""
# On every exit path (done, failed, cancelled, time limit): stop the workers, remove the DDS file.
cleanup() {
  if [ -n "$workers" ]; then
    scancel --signal=TERM "$SLURM_JOB_ID.0" 2>/dev/null || kill -TERM "$workers" 2>/dev/null || true
    wait "$workers" 2>/dev/null || true
  fi
  rm -f "$config"
}
trap cleanup EXIT
trap 'exit 143' TERM INT

# One Cyclone configuration listing every allocated node as a unicast peer.
{
  echo "<CycloneDDS><Domain id=\"any\"><General><AllowMulticast>false</AllowMulticast></General>"
  echo "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>$(( ${SLURM_NTASKS_PER_NODE:-64} + 4 ))</MaxAutoParticipantIndex><Peers>"
  for node in $(scontrol show hostnames "$SLURM_JOB_NODELIST"); do
    echo "<Peer address=\"$(getent hosts "$node" | awk '{print $1; exit}')\"/>"
  done
  echo "</Peers></Discovery></Domain></CycloneDDS>"
} > "$config"
export CYCLONEDDS_URI="file://$config"

# Workers: every task; they stop when the job step is cancelled below.
srun --kill-on-bad-exit=0 "$cafarm" worker --quiet --domain "$domain" &
workers=$!

status=0
if "$cafarm" query --db "$db" "SELECT campaign_id FROM campaigns WHERE finished_at IS NULL" 2>/dev/null | grep -q '^[0-9]'; then
  "$cafarm" resume --db "$db" --domain "$domain" --progress log || status=$?
else
  "$cafarm" coordinator "$sweep" --db "$db" --domain "$domain" --progress log || status=$?
fi
exit $status   # the EXIT trap stops the workers and removes the DDS file
