#!/usr/bin/python3
"""Runs the shell examples of README.md's usage section and of docs/*.md as a test.

Every line inside a fenced code block (```sh, ```bash, ```console or ```) that starts with
`./build/smlc ` or `smlc ` is an example: the binary is rewritten to the build's smlc, the line
runs with `sh -c` in a scratch folder holding `scenarios/` (a link to the source tree's), in
document order (later examples may read what earlier ones wrote), and a non-zero exit fails the
test unless the line ends with `# exit N` naming that code. To stay quick, `smlc reproduce`
examples run with `--only fig2to4` (the figure that runs no simulation) and `--no-plots`.

usage: docs_examples.py SOURCE_DIR SMLC_BINARY
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile


def blocks(text):
    """Lines of fenced code blocks, with their line numbers."""
    fence_open = False  # inside any fenced block
    shell = False  # ... of a shell language (or none given)
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("```"):
            if fence_open:
                fence_open = shell = False
            else:
                fence_open = True
                shell = stripped[3:].strip() in ("", "sh", "bash", "console", "shell")
            continue
        if shell:
            yield number, line


def usage_section(readme):
    """README.md from `## Usage` to the next `## ` heading, blanked elsewhere (line numbers
    stay those of the file)."""
    m = re.search(r"^## Usage\n(.*?)(?=^## )", readme, re.S | re.M)
    if not m:
        return ""
    return "\n" * readme[: m.start(1)].count("\n") + m.group(1)


def examples(source_dir):
    docs = [("README.md", usage_section(open(os.path.join(source_dir, "README.md")).read()))]
    docs_dir = os.path.join(source_dir, "docs")
    for name in sorted(os.listdir(docs_dir)):
        if name.endswith(".md"):
            docs.append(("docs/" + name, open(os.path.join(docs_dir, name)).read()))
    for doc, text in docs:
        for number, line in blocks(text):
            command = line.strip()
            if command.startswith("$ "):
                command = command[2:]
            if not (command.startswith("./build/smlc ") or command.startswith("smlc ")
                    or command in ("smlc", "./build/smlc")):
                continue
            yield doc, number, command


def prepare(command, binary):
    """(command to run, expected exit code)."""
    expected = 0
    m = re.search(r"\s#\s*exit\s+(\d+)", command)
    if m:
        expected = int(m.group(1))
    command = re.sub(r"\s#.*$", "", command).strip()
    command = re.sub(r"^(\./build/smlc|smlc)\b", "'" + binary + "'", command)
    if re.search(r"\sreproduce\b", command):
        command = re.sub(r"\s--only\s+\S+", "", command) + " --only fig2to4 --no-plots"
    return command, expected


def main():
    source_dir, binary = sys.argv[1], os.path.abspath(sys.argv[2])
    scratch = tempfile.mkdtemp(prefix="smlc_docs_examples_")
    failures = 0
    ran = 0
    try:
        os.symlink(os.path.join(source_dir, "scenarios"), os.path.join(scratch, "scenarios"))
        for doc, number, original in examples(source_dir):
            command, expected = prepare(original, binary)
            r = subprocess.run(["sh", "-c", command], cwd=scratch, capture_output=True,
                               text=True, timeout=300)
            ran += 1
            ok = r.returncode == expected
            print(("ok  " if ok else "FAIL") + f" {doc}:{number}: {original}")
            if not ok:
                failures += 1
                print(f"     exit {r.returncode}, expected {expected}")
                for line in (r.stdout + r.stderr).strip().splitlines()[-10:]:
                    print("     | " + line)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"{ran} examples, {failures} failed")
    if ran == 0:
        print("no examples found: the extraction is broken")
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
