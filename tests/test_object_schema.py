"""One object schema: a scenario's ``object:`` section and an object file read the same keys."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from planhrc.errors import DeprecatedInputWarning, InvalidValueError
from planhrc.model.objectspec import OBJECT_KEYS, base_of, object_of
from planhrc.model.orientations import OrientationSet
from planhrc.perception.objectfile import load_object, load_object_geometry
from planhrc.sim.scenario import ScenarioError, load_scenario, parse_scenario

REST = "initial: [0, 90, 90]\ngoal: [0, 0, 0]\n"


def _scenario(section: str) -> str:
    return f"object: {section}\n{REST}"


def _objectfile(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "obj.yaml"
    path.write_text(body)
    return path


@pytest.mark.parametrize(
    "section",
    [
        "{links: 3, orientations: 4}",
        "{links: 3, orientations: [0, 90, 180, 270]}",
        "{links: 3, orientations: [0, 90, 180, 270], circular: true}",
        "{links: 3, orientations: 4, markers: [5, 6, 7], length: 0.2, width: 0.04}",
        "{links: [{marker: 5}, {marker: 6, length: 0.1}, {marker: 7}], orientations: 4}",
        "{links: 3, orientations: 4, limits: {j2: '-90:90'}, base: [0.1, 0.2], max_fold: 150}",
    ],
)
def test_the_same_section_reads_alike_in_a_scenario_and_an_object_file(
    section: str, tmp_path: Path
) -> None:
    import yaml

    from_scenario = parse_scenario(_scenario(section), "s.yaml")
    data = yaml.safe_load(section)
    body = yaml.safe_dump(data)
    from_file = load_object(_objectfile(tmp_path, body))
    assert from_scenario.task.object == from_file == object_of(data)
    assert from_scenario.base == base_of(data)


def test_the_new_keys_mean_what_they_say() -> None:
    s = parse_scenario(
        _scenario(
            "{links: [{marker: 5}, {marker: 6, length: 0.1}, {marker: 7}], "
            "orientations: [0, 90, 180, 270], anchored: true, limits: {j3: '-90:90'}}"
        ),
        "s.yaml",
    )
    obj = s.task.object
    assert [link.marker_id for link in obj.links] == [5, 6, 7]
    assert obj.links[1].length == 0.1 and obj.anchored
    assert obj.orientations == OrientationSet.uniform(4)
    assert obj.limits[2] is not None and obj.limits[:2] == (None, None)
    chain = object_of({"links": 3, "orientations": [0, 45, 90], "circular": False})
    assert not chain.orientations.circular


def test_the_old_list_of_orientations_still_reads_with_a_one_line_notice() -> None:
    new = parse_scenario(_scenario("{links: 3, orientations: [0, 90, 180, 270]}"), "s.yaml")
    with pytest.warns(DeprecatedInputWarning) as record:
        old = parse_scenario(_scenario("{links: 3, angles: [0, 90, 180, 270]}"), "old.yaml")
    assert old.task == new.task
    (w,) = record
    text = str(w.message)
    assert "\n" not in text
    assert text.startswith("old.yaml: object.angles: ")
    assert "'angles: [...]' is deprecated" in text and "orientations: [...]" in text


def test_old_joint_names_still_read_with_a_notice(tmp_path: Path) -> None:
    path = _objectfile(tmp_path, "links: 3\norientations: 4\nlimits: {2: '-90:90'}\n")
    with pytest.warns(
        DeprecatedInputWarning, match=r"obj.yaml: limits: .*'2: \.\.\.'.*'j2: \.\.\.'"
    ):
        obj = load_object(path)
    assert obj.limits[1] is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new form warns about nothing
        load_object(_objectfile(tmp_path, "links: 3\norientations: 4\nlimits: {j2: '-90:90'}\n"))
        parse_scenario(_scenario("{links: 3, orientations: 4, limits: {j2: '-90:90'}}"), "s")


def test_every_shipped_scenario_is_in_the_new_form() -> None:
    from planhrc.sim.scenario import shipped_scenarios

    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecatedInputWarning)
        for name in shipped_scenarios():
            load_scenario(name)


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("{links: 3, orientation: 4}", "s.yaml: object: unknown key 'orientation'; valid keys: "),
        ("{links: 3}", "s.yaml: object.orientations: missing; give |O|"),
        ("{links: three, orientations: 4}", "s.yaml: object.links: 'three' is not of type"),
        ("{links: 3, orientations: 2}", "s.yaml: object.orientations: 2 is less than"),
        ("{links: 3, orientations: eight}", "valid: |O|, an integer 3..360, or a list of angles"),
        ("{links: 3, orientations: 4, angles: [0, 90]}", "object.angles: give only 'orientations'"),
        ("{links: 3, orientations: 4, circular: true}", "object.circular: only with a list"),
        ("{links: [{marker: 1, colour: red}], orientations: 4}", "object.links[0]: unknown key"),
        (
            "{links: [{marker: 0}], markers: [0], orientations: 4}",
            "object.markers: only with a count",
        ),
        ("{links: 3, orientations: 4, markers: [0, 1]}", "object.markers: a list of 3 marker ids"),
        ("{links: 3, orientations: 4, limits: {k2: '0:90'}}", "'k2' is not a joint jK, K in 1..3"),
        (
            "{links: 3, orientations: 4, limits: {j9: '0:90'}}",
            "object.limits: joint j9 is not in j1..j3",
        ),
        ("{links: 3, orientations: 4, limits: {j2: '90:-90:0'}}", "s.yaml: object.limits.j2: "),
        ("{links: 3, orientations: [0, 0, 90]}", "s.yaml: object.orientations: "),
    ],
)
def test_a_bad_section_is_one_line_naming_the_key(section: str, message: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_scenario(section), "s.yaml")
    text = str(info.value)
    assert "\n" not in text and message in text, text


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("links: 3\norientation: 4\n", "obj.yaml: (top level): unknown key 'orientation'"),
        ("links: 3\n", "obj.yaml: orientations: missing"),
        ("links: 3\norientations: 4\ncircular: true\n", "obj.yaml: circular: only with a list"),
        ("links: 0\norientations: 4\n", "obj.yaml: links: 0 is less than the minimum of 1"),
        ("links: 3\norientations: 4\nbase: [1]\n", "obj.yaml: base: [1] is too short"),
    ],
)
def test_a_bad_object_file_is_one_line_naming_the_key(
    body: str, message: str, tmp_path: Path
) -> None:
    with pytest.raises(InvalidValueError) as info:
        load_object_geometry(_objectfile(tmp_path, body))
    text = str(info.value)
    assert "\n" not in text and message in text, text


def test_the_python_api_checks_every_key_too() -> None:
    for data, message in [
        ({"links": 3, "orientations": 4, "colour": "red"}, "colour: unknown key"),
        ({"links": True, "orientations": 4}, "links: a count 1..64"),
        ({"links": 3, "orientations": 4, "length": -1}, "length: a positive number"),
        ({"links": 3, "orientations": 4, "anchored": "yes"}, "anchored: true or false"),
        ({"links": [{"marker": -1}], "orientations": 4}, "links[0].marker: a marker id"),
        ({"links": 3, "orientations": 4, "base": [0, "x"]}, "base: [x, y] in metres"),
    ]:
        with pytest.raises(InvalidValueError, match=message.replace("[", r"\[")):
            object_of(data)
            base_of(data)
    assert set(OBJECT_KEYS) >= {"links", "orientations", "markers", "circular", "base"}


def test_the_command_line_shows_the_notice_on_one_line(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    import subprocess
    import sys

    path = tmp_path / "old.yaml"
    path.write_text(
        _scenario("{links: 3, angles: [0, 90, 180, 270]}") + "perception: {mode: simulated}\n"
    )
    out = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", "run", str(path), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = [line for line in out.stderr.splitlines() if "deprecated" in line]
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("planhrc: warning: ") and "orientations: [...]" in lines[0]
