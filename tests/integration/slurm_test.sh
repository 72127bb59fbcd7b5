#!/bin/bash
# A sweep on a real single-node Slurm: starts munged (if needed), slurmctld and slurmd with a
# slurm.conf generated into a temporary folder (loopback only), submits a small sweep with
# tools/slurm/submit as a 3-task array plus the merge job, waits (bounded), and compares the merged
# results.h5 with a one-process run under h5diff.
#   slurm_test.sh HEADSTART SOURCE_DIR sweep     plain sweep
#   slurm_test.sh HEADSTART SOURCE_DIR preempt   one task requeued mid-run, one warned with USR1
#   slurm_test.sh HEADSTART SOURCE_DIR refuse    only the checks below that need no Slurm
# Before any of these (and without Slurm), submit runs against a fake sbatch: bad input (such as a
# --cpus the shards' --threads would refuse) is refused with exit 2 before anything is queued or
# made, and good input reaches sbatch with the expected options.
# Exit 77 (ctest: skipped) only when Slurm cannot be installed or run here.
set -u
headstart=$(realpath "$1")
source_dir=$(realpath "$2")
mode=$3
skip() { echo "SKIPPED: $*" >&2; exit 77; }
fail() { echo "FAILED: $*" >&2; for f in "$tmp"/*.log "$tmp"/run/slurm-*.out; do [ -f "$f" ] && { echo "== $f" >&2; tail -n 20 "$f" >&2; }; done; exit 1; }

tmp=$(mktemp -d /tmp/headstart_slurm_XXXXXX)
started_munge=""
cleanup() {
  for pidfile in "$tmp/slurmd.pid" "$tmp/slurmctld.pid" $started_munge; do
    [ -f "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    kill "$pid" 2> /dev/null
    for _ in $(seq 1 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
  done
  rm -rf "$tmp"
}
trap cleanup EXIT

# submit against a fake sbatch that logs its arguments and prints a job id.
mkdir -p "$tmp/fake"
cat > "$tmp/fake/sbatch" <<'FAKE'
#!/bin/bash
echo "$*" >> "${0%/*}/sbatch.log"
echo $((100 + $(wc -l < "${0%/*}/sbatch.log")))
FAKE
chmod +x "$tmp/fake/sbatch"
fake_submit() { PATH="$tmp/fake:$PATH" "$source_dir/tools/slurm/submit" --headstart "$headstart" "$@"; }
smoke=("$source_dir/configs/smoke.ini" --set run.seeds=2)
# Each refused: exit 2, a message naming the argument, no sbatch call, no --out folder.
refused() {
  local expect=$1; shift
  local err rc
  err=$(fake_submit "$@" 2>&1 > /dev/null); rc=$?
  [ "$rc" -eq 2 ] || fail "submit $* exited $rc, not 2: $err"
  grep -q -- "$expect" <<< "$err" || fail "submit $*: the message does not name $expect: $err"
  [ ! -e "$tmp/fake/sbatch.log" ] || fail "submit $* called sbatch: $(cat "$tmp/fake/sbatch.log")"
  [ ! -e "$tmp/refused" ] || fail "submit $* made its --out folder"
}
refused --cpus --cpus 5000 --shards 2 --out "$tmp/refused" "${smoke[@]}"
refused --cpus --cpus 99999999999999999999 --shards 2 --out "$tmp/refused" "${smoke[@]}"
refused --shards --cpus 2 --shards 0 --out "$tmp/refused" "${smoke[@]}"
refused nosuch --shards 2 --out "$tmp/refused" "${smoke[@]}" --set nosuch.key=1
refused "--cpus must come before" --shards 2 --out "$tmp/refused" "${smoke[@]}" --cpus 2
refused --threads --shards 2 --out "$tmp/refused" "${smoke[@]}" --threads 2
# A finished run in --out: the shards would have nothing to do and the merge would refuse.
mkdir -p "$tmp/finished" && touch "$tmp/finished/results.h5"
refused "a finished run is already there" --shards 2 --out "$tmp/finished" "${smoke[@]}"
# A given executable that is not one is refused, not replaced by the headstart on PATH.
refused "--headstart $tmp/none/headstart" --headstart "$tmp/none/headstart" --shards 2 \
  --out "$tmp/refused" "${smoke[@]}"
# So is a program whose dry run would pass only because it exits 0.
refused "not a headstart executable" --headstart "$(type -P true)" --shards 2 \
  --out "$tmp/refused" "${smoke[@]}"
submitted=$(fake_submit --cpus 2 --shards 2 --out "$tmp/queued" "${smoke[@]}") ||
  fail "submit with a fake sbatch failed: $submitted"
[ "$submitted" = "shards: job array 101 (1-2); merge: job 102; results: $tmp/queued/results.h5" ] ||
  fail "submit printed: $submitted"
[ -d "$tmp/queued" ] || fail "submit did not make its --out folder"
grep -q -- "--array=1-2 --cpus-per-task=2 " "$tmp/fake/sbatch.log" &&
  grep -q -- "--dependency=afterok:101 " "$tmp/fake/sbatch.log" ||
  fail "sbatch got: $(cat "$tmp/fake/sbatch.log")"
echo "PASSED: submit refuses bad input before queueing (fake sbatch)"
[ "$mode" = refuse ] && exit 0

for tool in slurmctld slurmd sbatch squeue sinfo scontrol munge munged h5diff; do
  command -v "$tool" > /dev/null || skip "$tool is not installed (tools/setup.sh installs slurm-wlm and munge)"
done
[ "$(id -u)" -eq 0 ] || skip "a single-node Slurm needs root (slurmd, munged)"

if ! munge -n > /dev/null 2>&1; then
  [ -f /etc/munge/munge.key ] || skip "no /etc/munge/munge.key (reinstall munge)"
  mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
  su -s /bin/sh munge -c /usr/sbin/munged || skip "munged does not start here"
  started_munge=/run/munge/munged.pid
  for _ in $(seq 1 50); do munge -n > /dev/null 2>&1 && break; sleep 0.1; done
  munge -n > /dev/null 2>&1 || fail "munged started but munge -n fails"
fi

host=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/MemAvailable/ { print int($2 / 1024 / 2) }' /proc/meminfo)
port=$((20000 + RANDOM % 20000))
cat > "$tmp/slurm.conf" <<CONF
ClusterName=headstart-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
CommunicationParameters=NoInAddrAny
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
ReturnToService=2
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
# A requeued job waits one credential lifetime before it may start again (120 s by default):
# 10 s keeps the preemption test short. Launches on this one node take well under that.
AuthInfo=cred_expire=10
KillWait=10
MinJobAge=300
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$tmp/state" "$tmp/spool"
export SLURM_CONF=$tmp/slurm.conf
slurmctld -f "$SLURM_CONF" || fail "slurmctld does not start"
slurmd -f "$SLURM_CONF" || fail "slurmd does not start"
for _ in $(seq 1 300); do
  [ "$(sinfo -h -o %t 2> /dev/null)" = "idle" ] && break
  sleep 0.1
done
[ "$(sinfo -h -o %t)" = "idle" ] || fail "the node did not come up: $(sinfo -h -o %t)"

# A small sweep: scripted play over two friction values x 3 seeds (6 jobs), dealt to 3 shards.
args=("$source_dir/configs/smoke.ini" --set run.seeds=3 --set scripted.episodes=4 --set checkpoint.episodes=1
      --set "sweep.physics.ground_friction=0.6,0.8")
if [ "$mode" = preempt ]; then
  # Long enough per shard (several seconds) to be caught mid-run: Slurm starts the two tasks
  # about a second apart, and at 16 episodes a shard finished within that second.
  args+=(--set scripted.episodes=96 --set scripted.episode_seconds=5)
fi
"$headstart" run "${args[@]}" --threads 2 --quiet --out "$tmp/reference" > "$tmp/reference.log" 2>&1 ||
  fail "the one-process run failed"

submitted=$("$source_dir/tools/slurm/submit" --shards 3 --out "$tmp/run" --headstart "$headstart" "${args[@]}") ||
  fail "submit failed: $submitted"
echo "$submitted"
array=$(sed -n 's/.*job array \([0-9]*\).*/\1/p' <<< "$submitted")
merge=$(sed -n 's/.*merge: job \([0-9]*\).*/\1/p' <<< "$submitted")
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in: $submitted"

if [ "$mode" = preempt ]; then
  # Tasks 1 and 2 start first (the node has room for two at a time), task 1 about a second
  # earlier. Each is interrupted as soon as it has checkpointed, while it still has work left:
  # task 1 gets the warning a site sends before its time limit, task 2 is requeued as a
  # preemption would. (Waiting for both before touching either let task 1 finish first.)
  for k in 1 2; do
    for _ in $(seq 1 2400); do
      [ "$(ls "$tmp/run/shard-$k-of-3/jobs" 2> /dev/null | wc -l)" -gt 0 ] && break
      sleep 0.05
    done
    [ "$(ls "$tmp/run/shard-$k-of-3/jobs" 2> /dev/null | wc -l)" -gt 0 ] ||
      fail "shard $k did not start within 120 s"
    [ -f "$tmp/run/shard-$k-of-3/shard.h5" ] && fail "shard $k finished before it could be interrupted"
    if [ "$k" = 1 ]; then
      scancel --batch --signal=USR1 "${array}_1" || fail "scancel --signal=USR1 failed"
    else
      scontrol requeue "${array}_2" || fail "scontrol requeue failed"
    fi
  done
fi

# Bounded wait for the merge job to leave the queue.
for _ in $(seq 1 3000); do
  [ -z "$(squeue -h -j "$array,$merge" 2> /dev/null)" ] && break
  sleep 0.1
done
[ -z "$(squeue -h -j "$array,$merge")" ] && [ -f "$tmp/run/results.h5" ] || {
  squeue >&2
  fail "the sweep did not finish within 300 s"
}
if [ "$mode" = preempt ]; then
  grep -q "interrupted:" "$tmp"/run/slurm-"${array}"_2.out || fail "task 2 was not interrupted"
  grep -q "interrupted:" "$tmp"/run/slurm-"${array}"_1.out || fail "task 1 was not interrupted"
  grep -q "requeueing" "$tmp"/run/slurm-"${array}"_1.out || fail "task 1 did not requeue itself after USR1"
fi

# Provenance names the process that wrote the file (the merge job, not the run), so it differs.
excludes=(--exclude-path /timing --exclude-path /provenance)
for job in $(h5ls "$tmp/reference/results.h5/jobs" | awk '{ print $1 }'); do
  excludes+=(--exclude-path "/jobs/$job/timing")
done
h5diff -q "${excludes[@]}" "$tmp/reference/results.h5" "$tmp/run/results.h5" ||
  fail "the merged results.h5 differs from the one-process run's"
echo "PASSED: $mode: the merged results.h5 equals the one-process run's"
