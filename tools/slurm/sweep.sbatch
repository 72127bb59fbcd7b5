#!/bin/bash
# One shard of a headstart sweep per Slurm array task; tools/slurm/submit submits the array and the
# merge job. Task K of an array of N runs `headstart run ... --shard K/N` into the shared run
# folder; a requeued task (same index) resumes from its checkpoints by itself.
#
# Signals: Slurm's own preemption, `scontrol requeue` and `scancel` send SIGTERM to every process
# of the job, headstart included, which checkpoints at the next episode boundary and exits. The
# warning before a time limit (--signal=B:USR1@120 below) reaches this script only: it is passed
# on to headstart, and once headstart has checkpointed the task requeues itself.
#SBATCH --job-name=headstart
#SBATCH --requeue
#SBATCH --signal=B:USR1@120
#SBATCH --open-mode=append
set -u

headstart=${HEADSTART:-headstart}
out=${HEADSTART_OUT:?set HEADSTART_OUT to the run folder (tools/slurm/submit does)}
index=${SLURM_ARRAY_TASK_ID:?submit this script as a job array (--array=1-N)}
count=${SLURM_ARRAY_TASK_COUNT:?submit this script as a job array (--array=1-N)}

"$headstart" run "$@" --shard "$index/$count" --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$out" \
  --resume-if-present --quiet &
child=$!
warned=0
trap 'warned=1; kill -USR1 "$child" 2>/dev/null' USR1
trap ':' TERM  # headstart gets Slurm's SIGTERM itself; wait for it to checkpoint
while :; do
  wait "$child"
  rc=$?
  # wait returns above 128 when a trapped signal interrupts it while headstart still runs.
  kill -0 "$child" 2>/dev/null || break
done
if [ "$rc" -eq 130 ] && [ "$warned" -eq 1 ]; then
  echo "headstart shard $index/$count: checkpointed after a warning signal, requeueing job $SLURM_JOB_ID" >&2
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$rc"
