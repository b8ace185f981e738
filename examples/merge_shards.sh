#!/usr/bin/env bash
# Merge the shards of a sweep: DIR/shard-*/{spectra,peaks}.csv -> DIR/{spectra,peaks}.csv.
# Every shard's CSV starts with the same header line: keep the first file's,
# drop it from the others. Rows stay grouped by shard; sort by
# speed_m_s, range_m, loss_factor (pandas: df.sort_values([...], kind="stable"))
# to get the unsharded case order back.
set -euo pipefail
dir=${1:?usage: merge_shards.sh DIR}
for name in spectra.csv peaks.csv; do
    files=("$dir"/shard-*/"$name")
    [ -e "${files[0]}" ] || continue
    { head -n 1 "${files[0]}"; for f in "${files[@]}"; do tail -n +2 "$f"; done; } > "$dir/$name"
    echo "wrote $dir/$name from ${#files[@]} shards"
done
