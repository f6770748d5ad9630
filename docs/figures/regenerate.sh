#!/usr/bin/env bash
# Regenerates every figure in docs/figures from a release build: the three Table II
# studies (seed 1, 8 subjects x 10 trials), a gain sweep on the circle, the trajectory
# test's synthesised demonstration, the paper's section V, and a simulated run.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q -p vguide-cli
V=target/release/vguide
OUT=docs/figures
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
for test in speed-matching trajectory circle; do
  $V experiment "$test" --subjects 8 --out "$WORK/$test" -q > /dev/null
  for fig in fig4_speed_vs_position fig5_speed_vs_time learning_curves; do
    cp "$WORK/$test/$fig.png" "$OUT/$test-$fig.png"
  done
done
$V sweep --experiment circle --vary k_tau=0.05:1:4 --vary k_sv=0:40:5 --subjects 4 --trials 3 \
  --out "$WORK/sweep" -q > /dev/null
cp "$WORK/sweep/sweep.png" "$OUT/sweep-circle-k_tau-k_sv.png"
$V demo inspect "$WORK/trajectory/demonstration.guide.json" --plot "$OUT/guide-trajectory-demonstration.png" > /dev/null
$V reproduce --out "$WORK/reproduce" > /dev/null
cp "$WORK"/reproduce/*.png "$OUT/"
$V simulate --config examples/passive.toml --out "$WORK/passive.csv" --plot "$OUT/simulate-passive.png" -q
ls "$OUT"
