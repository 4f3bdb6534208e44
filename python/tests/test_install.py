"""The documented install in a fresh venv: `python3 -m venv --system-site-packages`, then
`pip install --no-build-isolation .` (Debian's setuptools and wheel, offline: --no-index),
import, and the README's Python example. It builds the module again (setup.py runs CMake), in
this test's temporary folder: label slow (tests/CMakeLists.txt)."""
import os
import re
import subprocess

from conftest import SOURCE_DIR


def readme_python_example():
    text = open(os.path.join(SOURCE_DIR, "README.md")).read()
    section = text[text.index("\n## Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_fresh_venv_install_and_readme_example(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)],
                   check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SMLC_CLI")}
    env["SMLC_SETUPTOOLS_BUILD_DIR"] = str(tmp_path / "build")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    py = str(venv / "bin" / "python")
    p = subprocess.run([py, "-m", "pip", "install", "--no-build-isolation", "--no-index",
                        "--disable-pip-version-check", SOURCE_DIR],
                       env=env, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    where = subprocess.run([py, "-c", "import smlc; print(smlc.__file__)"], env=env, cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert where.startswith(str(venv)), where  # the installed package, not the build tree's
    # The README's example, as a user runs it from the repository's root.
    r = subprocess.run([py, "-c", readme_python_example()], env=env, cwd=SOURCE_DIR,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "phase margin" in r.stdout
    # Nothing was written into the source tree by the install (its build went to tmp_path).
    assert not os.path.exists(os.path.join(SOURCE_DIR, "smlc.egg-info"))
    assert not os.path.exists(os.path.join(SOURCE_DIR, "python", "smlc.egg-info"))
