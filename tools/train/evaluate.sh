#!/usr/bin/env bash
# Multi-view matching with a trained model against NCC (and MS-AFF when converted) on scenes the
# model never saw: 2, 3 and 5 views of v02, every metric of dimkit eval against the exact truth.
#   tools/train/evaluate.sh MODEL_JSON OUT_DIR SCENE_DIR [SCENE_DIR ...]
# SCENE_DIR is a `dimkit synth` output (truth/scene.json, truth/depth/). Writes OUT_DIR/table.md.
# MSAFF=build/models/msaff/model.json adds the authors' network (cosine, homography prior).
# LEARNED_ARGS="--learned-window 5" passes more flags to the learned runs (match and stereo).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${DIMKIT:-$root/build/apps/dimkit}
model=${1:?usage: evaluate.sh MODEL_JSON OUT_DIR SCENE_DIR...}
out=${2:?}
shift 2
mkdir -p "$out"
rows=()
run() {  # scene_dir name views similarity prior model
  local sd=$1 name=$2 views=$3 sim=$4 prior=$5 m=${6:-}
  local scene_name; scene_name=$(basename "$sd")
  local base="$out/$scene_name/$name"
  mkdir -p "$out/$scene_name"
  local gsd; gsd=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['gsd'])" "$sd/truth/scene.json")
  local t0; t0=$(date +%s.%N)
  "$bin" --quiet match "$sd/truth/scene.json" --ref v02 --views "$views" --similarity "$sim" ${m:+--model "$m"} \
      --prior "$prior" ${m:+${LEARNED_ARGS:-}} --out "$base.tif" > /dev/null
  local t1; t1=$(date +%s.%N)
  "$bin" eval --pred "$base.tif" --gt "$sd/truth/depth/v02.tif" --gsd "$gsd" --json "$base.eval.json" > /dev/null
  rows+=("$(/usr/bin/python3 - "$base.eval.json" "$scene_name" "$name" "$t0" "$t1" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["metrics"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {m['mae']:.3f} | {m['nmad']:.3f} | {m['d_1']:.1f} | {m['d_1.5']:.1f} | "
      f"{m['d_3']:.1f} | {m['completeness']:.1f} | {float(sys.argv[5]) - float(sys.argv[4]):.0f} |")
PY
)")
  echo "${rows[-1]}" >&2
}
for sd in "$@"; do
  for views in v01 v01,v03 v01,v03,v00,v04; do
    n=$(( $(tr ',' '\n' <<< "$views" | wc -l) + 1 ))
    run "$sd" "${n}v_ncc" "$views" ncc none
    run "$sd" "${n}v_ours_cosine_epipolar" "$views" cosine epipolar "$model"
    run "$sd" "${n}v_ours_cosine_none" "$views" cosine none "$model"
    run "$sd" "${n}v_ours_mlp_epipolar" "$views" mlp epipolar "$model"
    if [ -n "${MSAFF:-}" ] && [ "$n" = 3 ]; then run "$sd" "${n}v_msaff_cosine_homography" "$views" cosine homography "$MSAFF"; fi
  done
done
# Middlebury (out of distribution: lab scenes), when ../shared/data is there: bad > 1 and > 2 px
# on the non-occluded pixels, holes filled, integer disparities (the truth is integer on tsukuba).
mb=$root/../shared/data/middlebury
mrows=()
if [ -d "$mb" ]; then
  for spec in "tsukuba im3.png im4.png 15 16" "venus im2.ppm im6.ppm 19 8"; do
    set -- $spec
    for sim in ncc cosine mlp; do
      d="$out/middlebury/$1_$sim"
      mkdir -p "$out/middlebury"
      "$bin" --quiet stereo --left "$mb/$1/$2" --right "$mb/$1/$3" --disparities 0,$4 --similarity $sim \
          $([ $sim = ncc ] || echo --model "$model" ${LEARNED_ARGS:-}) --levels 1 --fill-holes --subpixel false --out "$d.tif" > /dev/null
      "$bin" eval --pred "$d.tif" --gt "$mb/$1/groundtruth.png" --gt-scale $5 --zero-invalid --gsd 1 --threshold 1000 \
          --mask-min 255 --mask nonocc="$mb/$1/nonocc.png" --json "$d.eval.json" > /dev/null
      mrows+=("$(/usr/bin/python3 -c "
import json,sys
j=json.load(open(sys.argv[1])); m=j['metrics']  # the nonocc mask's
print(f'| {sys.argv[2]} | {sys.argv[3]} | {100-m[\"d_1\"]:.2f} | {100-m[\"d_2\"]:.2f} |')" "$d.eval.json" "$1" "$sim")")
      echo "${mrows[-1]}" >&2
    done
  done
fi
{
  echo "| scene | run | MAE m | NMAD m | D_1xGSD % | D_1.5xGSD % | D_3xGSD % | completeness % | s |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|"
  printf '%s\n' "${rows[@]}"
  if [ ${#mrows[@]} -gt 0 ]; then
    echo
    echo "| Middlebury | similarity | bad > 1 px % (nonocc) | bad > 2 px % |"
    echo "|---|---|---:|---:|"
    printf '%s\n' "${mrows[@]}"
  fi
} > "$out/table.md"
cat "$out/table.md"
