"""The scenario format's reference: the template (``quadtrack show --template``) and
``docs/scenario-format.md`` name every key the schema accepts, and the template's defaults are
the loader's defaults."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadtrack import controllers, scenarios, tuning
from quadtrack.cli import main
from quadtrack.scenarios import build, controller_tables, schema, tables
from quadtrack.scenarios.builtins import template_text

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "scenario-format.md"
# "# key = value" (a default) and "# [table]" (its header); "#: ..." is an example of a key with
# no default. Prose lines never start with a key and " = " or with "[".
DEFAULT_LINE = re.compile(r"^# (?=[A-Za-z_][\w-]* = |\[)")
EXAMPLE_LINE = re.compile(r"^#: ")
ALTERNATIVE_LINE = re.compile(r"^#~ ")  # [path]: an alternative to the [[reference]] examples


def uncommented(text: str, *, examples: bool) -> str:
    """The template with its defaults (and, if ``examples``, its examples) uncommented."""
    lines = []
    for line in text.splitlines():
        line = DEFAULT_LINE.sub("", line)
        if examples:
            line = EXAMPLE_LINE.sub("", line)
        lines.append(line)
    return "\n".join(lines) + "\n"


def path_example(text: str) -> dict[str, Any]:
    """The template's required keys and its [path] alternative, uncommented and parsed."""
    required = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    alternative = [
        ALTERNATIVE_LINE.sub("", ln) for ln in text.splitlines() if ALTERNATIVE_LINE.match(ln)
    ]
    return tomllib.loads("\n".join(required + alternative))


def minimal() -> scenarios.Scenario:
    """A file with only the keys the template leaves uncommented: the required ones."""
    active = [ln for ln in template_text().splitlines() if ln and not ln.startswith("#")]
    assert [ln.split(" = ")[0] for ln in active] == ["name", "duration"]
    return scenarios.parse(tomllib.loads("\n".join(active)), "minimal")


def assert_same_scenario(a: scenarios.Scenario, b: scenarios.Scenario) -> None:
    """Every field that decides what runs, compared; gains, options and tuning ranges by what
    they give (the controller built, the search space), since writing a default out in
    ``[gains.NAME]`` fills the dictionary but changes no gain."""
    # vehicle_origin says which fields a file gave, not what they are: params compares those.
    plain = {f.name for f in dataclasses.fields(a)} - {
        "initial_state", "gains", "options", "bounds", "source", "text", "vehicle_origin",
    }  # fmt: skip
    for name in sorted(plain):
        assert getattr(a, name) == getattr(b, name), name
    np.testing.assert_array_equal(a.initial_state, b.initial_state)
    for name in controllers.REGISTRY:
        assert a.controller(name) == b.controller(name), name
        assert tuning.search_space(a, name) == tuning.search_space(b, name), name


def test_the_template_as_it_is_holds_only_the_required_keys() -> None:
    text = template_text()
    data = tomllib.loads(text)
    assert set(data) == {"name", "duration"}
    assert_same_scenario(scenarios.parse(data, "template"), minimal())


def test_every_default_of_the_template_is_the_loaders_default() -> None:
    text = uncommented(template_text(), examples=False)
    data = tomllib.loads(text)
    # everything but the tables without defaults (reference, path, disturbance, wind, noise)
    # and [tracking] (which needs a [path]) is written out
    assert set(schema.TOP_KEYS) - set(data) == {
        "control_period",
        "reference",
        "path",
        "tracking",
        "disturbance",
        "wind",
        "noise",
    }
    assert set(data["gains"]) == set(controllers.REGISTRY)
    assert_same_scenario(scenarios.parse(data, "template"), minimal())


def test_the_template_with_its_examples_loads() -> None:
    data = tomllib.loads(uncommented(template_text(), examples=True))
    assert set(data) | set(path_example(template_text())) == set(schema.TOP_KEYS)
    assert scenarios.parse(path_example(template_text()), "template").is_tracking
    scenario = scenarios.parse(data, "template")
    assert scenario.control_period is not None and scenario.params.has_rotor_limits
    assert scenario.reference.segments["z"] and scenario.cases[0].disturbance is not None
    assert scenario.cases[0].noise is not None


def test_a_changed_default_would_be_caught() -> None:
    """The comparison above sees a default that differs (the test can fail)."""
    text = uncommented(template_text(), examples=False)
    for old, new in (
        ("m = 0.23", "m = 0.24"),
        ("k1 = 1.0", "k1 = 1.5"),
        ("runs = 1000", "runs = 9"),
    ):
        changed = re.sub(rf"(?m)^{old}", new, text, count=1)
        assert changed != text
        with pytest.raises(AssertionError):
            assert_same_scenario(scenarios.parse(tomllib.loads(changed), "t"), minimal())


