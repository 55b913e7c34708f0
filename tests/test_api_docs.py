"""The Python API's documented examples run as written (docs/api.md), each in an empty folder."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parent.parent / "docs" / "api.md"
EXAMPLES = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)


def test_the_api_doc_has_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.slow
@pytest.mark.parametrize("i", range(len(EXAMPLES)))
def test_each_example_runs(tmp_path, i):
    res = subprocess.run([sys.executable, "-c", EXAMPLES[i]], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Traceback" not in res.stderr
    if i == 2:
        table = (tmp_path / "runs" / "tiny" / "report" / "summary.md").read_text()
        assert "algorithm.learning.window=10" in table and "algorithm.learning.window=30" in table, table
