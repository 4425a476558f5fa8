#!/usr/bin/env bash
# Remakes the shipped model (MODEL_CARD.md) from this checkout and checks it is the shipped file, byte for byte.
# Not run by CI (about an hour on a 2-core machine): run it by hand, from the repository root, after `make build`.
#   assets/models/remake.sh [WORK_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/ratbody-remake-model}
bin=./build/ratbody
mkdir -p "$work"
[ -f "$work/paper/dataset.json" ] || $bin simulate --preset paper --resolution 160x120 --out "$work/paper"
$bin train --data "$work/paper" --split D3 --out "$work/ratbody-sim-rat10.safetensors" --backend ref --seed 1 --epochs 20 \
  --augment-noise 8 --augment-copies 1 --augment-dropout 0.1 --rat-fit-every 0
if cmp "$work/ratbody-sim-rat10.safetensors" assets/models/ratbody-sim-rat10.safetensors; then
  echo "remake: the same bytes as assets/models/ratbody-sim-rat10.safetensors"
else
  echo "remake: DIFFERS from assets/models/ratbody-sim-rat10.safetensors" >&2
  exit 1
fi
