"""The report of ``quadtrack reproduce`` written out: report.md and report.html from its blocks,
and the document of results.json."""

from __future__ import annotations

import base64
import re
from dataclasses import asdict
from pathlib import Path
from typing import Any

from quadtrack.report.paper_figures import FIGURE_CAPTIONS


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
