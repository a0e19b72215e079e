#!/usr/bin/env bash
# Creates .venv with the pinned packages of requirements.txt and this checkout's package
# python/pneumatic_fmu installed editable (pip install -e .: .venv/bin/pneumatic-fmu, and
# `import pneumatic_fmu` in the tests, benchmarks and Dask workers, run the sources in
# place), when .venv is missing or requirements.txt or pyproject.toml changed since it was
# made. Run by scripts/pneumatic-fmu (and so scripts/run ...), scripts/test and build-fmus.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
stamp="$venv/.requirements.sha256"
want="$(cat "$root/requirements.txt" "$root/pyproject.toml" | sha256sum | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$root/requirements.txt"
  # the package's dependencies are pinned above; the build backend (hatchling) comes from PyPI
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps -e "$root"
  echo "$want" > "$stamp"
fi
