"""The results pages under docs/results/ are made from the result files committed beside them.

Each docs/results/<task>/<page>/ holds a results.md and results.png that `fist report` wrote from
docs/results/data/<task>/ (the result.json and per-start files of `fist reproduce`, no models or
data). Regenerating every page from that data gives the committed page, to the byte; the command
that does it is the first line of docs/results/<task>/<page>/command.txt.
"""
import os
import pathlib
import shlex
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("FIST_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[3]))
FIST = os.environ.get("FIST_EXECUTABLE", str(SOURCE / "build" / "fist"))
PAGES = sorted((SOURCE / "docs" / "results").glob("*/*/command.txt"))


def test_there_are_results_pages():
    assert PAGES, "no docs/results/<task>/<page>/command.txt"


@pytest.mark.parametrize("command_file", PAGES, ids=lambda p: f"{p.parent.parent.name}/{p.parent.name}")
def test_a_results_page_regenerates_from_its_committed_data(command_file, tmp_path):
    page = command_file.parent
    words = shlex.split(command_file.read_text().splitlines()[0])
    assert words[:2] == ["fist", "report"] and "--out-dir" in words, words
    out = words.index("--out-dir") + 1
    assert (SOURCE / words[out]).resolve() == page.resolve(), "the command writes another page"
    data = words[words.index("--work-dir") + 1]
    assert data.startswith("docs/results/data/"), data
    words[out] = str(tmp_path)
    done = subprocess.run([FIST] + words[1:], cwd=SOURCE, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for name in ("results.md", "results.png"):
        assert (tmp_path / name).read_bytes() == (page / name).read_bytes(), (
            f"{page / name} differs from what `{command_file.read_text().splitlines()[0]}` makes now: "
            "rerun it (from the repository's root) and commit the page")
