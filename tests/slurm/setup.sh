#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine for the cluster tests, idempotently:
#   - installs Debian's `slurm-wlm` and `munge` with apt-get when they are missing (root);
#   - creates the munge key when there is none and starts `munged`;
#   - writes /etc/slurm/slurm.conf for one node (this machine, as `slurmd -C` reports it) and
#     one partition `debug`, without slurmdbd (see below);
#   - starts `slurmctld` and `slurmd` directly (no systemd needed) and waits until the node
#     takes jobs.
# A second run with everything up changes nothing. Daemon logs, pid files and spool
# directories live under $MORPHOGEN_SLURM_STATE (default /var/lib/morphogen-slurm);
# `tests/slurm/stop.sh` stops the daemons this script started.
#
# Accounting: there is no slurmdbd (it needs a MySQL server), so `sacct` has no job database.
# The executor and the tests read job states from `squeue --states=all` / `scontrol show job`
# (finished jobs stay visible for MinJobAge = 300 s) and from `srun`'s exit status; every
# finished job is also appended to the job-completion log $MORPHOGEN_SLURM_STATE/jobcomp.txt
# (JobCompType=jobcomp/filetxt), which the tests read as the record of what ran.
#
# A slurm.conf this script did not write is never touched: if that cluster answers it is used
# as it is, otherwise the script stops with an error.
#
# Prints the environment the tests read as `export` lines, so
# `eval "$(bash tests/slurm/setup.sh)"` works:
#   MORPHOGEN_SLURM=1                 Slurm is up; the cluster tests run (and fail, not skip,
#                                     under CI when it is missing)
#   MORPHOGEN_SLURM_JOBCOMP=FILE      the job-completion log (when this script wrote the config)
#   MORPHOGEN_SLURM_STARTED=1         this run started a daemon (so a caller such as .ci/run
#                                     knows to run tests/slurm/stop.sh when it is done)
set -euo pipefail

state="${MORPHOGEN_SLURM_STATE:-/var/lib/morphogen-slurm}"
conf=/etc/slurm/slurm.conf
marker="# written by MorphoGen-rs tests/slurm/setup.sh"

log() { echo "tests/slurm/setup.sh: $*" >&2; }
die() { log "error: $*"; exit 1; }

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"

# --- packages --------------------------------------------------------------------------------
need=()
command -v slurmctld >/dev/null 2>&1 || need+=(slurm-wlm)
command -v munged >/dev/null 2>&1 || need+=(munge)
if [ ${#need[@]} -gt 0 ]; then
  log "installing ${need[*]}"
  $sudo apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >&2
fi

cluster_up() { timeout 10 sinfo -h -o %T >/dev/null 2>&1; }

if [ -e "$conf" ] && ! grep -qF "$marker" "$conf"; then
  cluster_up || die "$conf was not written by this script and its cluster does not answer (sinfo)"
  log "using the existing cluster of $conf"
  echo "export MORPHOGEN_SLURM=1"
  exit 0
fi

started=0

# --- munge -----------------------------------------------------------------------------------
munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if [ ! -s /etc/munge/munge.key ]; then
  log "creating the munge key"
  $sudo mungekey --create --force >&2
  $sudo chown munge:munge /etc/munge/munge.key
  $sudo chmod 0400 /etc/munge/munge.key
fi
if ! munge_ok; then
  log "starting munged"
  started=1
  $sudo install -d -o munge -g munge -m 0755 /run/munge
  $sudo install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
  $sudo runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge_ok && break; sleep 0.1; done
  munge_ok || die "munged does not answer (see /var/log/munge/munged.log)"
fi

# --- slurm.conf ------------------------------------------------------------------------------
host="$(hostname -s)"
# slurmd -C prints this machine's node line (CPUs, sockets, cores, RealMemory) and an UpTime line
node="$(slurmd -C | grep '^NodeName=')" || die "slurmd -C printed no node line"
$sudo install -d -m 0755 "$state" "$state/slurmctld" "$state/slurmd" /etc/slurm
want="$(cat <<EOF
$marker
# One node, one partition, no accounting database; see the script for why.
ClusterName=morphogen
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
# no cgroups needed: processes are tracked by their parent chain
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# cores are the consumable resource; memory is not enforced
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$state/jobcomp.txt
# finished jobs stay visible to squeue/scontrol for this many seconds
MinJobAge=300
# seconds between SIGTERM and SIGKILL when a job is cancelled or times out
KillWait=5
ReturnToService=2
StateSaveLocation=$state/slurmctld
SlurmdSpoolDir=$state/slurmd
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
$node State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
)"
changed=0
if [ ! -e "$conf" ] || [ "$(cat "$conf")" != "$want" ]; then
  log "writing $conf"
  printf '%s\n' "$want" | $sudo tee "$conf" >/dev/null
  changed=1
fi

# --- daemons ---------------------------------------------------------------------------------
alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
if [ "$changed" -eq 1 ]; then
  # a new config: restart whatever runs with the old one
  for d in slurmd slurmctld; do
    if alive "$state/$d.pid"; then
      log "stopping $d (new config)"
      $sudo kill "$(cat "$state/$d.pid")"
      for _ in $(seq 100); do alive "$state/$d.pid" || break; sleep 0.1; done
    fi
  done
fi
if ! alive "$state/slurmctld.pid"; then
  log "starting slurmctld"
  started=1
  $sudo slurmctld
fi
for _ in $(seq 100); do timeout 5 scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
timeout 5 scontrol ping 2>/dev/null | grep -q UP || die "slurmctld does not answer (see $state/slurmctld.log)"
if ! alive "$state/slurmd.pid"; then
  log "starting slurmd"
  started=1
  $sudo slurmd
fi

# wait until the node takes jobs; a node left down or drained by an earlier run is resumed
node_state() { sinfo -h -n "$host" -o %T 2>/dev/null | head -n1; }
for _ in $(seq 150); do
  case "$(node_state)" in
    idle*|mixed*|allocated*|completing*) break ;;
    down*|drain*|fail*) $sudo scontrol update NodeName="$host" State=RESUME 2>/dev/null || true ;;
  esac
  sleep 0.2
done
case "$(node_state)" in
  idle*|mixed*|allocated*|completing*) ;;
  *) die "node $host is '$(node_state)' (see $state/slurmd.log and $state/slurmctld.log)" ;;
esac
log "Slurm is up: node $host ($(node_state)), partition debug"

echo "export MORPHOGEN_SLURM=1"
echo "export MORPHOGEN_SLURM_JOBCOMP=$state/jobcomp.txt"
[ "$started" -eq 0 ] || echo "export MORPHOGEN_SLURM_STARTED=1"
