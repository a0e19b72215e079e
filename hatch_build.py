"""Hatchling build hook of the pneumatic-fmu wheel (configured in pyproject.toml).

The Python package is ``python/pneumatic_fmu`` as it is in the tree; this hook only adds its
data. Before hatchling assembles a wheel it builds the release pair with
``scripts/build-fmus.sh --all-platforms`` into ``target/wheel/fmus`` (each .fmu holds
linux64 for glibc 2.17 and win64), adds the files of the hook's ``fmus`` list as
``pneumatic_fmu/fmus/`` and the checkout folders of its ``data`` list (the scenarios) as
``pneumatic_fmu/<folder>``, and the native master (the sweeps' compiled runner, linux64
for glibc 2.17, ``scripts/build-native-master.sh --all-platforms``) as
``pneumatic_fmu/native/linux64/``: a ctypes library, not an extension module, so the
wheel stays ``py3-none-any`` and elsewhere the package runs sweeps on fmpy. An editable install (``pip install -e .``) gets nothing from
it: in the checkout the package reads the scenarios where they are and finds the FMUs in
``dist/``, built there when they are missing or stale (``pneumatic_fmu.core.paths``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface


class WheelBuildHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if version == "editable":
            return
        root = Path(self.root)
        built = self._build_fmus(root, root / "target" / "wheel" / "fmus")
        for name in self.config["fmus"]:
            if not (built / name).is_file():
                raise RuntimeError(f"scripts/build-fmus.sh did not write {name} in {built}")
            build_data["force_include"][str(built / name)] = f"pneumatic_fmu/fmus/{name}"
        native = self._build_native_master(root, built)
        build_data["force_include"][str(native)] = "pneumatic_fmu/native/linux64/libnative_master.so"
        for folder in self.config["data"]:
            build_data["force_include"][str(root / folder)] = f"pneumatic_fmu/{folder}"

    def _build_fmus(self, root: Path, out: Path) -> Path:
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        self.app.display_info(f"building the FMUs for linux64 and win64 into {out}")
        subprocess.run(["bash", "scripts/build-fmus.sh", "--all-platforms", "--out", str(out)],
                       cwd=root, env=_build_environment(), check=True)
        return out

    def _build_native_master(self, root: Path, out: Path) -> Path:
        self.app.display_info(f"building the native master for linux64 (glibc 2.17) into {out}")
        subprocess.run(["bash", "scripts/build-native-master.sh", "--all-platforms", "--out", str(out)],
                       cwd=root, env=_build_environment(), check=True)
        library = out / "native" / "linux64" / "libnative_master.so"
        if not library.is_file():
            raise RuntimeError(f"scripts/build-native-master.sh did not write {library}")
        return library


def _build_environment() -> dict[str, str]:
    """pip's isolated build environment reaches the build's own Python through these; the
    build scripts run the checkout's .venv, which must not see them."""
    return {k: v for k, v in os.environ.items()
            if k not in ("PYTHONPATH", "PYTHONNOUSERSITE", "PYTHONHOME", "VIRTUAL_ENV")}
