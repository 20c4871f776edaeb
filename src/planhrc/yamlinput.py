"""YAML from untrusted files, bounded: alias expansion, nesting, numbers (no NaN, no infinity)."""

from __future__ import annotations

import math
from typing import Any

import yaml

from planhrc.errors import InvalidValueError, shorten

MAX_NODES = 100_000  # scalars, lists and mappings after alias expansion
MAX_NUMBER = 1e12  # any number in a description of one tabletop episode


class YAMLInputError(InvalidValueError):
    """YAML text that is malformed, too large once expanded, or holds a non-finite number."""


def _expanded_size(root: yaml.Node, src: str) -> int:
    """Nodes the document has once every alias is expanded (stops counting past the bound)."""
    memo: dict[int, int] = {}
    active: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in memo:
            return memo[key]
        if key in active:
            raise YAMLInputError(f"{src}: an alias refers to its own anchor (a recursive document)")
        active.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            total += size(child)
            if total > MAX_NODES:
                break
        active.discard(key)
        memo[key] = total
        return total

    return size(root)


def load_yaml(text: str, src: str) -> Any:
    """The document's data; any problem is a one-line :class:`YAMLInputError` naming ``src``."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, src) > MAX_NODES:
            raise YAMLInputError(
                f"{src}: more than {MAX_NODES} values once aliases are expanded; "
                "write the document out plainly"
            )
        return loader.construct_document(node)
    except YAMLInputError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark is not None else ""
        raise YAMLInputError(
            f"{src}: not valid YAML{line}: {getattr(exc, 'problem', exc)}"
        ) from None
    except RecursionError:
        raise YAMLInputError(f"{src}: nested too deeply to be a planhrc file") from None
    except ValueError as exc:  # e.g. an integer with more digits than Python converts
        raise YAMLInputError(f"{src}: a value cannot be read: {str(exc)[:120]}") from None
    finally:
        loader.dispose()


def _where(path: list[Any]) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(top level)"


def check_numbers(data: Any, src: str, path: list[Any] | None = None) -> None:
    """Every number finite and within ±1e12, or an error naming its key."""
    path = path or []
    if isinstance(data, bool):
        return
    if isinstance(data, float) and not math.isfinite(data):
        raise YAMLInputError(f"{src}: {_where(path)}: {data} is not a finite number")
    if isinstance(data, int | float) and abs(data) > MAX_NUMBER:
        raise YAMLInputError(f"{src}: {_where(path)}: a number beyond ±{MAX_NUMBER:g}")
    if isinstance(data, dict):
        for k, v in data.items():
            check_numbers(v, src, [*path, k])
    elif isinstance(data, list):
        for i, v in enumerate(data):
            check_numbers(v, src, [*path, i])


def schema_problem(schema: dict[str, Any], data: Any) -> str | None:
    """The first violation of a JSON schema as ``key: what is wrong; what is valid``, or None.

    An unknown key lists the valid ones; a value of the wrong type or out of range adds the
    ``description`` the schema gives for that key.
    """
    import jsonschema  # only files checked by a schema need it

    validator = jsonschema.Draft202012Validator(schema)
    error = jsonschema.exceptions.best_match(validator.iter_errors(data))
    if error is None:
        return None
    where = _where(list(error.absolute_path))
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(str(k) for k in error.instance if k not in allowed)
        valid = ", ".join(allowed) if allowed else "keys of the form jK"
        return f"{where}: unknown key {extra[0]!r}; valid keys: {valid}"
    hint = error.schema.get("description") if isinstance(error.schema, dict) else None
    if hint is None and error.parent is not None and isinstance(error.parent.schema, dict):
        hint = error.parent.schema.get("description")
    valid = f"; valid: {hint}" if hint else ""
    return f"{where}: {shorten(error.message, 300)}{valid}"
