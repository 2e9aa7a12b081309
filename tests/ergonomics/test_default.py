"""The default function: rebuilt from the model it matches the bundled file; against the
thesis's measured C0; any stature in its range."""

from __future__ import annotations

import pytest

from cokitting.ergonomics import ergonomic_function
from cokitting.ergonomics.catalogue import default_function, kinematic_prior, thesis_function
from cokitting.ergonomics.default import WORKER_RANGE_CM, default_function_file
from cokitting.ergonomics.thesis import agreement, consistent_pairs, summary, thesis_subjects


@pytest.mark.slow
def test_the_bundled_file_is_what_the_model_gives() -> None:
    bundled = {m.object_height_cm: m for m in default_function().data.subjects[0].marks}
    rebuilt = default_function_file(step_cm=15.0)
    assert rebuilt.worker_range_cm == WORKER_RANGE_CM
    marks = rebuilt.subjects[0].marks
    assert len(marks) >= 12
    for mark in marks:
        assert bundled[mark.object_height_cm] == mark


def test_the_default_is_close_to_the_thesis_measurements() -> None:
    agreements = agreement(default_function())
    mad, within, compared = summary(agreements)
    assert compared >= 65
    assert mad <= 1.4
    assert within >= 0.6
    thesis_mad, thesis_within, _ = summary(agreement(thesis_function()))
    assert thesis_mad < mad and thesis_within > within  # the thesis fits its own data closer


def test_any_stature_in_range_and_none_beyond() -> None:
    function = ergonomic_function("default")
    low, high = WORKER_RANGE_CM
    for stature in (low, 163.5, 181.0, high):
        assert function.strain(stature, 0.55 * stature, 0.0) <= 5  # comfort in the middle
        assert function.strain(stature, 0.05 * stature, 0.0) >= 9
    for stature in (low - 1, high + 1):
        with pytest.raises(ValueError, match="worker_height_cm"):
            function.strain(stature, 100, 0)
    with pytest.raises(ValueError, match=r"object_height_cm.*above the reach"):
        function.strain(170, 220, 0)
    with pytest.raises(ValueError, match="load_kg"):
        function.strain(170, 100, -0.5)


def test_the_thesis_pairs_follow_the_kinematic_prior() -> None:
    model = thesis_function()
    for subject in thesis_subjects():
        for height, c_hat in subject.identified():
            a, b = model.scores(subject.worker_height_cm, height)
            prior = kinematic_prior(subject.worker_height_cm, height)
            distance = (a - prior[0]) ** 2 + (b - prior[1]) ** 2
            for other in consistent_pairs(c_hat):
                assert distance <= (other[0] - prior[0]) ** 2 + (other[1] - prior[1]) ** 2
