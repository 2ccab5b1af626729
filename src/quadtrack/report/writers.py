"""The report of ``quadtrack reproduce`` written out: report.md and report.html from its blocks,
and the document of results.json."""

from __future__ import annotations

import base64
import platform
import re
from collections.abc import Mapping
from dataclasses import asdict
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import quadtrack
from quadtrack.report.claims import Claim
from quadtrack.report.paper_figures import FIGURE_CAPTIONS
from quadtrack.report.paper_runs import GAIN_SETS, PAPER_CONTROLLERS
from quadtrack.scenarios import Scenario


def _image_html(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{path.stem}" src="data:image/png;base64,{data}" style="max-width:100%">'


def _inline_html(text: str) -> str:
    """``**bold**``, ``*italic*``, backticks and ``[text](target)`` links as HTML."""
    text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    parts = text.split("**")
    return "".join(f"<b>{p}</b>" if k % 2 else p for k, p in enumerate(parts)).replace("*", "")


def _anchor(heading: str) -> str:
    """An HTML id for a section heading (``"Scenario II — tracking"`` -> ``"scenario-ii-
    tracking"``)."""
    return re.sub(r"[^a-z0-9]+", "-", heading.lower()).strip("-") or "section"


def _html(markdown_blocks: list[tuple[str, str]], title: str) -> str:
    body = []
    toc = []
    taken: set[str] = set()
    for kind, text in markdown_blocks:
        if kind == "h":
            anchor, n = _anchor(text), 1
            while anchor in taken:  # two sections of one name
                n += 1
                anchor = f"{_anchor(text)}-{n}"
            taken.add(anchor)
            toc.append(f'<li><a href="#{anchor}">{text}</a></li>')
            body.append(f'<a id="{anchor}"></a><h2>{text}</h2>')
        elif kind == "p":
            body.append(f"<p>{_inline_html(text)}</p>")
        elif kind == "list":
            items = "".join(f"<li>{_inline_html(line)}</li>" for line in text.splitlines())
            body.append(f"<ul>{items}</ul>")
        elif kind == "img":
            caption = FIGURE_CAPTIONS.get(Path(text).stem, "")
            body.append(
                f"<figure>{_image_html(Path(text))}<figcaption><b>{Path(text).stem}.</b> "
                f"{_inline_html(caption)}</figcaption></figure>"
            )
        elif kind == "table":
            lines = [ln for ln in text.splitlines() if not ln.startswith("|---")]
            cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]
            head = "".join(f"<th>{c}</th>" for c in cells[0])
            rows = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in r) + "</tr>"
                for r in cells[1:]
            )
            body.append(f"<table><tr>{head}</tr>{rows}</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "vertical-align:top}th{background:#eee}figure{margin:1.5em 0}"
        "figcaption{font-size:0.92em;color:#333;margin-top:0.3em}nav{background:#f6f6f6;"
        "padding:0.5em 1.5em;border:1px solid #ddd}"
    )
    contents = f"<nav><b>Contents</b><ol>{''.join(toc)}</ol></nav>"
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
        f"<style>{style}</style></head><body><h1>{title}</h1>{contents}{''.join(body)}"
        "</body></html>\n"
    )


def _gains(controller: Any) -> dict[str, Any]:
    """The gains dataclass of a built-in controller, as a dictionary."""
    return asdict(controller.gains)


def markdown(blocks: list[tuple[str, str]]) -> str:
    """report.md from the report's blocks: the title, the contents line and each block."""
    md = ["# quadtrack reproduction of 'Tracking Control Design for Quadrotor UAV'", ""]
    md += ["Contents: " + " · ".join(text for kind, text in blocks if kind == "h"), ""]
    for kind, text in blocks:
        if kind == "img":
            stem = Path(text).stem
            md.append(f"![{stem}]({Path(text).name})")
            md.append("")
            md.append(f"*{stem}.* {FIGURE_CAPTIONS.get(stem, '')}".rstrip())
        elif kind == "list":
            md.append("\n".join(f"- {line}" for line in text.splitlines()))
        else:
            md.append(f"## {text}" if kind == "h" else text)
        md.append("")
    return "\n".join(md)


def _event_rows_by_run(events: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Per run, the rows of the events it met (the masks and attitudes stay out of the JSON)."""
    return {k: e["rows"] for k, e in events.items()}


def results_document(
    metrics: Mapping[str, Any],
    mismatch: Mapping[str, Any],
    claims: list[Claim],
    events: Mapping[str, Any],
    scenarios_: Mapping[str, Scenario],
    shipped: Mapping[str, Any],
) -> dict[str, Any]:
    """results.json: every number of the report, the settings that produced them and the
    versions of the software.

    Parameters
    ----------
    metrics : mapping
        Per gain set (``"default"``, ``"tuned"``), the scenarios' metrics.
    mismatch : mapping
        The model-mismatch section's numbers (:func:`quadtrack.report.mismatch.model_mismatch`).
    claims : list of Claim
        The verdicts.
    events : mapping
        Per scenario, the events of each run (Scenario I: per model variant).
    scenarios_ : mapping of name to Scenario
        The paper's scenarios with the default gains.
    shipped : mapping
        The shipped tuned gains (:func:`quadtrack.report.paper_runs.tuned_gains`).
    """
    one, four = scenarios_["I"], scenarios_["IV"]
    return {
        "gain_sets": {
            tag: {
                "scenarios": {
                    "I": metrics[tag]["I"]["coupled"],
                    "I-paper-literal": metrics[tag]["I"]["paper-literal"],
                    "II": metrics[tag]["II"],
                    "III": metrics[tag]["III"],
                    "IV": metrics[tag]["IV"]["metrics"],
                },
                "scenario_IV_disturbance_effect": metrics[tag]["IV"]["disturbance_effect"],
            }
            for tag in GAIN_SETS
        },
        "scenarios": {
            "I": metrics["default"]["I"]["coupled"],
            "I-paper-literal": metrics["default"]["I"]["paper-literal"],
            "II": metrics["default"]["II"],
            "III": metrics["default"]["III"],
            "IV": metrics["default"]["IV"]["metrics"],
        },
        "scenario_IV_disturbance_effect": metrics["default"]["IV"]["disturbance_effect"],
        "model_mismatch": mismatch,
        "claims": [asdict(c) for c in claims],
        "events": {
            "I": {v: _event_rows_by_run(events["I"][v]) for v in ("coupled", "paper-literal")},
            "II": _event_rows_by_run(events["II"]),
            "III": _event_rows_by_run(events["III"]),
            "IV": _event_rows_by_run(events["IV"]),
        },
        "model_variants": ["coupled", "paper-literal"],
        "parameters": asdict(one.params),
        "gains": {c: _gains(one.controller(c)) for c in PAPER_CONTROLLERS},
        "tuned": shipped,
        "seeds": {"IV": four.seed},
        "versions": {
            "quadtrack": quadtrack.__version__,
            "numpy": np.__version__,
            "numba": version("numba"),
            "python": platform.python_version(),
        },
    }
