#!/usr/bin/env bash
# Installs what is missing, builds, and runs the paper's experiment on the default fixture
# assembly (configs/port_and_path.json, or the file given): the closed loop with its scripted
# user (`vfkit run --plot`: the run's figures), the paper's Figure 8 for it
# (tools/plot_run.py) and the summary's key numbers. Re-running replaces the previous run.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/build.sh"
config=${1:-$root/configs/port_and_path.json}
out=${VFKIT_DEMO_OUT:-$root/build/demo}
vfkit="$root/build/bin/vfkit"
"$vfkit" validate "$config"
status=0
"$vfkit" run "$config" --out "$out" --force --plot || status=$?
# Debian's python3 has matplotlib (python3-matplotlib, tools/install_deps.sh).
python=/usr/bin/python3
"$python" "$root/tools/plot_run.py" trajectories "$out" -o "$out/fig8_trajectories.png"
"$python" - "$out/summary.json" "$config" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t = s["solve_time_us"]
print(f"\n{s['assembly']}: {s['scenario']['description']}")
print(f"  cycles {s['cycles']} ({s['simulated_time_s']:.3f} s at {s['period_s'] * 1e3:g} ms), "
      f"failures {s['failures']}, hard violations {s['hard_violations']}")
print(f"  solve time (us): median {t['median']:.1f}, p99 {t['p99']:.1f}, max {t['max']:.1f} "
      f"({s['solver']})")
for f in s["fixtures"]:
    r = f["regions"]
    print(f"  {f['name']:>6} ({f['primitive']}, {f['form']}{', soft' if f['soft'] else ''}): "
          f"max error {f['max_error'] * 1e3:.4f} mm; preferred {r['preferred'] * 1e3:g} mm, "
          f"limit {r['limit'] * 1e3:g} mm, enforced {r['enforced'] * 1e3:.4f} mm "
          f"+ tolerance {f['tolerance'] * 1e6:g} um")
d = sys.argv[1].rsplit('/', 1)[0]
print(f"  figures: {d}/fig8_trajectories.png (Figure 8), {d}/trajectories.png, errors.png, "
      "objective.png, solve_time.png")
print(f"  in 3D: build/bin/vfkit view {sys.argv[2]} {d}   (then open http://127.0.0.1:8765/)")
PY
exit $status
