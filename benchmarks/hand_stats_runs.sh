#!/bin/sh
# The logs behind docs/sim.md's "Hand statistics" table: on the ideal and the hardware profile,
# for three objects, `trace --create` (20 exploratory actions, then MPC) of two trajectories and
# one `hardware characterize` session (its rest gives the noise floor). Then `hand-stats` against
# the real-hand reference data (Azulay, Ben-David, Sintov, RA-L 2022; README in that folder).
#   sh benchmarks/hand_stats_runs.sh OUT_DIR [REFERENCE_DIR]
set -e
out=${1:?usage: hand_stats_runs.sh OUT_DIR [REFERENCE_DIR]}
ref=${2:-../shared/reference/realhand}
selfid=${SELFID:-.venv/bin/selfid}
mkdir -p "$out"
for profile in ideal hardware; do
  cfg=""
  [ "$profile" = hardware ] && cfg="--config configs/profiles/hardware.yaml"
  mkdir -p "$out/$profile"
  for obj in orange_cube apple pill_bottle; do
    for traj in triangle square; do
      s="$out/$profile/$obj-$traj"
      [ -d "$s" ] || nice -n 10 $selfid trace "$traj" --create -s "$s" -o "$obj" $cfg -q > "$s.txt" || echo "failed: see the .txt beside it"
    done
    c="$out/$profile/$obj-characterize.mcap"
    [ -f "$c" ] || nice -n 10 $selfid hardware characterize --out "$c" -o "$obj" $cfg -q > "$c.txt" || echo "failed: see the .txt beside it"
  done
done
nice -n 10 $selfid hand-stats "$out/ideal" "$out/hardware" --reference "$ref" --json "$out/hand_stats.json"
