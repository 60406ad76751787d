#!/bin/sh
# make demo: the live job of issue 5. Renders the room dataset once (cached under the build
# folder), serves it with the virtual GigE rig (Aravis fake cameras on loopback) inside a private
# network namespace, tracks the drill live through the GigE path, and prints the report (fix
# rate, accuracy against the truth, timing, camera health, frame sets dropped by processing).
#
#   scripts/demo_live.sh [BUILD_DIR]      environment: DEMO_FRAMES (dataset frames, default 100),
#                                         DEMO_SETS (frame sets tracked, default 2 loops),
#                                         DEMO_TRACK_ARGS (more `collinear track` flags, e.g.
#                                         --camera_timeout_ms=0 to wait for slow camera stages,
#                                         --source_queue_sets=0 to drop a set the tracker is late
#                                         for instead of queueing up to half a second of sets,
#                                         or --lost_packet_ratio=0.02 --stall=CAM1:5s@3s)
#
# The virtual rig needs its own network namespace (Aravis binds a discovery socket that could
# answer broadcasts on the host's interfaces): `unshare -n` + `ip link set lo up`, as root. When
# that is not possible the demo says so and tracks the same dataset from disk (dataset:).
set -eu
BUILD_DIR=${1:-build}
FRAMES=${DEMO_FRAMES:-100}
SETS=${DEMO_SETS:-$((2 * FRAMES))}
BIN=$BUILD_DIR/bin/collinear
OUT=$BUILD_DIR/demo
DATA=$OUT/room_random_walk_$FRAMES
mkdir -p "$OUT"

if [ ! -f "$DATA/dataset.yaml" ]; then
  echo "make demo: rendering the room dataset ($FRAMES frame sets of 4 cameras, once) to $DATA"
  # The writer renders into a temporary folder and renames it at the end: a cut-short render
  # leaves no half dataset behind to be taken for a cached one.
  "$BIN" render --scene=configs/scenes/room.yaml --trajectory=random_walk --frames="$FRAMES" \
    --seed=1 --format=RGB8 --output="$DATA"
fi

# The machine's load next to the result: on a shared machine a dropped set may be another
# process's doing (the report's "dropped by processing" line counts them).
echo "make demo: load average before tracking: $(cut -d' ' -f1-3 /proc/loadavg)"
TRACK_ARGS="--truth=$DATA --frames=$SETS --output=$OUT/track.csv --report=$OUT/track_report.txt --plot=$OUT/trajectory.png ${DEMO_TRACK_ARGS:-}"
if [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
  echo "make demo: serving $DATA as 4 GigE cameras (virtual rig, private network namespace) and tracking them live"
  unshare -n sh -c "ip link set lo up && exec '$BIN' track --source=virtual:'$DATA' $TRACK_ARGS"
else
  echo "make demo: not root (or no 'unshare -n'): the virtual GigE rig needs a private network"
  echo "make demo: namespace, so this run tracks the dataset from disk instead (--source=dataset:)"
  "$BIN" track --source=dataset:"$DATA" $TRACK_ARGS
fi
echo "make demo: load average after tracking: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "make demo: wrote $OUT/track.csv, $OUT/track_report.txt and $OUT/trajectory.png"
