#!/usr/bin/env bash
# Training pairs for tools/train/train.py from synthetic scenes, through dimkit's own GT:
# synth -> gt (from the Lidar, through the given cameras' true versions) -> export-pairs.
#   tools/train/make_dataset.sh OUT_DIR [CONFIG.json ...]   (default: tools/train/configs/train_*.json)
# The held-out configurations (configs/heldout_*.json) and the default sample's seed are kept
# out of training, so that the evaluation sees scenes the network never saw.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${DIMKIT:-$root/build/apps/dimkit}
[ -x "$bin" ] || { echo "make_dataset.sh: $bin not found (run ./scripts/build, or set DIMKIT)" >&2; exit 2; }
out=${1:?usage: make_dataset.sh OUT_DIR [CONFIG.json ...]}
shift || true
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=("$here"/configs/train_*.json)
mkdir -p "$out"
for c in "${configs[@]}"; do
  name=$(basename "$c" .json)
  echo "== $name" >&2
  "$bin" synth --quiet --config "$c" --out "$out/scenes/$name"
  # GT through the true cameras: training pairs must not carry the misregistration.
  "$bin" gt --quiet "$out/scenes/$name/truth/scene.json" --out "$out/gt/$name" > /dev/null
  "$bin" export-pairs --quiet "$out/scenes/$name/truth/scene.json" --gt "$out/gt/$name" \
      --out "$out/pairs/$name" --tile 512 --tile-overlap 64
done
echo "pairs in $out/pairs/*/index.csv" >&2
