"""The notebook-style example of docs/ runs on a finished study and plots what the results say."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import REPO


def test_the_qp_example_plots_a_finished_study(client, service, finished_study, tmp_path):
    pytest.importorskip("matplotlib")
    study_id, _ = finished_study
    out = tmp_path / "qp.png"
    env = dict(os.environ, MPLBACKEND="Agg", GRANULAR_SERVER=service)
    run = subprocess.run([sys.executable, str(REPO / "docs" / "examples" / "qp_vs_size_span.py"),
                          study_id, "--out", str(out)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10000
    # The printed table holds each S with the stored q/p (one seed: its own mean).
    lines = {float(line.split()[0]): line.split() for line in run.stdout.splitlines()
             if line.strip() and line.split()[0].replace(".", "", 1).isdigit()}
    results = client.results(study_id)
    assert sorted(lines) == [r["size_span"] for r in results]
    for r in results:
        assert float(lines[r["size_span"]][1]) == pytest.approx(r["q_over_p"]["mean"], abs=5e-5)
