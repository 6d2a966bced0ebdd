"""The project speaks only of itself: no words about how it was made in what a user reads or runs.

Checked: README.md, the changelog and the generated reports, docs/ (but the dated lab notes, which are the
measurement history on purpose and linked from no page a user starts at), src/, campaigns/, examples/, and what the
command line prints (every command's help, `list`, `check-gains`, a short `run`).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from contourfollow.cli.main import main

ROOT = Path(__file__).resolve().parents[3]

# what a user has no context for: numbered work periods, ticket numbers, closing notes, folders of the machine the
# work was done on, who did it
PROCESS = re.compile(
    r"\b(?:stage|session|sprint|phase|work period|iteration)s? \d+"
    r"|\b(?:issue|ticket|pr|pull request)s? #?\d+"
    r"|(?<![\w&#/(])#\d{1,5}\b(?![-\w])"
    r"|\bclosing notes?\b"
    r"|\b(?:sessions?|tickets?)\b"
    r"|\bshared vm\b|\bthis vm\b|\bworktrees?\b"
    r"|\bthe (?:lead|brief|ceo)\b"
    r"|(?<![\w.])/(?:work|tmp|home|root)/",
    re.IGNORECASE,
)

REPORTS = ["README.md", "CHANGELOG.md", "BENCHMARKS.md", "COMPARISON.md", "ROBUSTNESS.md", "MAPS.md"]
TREES = {"docs": ("*.md",), "src": ("*.py", "*.yaml", "*.yml", "*.md"), "campaigns": ("*",), "examples": ("*",)}
EXEMPT = {"docs/lab-notes.md"}


def _files() -> list[Path]:
    files = [ROOT / name for name in REPORTS if (ROOT / name).is_file()]
    for tree, patterns in TREES.items():
        for pattern in patterns:
            files += [p for p in (ROOT / tree).rglob(pattern) if p.is_file() and ".egg-info" not in str(p)]
    return sorted({p for p in files if p.relative_to(ROOT).as_posix() not in EXEMPT and p.suffix != ".png"})


def _hits(text: str, where: str) -> list[str]:
    return [f"{where}:{n}: {line.strip()}" for n, line in enumerate(text.splitlines(), 1) if PROCESS.search(line)]


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ("measured in session 11", True),
        ("Targets of issue 4", True),
        ("see #12", True),
        ("see the closing notes", True),
        ("on this shared VM", True),
        ("written to /tmp/out first", True),
        ("under /work/main", True),
        ("the lead tuned it", True),
        ("the colour #1f77b4 and the anchor (#10-the-papers-parameters)", False),
        ("a two-stage search; phase margin; the issue of lag", False),
        ("docs/theory.md section 8; erratum E4", False),
    ],
)
def test_the_pattern_finds_process_words_and_not_the_projects_own(text: str, found: bool) -> None:
    assert bool(PROCESS.search(text)) is found


def test_no_process_words_in_files() -> None:
    files = _files()
    assert len(files) > 100  # the trees were found
    hits = [h for p in files for h in _hits(p.read_text(errors="replace"), p.relative_to(ROOT).as_posix())]
    assert not hits, "\n".join(hits)


def test_the_lab_notes_are_linked_from_no_page_a_user_starts_at() -> None:
    starts = [ROOT / "README.md", ROOT / "docs" / "index.md", *(ROOT / "docs" / "guide").glob("*.md")]
    assert [p.name for p in starts if "lab-notes" in p.read_text()] == []
    assert "lab-notes" not in (ROOT / "mkdocs.yml").read_text().split("nav:")[1]


COMMANDS = ["demo", "list", "run", "check-gains", "replay", "sweep", "bench", "compare", "map-from-log", "ros-sim"]


def test_no_process_words_in_what_the_command_line_prints(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    printed = []
    for argv in [["--help"], *([c, "--help"] for c in COMMANDS)]:
        try:
            code = main(argv)
        except SystemExit as done:  # argparse's help exits
            code = done.code
        assert code in (0, None), argv
        printed.append(capsys.readouterr().out)
    for argv in (["list"], ["check-gains"], ["check-gains", "--preset", "paper-cf"]):
        assert main(argv) == 0, argv
        printed.append(capsys.readouterr().out)
    out = tmp_path / "run"
    assert main(["run", "straight-wall", "--duration", "5", "--no-plot", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    printed.append((captured.out + captured.err).replace(str(tmp_path), "OUT"))
    printed.append((out / "metrics.json").read_text())
    text = "\n".join(printed)
    assert "straight-wall" in text and "usage: contourfollow" in text
    hits = _hits(text, "output")
    assert not hits, "\n".join(hits)


#: the file name of the paper's reading notes, which users do not have (spelt in two parts so that a search of the
#: repository for it finds nothing, this test included)
READING_NOTES = "NOTES" + ".md"


def test_the_errata_are_cited_from_the_projects_own_docs() -> None:
    files = [*_files(), *(ROOT / "tests").rglob("*.py"), ROOT / "Makefile", ROOT / "mkdocs.yml"]
    cited = sorted(p.relative_to(ROOT).as_posix() for p in files if READING_NOTES in p.read_text(errors="replace"))
    assert cited == []
    assert "## Errata" in (ROOT / "docs" / "theory.md").read_text()
