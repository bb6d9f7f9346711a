#!/bin/bash
# A hab sweep sharded over a SLURM job array (docs/formats.md, "Sharding a sweep"): task i of
# N runs the runs whose index is i modulo N; a last job, after all of them, merges the shards.
#
#   sbatch --array=0-15 tools/slurm_sweep.sh studies/cornell.json out/cornell 16
#   sbatch --dependency=afterok:<array job id> --wrap \
#     "build/hab sweep --merge $(printf 'out/cornell/shard-%d.json ' $(seq 0 15)) --out out/cornell/results.json"
#
# Every task checks the whole grid before it runs anything and caches masters in the shared
# directory OUT/masters (written to a temporary name and renamed: tasks that make the same
# master at once write the same bytes). Make the masters first with one task (--array=0),
# then the rest, to spend their time once.
#SBATCH --job-name=hab-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=hab-sweep-%A_%a.log
set -euo pipefail
sweep=${1:?usage: slurm_sweep.sh SWEEP.json OUT_DIR SHARDS}
out=${2:?usage: slurm_sweep.sh SWEEP.json OUT_DIR SHARDS}
shards=${3:?usage: slurm_sweep.sh SWEEP.json OUT_DIR SHARDS}
task=${SLURM_ARRAY_TASK_ID:?run it as a job array: sbatch --array=0-$((shards - 1))}
hab=${HAB:-build/hab}
mkdir -p "$out"
exec "$hab" sweep "$sweep" --shard "$task/$shards" --cache "$out/masters" --out "$out/shard-$task.json"
