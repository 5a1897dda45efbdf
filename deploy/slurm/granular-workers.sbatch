#!/usr/bin/env bash
# Starts granular workers on compute nodes as a Slurm job array, each pointing at the server:
#
#   GRANULAR_SERVER=login01:50051 sbatch --array=0-15 deploy/slurm/granular-workers.sbatch
#
# Every array task is one worker with a slot per allocated CPU. It leaves when nothing has been
# queued for GRANULAR_IDLE_SECONDS (default 600), so idle allocations are given back. When
# Slurm ends the job it sends SIGTERM first: 120 s before the time limit (--signal below), or at
# scancel (then SIGKILL after the cluster's KillWait, 30 s by default). The worker checkpoints
# its runs and hands them back, and another worker resumes them. GRANULAR_WORKER_BIN names the
# worker program (default: granular-worker on PATH); options given to sbatch (--cpus-per-task,
# --time, --output...) override the defaults below. docs/service.md ("Scaling past one machine:
# Slurm") has the whole setup.
#
# Against a server with TLS and tokens (docs/service.md, "Security"), export before sbatch (Slurm
# passes the environment on) the CA and a file holding a worker token, readable by you alone:
#
#   GRANULAR_TLS_CA=$HOME/.granular/ca.crt GRANULAR_TOKEN_FILE=$HOME/.granular/worker.token \
#   GRANULAR_SERVER=login01:50051 sbatch --array=0-15 deploy/slurm/granular-workers.sbatch
#SBATCH --job-name=granular-worker
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=2G
#SBATCH --time=24:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --output=granular-worker-%A_%a.log
set -euo pipefail

: "${GRANULAR_SERVER:?set GRANULAR_SERVER=host:port of the granular-server}"
worker="${GRANULAR_WORKER_BIN:-granular-worker}"
work="${TMPDIR:-/tmp}/granular-worker-${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-0}}-${SLURM_ARRAY_TASK_ID:-0}"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT

# --signal above says B: because without it Slurm signals only job steps (srun), never this
# batch shell nor the worker it starts: the worker would first hear of the time limit from the
# SIGTERM that comes KillWait seconds before SIGKILL. This shell forwards the signal; at scancel
# the worker gets one from Slurm as well, and a second SIGTERM changes nothing. exec would keep
# the worker's signals but lose the clean-up of $work.
pid=""
stopping=no
trap 'stopping=yes; [ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null || true' TERM
[ "$stopping" = no ] || exit 0  # told to stop before the worker started
"$worker" serve \
  --server "$GRANULAR_SERVER" \
  --slots "${SLURM_CPUS_PER_TASK:-1}" \
  --id "$(hostname)-${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-0}}-${SLURM_ARRAY_TASK_ID:-0}" \
  --work "$work" \
  --exit-when-idle "${GRANULAR_IDLE_SECONDS:-600}" &
pid=$!
# A TERM trapped after the check above but before pid was set had no worker to pass on to.
if [ "$stopping" = yes ]; then kill -TERM "$pid" 2>/dev/null || true; fi
# A trapped signal ends `wait` early (status above 128): wait again until the worker has
# checkpointed, handed its runs back and exited.
status=0
while :; do
  wait "$pid" && status=0 || status=$?
  [ -e "/proc/$pid" ] || break
done
# A worker that stopped because it was asked to (status 130) has handed its runs back: that is
# this job's normal end, not a failure. One killed by the TERM before it set its handler (status
# 143) had leased nothing yet.
if [ "$stopping" = yes ] && { [ "$status" -eq 130 ] || [ "$status" -eq 143 ]; }; then
  echo "granular-worker stopped on SIGTERM; its runs went back to the queue"
  exit 0
fi
exit "$status"
