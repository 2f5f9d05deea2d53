#!/usr/bin/env bash
# The arm task's GPU work in one 10-minute device call (issue 19; docs/mjx_arm.md). Usage:
#   source benchmarks/device_setup.sh && SEED=... bash benchmarks/arm_gpu.sh
# 1. bare MJX physics of the pad-sphere model beside the box-contact model it replaced, batch 4096;
# 2. the closed loop's share of bare MJX at batch 4096;
# 3. the shipped controller (the CPU stages' last) on 200 test scenes of SEED in MJX on this card;
# 4. the schedule's mjx stage (memetic, 2,048 particles x 16 scenes) from it for TRAIN_S s of
#    search, resumable: carry the returned run.tgz (untarred) as RUN to go on.
# Everything it returns lies under $OUT (at most 8 files).
set -uo pipefail
RUN=${RUN:-runs/arm_mjx}
SEED=${SEED:?the test seed of the 200 evaluation scenes}
TRAIN_S=${TRAIN_S:-240}
timeout 150 python3 -u benchmarks/arm_physics.py --batch 4096 --ticks 50 --repeats 2 \
  --out "$OUT/arm_physics.jsonl" 2>&1 | grep -v warp | tail -3
# four compiles of 21-34 s each on an H100 (2026-12-24: a 100 s limit cut it off before its first line)
timeout 240 python3 -u benchmarks/mjx_closed_loop.py --robot arm --batch 4096 --ticks 100 \
  --repeats 2 --out "$OUT/speed.jsonl" 2>&1 | grep -v warp | tail -3
# the shipped controller (the CPU stages' last, experiments/results/mjx_arm) on this card
timeout 120 python3 -u -m wormjax evaluate experiments/mjx_arm.toml --params experiments/results/mjx_arm \
  --scenes 200 --seed "$SEED" --simulator mjx --per-scene "$OUT/per_scene_mjx_gpu.jsonl" --json 2>&1 \
  | grep -v warp | tail -1 > "$OUT/eval_mjx_gpu.json"
cut -c1-400 "$OUT/eval_mjx_gpu.json"
# the schedule's last stage (mjx) as experiments/mjx_arm.toml resolves it, started from the
# committed CPU stages (experiments/results/mjx_arm/stages: the edge stage's vector), for TRAIN_S
# seconds of search (the run's whole search time: raise TRAIN_S by what earlier calls spent); a
# carried RUN (untar a previous call's run.tgz) resumes; a SIGTERM from the timeout checkpoints the
# round in flight. SETS: extra "--set key=value" arguments of a fresh run (e.g. a smaller population)
# The search stops by CALL_S s into the script (default 560), so that best.npy and run.tgz are written
# inside the device call's 600 s (2026-12-24: a resume that ran to the call's limit lost its rounds).
LIMIT=$((TRAIN_S + 90))
LEFT=$((${CALL_S:-560} - SECONDS))
[ "$LEFT" -lt "$LIMIT" ] && LIMIT=$LEFT
if [ -d "$RUN"/checkpoints ]; then
  sed -i "s/^max_seconds = .*/max_seconds = ${TRAIN_S}.0/" "$RUN"/config.toml
  timeout "$LIMIT" python3 -u -m wormjax run --resume "$RUN" 2>&1 | grep -v warp | tail -8
else
  STAGE=$(mktemp --suffix=.toml)
  python3 -c "import sys
from wormjax.experiments.config import config_to_toml
from wormjax.experiments.schedule import stage_configs
_, cfg = stage_configs('experiments/mjx_arm.toml', run_dir='experiments/results/mjx_arm/stages')[-1]
open(sys.argv[1], 'w').write(config_to_toml(cfg))" "$STAGE"
  # shellcheck disable=SC2086
  timeout "$LIMIT" python3 -u -m wormjax run "$STAGE" --set experiment.max_seconds=${TRAIN_S} \
    --set output.progress=false --out "$RUN" ${SETS:-} 2>&1 | grep -v warp | tail -8
fi
[ -f "$RUN"/best.npy ] || python3 benchmarks/best_from_checkpoint.py "$RUN"
cp "$RUN"/best.npy "$RUN"/metrics.jsonl "$OUT"/ 2>/dev/null
tar czf "$OUT/run.tgz" "$RUN"
