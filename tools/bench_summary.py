#!/usr/bin/env python3
"""The targets table of docs/performance.md from backdrive-bench's JSON.

  backdrive-bench --benchmark_format=json > bench.json
  tools/memory_soak.sh > memory.json            # optional: the resident-memory row
  tools/bench_summary.py bench.json [--memory memory.json] [--kdl] [--strict] [--json]

Prints each target with the measured value and measured/target (or
target/measured for "at least" targets), so a ratio above 1 is a miss.
Runs with --benchmark_repetitions use the median aggregate. --strict exits 1
when a target is missed (for a machine that is supposed to meet them);
a benchmark that is missing or reported an error is a failure (exit 1) always.
"""
import argparse
import json
import sys

UNIT = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def load(path):
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"bench_summary.py: cannot read {path}: {e}")
    if "benchmarks" not in doc:
        sys.exit(f"bench_summary.py: {path} is not Google Benchmark JSON (no 'benchmarks')")
    runs, errors = {}, {}
    for b in doc["benchmarks"]:
        name = b.get("run_name", b["name"])
        if b.get("error_occurred"):
            errors[name] = b.get("error_message", "error")
            continue
        kind = b.get("run_type", "iteration")
        if kind == "aggregate" and b.get("aggregate_name") != "median":
            continue
        if kind == "iteration" and name in runs and runs[name].get("run_type") == "aggregate":
            continue
        if kind == "aggregate" or name not in runs:
            runs[name] = b
    return doc.get("context", {}), runs, errors


def time_ns(b):
    return b["real_time"] * UNIT[b.get("time_unit", "ns")]


