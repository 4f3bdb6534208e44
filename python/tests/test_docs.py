"""The Python examples of docs/python.md run as written (from the repository's root; they write
nothing)."""
import os
import re
import subprocess
import sys

import pytest
from conftest import SOURCE_DIR

DOC = os.path.join(SOURCE_DIR, "docs", "python.md")
BLOCKS = re.findall(r"```python\n(.*?)```", open(DOC).read(), re.S)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_docs_python_block(index):
    p = subprocess.run([sys.executable, "-c", BLOCKS[index]], cwd=SOURCE_DIR,
                       capture_output=True, text=True)
    assert p.returncode == 0, f"docs/python.md block {index + 1}:\n{p.stderr}"


def test_there_are_blocks():
    assert len(BLOCKS) >= 2
