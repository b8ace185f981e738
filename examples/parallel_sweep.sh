#!/usr/bin/env bash
# The same sweep in 8 shards under GNU parallel on one or more machines
# (add --sshlogin for more hosts), then merged:
#   bash examples/parallel_sweep.sh
set -euo pipefail
parallel --jobs 4 seisig sweep --vehicle leopard1 --speed 1:15:0.001 --range 11.8,30,100 \
    --shard {}/8 --jobs 1 --spectra none --out sweep-leopard/shard-{} ::: $(seq 1 8)
bash "$(dirname "$0")/merge_shards.sh" sweep-leopard