def find(runs, prefix):
    return {k: v for k, v in runs.items() if k.startswith(prefix)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bench_json")
    ap.add_argument("--memory", help="JSON line of tools/memory_soak.sh")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON instead of a table")
    ap.add_argument("--kdl", action="store_true", help="also print the side-by-side table with orocos-kdl")
    a = ap.parse_args()
    ctx, runs, errors = load(a.bench_json)
    rows, problems = [], []
    # every benchmark that reported an error is a problem, needed by a row or not
    reported = set()
    for name, msg in sorted(errors.items()):
        problems.append(f"{name}: {msg}")
        reported.add(name)

    def need(name):
        if name in errors:
            return None
        b = runs.get(name)
        if b is None:
            problems.append(f"{name}: not in the JSON")
        return b

    def row(what, bench, target, measured, unit, at_most=True):
        if measured is None:
            rows.append({"what": what, "benchmark": bench, "target": target, "unit": unit, "measured": None,
                         "ratio": None, "met": None})
            return
        ratio = measured / target if at_most else target / measured
        rows.append({"what": what, "benchmark": bench, "target": target, "unit": unit,
                     "measured": measured, "ratio": ratio, "met": ratio <= 1.0, "at_most": at_most})

    # all model functions of a 2-DOF robot: the slowest 2-DOF robot (MIT-MANUS)
    worst = None
    for robot in ("manus", "motus"):
        b = need(f"model/{robot}/all")
        if b and (worst is None or time_ns(b) > worst[1]):
            worst = (f"model/{robot}/all", time_ns(b))
    row("all model functions of a 2-DOF robot", worst[0] if worst else "model/*/all", 100, worst and worst[1], "ns")

    laws = {}
    for robot in ("manus", "motus"):
        for k, b in find(runs, f"law/{robot}/").items():
            if not k.endswith("+passivity"):
                laws[k] = time_ns(b)
    if laws:
        k = max(laws, key=laws.get)
        row("one law's update, 2-DOF (slowest law)", k, 200, laws[k], "ns")
    else:
        problems.append("law/manus/*: not in the JSON")

    b = need("tick/manus_vertical/full")
    row("full tick, MIT-MANUS + vertical", "tick/manus_vertical/full", 1000, b and time_ns(b), "ns")

    ratios = {}
    for robot in ("manus", "vertical", "motus", "manus_vertical"):
        m, k = need(f"model/{robot}/all"), need(f"kdl/{robot}/all")
        if m and k:
            ratios[robot] = time_ns(k) / time_ns(m)
    if ratios:
        r = min(ratios, key=ratios.get)
        row("backdrive's models against KDL's general solvers (smallest speed-up)", f"kdl/{r}/all ÷ model/{r}/all",
            10, ratios[r], "×", at_most=False)

    b = need("plant/manus/step_1ms")
    row("simulated plant, 1 ms step with patient", "plant/manus/step_1ms", 2000, b and time_ns(b), "ns")

    fast = find(runs, "run_fast/manus/60s_with_log")
    if fast:
        b = next(iter(fast.values()))
        row("60 s backdrive-run --fast with a log", next(iter(fast)), 500, b.get("speedup"), "× real time",
            at_most=False)
    else:
        need("run_fast/manus/60s_with_log")

    b = need("lcm/state/decode_from_log/real_time") or runs.get("lcm/state/decode_from_log")
    row("log decode", "lcm/state/decode_from_log", 1e6, b and b.get("messages_per_s"), "messages/s", at_most=False)

    sysid = find(runs, "sysid/log")
    if sysid:
        k = next(iter(sysid))
        row("backdrive-sysid, 60 s log", k, 2e9, time_ns(sysid[k]), "ns")
    else:
        rows.append({"what": "backdrive-sysid, 60 s log", "benchmark": "(needs the log sysid of issue 10)",
                     "target": 2e9, "unit": "ns", "measured": None, "ratio": None, "met": None})

    if a.memory:
        try:
            mem = json.loads(open(a.memory).read().strip().splitlines()[-1])
        except (OSError, ValueError, IndexError) as e:
            sys.exit(f"bench_summary.py: cannot read {a.memory}: {e}")
        row("backdrive-run resident memory, 1 h --fast (max)", "tools/memory_soak.sh", 20, mem["rss_mb_max"], "MB")
        row("  growth from minute 1 to the end", "tools/memory_soak.sh", 1.0, max(mem["growth_mb_from_1_min"], 0.0),
            "MB")

    if a.json:
        print(json.dumps({"context": {k: ctx.get(k) for k in ("date", "host_name", "num_cpus", "mhz_per_cpu")},
                          "rows": rows, "problems": problems}, indent=1))
    else:
        print(f"backdrive-bench on {ctx.get('host_name', '?')} ({ctx.get('num_cpus', '?')} CPUs), {ctx.get('date', '')}")
        print("| what | benchmark | target | measured | ratio | met |")
        print("| --- | --- | --- | --- | --- | --- |")
        for r in rows:
            sign = "≤" if r.get("at_most", True) else "≥"
            meas = "—" if r["measured"] is None else f"{r['measured']:.4g} {r['unit']}"
            ratio = "—" if r["ratio"] is None else f"{r['ratio']:.2f}"
            met = "n/a" if r["met"] is None else ("yes" if r["met"] else "**no**")
            print(f"| {r['what']} | {r['benchmark']} | {sign} {r['target']:.4g} {r['unit']} | {meas} | {ratio} | {met} |")
        if a.kdl:
            print()
            print("| robot | function | backdrive | orocos-kdl | KDL / backdrive |")
            print("| --- | --- | --- | --- | --- |")
            for robot in ("manus", "vertical", "motus", "manus_vertical"):
                for fn in ("forward_kinematics", "jacobian", "mass_matrix", "coriolis", "gravity", "all"):
                    m, k = runs.get(f"model/{robot}/{fn}"), runs.get(f"kdl/{robot}/{fn}")
                    if m and k:
                        print(f"| {robot} | {fn} | {time_ns(m):.3g} ns | {time_ns(k):.4g} ns | {time_ns(k) / time_ns(m):.0f} |")
        for p in problems:
            print(f"problem: {p}", file=sys.stderr)
    if problems:
        return 1
    if a.strict and any(r["met"] is False for r in rows):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
