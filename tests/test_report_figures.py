"""Figures: one colour per controller name, and a demo judged by its own numbers."""

from __future__ import annotations

from pathlib import Path

from quadtrack import scenarios
from quadtrack.demo import run_demo
from quadtrack.report import figures, reproduce, style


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


def test_the_report_opens_with_the_scenarios_and_ends_with_a_glossary_and_captions(
    tmp_path: Path,
) -> None:
    sc = {name: scenarios.load(name) for name in ("I", "II", "III", "IV")}
    intro = reproduce.introduction(sc, tmp_path)
    text = "\n".join(t for _, t in intro)
    assert "[docs/controllers.md](../" in text  # relative: the report may be moved with it
    assert "file:" not in text and "](/" not in text
    for name in ("I", "II", "III", "IV"):
        assert f"**Scenario {name}**: " in text and f"for {sc[name].duration:g} s." in text
    assert "starts at roll, pitch, yaw = -1, -1, -1 rad and x, y, z = 1, 1, 1 m" in text
    assert "The ground is off in all four scenarios, as in the paper, whose model has none" in text
    assert all(f"**{c}**" in text for c in ("smc-bs", "lqr", "backstepping", "pid"))
    assert "controllers.md" in text
    terms = {term.lower() for term in reproduce.GLOSSARY}
    assert {"tilt inversion", "paper-literal eq. (6) reading", "sliding variable",
            "boundary layer"} <= terms  # fmt: skip
    png = tmp_path / "fig6_angles.png"
    png.write_bytes(b"\x89PNG not really")
    html = reproduce._html([*intro, ("h", "Scenario IV"), ("img", str(png))], "title")
    assert html.count('<li><a href="#') == 3  # the table of contents: one entry per section
    assert '<a id="scenario-iv"></a><h2>Scenario IV</h2>' in html
    assert f"<figcaption><b>fig6_angles.</b> {reproduce.FIGURE_CAPTIONS['fig6_angles']}" in html
    assert "<b>smc-bs</b>" in html and "<ul>" in html
