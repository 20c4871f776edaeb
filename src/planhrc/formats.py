"""The formats planhrc writes for others to read: their schema versions and JSON Schema files.

Each document carries ``schema_version`` (a trace, on its header line); each format has a JSON
Schema file in the package (``planhrc/data/schemas/NAME.schema.json``, docs/formats.md). An
optional field added keeps the version; a field renamed or removed, or a meaning changed, makes a
new version, and readers keep reading the old ones (a trace: versions 1 and 2).
"""

from __future__ import annotations

import json
from typing import Any

from planhrc.errors import InvalidValueError

#: The current version of each format, by the name of its schema file.
VERSIONS: dict[str, int] = {
    "trace": 2,  # 1: configurations with "angles", perceptions with "state", issues as text
    "summary": 1,
    "plan-result": 1,
    "perception": 1,
    "soak": 1,
}


def stamped(name: str, document: dict[str, Any]) -> dict[str, Any]:
    """The document with its format's ``schema_version`` first."""
    return {"schema_version": VERSIONS[name], **document}


def schema(name: str) -> dict[str, Any]:
    """The JSON Schema of a format (a test validates real outputs against it)."""
    if name not in VERSIONS:
        raise InvalidValueError(f"no schema {name!r}; planhrc's formats: {', '.join(VERSIONS)}")
    import importlib.resources  # here: it imports tempfile, which plan --json otherwise does not

    path = importlib.resources.files("planhrc") / "data" / "schemas" / f"{name}.schema.json"
    loaded: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    return loaded


def check_version(name: str, version: object, where: str) -> int:
    """A version this planhrc reads (1 up to the current one), else an error naming ``where``."""
    current = VERSIONS[name]
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= current:
        known = ", ".join(str(v) for v in range(1, current + 1))
        raise InvalidValueError(
            f"{where}: {name} schema_version {version!r}; this planhrc reads {known} "
            "(a newer planhrc wrote it?)"
        )
    return version
