"""The repository as a newcomer finds it: a short README whose numbers are results/'s, a manual whose links resolve
and whose quoted tables are the generated files', results/ small and generated, no dates in code or configs."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
VERBATIM = re.compile(r"<!-- verbatim: (\S+) -->")
DATE = re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b|\btoday\b", re.IGNORECASE)


def pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def table_after(lines: list[str], start: int) -> list[str]:
    """The Markdown table that begins at ``lines[start]`` (its rows up to the first line that is not one)."""
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def broken_links(page: Path) -> list[str]:
    """The relative link targets of ``page`` that name no file (web links and anchors of the page itself skipped)."""
    return [target for target in LINK.findall(page.read_text())
            if not re.match(r"[a-z]+:", target) and not target.startswith("#")
            and not (page.parent / target.split("#")[0]).exists()]


def misquoted(page: Path, root: Path = ROOT) -> list[str]:
    """Each table after a ``<!-- verbatim: <file under root> -->`` marker must be rows of that file, word for word:
    the rows that are not, and the markers with no table."""
    lines, wrong = page.read_text().splitlines(), []
    for i, line in enumerate(lines):
        found = VERBATIM.search(line)
        if not found:
            continue
        source = root / found.group(1)
        quoted = table_after(lines, i + 1)
        have = set(source.read_text().splitlines()) if source.is_file() else set()
        if not quoted:
            wrong.append(f"{page.name}:{i + 1}: no table after the marker")
        wrong += [f"{page.name}: {row} is not in {found.group(1)}" for row in quoted if row not in have]
    return wrong


def test_the_readme_is_a_manual_of_at_most_150_lines_and_each_docs_page_at_most_250():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150
    long = {str(p.relative_to(ROOT)): n for p in (ROOT / "docs").rglob("*.md")
            if (n := len(p.read_text().splitlines())) > 250}
    assert not long, long


def test_the_readme_opens_with_the_install_and_run_and_the_test_commands():
    head = "\n".join((ROOT / "README.md").read_text().splitlines()[:40])
    assert "pip install -e . && python -m cep.train" in head
    assert 'pip install -e ".[test]" && python -m pytest' in head
    assert "python scripts/reproduce.py --seeds 0 1 2" in head
    assert "Nishant Mohanty" in head and "Suresh Sundaram" in head


def test_every_relative_link_of_the_readme_and_the_docs_resolves():
    broken = {str(page.relative_to(ROOT)): found for page in pages() if (found := broken_links(page))}
    assert not broken, broken


def test_the_link_check_sees_a_broken_link(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("[there](there.md) [web](https://example.org) [here](#here) [self](page.md#x)\n")
    assert broken_links(page) == ["there.md"]


def test_the_readme_headline_is_results_paper_headline():
    readme = (ROOT / "README.md").read_text().splitlines()
    headline = (ROOT / "results" / "paper" / "headline.md").read_text().splitlines()
    start = readme.index(headline[0])
    assert table_after(readme, start) == headline


def test_every_quoted_table_of_the_docs_is_its_generated_file_word_for_word():
    wrong = [w for page in pages() for w in misquoted(page)]
    assert not wrong, wrong
    assert sum(len(VERBATIM.findall(p.read_text())) for p in pages()) >= 3  # the check has tables to check


def test_the_quote_check_sees_a_changed_number_and_a_missing_table(tmp_path):
    (tmp_path / "made.md").write_text("| a | b |\n|---|---|\n| 1 | 2 |\n")
    page = tmp_path / "page.md"
    page.write_text("<!-- verbatim: made.md -->\n| a | b |\n|---|---|\n| 1 | 3 |\n\n<!-- verbatim: made.md -->\n\n")
    assert misquoted(page, tmp_path) == ["page.md: | 1 | 3 | is not in made.md", "page.md:6: no table after the marker"]


def test_the_deviation_count_of_the_readme_and_of_the_page_is_the_table_of_the_page():
    page = (ROOT / "docs" / "deviations.md").read_text()
    rows = [line for line in page.split("## Readings")[0].splitlines() if re.match(r"\| \d+ \|", line)]
    assert [int(line.split("|")[1]) for line in rows] == list(range(1, len(rows) + 1))
    assert f"in the **{len(rows)}** config values" in page
    assert f"deviates from the paper in {len(rows)} places" in (ROOT / "README.md").read_text()


def test_results_holds_at_most_80_generated_files_and_no_python():
    files = [p for p in (ROOT / "results").rglob("*") if p.is_file()]
    assert 0 < len(files) <= 80, len(files)
    assert not [p for p in files if p.suffix in (".py", ".pyc")]
    assert (ROOT / "results" / "paper" / "PROVENANCE.json").is_file()


def test_no_comment_in_the_package_or_the_configs_carries_a_date_or_today():
    dated = [f"{p.relative_to(ROOT)}:{n}" for p in [*(ROOT / "cep").rglob("*.py"), *(ROOT / "conf").rglob("*.yaml")]
             for n, line in enumerate(p.read_text().splitlines(), 1) if DATE.search(line)]
    assert not dated, dated


def test_the_deprecated_aliases_are_gone_and_the_licence_citation_and_changelog_exist():
    assert not [m for m in ("env", "sr2l", "planner") if (ROOT / "cep" / f"{m}.py").exists()]
    assert "MIT License" in (ROOT / "LICENSE").read_text()
    citation = (ROOT / "CITATION.cff").read_text()
    assert "Scaffolding Reflection in Reinforcement Learning" in citation and "Mohanty" in citation
    import tomllib

    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert f"## {version}" in (ROOT / "CHANGELOG.md").read_text()


@pytest.mark.slow
def test_the_configuration_page_is_what_the_schema_says():
    out = subprocess.run([sys.executable, "scripts/config_reference.py", "--check"], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
