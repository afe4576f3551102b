"""The README's Python agent runs as printed and is scored."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_agent_is_scored(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    agent = next(b for b in blocks if "imitgym.benchmark(" in b)
    assert len(agent.strip().splitlines()) <= 25
    scope: dict = {}
    exec(compile(agent, "README.md", "exec"), scope)
    report = scope["report"]
    s = report["tasks"]["box-goal"]["agents"]["modal-box"]
    assert s["scored_episodes"] == 2 and s["retrieval_error_percent"] == 0.0
    assert "modal-box" in capsys.readouterr().out


def test_the_readme_imitator_block_runs(capsys, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    block = next(b for b in blocks if "imitator=" in b)
    monkeypatch.chdir(README.parent)
    exec(compile(block, "README.md", "exec"), {})
    assert "(7,) arm7 ['joint1', 'joint2']" in capsys.readouterr().out
