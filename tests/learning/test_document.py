"""The exported model: a versioned document another station starts from, read back exactly."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from cokitting.execution import ExecutedPick
from cokitting.learning import DocumentError, document, fit, read_document
from cokitting.model import Agent


def picks(count: int, seed: int = 0) -> list[ExecutedPick]:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        obj = str(int(rng.integers(8)))
        agent = Agent.ROBOT if k % 4 == 0 else Agent.HUMAN
        nominal = 4.0 + int(obj) / 4
        duration = nominal * (1.2 + 0.05 * int(obj)) * float(rng.lognormal(-0.03, 0.25))
        if k == 50:
            duration *= 40  # a break
        out.append(ExecutedPick(k // 8, obj, agent, 6.0 * k, 6.0 * k + duration, 0.5, 5, nominal))
    return out


def test_a_model_read_back_from_its_document_goes_on_as_the_original() -> None:
    history = picks(300)
    original = fit(history[:200])
    text = json.dumps(document(original, "anna", "default"))
    parsed, restored = read_document(json.loads(text), "anna.json")
    assert (parsed.worker, parsed.station, parsed.version) == ("anna", "default", 1)
    for pick in history[200:]:
        assert original.observe(pick) == restored.observe(pick)
    for agent in Agent:
        for obj in original.of(agent).objects:
            assert restored.of(agent).estimate(obj) == original.of(agent).estimate(obj)
    assert restored.human.estimate("2").picks > 0
    assert sum(restored.human.estimate(o).excluded for o in restored.human.objects) == 1


def bad(change: dict[str, Any]) -> dict[str, Any]:
    data = document(fit(picks(40)), "anna")
    for path, value in change.items():
        *parents, last = path.split(".")
        node = data
        for key in parents:
            node = node[key]
        node[last] = value
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"format": "something"}, "format: not a worker model"),
        ({"version": 2}, "version: 2 is not one this CoKitting reads"),
        ({"worker": ""}, "worker"),
        ({"human.prior.noise_cv": -1}, "human.prior.noise_cv"),
        ({"robot.objects.0.picks": -3}, "robot.objects.0.picks"),
        ({"human.objects.2.mean_log_ratio": "fast"}, "human.objects.2.mean_log_ratio"),
        ({"human.reference.speed": 0}, "human.reference.speed"),
        ({"human.colour": "red"}, "human.colour: unknown field"),
    ],
)
def test_a_document_that_is_wrong_is_refused_naming_the_field(
    change: dict[str, Any], message: str
) -> None:
    with pytest.raises(DocumentError) as error:
        read_document(bad(change), "anna.json")
    assert str(error.value).startswith("anna.json: ")
    assert message in str(error.value)
    with pytest.raises(DocumentError, match="a worker model is a JSON object"):
        read_document([1, 2])
