"""The audit of camera frames against a simulation's truth: what counts as a wrong confident
reading (certain, and another configuration than the one nearest the true angles) and the angle
errors of the links a frame measured."""

from __future__ import annotations

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import LinkIssue, Perception
from planhrc.model.pose import ObjectPose
from planhrc.perception.audit import PerceptionAudit

OBJ = ArticulatedObject.chain(3, OrientationSet.uniform(8))


def _reading(indices: tuple[int, ...], measured: tuple[float | None, ...]) -> Perception:
    return Perception(1.5, Configuration(OBJ, Frame.ABSOLUTE, indices), measured)


def test_a_certain_reading_of_the_nearest_configuration_is_right_and_its_errors_are_kept() -> None:
    truth = ObjectPose(OBJ, (0.0, 0.0), (0.4, 44.0, 91.5))  # off the grid by up to 1.5 deg
    audit = PerceptionAudit()
    audit.score(_reading((0, 1, 2), (0.5, 44.2, 90.1)), truth)
    d = audit.as_dict()
    assert (d["frames"], d["certain"], d["wrong_certain"], d["first_wrong"]) == (1, 1, 0, None)
    assert d["links_measured"] == 3 and d["links_within_1deg"] == 2  # 91.5 read as 90.1
    assert abs(d["max_error_deg"] - 1.4) < 1e-9 and abs(d["median_error_deg"] - 0.2) < 1e-3


def test_a_certain_reading_of_another_configuration_is_wrong_and_named() -> None:
    truth = ObjectPose(OBJ, (0.0, 0.0), (0.0, 70.0, 90.0))  # j2's link nearest 90, not 45
    audit = PerceptionAudit()
    audit.score(_reading((0, 1, 2), (0.0, 66.0, 90.0)), truth)
    d = audit.as_dict()
    assert d["certain"] == 1 and d["wrong_certain"] == 1
    assert d["first_wrong"].startswith("t=1.50s read ") and "70.0" in d["first_wrong"]


def test_an_uncertain_or_covered_reading_is_never_counted_wrong() -> None:
    truth = ObjectPose(OBJ, (0.0, 0.0), (0.0, 70.0, 90.0))
    audit = PerceptionAudit()
    issue = LinkIssue(2, "not seen")
    audit.score(Perception(0.0, None, (0.1, None, 90.2), (issue,)), truth)
    d = audit.as_dict()
    assert (d["frames"], d["certain"], d["wrong_certain"]) == (1, 0, 0)
    assert (d["links_measured"], d["links_hidden"], d["within_1deg_rate"]) == (2, 1, 1.0)
    assert PerceptionAudit().as_dict()["within_1deg_rate"] is None  # nothing measured yet
