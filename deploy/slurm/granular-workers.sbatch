#!/usr/bin/env bash
# Starts granular workers on compute nodes as a Slurm job array, each pointing at the server:
#
#   GRANULAR_SERVER=login01:50051 sbatch --array=0-15 deploy/slurm/granular-workers.sbatch
#
# Every array task is one worker with a slot per allocated CPU. It leaves when nothing has been
# queued for GRANULAR_IDLE_SECONDS (default 600), so idle allocations are given back. When
# Slurm ends the job (time limit, scancel) it sends SIGTERM first (--signal below): the worker
# checkpoints its runs and hands them back, and another worker resumes them.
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
#SBATCH --signal=TERM@120
#SBATCH --output=granular-worker-%A_%a.log
set -euo pipefail

: "${GRANULAR_SERVER:?set GRANULAR_SERVER=host:port of the granular-server}"
worker="${GRANULAR_WORKER_BIN:-granular-worker}"
work="${TMPDIR:-/tmp}/granular-worker-${SLURM_ARRAY_JOB_ID:-0}-${SLURM_ARRAY_TASK_ID:-0}"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT

# exec would lose the trap; run in the foreground and forward Slurm's SIGTERM.
"$worker" serve \
  --server "$GRANULAR_SERVER" \
  --slots "${SLURM_CPUS_PER_TASK:-1}" \
  --id "$(hostname)-${SLURM_ARRAY_JOB_ID:-0}-${SLURM_ARRAY_TASK_ID:-0}" \
  --work "$work" \
  --exit-when-idle "${GRANULAR_IDLE_SECONDS:-600}" &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null; wait "$pid"; rm -rf "$work"' TERM
wait "$pid"
