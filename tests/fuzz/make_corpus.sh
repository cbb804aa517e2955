#!/usr/bin/env bash
# Regenerates the seed corpora of tests/fuzz/corpus/ (committed; run again after a format
# change). assembly: a selection of configs/, minified. qp_dump: `vfkit step --dump-qp` of
# three assemblies (hard and soft port-and-path with 8 hyperplanes, the planar arm), minified,
# plus hand-written edge cases. qp_solver: random bytes with a fixed seed (any bytes decode).
# nonlinear: random bytes and hand-built problems, one per structure (byte layout: decode() in
# fuzz_nonlinear.cpp).
# Needs build/bin/vfkit (tools/build.sh) and /usr/bin/python3.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
corpus="$root/tests/fuzz/corpus"
vfkit="$root/build/bin/vfkit"
py=/usr/bin/python3
mkdir -p "$corpus"/{assembly,qp_dump,qp_solver,nonlinear}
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

"$py" - "$corpus/nonlinear" <<'PY'
import random, sys
out = sys.argv[1]
r = random.Random(11)
for i in range(8):
    n = r.choice([32, 64, 96, 128])
    open(f"{out}/seed{i:02d}", "wb").write(bytes(r.randrange(256) for _ in range(n)))

# The bytes decode() reads, in its order. su(v, R): a byte of signed_unit(R), exact for
# multiples of R/128.
def su(v, R):
    b = round(v * 128 / R + 128)
    assert 0 <= b < 256 and (b - 128) * R / 128 == v, (v, R)
    return b
SCALE = {1e-4: 0, 1e-3: 1, 1e-2: 2, 0.1: 3, 1.0: 4, 10.0: 5, 100.0: 6}
def problem(name, n_dq, scale, planted, M, d, g, box, rows=(), nl=(), variant=0):
    """box: (lb, width, planted fraction byte); rows: (a, kind, margin, other, bound, slack);
    nl: (kind, C rows, margin, e, b, slack); slack: None or (exponent, mantissa, up) bytes:
    H_ss = (1 + mantissa % 4 / 4) 2^(exponent % 48 - 40), s_up = (1 + up) / 64."""
    b = [n_dq - 1, len(rows), len(nl) - 1, SCALE[scale], 1 if planted else 0]
    b += [su(v, 2.0) for row in M for v in row] + [d] + [su(v, 8.0) for v in g]
    for lb, width, frac in box:
        b += [su(lb, 4.0), width, frac]
    for a, kind, margin, other, bound, slack in rows:
        b += [su(v, 2.0) for v in a] + [kind, margin, other]
        if not planted:
            b.append(su(bound, 4.0))
        if kind == 0:
            b.append(0 if slack else 1)
            if slack:
                b += list(slack)
    for kind, C, margin, e, rhs, slack in nl:
        b += [kind] + [su(v, 2.0) for row in C for v in row] + [margin]
        if kind < 3:
            b += [su(v, 4.0) for v in e]
        elif not planted:
            b.append(su(rhs, 4.0))
        b.append(0 if slack else 1)
        if slack:
            b += list(slack)
    b.append(variant)
    open(f"{out}/{name}", "wb").write(bytes(b))

I2 = [[1.0, 0.0], [0.0, 1.0]]
# A point constraint (stay_on_point): a ball around e, planted, at the controller's 1e-3.
problem("ball_planted_scale1e-3", 2, 1e-3, True, I2, 0, [-4.0, 2.0],
        [(-1.0, 64, 128), (-1.0, 64, 128)], nl=[(1, I2, 16, [0.5, -0.25], 0, None)])
# A line (move_along_line): a cylinder, C of two rows over 3 dq, relaxed by a slack.
problem("soft_cylinder_free", 3, 1e-2, False, [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        16, [1.0, -3.0, 0.5], [(-2.0, 128, 0)] * 3,
        nl=[(1, [[1.0, 0.0, 0.25], [0.0, 1.0, -0.5]], 32, [1.0, 1.5], 0, (30, 0, 64))])
# A plane as a nonlinear (affine) constraint with a linear equality row, planted.
problem("plane_and_equality_planted", 2, 1.0, True, I2, 64, [3.0, 3.0],
        [(-2.0, 128, 100), (-2.0, 128, 160)],
        rows=[([1.0, -1.0], 3, 8, 8, 0, None)], nl=[(3, [[1.0, 1.0]], 8, [], 0, None)])
# A ball that misses the box: infeasible.
problem("ball_outside_box_infeasible", 2, 0.1, False, I2, 0, [0.0, 0.0],
        [(-1.0, 64, 0), (-1.0, 64, 0)], nl=[(1, I2, 16, [3.5, 0.0], 0, None)])
# The soft port of the configs: a nearly free slack (H_ss = 2^-40) in m^2 at dq ~ 1e-3.
problem("soft_ball_nearly_free_slack", 2, 1e-3, False, I2, 0, [-7.0, -7.0],
        [(-4.0, 255, 0), (-4.0, 255, 0)], nl=[(1, I2, 8, [0.0, 0.0], 0, (0, 0, 32))])
# A soft linear row and two balls at scale 1e2.
problem("soft_row_two_balls_scale1e2", 2, 100.0, False, I2, 32, [-2.0, 1.0],
        [(-2.0, 128, 0), (-2.0, 128, 0)], rows=[([1.0, 1.0], 0, 8, 8, -0.5, (44, 0, 16))],
        nl=[(1, I2, 64, [0.5, 0.0], 0, None), (1, I2, 64, [-0.5, 0.0], 0, None)])
# The largest shape: 4 dq, 3 rows, 3 curved constraints (one relaxed), planted, 1 ms cap.
M4 = [[1.0, 0.25, 0.0, 0.0], [0.0, 1.0, -0.5, 0.0], [0.0, 0.0, 1.0, 0.5], [0.25, 0.0, 0.0, 1.0]]
problem("largest_planted", 4, 1e-3, True, M4, 8, [1.0, -2.0, 3.0, -4.0], [(-1.0, 64, 96)] * 4,
        rows=[([1.0, 0.0, 1.0, 0.0], 0, 4, 4, 0, (47, 1, 8)), ([0.0, 1.0, 0.0, -1.0], 2, 4, 4, 0, None),
              ([1.0, 1.0, 1.0, 1.0], 1, 4, 4, 0, None)],
        nl=[(2, [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]], 4, [0.25, 0.0, -0.25], 0, (20, 0, 64)),
            (0, [[0.0, 0.0, 1.0, 1.0]], 8, [0.5], 0, None), (3, [[0.5, 0.5, -0.5, 0.0]], 8, [], 0, None)])
PY
