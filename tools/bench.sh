#!/usr/bin/env bash
# Builds the benchmark programs and runs every benchmark of docs/benchmarks.md, writing the raw
# outputs and the tables to OUT (default build/bench-results/):
#   <name>.txt / <name>.json   each Google Benchmark program (5 repetitions, aggregates only)
#   table3.txt / table3.json   vfkit bench on the port-and-path fixture (Table III for vfkit)
#   table3.png                 its plot (needs matplotlib)
#   tables.md                  every table in Markdown, with the date, host and load
# Usage: tools/bench.sh [OUT] ; environment: CYCLES (vfkit bench, default 1000),
# REPETITIONS (default 5). Ipopt takes milliseconds per cycle: the whole run takes minutes.
# Numbers on a shared machine are noisy: read the medians, compare CPU time, and keep the load
# (recorded in tables.md) beside them.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/build/bench-results}
cycles=${CYCLES:-1000}
reps=${REPETITIONS:-5}
mkdir -p "$out"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DVFKIT_WERROR=ON \
  -DVFKIT_BUILD_BENCHMARKS=ON >/dev/null
cmake --build "$root/build" -j2 --target vfkit qp lsi sqp ipopt steady_hand urdf dh_chain \
  follow_curve follow_input port stay_on_point maintain_direction move_along_line \
  rotate_around_line stay_above_plane qp_bench nlp_bench robot_bench primitive_bench cycle_bench
bin=$root/build/bin
fixture=$root/configs/port_and_path_soft_linear.json

{
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "host: $(uname -n), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
  echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/env.txt"

for b in qp_bench nlp_bench robot_bench primitive_bench cycle_bench; do
  echo "== $b (load $(cut -d' ' -f1-3 /proc/loadavg))" >&2
  "$bin/$b" --benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true \
    --benchmark_out="$out/$b.json" --benchmark_out_format=json | tee "$out/$b.txt"
done

echo "== vfkit bench (load $(cut -d' ' -f1-3 /proc/loadavg))" >&2
"$bin/vfkit" bench "$fixture" --solvers qp,lsi,sqp,ipopt --hyperplanes 4,8,16,32 \
  --cycles "$cycles" --json "$out/table3.json" --plot "$out/table3.png" | tee "$out/table3.txt"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/env.txt"

# Debian's python3 (a pyenv or venv python3 earlier on PATH may lack what the scripts use).
python=/usr/bin/python3
[ -x "$python" ] || python=python3
"$python" - "$out" <<'PY' >"$out/tables.md"
import json, sys
out = sys.argv[1]
print("```")
print(open(f"{out}/env.txt").read().rstrip())
print("```\n")
for b in ["qp_bench", "nlp_bench", "robot_bench", "primitive_bench", "cycle_bench"]:
    data = json.load(open(f"{out}/{b}.json"))
    print(f"### {b}\n")
    keys = sorted({k for r in data["benchmarks"] for k in r
                   if k not in ("name", "run_name", "run_type", "repetitions", "repetition_index",
                                "threads", "iterations", "real_time", "cpu_time", "time_unit",
                                "aggregate_name", "aggregate_unit", "family_index",
                                "per_family_instance_index", "error_occurred", "error_message")})
    print("| benchmark | real (median) | cpu (median) | " + " | ".join(keys) + " |")
    print("|---" * (3 + len(keys)) + "|")
    for r in data["benchmarks"]:
        if r.get("aggregate_name") != "median":
            continue
        cells = [f"{r.get(k, ''):.3g}" if isinstance(r.get(k), float) else str(r.get(k, "")) for k in keys]
        print(f"| {r['run_name']} | {r['real_time']:.3g} {r['time_unit']} | "
              f"{r['cpu_time']:.3g} {r['time_unit']} | " + " | ".join(cells) + " |")
    print()
print("### vfkit bench (Table III)\n")
rows = json.load(open(f"{out}/table3.json"))["rows"]
cols = ["solver", "form", "hyperplanes", "cycles", "median_us", "p99_us", "max_us",
        "iterations_mean", "failures", "objective_gap", "max_violation"]
print("| " + " | ".join(cols) + " |")
print("|---" * len(cols) + "|")
for r in rows:
    print("| " + " | ".join(f"{r[c]:.3g}" if isinstance(r.get(c), float) else str(r.get(c, ""))
                          for c in cols) + " |")
PY
echo "tables: $out/tables.md" >&2
