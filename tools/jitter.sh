#!/usr/bin/env bash
# The loop's wake-up jitter against the kernel's own (docs/performance.md).
#   tools/jitter.sh [--duration S] [--cpu N] [--priority P] [--no-realtime] [--json] [--run PATH]
# Back to back on this machine, with the same priority, CPU and period (1 kHz):
#   1. cyclictest (Debian rt-tests): -m -t1 -i1000 -p P -a N -h, for S seconds;
#   2. backdrive-run --duration S --json (the simulated MIT-MANUS demo, telemetry
#      on memq://, so nothing leaves the machine), pinned to the same CPU, with
#      the stall threshold lifted so that a stall of the VM does not end it early,
#      holding the PM QoS request at 0 µs as cyclictest does.
# Prints both wake-up latency distributions (p50, p99, p99.9, max, µs) and
# backdrive/cyclictest for each. Goal: p50 and p99.9 within 1.2x, max within 1.5x.
# --no-realtime: both as ordinary (SCHED_OTHER) processes, not pinned, no memory
# locking, no PM QoS request (cyclictest --laptop).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
duration=60 cpu=1 prio=80 rt=1 json=0 run="$here/build/bin/backdrive-run"
usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration=$2; shift 2 ;;
    --cpu) cpu=$2; shift 2 ;;
    --priority) prio=$2; shift 2 ;;
    --no-realtime) rt=0; shift ;;
    --json) json=1; shift ;;
    --run) run=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "jitter.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
