"""A folder whose ``sitecustomize`` makes some modules unimportable, for a subprocess that must
behave as a Python without an extra installed (put the folder first on its PYTHONPATH)."""

from __future__ import annotations

from pathlib import Path


def hiding(tmp_path: Path, modules: tuple[str, ...] = ("mujoco", "mink")) -> Path:
    """The folder (under ``tmp_path``) whose path hook refuses ``modules`` as a venv without
    them would (``ModuleNotFoundError``)."""
    hide = tmp_path / "hide"
    hide.mkdir(exist_ok=True)
    (hide / "sitecustomize.py").write_text(
        "import sys\n"
        "class _No:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name.split('.')[0] in {modules!r}:\n"
        "            raise ModuleNotFoundError(name)\n"
        "        return None\n"
        "sys.meta_path.insert(0, _No())\n"
    )
    return hide
