#!/bin/sh
# Tracking from geometry: experiments (issue 6 §3; benchmarks/README.md has the results).
# Renders the clean stereo book sequence (Table 4.4) and the room variants (30 frames each, seed 3)
# into $OUT, then runs collinear compare-trackers on each. Run from the source folder:
#   sh benchmarks/tracker_experiments.sh [OUT=/work/scratch/geomapp] [BIN=build/bin/collinear]
set -e
OUT=${OUT:-/work/scratch/geomapp}
BIN=${BIN:-build/bin/collinear}
FRAMES=${FRAMES:-30}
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
for d in book90_clean room room_occluded room_low_texture room_light_change room_distorted; do
  "$BIN" compare-trackers --quiet --source=dataset:"$OUT/$d" --windows=2,5,10 \
    --output="$OUT/$d.csv" --report="$OUT/$d.txt"
  cat "$OUT/$d.txt"
done
