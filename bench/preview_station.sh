#!/usr/bin/env bash
# The preview's benchmark (docs/benchmarks.md, "Preview"): `probeplace preview` on the station's
# default views (one per room, 480x270, 4 spp, roughness 0.2 and 0.5) from a placement with its
# bake. Prints the conditions and the wall, user and system seconds of each of `reps` runs.
# Usage: bench/preview_station.sh [BUILD_DIR] [reps]   (places the station first when
# /tmp/pp_bench_preview/probes.json is missing)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
reps=${2:-2}
out=/tmp/pp_bench_preview
if [ ! -f "$out/probes.json" ]; then
  "$build/probeplace" place "$root/scenes/station.json" --no-cache -o "$out" >/dev/null
fi
echo "probeplace preview scenes/station.json, default views, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg); $(date -u +%FT%TZ)"
echo "| run | wall s | user s | sys s | views | maps s | views s |"
echo "|---|---|---|---|---|---|---|"
for r in $(seq 1 "$reps"); do
  t=$( { /usr/bin/time -f "%e %U %S" "$build/probeplace" preview "$root/scenes/station.json" \
        --probes "$out/probes.json" --json > "$out/bench.json"; } 2>&1 | tail -1)
  read -r wall user sys <<<"$t"
  views=$(python3 -c "import json;d=json.load(open('$out/bench.json'));print(len(d['views']),round(d['seconds']['maps'],2),round(d['seconds']['views'],2))")
  read -r nv ms vs <<<"$views"
  echo "| $r | $wall | $user | $sys | $nv | $ms | $vs |"
done
