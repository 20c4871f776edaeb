"""The package's layers (pyproject ``[tool.importlinter]``): imports go one way, the core stays pure,
no package or module cycles — checked by import-linter on the real import graph, and shown to
fail when an illegal import is added to that graph."""

from __future__ import annotations

import importlib
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import grimp
import pytest
from importlinter import configuration
from importlinter.contracts.acyclic_siblings import AcyclicSiblingsContract
from importlinter.contracts.forbidden import ForbiddenContract
from importlinter.contracts.layers import LayersContract
from importlinter.domain.contract import Contract

ROOT = Path(__file__).resolve().parents[1]
CONFIG: dict[str, Any] = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"][
    "importlinter"
]
KINDS: dict[str, type[Contract]] = {
    "layers": LayersContract,
    "forbidden": ForbiddenContract,
    "acyclic_siblings": AcyclicSiblingsContract,
}
configuration.configure()  # what the lint-imports command does before it checks
PACKAGES_WITH_PUBLIC_NAMES = ("model", "pddl", "planning", "knowledge", "execution", "sim", "app")


def contract(cid: str) -> Contract:
    options = next(c for c in CONFIG["contracts"] if c["id"] == cid)
    session = {k: v for k, v in CONFIG.items() if k != "contracts"}
    return KINDS[options["type"]](options["name"], session, dict(options))


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph(
        "planhrc",
        include_external_packages=True,
        exclude_type_checking_imports=False,
        cache_dir=None,
    )


def kept(cid: str, g: grimp.ImportGraph) -> bool:
    import copy

    return bool(contract(cid).check(copy.deepcopy(g), verbose=False).kept)


def test_lint_imports_keeps_every_contract() -> None:
    # lint-imports' console script, run by this interpreter (it may be .venv-ros's, whose bin
    # holds planhrc's script only: the dev tools live in .venv, which it extends)
    main = "import sys; from importlinter.cli import lint_imports_command; lint_imports_command()"
    out = subprocess.run(
        [sys.executable, "-c", main, "--no-cache", "--no-logo"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


@pytest.mark.parametrize("cid", ["layers", "pure-core", "physics-edge", "acyclic"])
def test_each_contract_holds_on_the_real_graph(cid: str, graph: grimp.ImportGraph) -> None:
    assert kept(cid, graph)


@pytest.mark.parametrize(
    ("cid", "importer", "imported"),
    [
        ("layers", "planhrc.execution.monitor", "planhrc.sim.world"),  # core → simulator
        ("layers", "planhrc.planning.backend", "planhrc.planners.registry"),  # the old cycle
        ("layers", "planhrc.perception.detect", "planhrc.planners.command"),  # siblings
        ("layers", "planhrc.dashboard.control", "planhrc.cli.parsing"),  # the old cycle
        ("pure-core", "planhrc.model.geometry", "cv2"),
        ("pure-core", "planhrc.knowledge.base", "owlready2"),
        ("pure-core", "planhrc.execution.trace", "rclpy"),
        ("acyclic", "planhrc.model.articulated", "planhrc.model.geometry"),
    ],
)
def test_an_illegal_import_breaks_the_contract(
    cid: str, importer: str, imported: str, graph: grimp.ImportGraph
) -> None:
    import copy

    g = copy.deepcopy(graph)
    g.add_import(importer=importer, imported=imported, line_number=1, line_contents="import x")
    assert not kept(cid, g)


@pytest.mark.parametrize("package", PACKAGES_WITH_PUBLIC_NAMES)
def test_public_names_load_from_the_package_or_below(package: str) -> None:
    """The lazy ``__getattr__`` maps name modules by string, which import-linter cannot see: each
    must live in the package itself or in a layer below it, and every name must resolve."""
    layers = [
        {p.strip().removeprefix("planhrc.") for p in line.split("|")}
        for line in next(c for c in CONFIG["contracts"] if c["id"] == "layers")["layers"]
    ]
    level = next(i for i, names in enumerate(layers) if package in names)
    below = set().union(*layers[level + 1 :])
    module = importlib.import_module(f"planhrc.{package}")
    homes: dict[str, str] = getattr(module, "_HOME", {})
    assert not homes or set(homes) == set(module.__all__)
    for name in module.__all__:
        value = getattr(module, name)
        home = homes.get(name) or value.__module__
        owner = home.split(".")[1]
        assert owner == package or owner in below, f"{package}.{name} comes from {home}"
        assert value is getattr(importlib.import_module(home), name)
