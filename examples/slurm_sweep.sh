#!/usr/bin/env bash
# A seisig sweep as a Slurm job array: 16 shards of one sweep, one task each.
#   sbatch examples/slurm_sweep.sh
# Each task writes its own directory sweep-leopard/shard-K/; merge afterwards
# with examples/merge_shards.sh sweep-leopard.
#SBATCH --job-name=seisig-sweep
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=sweep-leopard/slurm-%A_%a.out
set -euo pipefail
N=${SLURM_ARRAY_TASK_COUNT:-16}
K=${SLURM_ARRAY_TASK_ID:?run me with sbatch --array}
mkdir -p sweep-leopard
seisig sweep --vehicle leopard1 --speed 1:15:0.001 --range 11.8,30,100 \
    --shard "$K/$N" --jobs "${SLURM_CPUS_PER_TASK:-4}" --out "sweep-leopard/shard-$K"