def schema_keys(monkeypatch: pytest.MonkeyPatch) -> dict[str, set[str]]:
    """Every key set the schema checks tables against (``_Reader.keys``), by key path, as
    reached by loading the template with its examples; every call of ``_Reader.keys`` in
    schema.py, build.py, tables.py and controller_tables.py must have been reached."""
    seen: dict[str, set[str]] = {}
    sites: set[tuple[str, int]] = set()
    original = schema._Reader.keys

    def recording(
        self: Any, table: dict[str, Any], allowed: set[str] | tuple[str, ...], where: str
    ) -> None:
        caller = sys._getframe(1)
        sites.add((Path(caller.f_code.co_filename).name, caller.f_lineno))
        path = re.sub(r"\[\d+\]", "[]", where)
        seen.setdefault(path, set()).update(allowed)
        original(self, table, allowed, where)

    monkeypatch.setattr(schema._Reader, "keys", recording)
    scenarios.parse(tomllib.loads(uncommented(template_text(), examples=True)), "template")
    scenarios.parse(path_example(template_text()), "template")
    # [options.pd]: a controller without options (the template has no such table)
    scenarios.parse({"name": "t", "duration": 1.0, "options": {"pd": {}}}, "t")
    calls = {
        (Path(module.__file__ or "").name, node.lineno)
        for module in (schema, build, tables, controller_tables)
        for node in ast.walk(ast.parse(inspect.getsource(module)))
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "keys"
        and isinstance(node.func.value, ast.Name)
        and node.func.value.id == "r"
    }
    assert {name for name, _ in calls} == {
        "schema.py",
        "build.py",
        "tables.py",
        "controller_tables.py",
    }
    assert calls <= sites, f"key checks not reached: {sorted(calls - sites)}"
    for name, entry in controllers.REGISTRY.items():  # options of every controller
        assert set(entry.options) <= seen.get(f"options.{name}.", set()), name
    return seen


def test_every_key_of_the_schema_is_in_the_template(monkeypatch: pytest.MonkeyPatch) -> None:
    text = template_text()
    missing = []
    for where, keys in schema_keys(monkeypatch).items():
        for key in keys:
            as_key = re.compile(rf"(?m)(^#[:~]? |[{{,] |^#: +){re.escape(key)} = ")
            as_table = re.compile(rf"(?m)^#[:~]? \[+(?:[\w-]+\.)*{re.escape(key)}(?:\.[\w-]+)*\]+")
            if not (as_key.search(text) or as_table.search(text)):
                missing.append(f"{where}{key}")
    assert not missing, f"not in template.toml: {missing}"


def tables_at(data: Any, where: str) -> list[dict[str, Any]]:
    """The tables of a parsed file at a key path such as ``reference[].segments[].``."""
    found = [data]
    for part in [p for p in re.split(r"\.(?![^\[]*\])", where.rstrip(".")) if p]:
        name, many = part.removesuffix("[]"), part.endswith("[]")
        found = [t[name] for t in found if isinstance(t, dict) and name in t]
        if many:
            found = [t for entries in found for t in entries]
    return [t for t in found if isinstance(t, dict)]


# Key paths whose keys the template names elsewhere, not in that table: per-channel and
# per-state tables (an example uses a few), a spread's one-of form, the cases' own disturbance
# and noise (the form of [disturbance] and [noise]), and tuning ranges (the guards and the LQR
# weights have no default range).
PARTLY_SHOWN = re.compile(
    r"^(?:.*\.(?:bias|variance)\.|montecarlo\.(?:vehicle|initial)\.\w+\.|montecarlo\.initial\."
    r"|cases\[\]\.(?:disturbance|noise)\..*|tune\..+)$"
)
# pd takes no options; the weights of the LQR and the MPCs have no range a file can give; a
# gust's length and the turbulence's w20 are the one-of alternatives of rise and intensity
# (named in a comment: an example with both would be refused).
NOT_SHOWN = {"options.pd", "tune.lqr", "tune.mpc", "tune.mpc-path", "tune.nmpc",
             "wind.gust[].length", "wind.dryden.w20"}  # fmt: skip


def test_every_table_of_the_template_shows_all_its_keys(monkeypatch: pytest.MonkeyPatch) -> None:
    data = tomllib.loads(uncommented(template_text(), examples=True))
    data |= path_example(template_text())
    missing = []
    for where, keys in schema_keys(monkeypatch).items():
        if PARTLY_SHOWN.match(where):
            continue
        present = {key for table in tables_at(data, where) for key in table}
        missing += [f"{where}{key}" for key in sorted(keys - present)]
    missing = [key for key in missing if key not in NOT_SHOWN]
    assert not missing, f"not in their table of template.toml: {missing}"


def test_every_key_of_the_schema_is_in_the_doc(monkeypatch: pytest.MonkeyPatch) -> None:
    doc = DOC.read_text(encoding="utf-8")
    spans = set(re.findall(r"`([^`\n]+)`", doc))
    missing = [
        f"{where}{key}"
        for where, keys in schema_keys(monkeypatch).items()
        for key in keys
        if key not in spans and f"[{where}{key}]" not in spans
    ]
    assert not missing, f"not in docs/scenario-format.md: {missing}"


def test_readme_links_the_format() -> None:
    assert "(docs/scenario-format.md)" in (ROOT / "README.md").read_text(encoding="utf-8")


def test_show_template_prints_the_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "--template"]) == 0
    assert capsys.readouterr().out == template_text()
    shipped = ROOT / "src" / "quadtrack" / "scenarios" / "template.toml"
    assert template_text() == shipped.read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["show"], "one of the arguments name --template is required"),
        (["show", "I", "--template"], "argument --template: not allowed with argument name"),
    ],
    ids=["neither", "both"],
)
def test_show_takes_a_name_or_template(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
