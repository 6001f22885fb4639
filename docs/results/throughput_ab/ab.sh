#!/bin/bash
# Throughput of the trainer at the commit `curinav bench solve` was timed on
# (b1fdf9d, 2026-12-14) against a later commit, same config, alternating:
#   bash docs/results/throughput_ab/ab.sh [NEW_COMMIT]   (from a checkout of the repository)
# Each leg is `curinav bench solve --seeds 1 --max-wall-s 150`; the line per leg is
# the env steps/s between the first validation after 30 s and the last one.
set -euo pipefail
repo=$(git rev-parse --show-toplevel)
new=${1:-HEAD}
work=$(mktemp -d)
git -C "$repo" worktree add -q --detach "$work/old" b1fdf9d
git -C "$repo" worktree add -q --detach "$work/new" "$new"
for i in 1 2; do
  for tree in old new; do
    (cd "$work/$tree" && PYTHONPATH="$work/$tree" curinav bench solve --config icm_entropy_fast --seeds 1 \
      --max-wall-s 150 --out "$work/${tree}_$i" --quiet > "$work/${tree}_$i.log" 2>&1)
    python3 - "$work/${tree}_$i/s1/progress.csv" "$tree" "$i" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
a = next(r for r in rows if float(r["wall_seconds"]) >= 30)
b = rows[-1]
rate = (float(b["env_steps"]) - float(a["env_steps"])) / (float(b["wall_seconds"]) - float(a["wall_seconds"]))
print(sys.argv[2], sys.argv[3], "env_steps", b["env_steps"], "wall", b["wall_seconds"],
      "rate_after_30s", round(rate), "overall", round(float(b["env_steps"]) / float(b["wall_seconds"])))
PY
  done
done
git -C "$repo" worktree remove --force "$work/old"
git -C "$repo" worktree remove --force "$work/new"
