"""Runs every code block of docs/guides.md and of each guide in docs/guides/, in order, from the
repository root, so the guides cannot go stale. Python blocks share one namespace per block; shell
blocks run in bash."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GUIDES = ROOT / "docs" / "guides.md"
TOPIC_GUIDES = sorted((ROOT / "docs" / "guides").glob("*.md"))
BLOCK = re.compile(r"```(python|sh)\n(.*?)```", re.DOTALL)


def blocks(guide=GUIDES):
    return [(m.group(1), m.group(2)) for m in BLOCK.finditer(guide.read_text())]


def test_the_guides_have_code():
    kinds = [kind for kind, _ in blocks()]
    assert kinds.count("python") >= 4 and kinds.count("sh") >= 1
    assert ROOT / "docs" / "guides" / "ssp.md" in TOPIC_GUIDES
    for guide in TOPIC_GUIDES:
        assert blocks(guide), f"{guide.name} has no code block to run"


@pytest.mark.parametrize("guide", [GUIDES, *TOPIC_GUIDES], ids=lambda path: path.name)
def test_every_code_block_of_the_guides_runs(monkeypatch, guide):
    monkeypatch.chdir(ROOT)
    for number, (kind, code) in enumerate(blocks(guide), start=1):
        if kind == "python":
            exec(compile(code, f"{guide.name} block {number}", "exec"), {"__name__": "__guide__"})
        else:
            completed = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=ROOT, capture_output=True, text=True)
            assert completed.returncode == 0, f"block {number} failed:\n{completed.stdout}\n{completed.stderr}"
