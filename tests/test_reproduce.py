"""``quadtrack reproduce`` writes every promised file and computes (not types) its verdicts."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from quadtrack.cli import main
from quadtrack.report.reproduce import PAPER_TABLE2, VERDICTS, ZERO_OVERSHOOT_PCT


def test_reproduce_writes_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert str((tmp_path / "report.html").resolve()) in out
    for stem in ("fig2_coupled", "fig2_literal", "fig3_positions", "fig4_angles", "fig5_altitude",
                 "fig6_angles", "fig7_altitude", "sliding_IV", "inputs_IV"):  # fmt: skip
        assert (tmp_path / f"{stem}.png").stat().st_size > 10_000
        assert (tmp_path / f"{stem}.svg").stat().st_size > 10_000
    results = json.loads((tmp_path / "results.json").read_text())
    smc = results["scenarios"]["I"]["smc-bs"]
    for signal in ("roll", "pitch", "yaw", "x", "y", "z"):
        assert smc[signal]["settling_time_s"] <= PAPER_TABLE2[signal]["smc-bs"][0]
    # Zero at the paper's printed precision (one decimal); the raw value here is about 1e-7 %.
    for signal in ("x", "y", "z"):
        assert smc[signal]["overshoot_pct"] < ZERO_OVERSHOOT_PCT
    literal = results["scenarios"]["I-paper-literal"]["smc-bs"]
    assert all(literal[s]["overshoot_pct"] < ZERO_OVERSHOOT_PCT for s in literal)
    assert set(results["versions"]) >= {"quadtrack", "numpy", "numba"}
    verdicts = {c["where"]: c["verdict"] for c in results["claims"]}
    assert set(verdicts.values()) <= set(VERDICTS)
    assert verdicts["Scenario I, coupled model"] == "refuted"
    assert verdicts["Scenario I, paper-literal eq. (6) reading"] == "reproduced"
    with (tmp_path / "table2_coupled.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 * 2 * 3
    html = (tmp_path / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 8 and "refuted" in html
    assert "impossible" in (tmp_path / "report.md").read_text()
    assert not list(tmp_path.glob(".*.tmp"))
