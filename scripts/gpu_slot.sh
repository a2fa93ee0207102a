#!/usr/bin/env bash
# One GPU slot: a new run that starts from the main run's weights, trains for MINUTES on the
# GPU with many loader processes, and writes the exported weights, the logs and the paired
# validation loss against the bundled weights (evaluate.md) to $OUT.
#
#   device run, from this checkout (the checkpoint is gitignored, so it is carried when there is
#   one; without it the slot starts from training/lineage, the newest run's weights in git):
#     command: bash scripts/gpu_slot.sh    carry: ["runs/main/ckpt.pt"]    timeout_s: 600
#   then here: .venv/bin/python bench/bench_pipeline.py --weights <files_at>/weights --first-seed 10700000 ...
#
#   smoke test on the CPU first (a few steps):
#     OUT=/tmp/gpu_smoke MINUTES=0.3 WORKERS=1 BATCH=8 PYTHON=.venv/bin/python bash scripts/gpu_slot.sh
#   the same with a larger encoder, from the newest weights (their size otherwise):
#     OUT=/tmp/gpu_smoke MINUTES=0.3 WORKERS=1 BATCH=8 REENCODE="1024 128" PYTHON=.venv/bin/python bash scripts/gpu_slot.sh
#   and with scheduled sampling (bench/bench_history.py: a right history fixes much of the count):
#     OUT=/tmp/gpu_smoke MINUTES=0.3 WORKERS=1 BATCH=8 OWN_HISTORY=0.25 PYTHON=.venv/bin/python bash scripts/gpu_slot.sh
#   and in bfloat16 (train.py --bf16: 1.46x the float32 step on this machine's CPU; untried on a GPU):
#     OUT=/tmp/gpu_smoke MINUTES=0.3 WORKERS=1 BATCH=8 BF16=1 PYTHON=.venv/bin/python bash scripts/gpu_slot.sh
#   The device's image has Python 3.12, NumPy 2.5 and torch 2.11 (no trimesh, which training does
#   not need). The last smoke test above also ran under NumPy 2.4.6 and torch 2.13 (a Python 3.11
#   venv with numpy>=2, torch, scipy and tqdm; 2026-12-23), as did tests/ (438 passed).
#
# Why a new run and not a resume: the main run's cosine schedule is spent (its rate is at the
# floor), and a slot is worth many CPU hours, so it gets its own warm-up and cosine.  Data seed 2
# is a sample stream the main run (seed 1) never read.
set -euo pipefail
cd "$(dirname "$0")/.."
: "${OUT:?set OUT to the folder the results go to}"
PYTHON=${PYTHON:-python}
MINUTES=${MINUTES:-8}                              # training time; export and copying follow
WORKERS=${WORKERS:-$(( $(nproc) > 3 ? $(nproc) - 2 : 1 ))}  # corpus generation is the CPU side's work
BATCH=${BATCH:-128}
REENCODE=${REENCODE:-}                             # e.g. "1024 128": more points through more queries (train.py --reencode)
OWN_HISTORY=${OWN_HISTORY:-}                       # e.g. 0.25: scheduled sampling (train.py --own-history)
SQUARE=${SQUARE-1}                                 # samples turned square, as the add-on reads them (train.py --square);
                                                   # on by default since training/lineage is a squared run; SQUARE= for plain ones
BF16=${BF16:-}                                     # 1: the forward pass under bfloat16 autocast (train.py --bf16)
# the main run's checkpoint when carried, else the newest run's weights (in git; fp16, fresh optimizer)
INIT=${INIT:-$( [ -f runs/main/ckpt.pt ] && echo runs/main/ckpt.pt || echo training/lineage )}
export PYTHONUNBUFFERED=1

[ -e "$INIT" ] || { echo "no checkpoint or weights at $INIT"; exit 2; }
mkdir -p "$OUT/run"
"$PYTHON" -c "import torch; print('torch', torch.__version__, 'cuda', torch.cuda.is_available())"
"$PYTHON" -m training.train --out "$OUT/run" --init-from "$INIT" --minutes "$MINUTES" --steps 1000000 \
    --batch "$BATCH" --lr 3e-4 --warmup 300 --workers "$WORKERS" --data-seed 2 --val-every 500 \
    --ckpt-minutes 2 ${REENCODE:+--reencode $REENCODE} ${OWN_HISTORY:+--own-history $OWN_HISTORY} ${SQUARE:+--square} ${BF16:+--bf16} 2>&1 | tr '\r' '\n' | grep -v '^ *[0-9]*%|' | tee "$OUT/train.log"
"$PYTHON" -m training.export "$OUT/run/ckpt.pt" --out "$OUT/weights"
# train.log's validation losses are seed 0's draw; the mean of 8 seeded draws goes into model.json, and
# the paired comparison with the bundled weights (when both read the same points) into evaluate.md
"$PYTHON" -m training.evaluate "$OUT/weights" --seeds 8 --record ${SQUARE:+--square} > /dev/null
"$PYTHON" -m training.evaluate primitive_anything_addon/weights "$OUT/weights" --seeds 8 ${SQUARE:+--square} > "$OUT/evaluate.md" 2>&1 || true
cp "$OUT/run/log.jsonl" "$OUT/run/config.json" "$OUT/"
rm -f "$OUT/run/ckpt.pt" "$OUT/run/"*.tmp  # 45 MB: over what comes back; the exported weights do
ls -la "$OUT" "$OUT/weights"
