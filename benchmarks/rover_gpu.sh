#!/usr/bin/env bash
# The rover task's GPU work in 10-minute device calls (docs/rover.md). Usage, in one device call:
#   source benchmarks/device_setup.sh && bash benchmarks/rover_gpu.sh train   # train, pack, evaluate
#   source benchmarks/device_setup.sh && bash benchmarks/rover_gpu.sh more    # the shipped vector's GPU figures
#   source benchmarks/device_setup.sh && bash benchmarks/rover_gpu.sh split   # a memetic round's time split (issue 20)
# Everything it returns lies under $OUT (at most 8 files).
set -uo pipefail
SEED=${SEED:-20261405}   # the seed of the 200 scenes evaluated after training (test split; 20261219,
                         # 20261401-20261404, 20261406-20261408 have judged earlier vectors and designs)
FIG_SEED=${FIG_SEED:-20261408}  # the held-out seed of the shipped vector's CPU figures (docs/rover.md)
RUN=${RUN:-runs/mjx_parking}   # the run folder (carry it to resume)
SETS=${SETS:-}           # extra "--set key=value" arguments of a fresh run
case "${1:-}" in
  train)
    # A carried $RUN (untar a previous call's run.tgz) resumes; max_seconds counts the
    # run's whole search time, so raise TRAIN_S by what the earlier calls spent.
    if [ -d "$RUN"/checkpoints ]; then
      # --resume takes the run's own config: its time budget is raised there
      sed -i "s/^max_seconds = .*/max_seconds = ${TRAIN_S:-600}.0/" "$RUN"/config.toml
      timeout 420 python3 -u -m wormjax run --resume "$RUN" 2>&1 | grep -v warp | tail -20
    else
      timeout 420 python3 -u -m wormjax run experiments/mjx_parking.toml --out "$RUN" \
        --set experiment.max_seconds=${TRAIN_S:-240} --set output.progress=false $SETS 2>&1 | grep -v warp | tail -20
    fi
    # a run the time limit stopped has its checkpoint but no best.npy
    [ -f "$RUN"/best.npy ] || python3 benchmarks/best_from_checkpoint.py "$RUN"
    cp "$RUN"/best.npy "$RUN"/metrics.jsonl "$OUT"/
    cp "$RUN"/summary.json "$OUT"/ 2>/dev/null
    tar czf "$OUT/run.tgz" "$RUN"
    timeout 150 python3 -u benchmarks/rover_controller.py --params "$RUN" --scenes 200 \
      --seed "$SEED" --simulator mjx --per-scene "$OUT/per_scene_mjx_gpu.jsonl" --out "$OUT/eval.jsonl" \
      2>&1 | grep -v warp | tail -1 | cut -c1-400
    ;;
  more)
    # the shipped vector on MJX on this GPU, on the seed of its CPU figures (issue 18's GPU rows)
    P=${PARAMS:-experiments/results/mjx_parking}
    timeout 130 python3 -u benchmarks/rover_controller.py --params "$P" --scenes 200 --seed "$FIG_SEED" \
      --simulator mjx --per-scene "$OUT/per_scene_mjx_gpu.jsonl" --out "$OUT/eval.jsonl" 2>&1 \
      | grep -v warp | tail -1 | cut -c1-400
    timeout 130 python3 -u benchmarks/rover_controller.py --params "$P" --scenes 50 --seed "$FIG_SEED" \
      --simulator mjx --scene avoidance --out "$OUT/eval.jsonl" 2>&1 | grep -v warp | tail -1 | cut -c1-400
    timeout 130 python3 -u benchmarks/rover_controller.py --params "$P" --scenes 200 --seed "$FIG_SEED" \
      --simulator mjx --noise-std 0.02 --noise-draws 5 --out "$OUT/eval.jsonl" 2>&1 | grep -v warp \
      | tail -1 | cut -c1-400
    timeout 150 python3 -u benchmarks/mjx_closed_loop.py --robot rover --batch 4096 16384 --ticks 200 \
      --repeats 2 --out "$OUT/speed.jsonl" 2>&1 | grep -v warp | tail -4
    ;;
  split)
    # issue 20, item 3: one round at 4096 particles x 16 scenes, half an episode (1000 ticks) so
    # that the round, its evaluation and the three replays fit one call
    timeout 560 python3 -u benchmarks/mjx_round_split.py --pop 4096 --scenes 16 --ticks 1000 \
      --repeats 1 --out "$OUT/split.jsonl" 2>&1 | grep -v warp | tail -8
    ;;
  *) echo "usage: rover_gpu.sh train|more|split" >&2; exit 2 ;;
esac
