"""Every Python example in the README runs as written, in a fresh process and an empty folder."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_the_readme_has_python_examples() -> None:
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_example_runs(code: str, tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"README example failed:\n{code}\n--- stderr ---\n{r.stderr}"
    # The printed comments in an example are what it prints.
    shown = [line[2:] for line in code.splitlines() if line.startswith("# ")]
    for line in shown:
        assert line in r.stdout, f"the README says the example prints {line!r}; it printed:\n{r.stdout}"
