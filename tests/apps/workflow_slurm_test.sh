#!/usr/bin/env bash
# The workflow of a synthetic tiled block, run by Snakemake locally and on a one-node Slurm
# cluster started here (scripts/slurm-local): the same outputs, byte for byte. Skips (exit 77)
# without slurm-wlm, munge, snakemake or root, saying why.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
dimkit=${DIMKIT:?set DIMKIT to the dimkit binary}
for tool in snakemake slurmctld slurmd munged sbatch; do
  command -v $tool >/dev/null || { echo "SKIP: $tool not installed (scripts/setup --with-slurm)"; exit 77; }
done
[[ $(id -u) -eq 0 ]] || { echo "SKIP: a local Slurm cluster needs root"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 - "$root/data-samples/tiny.json" "$work/tiled.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1])); c["lidar"]["tile_m"] = 25
json.dump(c, open(sys.argv[2], "w"))
PY
"$dimkit" -q synth --config "$work/tiled.json" --out "$work/s" >/dev/null
for run in local slurm; do
  "$dimkit" workflow "$work/s/scene.json" --out "$work/$run" --tile 96,72 --num-views 2 \
      --match-args "--depth-range 80,140" --dimkit "$dimkit" >/dev/null
done
snakemake -s "$work/local/Snakefile" --cores 2 -q >/dev/null 2>&1
mkdir -p "$work/slurm/logs/slurm"
( cd "$work/slurm" && DIMKIT_SLURM_DIR="$work/cluster" "$root/scripts/slurm-local" run \
    snakemake -s Snakefile --jobs 4 --latency-wait 10 --max-status-checks-per-second 5 \
    --cluster "sbatch --parsable --cpus-per-task={threads} --mem={resources.mem_mb} --time={resources.runtime} --output=logs/slurm/%j.out" \
    --cluster-cancel scancel -q > "$work/slurm.log" 2>&1 ) || { tail -30 "$work/slurm.log"; exit 1; }
jobs=$(ls "$work/slurm/logs/slurm" | wc -l)
[[ $jobs -gt 0 ]] || { echo "FAIL: no job went through Slurm"; exit 1; }
differ=0
for f in $(cd "$work/local" && find gt match eval -type f \( -name '*.tif' -o -name '*.json' \) | sort); do
  case $f in *visibility.json|*gt.json|match/*.json|eval/*.json) continue ;; esac  # timings inside
  cmp -s "$work/local/$f" "$work/slurm/$f" || { echo "differs: $f"; differ=$((differ + 1)); }
done
for f in $(cd "$work/local" && ls eval/*.json); do
  /usr/bin/python3 -c "import json,sys; a,b=(json.load(open(p))['metrics'] for p in sys.argv[1:]); sys.exit(a!=b)" \
      "$work/local/$f" "$work/slurm/$f" || { echo "metrics differ: $f"; differ=$((differ + 1)); }
done
[[ $differ -eq 0 ]] || { echo "FAIL: $differ outputs differ between the local and the Slurm run"; exit 1; }
echo "PASS: $jobs Slurm jobs; every raster and metric equal to the local run"
