#!/usr/bin/env bash
# Regenerates the seed corpora of tests/fuzz/corpus/ (committed; run again after a format
# change). assembly: a selection of configs/, minified. qp_dump: `vfkit step --dump-qp` of
# three assemblies (hard and soft port-and-path with 8 hyperplanes, the planar arm), minified,
# plus hand-written edge cases. qp_solver: random bytes with a fixed seed (any bytes decode).
# Needs build/bin/vfkit (tools/build.sh) and /usr/bin/python3.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
corpus="$root/tests/fuzz/corpus"
vfkit="$root/build/bin/vfkit"
py=/usr/bin/python3
mkdir -p "$corpus"/{assembly,qp_dump,qp_solver}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

minify() { "$py" -c 'import json,sys; json.dump(json.load(open(sys.argv[1])), open(sys.argv[2], "w"), separators=(",", ":"))' "$1" "$2"; }

for f in port_and_path port_and_path_hard_nonlinear port_and_path_normal_force_soft_linear \
         planar_6link_point_linear planar_6link_point_nonlinear; do
  minify "$root/configs/$f.json" "$corpus/assembly/$f.json"
done
for f in "$root"/configs/examples/*.json; do
  minify "$f" "$corpus/assembly/example_$(basename "$f")"
done

# Fewer hyperplanes keep the dumps small (a 39-variable soft dump is 30 kB).
hyperplanes() {  # in out N
  "$py" - "$1" "$2" "$3" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
for f in a["fixtures"]:
    if "constraint" in f and "hyperplanes" in f["constraint"]:
        f["constraint"]["hyperplanes"] = int(sys.argv[3])
json.dump(a, open(sys.argv[2], "w"))
PY
}
hyperplanes "$root/configs/port_and_path_hard_linear.json" "$tmp/hard.json" 8
hyperplanes "$root/configs/port_and_path.json" "$tmp/soft.json" 4
cp "$root/configs/planar_6link_point_linear.json" "$tmp/planar.json"
for f in hard soft planar; do
  "$vfkit" step "$tmp/$f.json" --input 0,1,0,0,0,0 --dump-qp "$tmp/$f.dump.json" >/dev/null
  minify "$tmp/$f.dump.json" "$corpus/qp_dump/$f.json"
done
cat >"$corpus/qp_dump/tiny.json" <<'JSON'
{"n":2,"m":1,"H":[[2,0],[0,2]],"g":[-2,-5],"A":[[1,1]],"lbA":[null],"ubA":[1],"lb":[0,null],"ub":[1e20,3]}
JSON
cat >"$corpus/qp_dump/slack.json" <<'JSON'
{"n":3,"m":2,"n_dq":2,"H":[[1,0,0],[0,1,0],[0,0,4]],"g":[-1,0,0],"A":[[1,0,-1],[0,1,0]],"lbA":[null,-1],"ubA":[0.5,1],"lb":[-1,-1,0],"ub":[1,1,0.25],"slacks":[[0,false]]}
JSON
cat >"$corpus/qp_dump/empty.json" <<'JSON'
{"n":0,"m":0,"H":[],"g":[],"A":[],"lbA":[],"ubA":[],"lb":[],"ub":[]}
JSON

"$py" - "$corpus/qp_solver" <<'PY'
import random, sys
r = random.Random(7)
for i in range(12):
    n = r.choice([24, 48, 80, 120])
    open(f"{sys.argv[1]}/seed{i:02d}", "wb").write(bytes(r.randrange(256) for _ in range(n)))
PY
