"""Figures: one colour per controller name, and a demo judged by its own numbers."""

from __future__ import annotations

from pathlib import Path

from quadtrack.demo import run_demo
from quadtrack.report import figures, style


def test_built_in_controllers_keep_their_colours_and_user_controllers_get_distinct_ones() -> None:
    assert figures.colour("smc-bs") == figures.COLOURS["smc-bs"]
    assert figures.colour("smc-bs", 3) == figures.colour("smc-bs")
    users = style.colours(f"mine-{k}" for k in range(12))
    assert len(set(users.values())) == 12
    assert not set(users.values()) & set(figures.COLOURS.values())
    assert figures.colour("mine-0") == figures.colour("mine-0")  # fixed on a second figure


def test_demo_flies_what_pd_controls_and_says_how_well(tmp_path: Path) -> None:
    out = run_demo(tmp_path)
    text = "\n".join(out.summary)
    assert "z step from t = 0 s: settles in" in text and "yaw step from t = 3 s" in text
    assert "never settles" not in text and "x, y not controlled by PD" in text
    assert (tmp_path / "demo_responses.png").stat().st_size > 10_000
