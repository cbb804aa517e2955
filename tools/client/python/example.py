"""Drive a fixture from Python through `vfkit serve` (docs/serve.md):

    build/bin/vfkit serve configs/port_and_path.json &
    python3 tools/client/python/example.py configs/port_and_path.json 127.0.0.1:47000

A kinematic robot starting at the fixture file's q0: each cycle it pushes with 1 N along +y of
the input frame, moves to the commanded q_next, and prints how far each fixture lets it go.
"""

import json
import sys

from vfkit_client import Client

q = json.load(open(sys.argv[1]))["robot"]["q0"]
host, port = (sys.argv[2] if len(sys.argv) > 2 else "127.0.0.1:47000").rsplit(":", 1)
client = Client((host, int(port)))
for k in range(2000):
    command = client.cycle(q, wrench=(0, 1.0, 0, 0, 0, 0))
    if command is None or command.link != "ok":
        continue  # hold: the robot stays where it is
    q = command.q_next
    if k % 500 == 0:
        errors = ", ".join(f"{f.true_error:.2e}" for f in command.fixtures)
        print(f"cycle {k}: {command.cycle_status}, true errors {errors}")
print("q =", ", ".join(f"{v:.6f}" for v in q))
