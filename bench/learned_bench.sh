#!/usr/bin/env bash
# Learned similarities on the synthetic default scene (exact truth): NCC vs MS-AFF cosine with
# each geometry prior, 3 and 5 views of v02, every metric of dimkit eval; feature seconds and
# sweep cells/s from the sidecars. Needs a converted model (tools/models/convert_torchscript.py).
#   bench/learned_bench.sh [MODEL_JSON] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
model=${1:-build/models/msaff/model.json}
out=${2:-out/learned_bench}
bin=${DIMKIT_BUILD_DIR:-build}/apps/dimkit
scene=data-samples/default/truth/scene.json
truth=data-samples/default/truth/depth/v02.tif
mkdir -p "$out"
run() {  # name views similarity prior [rotate]
  local name=$1 views=$2 sim=$3 prior=$4 rotate=${5:-auto}
  local t0=$(date +%s.%N)
  "$bin" match "$scene" --ref v02 --views "$views" --similarity "$sim" --model "$model" \
      --prior "$prior" --rotate "$rotate" --out "$out/$name.tif" --quiet > /dev/null
  "$bin" eval --pred "$out/$name.tif" --gt "$truth" --gsd 0.08 --json "$out/$name.eval.json" \
      --label "$name" --tag "similarity=$sim" --tag "prior=$prior" --tag "views=$views" > /dev/null
  /usr/bin/python3 - "$out/$name" "$(date +%s.%N)" "$t0" <<'PY'
import json, sys
base, t1, t0 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
m = json.load(open(base + ".eval.json"))["metrics"]
s = json.load(open(base + ".json"))
fin = s["levels"][-1]
print(f"{base.split('/')[-1]:24s} mae {m['mae']:.3f} nmad {m['nmad']:.3f} D1 {m['d_1']:5.1f} D3 {m['d_3']:5.1f} "
      f"D5 {m['d_5']:5.1f} compl {m['completeness']:5.1f} | features {s['feature_seconds']:6.1f} s, "
      f"finest sweep {fin['cost_cells'] / fin['sweep_seconds'] / 1e6:6.1f} M cells/s, total {t1 - t0:6.1f} s")
PY
}
# VIEWS="v01 v01,v03,v00" MLP=1 bench/learned_bench.sh ... picks the view sets (default 3 and 5
# views) and adds the MLP runs (slow: minutes each).
for views in ${VIEWS:-v01,v03 v01,v03,v00,v04}; do
  n=$(( $(tr ',' '\n' <<< "$views" | wc -l) + 1 ))
  run "ncc_${n}v" "$views" ncc none
  for prior in none epipolar homography; do run "cosine_${prior}_${n}v" "$views" cosine "$prior"; done
  run "cosine_homography90_${n}v" "$views" cosine homography 90
  if [ -n "${MLP:-}" ]; then
    for prior in none epipolar homography; do run "mlp_${prior}_${n}v" "$views" mlp "$prior"; done
  fi
done
