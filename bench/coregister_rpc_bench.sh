#!/usr/bin/env bash
# coregister --tie-points on three 1000 x 1000 RPC images (a synthetic satellite triplet with
# 1 px pointing biases; the real Pleiades crops in ../shared are pairs): seconds (median of RUNS)
# and peak memory, and the same for the real Gizeh pair (2 x 0.64 Mpx) when ../shared is there.
#   bench/coregister_rpc_bench.sh [DIMKIT] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
dimkit=${1:-build/apps/dimkit}
runs=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/triplet.json" <<'JSON'
{ "name": "triplet", "crs": "EPSG:32631", "origin_x": 360000, "origin_y": 4830000,
  "city": { "width_m": 330, "depth_m": 330, "buildings": 40, "trees": 30, "cars": 20 },
  "cameras": { "model": "rpc", "views": 3, "strips": 1, "gsd_m": 0.3, "width": 1000, "height": 1000,
               "flying_height_m": 600000, "base_to_height": 0.15 },
  "render": { "supersampling": 1, "bits": 12, "dark_dn": 250, "bright_dn": 1800 },
  "lidar": { "density": 2 },
  "misregistration": { "rotation_deg": 0, "position_m": 0, "rpc_bias_px": 1 } }
JSON
"$dimkit" --quiet synth --out "$work/scene" --config "$work/triplet.json" > /dev/null
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_runs() {  # label, then the command
  local label=$1; shift
  local times=() mem=0
  for ((i = 0; i < runs; i++)); do
    /usr/bin/time -f "%e %M" -o "$work/t" "$@" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
    read -r t m < "$work/t"
    times+=("$t"); (( m > mem )) && mem=$m
  done
  printf '%s: median %s s over %d runs, peak RSS %d MB\n' "$label" "$(printf '%s\n' "${times[@]}" | median)" "$runs" $((mem / 1024))
  grep -E "pair|correction" "$work/log" | head -6
}
time_runs "synthetic triplet 3 x 1 Mpx (12-bit)" "$dimkit" coregister "$work/scene/scene.json" --tie-points \
  --out "$work/c/scene.json"
crops=../shared/data/real/pleiades/crops_with_rpc
if [[ -d "$crops" ]]; then
  c=$(cd "$crops" && pwd)
  mkdir -p "$work/gizeh/cams"
  printf '{"model": "rpc", "width": 800, "height": 801, "rpc": "%s"}\n' "$c/gizeh_img1_rpc.tif" > "$work/gizeh/cams/g1.json"
  printf '{"model": "rpc", "width": 795, "height": 801, "rpc": "%s"}\n' "$c/gizeh_img2_rpc.tif" > "$work/gizeh/cams/g2.json"
  printf '{"name": "gizeh", "crs": "EPSG:32636", "images": [{"id": "g1", "image": "%s", "camera": "cams/g1.json"}, {"id": "g2", "image": "%s", "camera": "cams/g2.json"}]}\n' \
    "$c/gizeh_img1_rpc.tif" "$c/gizeh_img2_rpc.tif" > "$work/gizeh/scene.json"
  time_runs "real Gizeh pair 2 x 0.64 Mpx" "$dimkit" coregister "$work/gizeh/scene.json" --tie-points --out "$work/gizeh/c/scene.json"
  time_runs "real Gizeh match, defaults (0.64 Mpx reference)" "$dimkit" match "$work/gizeh/c/scene.json" --ref g1 --out "$work/gizeh/g1.tif"
fi
