#!/bin/bash
set -e
cd "$(dirname "$0")/../../.."
OUT=runs/brisk-native
TRAIN=".venv/bin/snake-train --every-start --resample-starts all --checkpoint-every 1 --workers 2 --accumulate --resume"
T0=$(date +%s)
echo "start $(date -u +%FT%TZ)"
$TRAIN --task nav-near --config train/configs/nav.ini --score goal --starts 6 --collision-penalty 0.05 --generations 14 --seed 1 --out $OUT/stage1
echo "stage1 done $(( $(date +%s) - T0 )) s"
$TRAIN --task nav-brisk --config train/configs/nav-relu.ini --init-from $OUT/stage1/best.json --score clean --episode-offset 1000 --starts 2 \
  --train-layouts 3 --jitter 0.1,10 --range-noise-mm 10 --generations 18 --seed 2 --out $OUT/stage2
echo "stage2 done $(( $(date +%s) - T0 )) s"
.venv/bin/snake-train pick $OUT/stage2/best.json $OUT/stage2/generations/0017.json --starts 20 --layouts 10 --workers 2 --out $OUT/pick
echo "pick done $(( $(date +%s) - T0 )) s"
.venv/bin/python -m snakeneat.genome_io $OUT/stage2/generations/0017.json $OUT/model
echo "all done $(( $(date +%s) - T0 )) s"
