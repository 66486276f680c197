#!/usr/bin/env bash
# The reward-quality report (docs/REWARDS.md, "Reward quality") for every
# committed demonstration set: Phase I with the experiment's preset, then
# MaxEnt-IRL (`--model`) and the model-free reward (`--check-on`) on the
# domain, each printing one line per segment.
#
#   tools/reward-quality.sh [OUT_DIR] [extra `swirl reward` arguments...]
#
# SWIRL (default target/release/swirl) is the binary to run.
set -euo pipefail
out=${1:-/tmp/swirl-reward-quality}
shift || true
swirl=${SWIRL:-target/release/swirl}
mkdir -p "$out"
# set | demonstrations | preset | domain | domain settings
sets=(
  "gridworld|fixtures/demos/gridworld|gridworld|gridworld|"
  "gridworld2|fixtures/demos/gridworld2|gridworld2|gridworld2|"
  "gridworld2-strict|fixtures/demos/gridworld2-strict|gridworld2-strict|gridworld2|map=builtin:gridworld2-strict"
  "two-bridges|fixtures/demos/two-bridges|two-bridges|two-bridges|"
  "pp-fo|fixtures/demos/pp-fo|pp-fo|pp-fo|"
  "pp-po|fixtures/demos/pp-fo|pp-po|pp-po|"
  "pp-fo-lane|fixtures/demos/pp-fo-lane|pp-fo-lane|pp-fo|layout=Lane"
  "pp-po-lane|fixtures/demos/pp-fo-lane|pp-po-lane|pp-po|layout=Lane"
  "pp-fo-strict|fixtures/demos/pp-fo-strict|pp-fo-strict|pp-fo|layout=Strict"
  "pp-po-strict|fixtures/demos/pp-fo-strict|pp-po-strict|pp-po|layout=Strict"
  "acrobot|fixtures/demos/acrobot|acrobot|acrobot|"
)
for row in "${sets[@]}"; do
  IFS='|' read -r name demos preset domain set <<<"$row"
  seg="$out/$name-segmentation.json"
  "$swirl" segment "$demos" --preset "$preset" --out "$seg" >/dev/null
  setargs=()
  [ -n "$set" ] && setargs=(--set "$set")
  echo "== $name: MaxEnt-IRL on $domain"
  "$swirl" reward --demos "$demos" --segmentation "$seg" --model "$domain" "${setargs[@]}" \
    --out "$out/$name-maxent.json" "$@"
  echo "== $name: model-free, checked on $domain"
  "$swirl" reward --demos "$demos" --segmentation "$seg" --check-on "$domain" "${setargs[@]}" \
    --out "$out/$name-quadratic.json"
done
