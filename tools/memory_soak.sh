#!/usr/bin/env bash
# Resident memory of a long --fast run (docs/performance.md, target: <= 20 MB
# and flat from the first simulated minute to the last).
#   tools/memory_soak.sh [SIMULATED_SECONDS=3600] [BACKDRIVE_RUN=build/bin/backdrive-run] [-- extra backdrive-run options]
# Samples VmRSS from /proc every 0.2 s of wall time and prints one JSON object:
# rss at the first simulated minute and at the end, the maximum, the growth.
set -euo pipefail
if [ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
duration=${1:-3600}
run=${2:-$here/build/bin/backdrive-run}
shift $(( $# > 2 ? 2 : $# )) || true
[ "${1:-}" = "--" ] && shift
[ -x "$run" ] || { echo "memory_soak.sh: no executable $run (build first: tools/quickstart.sh build)" >&2; exit 2; }
out=$(mktemp); samples=$(mktemp)
trap 'rm -f "$out" "$samples"' EXIT
"$run" --config "$here/robots/manus.yaml" --fast --duration "$duration" --lcm-url memq:// --json "$@" >"$out" &
pid=$!
start=$(date +%s.%N)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  [ -n "$rss" ] && echo "$(date +%s.%N) $rss" >>"$samples"
  sleep 0.2
done
wait "$pid"
end=$(date +%s.%N)
python3 - "$samples" "$start" "$end" "$duration" "$out" <<'PY'
import json, sys
samples_path, start, end, duration, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
rows = [tuple(map(float, l.split())) for l in open(samples_path) if l.strip()]
wall = end - start
# simulated time of a sample, from the run's (constant) speed
sim = [((t - start) / wall * duration, kb / 1024.0) for t, kb in rows]
after_first_minute = [mb for s, mb in sim if s >= 60.0] or [mb for _, mb in sim]
first = after_first_minute[0]
last = sim[-1][1]
run = json.loads(open(out).read().strip().splitlines()[-1])
print(json.dumps({"simulated_s": duration, "wall_s": round(wall, 2), "samples": len(sim),
                  "rss_mb_at_1_min": round(first, 2), "rss_mb_at_end": round(last, 2),
                  "rss_mb_max": round(max(mb for _, mb in sim), 2),
                  "growth_mb_from_1_min": round(last - first, 2),
                  "speedup": run.get("speedup")}))
PY
