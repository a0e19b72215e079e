"""Hatchling build hook of the pneumatic-fmu wheel (configured in pyproject.toml).

Before hatchling assembles the wheel it

1. builds the release pair with ``scripts/build-fmus.sh --all-platforms`` into
   ``target/wheel/fmus`` (each .fmu holds linux64 for glibc 2.17 and win64) and adds the
   files of the hook's ``fmus`` list as ``pneumatic_fmu/fmus/``;
2. copies the Python packages of ``scripts/`` named in the hook's ``subpackages`` table into
   ``target/wheel/src`` as subpackages of ``pneumatic_fmu``. In the checkout they are
   top-level packages on ``scripts/`` that import each other absolutely (``from cosim import
   paths``); in site-packages top-level ``cosim`` and ``tuning`` would collide with the PyPI
   distributions of those names, so those imports are qualified in the copies
   (``from pneumatic_fmu.cosim import paths``), the one change made to them. An absolute
   ``import cosim`` statement cannot be qualified that way and stops the build.

The sources stay where they are, so the checkout's ``scripts/run`` and the wheel use the
same files.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

PACKAGE = "pneumatic_fmu"


class WheelBuildHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if version == "editable":
            raise RuntimeError("pneumatic-fmu has no editable install: in the checkout use "
                               "scripts/run and scripts/tune, which run the sources in place")
        root = Path(self.root)
        staging = root / "target" / "wheel"
        built = self._build_fmus(root, staging / "fmus")
        for name in self.config["fmus"]:
            if not (built / name).is_file():
                raise RuntimeError(f"scripts/build-fmus.sh did not write {name} in {built}")
            build_data["force_include"][str(built / name)] = f"{PACKAGE}/fmus/{name}"
        subpackages: dict[str, str] = self.config.get("subpackages", {})
        exclude = set(self.config.get("exclude", []))
        src = staging / "src"
        shutil.rmtree(src, ignore_errors=True)
        for name, source in subpackages.items():
            dest = src / name
            copy_qualified(root / source, dest, set(subpackages), exclude, name)
            build_data["force_include"][str(dest)] = f"{PACKAGE}/{name}"

    def _build_fmus(self, root: Path, out: Path) -> Path:
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        self.app.display_info(f"building the FMUs for linux64 and win64 into {out}")
        # pip's isolated build environment reaches the build's own Python through these;
        # build-fmus.sh runs the checkout's .venv, which must not see them.
        env = {k: v for k, v in os.environ.items()
               if k not in ("PYTHONPATH", "PYTHONNOUSERSITE", "PYTHONHOME", "VIRTUAL_ENV")}
        subprocess.run(["bash", "scripts/build-fmus.sh", "--all-platforms", "--out", str(out)],
                       cwd=root, env=env, check=True)
        return out


def copy_qualified(source: Path, dest: Path, packages: set[str], exclude: set[str],
                   name: str) -> None:
    """Copy the package ``source`` to ``dest`` (without caches and the files in ``exclude``,
    given as ``<package>/<file>``), qualifying absolute imports of ``packages``."""
    if not (source / "__init__.py").is_file():
        raise RuntimeError(f"{source} is not a Python package")
    for path in sorted(source.rglob("*")):
        rel = path.relative_to(source)
        if "__pycache__" in rel.parts or path.suffix == ".pyc" or path.is_dir():
            continue
        if f"{name}/{rel.as_posix()}" in exclude:
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".py":
            target.write_text(qualify_imports(path.read_text(), packages, path))
        else:
            shutil.copy2(path, target)


def qualify_imports(text: str, packages: set[str], path: Path) -> str:
    """``from <pkg>[.mod] import x`` -> ``from pneumatic_fmu.<pkg>[.mod] import x`` for the
    top-level names in ``packages`` (module-level or inside functions)."""
    lines = text.splitlines(keepends=True)
    for node in ast.walk(ast.parse(text, filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in packages:
                    raise RuntimeError(f"{path}:{node.lineno}: 'import {alias.name}' cannot be "
                                       f"qualified for the wheel; write 'from {alias.name} import ...'")
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] in packages:
            i = node.lineno - 1
            pattern = rf"\bfrom\s+{re.escape(node.module)}\b"
            new, n = re.subn(pattern, f"from {PACKAGE}.{node.module}", lines[i], count=1)
            if n != 1:
                raise RuntimeError(f"{path}:{node.lineno}: cannot qualify the import of {node.module}")
            lines[i] = new
    return "".join(lines)
