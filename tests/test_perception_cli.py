"""``planhrc perceive`` end to end, and the object-description file it reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("cv2", reason="perception needs the camera extra (opencv)")

from planhrc.cli.main import main
from planhrc.errors import InvalidValueError
from planhrc.perception.objectfile import load_object, object_from_dict

OBJECT_YAML = """\
links: 5
length: 0.155
width: 0.03
markers: [0, 1, 2, 3, 4]
orientations: 8
anchored: false
"""


def test_object_file_yaml_and_json(tmp_path: Path) -> None:
    y = tmp_path / "obj.yaml"
    y.write_text(OBJECT_YAML)
    obj = load_object(y)
    assert obj.n == 5 and obj.orientations.size == 8 and obj.links[4].marker_id == 4
    j = tmp_path / "obj.json"
    j.write_text(
        json.dumps(
            {
                "links": [{"length": 0.2, "marker": 7}, {"width": 0.04, "marker": 3}],
                "orientations": [0, 90, 180, 270],
                "anchored": True,
                "limits": {"j2": "-90:90"},
            }
        )
    )
    two = load_object(j)
    assert [link.marker_id for link in two.links] == [7, 3]
    assert two.links[0].length == 0.2 and two.links[1].width == 0.04 and two.anchored
    assert two.limits[1] is not None and two.orientations.is_group


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"links": 3}, "orientations: missing; give"),
        ({"links": 3, "orientations": 8, "colour": "red"}, "colour: unknown key; valid keys"),
        ({"links": 3, "orientations": 8, "markers": [0, 1]}, "a list of 3 marker ids"),
        ({"links": 3, "orientations": 8, "limits": {"j9": "-90:90"}}, "j9 is not in j1..j3"),
    ],
)
def test_object_file_errors_name_the_problem(data: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidValueError, match=message):
        object_from_dict(data)


def test_render_then_perceive_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    obj = tmp_path / "obj.yaml"
    obj.write_text(OBJECT_YAML)
    img = tmp_path / "frame.png"
    args = ["--object", str(obj), "--angles", "0,45,90,45,135", "--out", str(img)]
    assert main(["perceive-render", *args]) == 0
    capsys.readouterr()
    assert main(["perceive", str(img), "--object", str(obj), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["certain"] and data["issues"] == []
    assert data["absolute"] == [0, 45, 90, 45, 135]
    assert data["relative"] == [0, 45, 45, 315, 90]
    assert set(data["markers_seen"]) >= {0, 1, 2, 3, 4, 46, 47, 48, 49}


def test_perceive_reports_uncertainty_with_exit_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = tmp_path / "hand.png"
    common = ["--links", "3", "--orientations", "4"]
    assert (
        main(["perceive-render", *common, "--angles", "0,90,0", "--hand", "0,0", "--out", str(img)])
        == 0
    )
    capsys.readouterr()
    assert main(["perceive", str(img), *common]) == 1
    out = capsys.readouterr().out
    assert "uncertain" in out and "l2: marker 1 not visible" in out


def test_perceive_bad_input_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["perceive", str(tmp_path / "none.png"), "--links", "3", "--orientations", "4"]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such image file" in err[0]
    assert main(["perceive", "--links", "3", "--orientations", "4"]) == 2
    assert "IMAGE file or --camera N" in capsys.readouterr().err


def test_perceive_bench_small(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv = tmp_path / "bench.csv"
    assert main(["perceive-bench", "--frames", "2", "--sweeps", "links", "--csv", str(csv)]) == 0
    rows = csv.read_text().splitlines()
    assert len(rows) == 6 and "detection_rate" in rows[0]


def test_perceive_says_whether_the_reading_is_free_of_contacts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    common = ["--links", "3", "--orientations", "8"]
    img = tmp_path / "f.png"
    verdicts = []
    for angles in ("0,135,270", "0,90,0"):  # l3 across l1; then an L, free of contacts
        assert main(["perceive-render", *common, "--angles", angles, "--out", str(img)]) == 0
        capsys.readouterr()
        assert main(["perceive", str(img), *common, "--json"]) == 0
        verdicts.append(json.loads(capsys.readouterr().out)["physical"])
    assert verdicts[0]["feasible"] is False and verdicts[0]["contact"]["links"] == [3, 1]
    assert verdicts[1] == {"feasible": True, "contact": None}
    obj = tmp_path / "o.yaml"
    obj.write_text("links: 3\norientations: 8\nignore_collisions: true\n")
    assert main(["perceive", str(img), "--object", str(obj), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["physical"] is None


def test_one_image_is_read_without_loading_numba_or_rich(tmp_path: Path) -> None:
    """``perceive FRAME --json`` as a process: the marker kernels run as Python (loading numba's
    compiled ones costs more than one image saves), rich is not needed for JSON; the reading is
    the one the compiled kernels give (tests/test_perception_tracking.py checks them equal)."""
    import subprocess
    import sys

    frame = tmp_path / "frame.png"
    render = ["perceive-render", "--links", "5", "--orientations", "8"]
    assert main([*render, "--angles", "0,45,90,45,0", "--out", str(frame)]) == 0
    code = (
        "import sys, json, io, contextlib\n"
        "from planhrc.cli.main import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        f"    code = main(['perceive', {str(frame)!r}, '--links', '5', '--orientations', '8',"
        " '--json'])\n"
        "print(out.getvalue().strip())\n"
        "print(json.dumps([code, sorted({m.split('.')[0] for m in sys.modules}"
        " & {'numba', 'llvmlite', 'rich', 'yaml', 'scipy'})]))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-1000:]
    reading, status = (json.loads(line) for line in run.stdout.strip().splitlines())
    assert status == [0, []]
    assert reading["certain"] and reading["absolute"] == [0.0, 45.0, 90.0, 45.0, 0.0]


def test_a_process_loads_the_compiled_kernels_when_they_pay() -> None:
    from planhrc.perception import kernels

    assert not kernels.pay(5) and not kernels.pay(3 * 20)  # one frame; three of 20 links
    assert kernels.pay(10 * 20)  # a burst of ten frames of 20 links
