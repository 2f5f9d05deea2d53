#!/usr/bin/env bash
# The arm task's GPU work in one 10-minute device call (issue 19; docs/mjx_arm.md). Usage:
#   source benchmarks/device_setup.sh && RUN=runs/arm3 SEED=... bash benchmarks/arm_gpu.sh
# 1. bare MJX physics of the pad-sphere model beside the box-contact model it replaced, batch 4096;
# 2. the closed loop's share of bare MJX at batch 4096;
# 3. the CPU stages' controller (RUN's last stage) on 200 test scenes of SEED in MJX on this card;
# 4. the schedule's mjx stage (memetic, 2,048 particles) for what is left of the call, resumable:
#    carry the returned run.tgz (untarred) as RUN to go on.
# Everything it returns lies under $OUT (at most 8 files).
set -uo pipefail
RUN=${RUN:-runs/arm}
SEED=${SEED:?the test seed of the 200 evaluation scenes}
TRAIN_S=${TRAIN_S:-240}
timeout 100 python3 -u benchmarks/arm_physics.py --batch 4096 --ticks 50 --repeats 2 \
  --out "$OUT/arm_physics.jsonl" 2>&1 | grep -v warp | tail -3
timeout 100 python3 -u benchmarks/mjx_closed_loop.py --robot arm --batch 4096 --ticks 100 \
  --repeats 2 --out "$OUT/speed.jsonl" 2>&1 | grep -v warp | tail -3
LAST=$(ls -d "$RUN"/[0-9]-* | sort | tail -1)
timeout 120 python3 -u -m wormjax evaluate experiments/mjx_arm.toml --params "$LAST" --scenes 200 \
  --seed "$SEED" --simulator mjx --per-scene "$OUT/per_scene_mjx_gpu.jsonl" --json 2>&1 \
  | grep -v warp | tail -1 > "$OUT/eval_mjx_gpu.json"
cat "$OUT/eval_mjx_gpu.json" | cut -c1-400
# the mjx stage's time budget (its whole search time: raise TRAIN_S by what earlier calls spent);
# a SIGTERM from the timeout checkpoints the round in flight (resume goes on from there)
sed -i "/task.stage=mjx/ s/experiment.max_seconds=[0-9.]*\"\]$/experiment.max_seconds=${TRAIN_S}\"]/" "$RUN"/schedule.toml
grep -n "mjx" "$RUN"/schedule.toml | tail -2
timeout "$((TRAIN_S + 90))" python3 -u -m wormjax run --resume "$RUN" 2>&1 | grep -v warp | tail -8
M=$(ls -d "$RUN"/[0-9]-mjx 2>/dev/null | tail -1)
if [ -n "$M" ]; then
  [ -f "$M"/best.npy ] || python3 benchmarks/best_from_checkpoint.py "$M"
  cp "$M"/best.npy "$M"/metrics.jsonl "$OUT"/ 2>/dev/null
fi
tar czf "$OUT/run.tgz" "$RUN"
