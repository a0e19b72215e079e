#!/usr/bin/env bash
# Valgrind memcheck over a full fmpy co-simulation of EXP12 (scripts/memcheck_exp12.py:
# both FMUs coupled at 1 ms for 3 s, FMU state get/set/serialize/deserialize/free, reset,
# terminate, free). Fails on any invalid read/write/free, use of uninitialised values or
# definite leak whose stack involves our libraries (PneumaticActuator.so,
# DualModeController.so); errors only inside Python, numpy or libffi are counted and
# shown, not failed on.
#
#   scripts/memcheck.sh                 build the FMUs, run, check (about 1-2 min)
#   MEMCHECK_NO_BUILD=1 scripts/memcheck.sh   use dist/*.fmu as they are
#   MEMCHECK_SECONDS=1 scripts/memcheck.sh    shorter co-simulation
#
# Output: out/memcheck/valgrind.xml (full report) and a summary on stdout.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! command -v valgrind >/dev/null; then
  echo "memcheck: installing valgrind" >&2
  apt-get update -qq && apt-get install -y -qq valgrind >/dev/null
fi
bash scripts/ensure-venv.sh
if [ -z "${MEMCHECK_NO_BUILD:-}" ]; then
  bash scripts/build-fmus.sh
fi

out="$root/out/memcheck"
mkdir -p "$out"
xml="$out/valgrind.xml"
rm -f "$xml"

# PYTHONMALLOC=malloc: every Python allocation goes through malloc, so valgrind sees real
# block boundaries instead of pymalloc's arenas (which it would report as noise).
set +e
PYTHONMALLOC=malloc timeout 900 valgrind \
  --tool=memcheck \
  --leak-check=full \
  --show-leak-kinds=definite \
  --errors-for-leak-kinds=definite \
  --num-callers=40 \
  --xml=yes --xml-file="$xml" \
  -v --log-file="$out/valgrind.log" \
  "$root/.venv/bin/python" "$root/scripts/memcheck_exp12.py" --seconds "${MEMCHECK_SECONDS:-3.0}"
status=$?
set -e
if [ "$status" -ne 0 ]; then
  echo "memcheck: the co-simulation under valgrind exited with status $status" >&2
  exit 1
fi

"$root/.venv/bin/python" - "$xml" "$out/valgrind.log" <<'PYEOF'
"""Sort valgrind's errors into ours (a frame in one of our libraries) and the rest."""
import collections
import sys
import xml.etree.ElementTree as ET

OURS = ("PneumaticActuator.so", "DualModeController.so")
tree = ET.parse(sys.argv[1])
ours, others = [], collections.Counter()
for err in tree.getroot().iter("error"):
    kind = err.findtext("kind")
    frames = [
        (f.findtext("obj") or "", f.findtext("fn") or "?", f.findtext("file") or "", f.findtext("line") or "")
        for stack in err.iter("stack") for f in stack.iter("frame")
    ]
    if any(obj.endswith(OURS) for obj, *_ in frames):
        text = err.findtext("what") or (err.find("xwhat").findtext("text") if err.find("xwhat") is not None else kind)
        lines = [f"    {fn} ({obj.rsplit('/', 1)[-1]}{' ' + file + ':' + line if file else ''})" for obj, fn, file, line in frames[:12]]
        ours.append(f"{kind}: {text}\n" + "\n".join(lines))
    else:
        others[kind] += 1
log = open(sys.argv[2], errors="replace").read()
loaded = [name for name in OURS if f"{name}" in log]
print(f"memcheck: {len(ours)} error(s) involving our libraries; outside them: {dict(others) or 'none'}")
for e in ours:
    print(e)
if len(loaded) != len(OURS):
    print(f"memcheck: valgrind did not read the symbols of {set(OURS) - set(loaded)}: not loaded?")
    sys.exit(1)
sys.exit(1 if ours else 0)
PYEOF
