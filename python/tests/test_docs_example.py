"""docs/python.md's planning example runs as written (from the repository root)."""

import os
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def test_the_planning_example_of_the_docs_runs(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    text = (REPO / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "docs/python.md has one Python example"
    code = blocks[0].replace('"tests/data/', f'"{REPO}/tests/data/')
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/python.md", "exec"), {})
    assert (tmp_path / "plan.png").stat().st_size > 10_000
    out = capsys.readouterr().out
    assert re.search(r"release -?\d+ m east", out) and "CEP50" in out
