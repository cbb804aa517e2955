#!/usr/bin/env python3
"""The fingerprint of vfkit's plugin-facing headers, and the check that it is recorded.

A plugin compiled against one set of public headers is loaded only by a core whose
vfkit::kAbiVersion (vfkit/sdk/plugin.h) is the same, so that number must change whenever those
headers change in a way that affects layout, vtables or inline code across the boundary
(docs/extending.md, "ABI version"). Whether a change does is a judgement; this script makes
sure it is made. It hashes, file by file, every header of the plugin SDK (core/include/vfkit/sdk/,
the headers a plugin compiles against), with comments and whitespace removed, and compares
them with core/abi.lock, which records the ABI version they were judged under. It also fails
if an SDK header includes a vfkit header outside the SDK: the boundary must stay closed.

  tools/abi_fingerprint.py --check core/abi.lock   # ctest abi_check: exit 1 if not current
  tools/abi_fingerprint.py --write core/abi.lock   # after deciding: bump kAbiVersion or not
"""
import hashlib
import re
import sys
from pathlib import Path

def strip_comments(text):
    """The C++ source without comments, string and character literals kept, whitespace runs
    collapsed to one space."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
            out.append(" ")
        elif c in "\"'":
            m = re.match(r'R"([^(]*)\(', text[i:]) if c == '"' and i > 0 and text[i - 1] == "R" else None
            if m:
                end = text.find(")" + m.group(1) + '"', i)
                j = n if end < 0 else end + len(m.group(1)) + 2
            else:
                j = i + 1
                while j < n and text[j] != c:
                    j += 2 if text[j] == "\\" else 1
                j += 1
            out.append(text[i:j])
            i = j
        else:
            out.append(c)
            i += 1
    return re.sub(r"\s+", " ", "".join(out)).strip()


def sdk_headers(sdk_dir):
    """Every header below the SDK folder, as paths relative to it, sorted."""
    return sorted(str(p.relative_to(sdk_dir)) for p in sdk_dir.rglob("*.h"))


def outside_includes(sdk_dir):
    """(header, included) pairs where an SDK header includes a vfkit header outside the SDK."""
    found = []
    for name in sdk_headers(sdk_dir):
        for inc in re.findall(r'#include\s*[<"](vfkit/[a-z_/]+\.h)[>"]', (sdk_dir / name).read_text()):
            if not inc.startswith("vfkit/sdk/"):
                found.append((name, inc))
    return found


def abi_version(include_dir):
    m = re.search(r"kAbiVersion\s*=\s*(\d+)\s*;", (include_dir / "plugin.h").read_text())
    return int(m.group(1))


def current(include_dir):
    lines = [f"abi_version {abi_version(include_dir)}"]
    for name in sdk_headers(include_dir):
        digest = hashlib.sha256(strip_comments((include_dir / name).read_text()).encode()).hexdigest()
        lines.append(f"{digest[:16]} {name}")
    return lines


def main(argv):
    if len(argv) != 3 or argv[1] not in ("--check", "--write"):
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        print("usage: abi_fingerprint.py --check|--write core/abi.lock", file=sys.stderr)
        return 2
    lock = Path(argv[2])
    include_dir = lock.resolve().parent / "include" / "vfkit" / "sdk"
    leaks = outside_includes(include_dir)
    if leaks:
        for name, inc in leaks:
            print(f"vfkit/sdk/{name} includes {inc}, which is not part of the plugin SDK",
                  file=sys.stderr)
        return 1
    now = current(include_dir)
    header = ["# The plugin-facing headers as judged for the ABI version below (tools/abi_fingerprint.py).",
              "# A change to one of them fails ctest abi_check until this file is rewritten: bump",
              "# vfkit::kAbiVersion first if the change affects layout, vtables or inline code across",
              "# the boundary (docs/extending.md, \"ABI version\"), then --write."]
    if argv[1] == "--write":
        lock.write_text("\n".join(header + now) + "\n")
        print(f"{lock}: {now[0]}, {len(now) - 1} headers")
        return 0
    recorded = [l for l in lock.read_text().splitlines() if l and not l.startswith("#")]
    if recorded == now:
        print(f"{lock}: current ({now[0]}, {len(now) - 1} headers)")
        return 0
    rec = dict(reversed(l.split(" ", 1)) for l in recorded[1:])
    cur = dict(reversed(l.split(" ", 1)) for l in now[1:])
    changed = sorted(n for n in set(rec) | set(cur) if rec.get(n) != cur.get(n))
    print(f"{lock} is not current: recorded {recorded[0] if recorded else 'nothing'}, now {now[0]}",
          file=sys.stderr)
    if changed:
        print("changed since it was recorded: " + ", ".join(changed), file=sys.stderr)
        print("If the change affects layout, vtables or inline code across the plugin boundary, bump "
              "vfkit::kAbiVersion in core/include/vfkit/sdk/plugin.h (docs/extending.md, \"ABI version\"); "
              f"then record the decision: tools/abi_fingerprint.py --write {argv[2]}", file=sys.stderr)
    else:
        print(f"kAbiVersion changed: record it with tools/abi_fingerprint.py --write {argv[2]}",
              file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