command -v cyclictest >/dev/null || { echo "jitter.sh: cyclictest not found (Debian rt-tests; tools/quickstart.sh deps)" >&2; exit 2; }
[ -x "$run" ] || { echo "jitter.sh: no executable $run (build first: tools/quickstart.sh build)" >&2; exit 2; }
ncpu=$(nproc)
[ "$cpu" -lt "$ncpu" ] || { echo "jitter.sh: --cpu $cpu, but this machine has $ncpu CPUs" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
loops=$((duration * 1000))

# 1. cyclictest: histogram in 1 µs bins up to 20 ms (-h), quiet.
if [ "$rt" = 1 ]; then
  cyclictest -m -t1 -i1000 -l "$loops" -q -p "$prio" -a "$cpu" -h 20000 >"$tmp/cyclictest.txt" 2>"$tmp/cyclictest.err" ||
    { cat "$tmp/cyclictest.err" >&2; echo "jitter.sh: cyclictest failed (SCHED_FIFO needs root or CAP_SYS_NICE; try --no-realtime)" >&2; exit 1; }
else
  # ordinary processes, neither pinned (pinning the whole of backdrive-run would
  # put its telemetry thread on the loop's CPU); --laptop: cyclictest does not
  # hold /dev/cpu_dma_latency either (backdrive-run holds it here only in real time)
  cyclictest --laptop -t1 -i1000 -l "$loops" -q -h 20000 >"$tmp/cyclictest.txt" 2>"$tmp/cyclictest.err" ||
    { rc=$?; cat "$tmp/cyclictest.err" >&2; echo "jitter.sh: cyclictest exited with status $rc" >&2; exit 1; }
fi

# 2. backdrive-run on the same CPU and priority.
cfg="$tmp/manus.yaml"
python3 - "$here/robots/manus.yaml" "$cfg" "$cpu" "$prio" "$rt" <<'PY'
import re, sys
src, dst, cpu, prio, rt = sys.argv[1:]
text = open(src).read()
# in real time the loop holds the PM QoS request as cyclictest does (0 µs)
line = (f"  realtime: {{enable: {'true' if rt == '1' else 'false'}, priority: {prio}, cpu: {cpu}, "
        f"lock_memory: {'true' if rt == '1' else 'false'}, cpu_dma_latency_us: {0 if rt == '1' else -1}}}")
text, n = re.subn(r"^  realtime: \{.*\}$", line, text, flags=re.M)
if n != 1:
    sys.exit("jitter.sh: robots/manus.yaml has no one-line loop.realtime entry to set")
# A stall of the machine (>= 10 slots) is a safe stop for a robot, and would end
# the measurement early: the jitter run lifts the stall threshold (and says so).
text, n = re.subn(r"^(    max_missed_ticks:) *[0-9]+", r"\1 100000", text, flags=re.M)
if n != 1:
    sys.exit("jitter.sh: robots/manus.yaml has no controller.safety.max_missed_ticks entry to lift")
open(dst, "w").write(text.replace("urdf: ", "urdf: " + src.rsplit("/", 1)[0] + "/", 1))
PY
extra=()
[ "$rt" = 1 ] || extra=(--no-realtime)
"$run" --config "$cfg" --duration "$duration" --lcm-url memq:// --json ${extra[@]+"${extra[@]}"} >"$tmp/run.txt" 2>"$tmp/run.err" ||
  { rc=$?; cat "$tmp/run.err" >&2; echo "jitter.sh: backdrive-run exited with status $rc" >&2; exit 1; }

python3 - "$tmp/cyclictest.txt" "$tmp/run.txt" "$json" "$rt" "$duration" "$cpu" "$prio" <<'PY'
import json, sys
hist_path, run_path, as_json, rt, duration, cpu, prio = sys.argv[1:]
counts, overflow, max_us = {}, 0, None
for line in open(hist_path):
    if line.startswith("# Max Latencies:"):
        max_us = float(line.split()[-1])
    elif line.startswith("# Histogram Overflows:"):
        overflow = int(line.split()[-1])
    elif line.strip() and not line.startswith("#"):
        us, n = line.split()[:2]
        if int(n):
            counts[int(us)] = int(n)
total = sum(counts.values()) + overflow
def q(p):
    target, acc = p * total, 0
    for us in sorted(counts):
        acc += counts[us]
        if acc >= target:
            return float(us)
    return float(max_us or 0)
cyc = {"p50": q(0.5), "p99": q(0.99), "p999": q(0.999), "max": float(max_us if max_us is not None else max(counts)),
       "count": total}
run = json.loads(open(run_path).read().strip().splitlines()[-1])
w = run["wakeup_latency_us"]
bd = {"p50": w["p50"], "p99": w["p99"], "p999": w["p999"], "max": w["max"], "count": w["count"]}
ratio = {k: (bd[k] / cyc[k] if cyc[k] > 0 else None) for k in ("p50", "p99", "p999", "max")}
goal = {"p50": 1.2, "p999": 1.2, "max": 1.5}
met = {k: ratio[k] is not None and ratio[k] <= v for k, v in goal.items()}
out = {"realtime": rt == "1", "duration_s": float(duration), "cpu": int(cpu), "priority": int(prio),
       "cyclictest_us": cyc, "backdrive_us": bd, "ratio": ratio, "goal": goal, "met": met,
       "backdrive_missed_ticks": run.get("missed_ticks"), "backdrive_exit": run.get("exit_reason"),
       "backdrive_sched_fifo": run.get("realtime", {}).get("sched_fifo"),
       "backdrive_cpu_dma_latency_us": run.get("realtime", {}).get("cpu_dma_latency_us")}
if as_json == "1":
    print(json.dumps(out))
else:
    mode = f"SCHED_FIFO {prio} on CPU {cpu}" if rt == "1" else "SCHED_OTHER, not pinned"
    print(f"wake-up latency, {duration} s at 1 kHz, {mode} (µs)")
    print(f"{'':14}{'p50':>9}{'p99':>9}{'p99.9':>9}{'max':>9}")
    for name, d in (("cyclictest", cyc), ("backdrive-run", bd)):
        print(f"{name:14}" + "".join(f"{d[k]:9.1f}" for k in ("p50", "p99", "p999", "max")))
    print(f"{'ratio':14}" + "".join(f"{ratio[k]:9.2f}" if ratio[k] is not None else f"{'-':>9}" for k in ("p50", "p99", "p999", "max")))
    print("goal: p50, p99.9 <= 1.2x; max <= 1.5x: " + ", ".join(f"{k} {'met' if v else 'MISSED'}" for k, v in met.items()))
    print(f"backdrive-run: {run.get('exit_reason')}, {run.get('missed_ticks')} missed ticks")
PY
