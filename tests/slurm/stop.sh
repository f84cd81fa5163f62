#!/usr/bin/env bash
# Stops the single-node Slurm cluster that tests/slurm/setup.sh started: cancels every job left,
# then ends slurmd, slurmctld and munged by the pids in their pid files (nothing else).
# Safe to run when nothing is running. Leaves the packages, the config and the munge key.
set -euo pipefail

state="${MORPHOGEN_SLURM_STATE:-/var/lib/morphogen-slurm}"
conf=/etc/slurm/slurm.conf
marker="# written by MorphoGen-rs tests/slurm/setup.sh"

log() { echo "tests/slurm/stop.sh: $*" >&2; }

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"

if [ ! -e "$conf" ] || ! grep -qF "$marker" "$conf"; then
  log "$conf was not written by tests/slurm/setup.sh: nothing to stop"
  exit 0
fi

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
stop() {
  local name=$1 pidfile=$2
  if alive "$pidfile"; then
    log "stopping $name"
    $sudo kill "$(cat "$pidfile")"
    for _ in $(seq 100); do alive "$pidfile" || return 0; sleep 0.1; done
    log "$name did not stop within 10 s; killing it"
    $sudo kill -KILL "$(cat "$pidfile")" 2>/dev/null || true
  fi
}

if alive "$state/slurmctld.pid"; then
  timeout 10 scancel --full --user="$(id -un)" 2>/dev/null || true
  timeout 10 scancel --full --state=PENDING 2>/dev/null || true
  for _ in $(seq 100); do
    [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
    sleep 0.1
  done
fi
stop slurmd "$state/slurmd.pid"
stop slurmctld "$state/slurmctld.pid"
stop munged /run/munge/munged.pid
