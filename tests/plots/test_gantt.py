"""The Gantt chart draws every pick, the box change and the positions."""

from __future__ import annotations

from pathlib import Path

import pytest

from cokitting.examples import example_instance
from cokitting.plots import gantt, save
from cokitting.scheduling import solve


@pytest.mark.slow
def test_the_chart_labels_every_pick_and_the_box_change(tmp_path: Path) -> None:
    instance = example_instance("kit8.json")
    figure = gantt(instance, solve(instance))
    rows, positions = figure.axes
    texts = {t.get_text() for t in rows.texts}
    assert {o.id for o in instance.objects} <= texts
    assert "box change" in texts
    assert any(t.startswith("x=") for t in texts)
    assert len(positions.lines) >= len(instance.objects)
    for ending in ("png", "svg", "html"):
        assert save(figure, tmp_path / f"g.{ending}").stat().st_size > 1000
    with pytest.raises(ValueError, match="unknown figure format"):
        save(figure, tmp_path / "g.pdf")


def test_a_replan_shows_the_picks_under_way() -> None:
    instance = example_instance("kit8-replan.json")
    texts = {t.get_text() for t in gantt(instance, solve(instance)).axes[0].texts}
    assert "under way" in texts
