"""The README's snippets run as written.

Every shell and Python block marked `<!-- runnable -->` runs, in the README's order, in one folder
that holds a `build` link to this build and small PointMaze files named as the README names a
user's: `my_data.h5` (offline data) and `my_demos.h5` (10 demos). Training is shortened to a tiny
budget (the flags below are appended; the Python commands get the same as keyword arguments), so
what is checked is that every command, flag, function and keyword exists and the steps fit
together. The C++ blocks are checked against the examples that CI builds and runs.
"""
import os
import pathlib
import re
import subprocess
import sys

import pytest

SOURCE = pathlib.Path(os.environ.get("FIST_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[3]))
README = SOURCE / "README.md"
FIST = os.environ.get("FIST_EXECUTABLE", str(SOURCE / "build" / "fist"))

# Appended to a README command line that trains (the parser keeps a flag's last value).
SHORTER = {
    "build/fist train skills": "--steps 20 --quiet",
    "build/fist train distance": "--steps 20 --quiet",
    "build/fist finetune": "--epochs 1 --quiet",
}
# The same for the Python commands, as keyword arguments they take unless the snippet gives them.
PYTHON_SHORTER = """
import fist as _fist
def _shorter(function, **tiny):
    def call(*args, **kwargs):
        return function(*args, **{**tiny, **{k: v for k, v in kwargs.items() if k not in tiny}})
    return call
_fist.train_skills = _shorter(_fist.train_skills, steps=20, quiet=True)
_fist.train_distance = _shorter(_fist.train_distance, steps=20, quiet=True)
_fist.finetune = _shorter(_fist.finetune, epochs=1, quiet=True)
"""


def blocks(language=None):
    """(language, text, runnable) of every fenced block of the README, in order."""
    lines = README.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if not m or not m.group(1):
            i += 1
            continue
        runnable = i > 0 and lines[i - 1].strip() == "<!-- runnable -->"
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if language is None or m.group(1) in language:
            out.append((m.group(1), "\n".join(lines[i + 1:j]), runnable))
        i = j + 1
    return out


def test_the_readme_is_short():
    assert len(README.read_text().splitlines()) <= 300


def test_every_runnable_snippet_runs_in_order(tmp_path):
    runnable = [(lang, text) for lang, text, run in blocks() if run]
    assert any(lang in ("sh", "bash") for lang, _ in runnable), "no runnable shell snippet"
    assert any(lang == "python" for lang, _ in runnable), "no runnable Python snippet"
    (tmp_path / "build").symlink_to(pathlib.Path(FIST).resolve().parent)
    env = dict(os.environ, OMP_NUM_THREADS="1")

    def run(command, what):
        r = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{what} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"

    # The user's files: a little PointMaze data from the Left task's blocked maze, and 10 demos.
    run([FIST, "maze", "data", "--out", "my_data.h5", "--transitions", "30000", "--quiet"], "making my_data.h5")
    run([FIST, "maze", "demos", "--region", "left", "--out", "my_demos.h5"], "making my_demos.h5")
    for lang, text in runnable:
        if lang == "python":
            run([sys.executable, "-c", PYTHON_SHORTER + text], "the Python snippet:\n" + text)
            continue
        for line in text.splitlines():
            line = line.split("  #")[0].strip()
            if not line or line.startswith("#"):
                continue
            for prefix, extra in SHORTER.items():
                if line.startswith(prefix + " "):
                    line += " " + extra
            run(["bash", "-c", line], "README line: " + line)


def test_the_cpp_snippets_are_lines_of_the_examples_ci_builds():
    example_lines = set()
    for path in (SOURCE / "examples" / "cpp").rglob("*"):
        if path.is_file() and (path.suffix in (".cpp", ".h", ".txt") or path.name == "CMakeLists.txt"):
            example_lines.update(line.strip() for line in path.read_text().splitlines())
    checked = 0
    for lang, text, _ in blocks(("cpp", "cmake")):
        for line in text.splitlines():
            line = line.strip()
            if not line or line.startswith("//") or line.startswith("#") and lang == "cmake":
                continue
            assert line in example_lines, f"README {lang} line not in examples/cpp: {line}"
            checked += 1
    assert checked > 0


def page_rows(page):
    """{(variant, method): (held-out success, development success)} of a results page's
    held-out-beside-development table, as the page writes them ("0.97 +- 0.02")."""
    lines = page.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("### Held-out seeds beside the development seeds"))
    header = [c.strip() for c in lines[start + 2].strip("|").split("|")]
    held, dev = header.index("success, held-out"), header.index("success, development")
    rows = {}
    for line in lines[start + 4:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[(cells[0], cells[1])] = (cells[held], cells[dev])
    return rows


def test_the_results_table_gives_the_numbers_of_the_pages_it_links():
    """A row of "Results at a glance" that links a generated results page gives that page's numbers:
    our FIST's and the named best method's success on the held-out seeds, each with its development
    seeds' number beside it."""
    checked = 0
    section = README.read_text().split("## Results at a glance", 1)[1].split("\n## ", 1)[0]
    for line in section.splitlines():
        link = re.search(r"\]\((docs/results/[^)]+/results\.md)\)", line)
        if not line.startswith("| ") or not link:
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        variant = cells[0].split()[-1].lower()
        rows = page_rows(SOURCE / link.group(1))
        numbers = lambda cell: [n.replace("±", "+-") for n in re.findall(r"\d\.\d\d ± \d\.\d\d", cell)]
        best = re.search(r"`([a-z0-9-]+)`", cells[3]).group(1)
        for method, cell in (("fist", cells[2]), (best, cells[3])):
            assert numbers(cell) == list(rows[(variant, method)]), (line, method, rows[(variant, method)])
            checked += 1
    assert checked > 0, "no row of the results table links a generated results page"
