#!/bin/sh
# Tracking from geometry: experiments (issue 6 §3; benchmarks/README.md has the results).
# Renders the clean stereo book sequence (Table 4.4) and the room variants (FRAMES frames each,
# seed 3) into $OUT, then runs collinear compare-trackers on each. On the room variants
# MODEL=auto compares LK with the chuck model (frontend/chuck_tracker.h); MODEL=point gives the
# single-patch point tracker of the session-2 table, MODEL=both all three. Run from the source
# folder:
#   sh benchmarks/tracker_experiments.sh [OUT=/work/scratch/geomapp] [BIN=build/bin/collinear]
#     [FRAMES=30] [MODEL=auto] [WINDOWS=2,5,10]
set -e
OUT=${OUT:-/work/scratch/geomapp}
BIN=${BIN:-build/bin/collinear}
FRAMES=${FRAMES:-30}
MODEL=${MODEL:-auto}
WINDOWS=${WINDOWS:-2,5,10}
mkdir -p "$OUT"
if [ ! -d "$OUT/book90_clean" ]; then
  "$BIN" render --quiet --scene=configs/scenes/stereo.yaml --trajectory=book --noise_dn=0 \
    --shot_noise=0 --output="$OUT/book90_clean"
fi
for v in room room_occluded room_low_texture room_light_change room_distorted; do
  if [ ! -d "$OUT/$v" ]; then
    "$BIN" render --quiet --scene=configs/scenes/$v.yaml --trajectory=random_walk \
      --frames="$FRAMES" --seed=3 --output="$OUT/$v"
  fi
done
"$BIN" compare-trackers --quiet --source=dataset:"$OUT/book90_clean" --windows="$WINDOWS" \
  --output="$OUT/book90_clean.csv" --report="$OUT/book90_clean.txt"
cat "$OUT/book90_clean.txt"
for d in room room_occluded room_low_texture room_light_change room_distorted; do
  "$BIN" compare-trackers --quiet --source=dataset:"$OUT/$d" --windows="$WINDOWS" \
    --geometry_model="$MODEL" --output="$OUT/$d.$MODEL.csv" --report="$OUT/$d.$MODEL.txt"
  cat "$OUT/$d.$MODEL.txt"
done
