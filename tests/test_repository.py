"""The repository as a newcomer finds it: a short README whose numbers are results/'s, a manual whose links resolve
and whose quoted tables are the generated files', results/ small and generated, no dates in code or configs."""

import re
import subprocess
import sys
from decimal import ROUND_HALF_UP, Decimal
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


def tables(lines: list[str]) -> list[list[str]]:
    """Every whole Markdown table of ``lines``: each run of consecutive table rows."""
    return [table_after(lines, i) for i, line in enumerate(lines)
            if line.startswith("|") and (i == 0 or not lines[i - 1].startswith("|"))]


def misquoted(page: Path, root: Path = ROOT) -> list[str]:
    """Each table after a ``<!-- verbatim: <file under root> -->`` marker must be a whole table of that file, word for
    word: every row, in order. The markers whose table is not, and the markers with no table."""
    lines, wrong = page.read_text().splitlines(), []
    for i, line in enumerate(lines):
        found = VERBATIM.search(line)
        if not found:
            continue
        source = root / found.group(1)
        quoted = table_after(lines, i + 1)
        whole = tables(source.read_text().splitlines()) if source.is_file() else []
        if not quoted:
            wrong.append(f"{page.name}:{i + 1}: no table after the marker")
        elif quoted not in whole:
            wrong.append(f"{page.name}:{i + 1}: the table is not one of {found.group(1)}'s, whole and in order")
    return wrong


#: a result's number in prose: a decimal, or a whole number read as a percentage or a ratio (``85%``, ``15x``)
PROSE_NUMBER = re.compile(r"(?<![\w.\-/'])-?\d+(?:,\d{3})*(?:\.\d+)?(?=x\b|%|[^\w/.]|\.\D|\.$|$)")
#: a file a page cites: a path under results/, or a path at a commit of main (``d3bb745:README.md``)
CITED_AT_COMMIT = re.compile(r"\b([0-9a-f]{7,40}):([\w./\-]+)")
CITED_RESULT = re.compile(r"\bresults/[\w./\-]*\w")


def cited_texts(page: Path, root: Path = ROOT) -> list[str]:
    """The texts of the result files ``page`` cites: its links and paths under results/ (a folder: its files) and
    its ``<commit>:<path>`` files."""
    text, paths = page.read_text(), set()
    for target in [*CITED_RESULT.findall(text), *LINK.findall(text)]:
        for base in (root, page.parent):
            path = (base / target.split("#")[0]).resolve()
            if path.is_relative_to(root / "results") and path.exists():
                paths |= {q for q in path.rglob("*") if q.is_file()} if path.is_dir() else {path}
    texts = [p.read_text(errors="ignore") for p in sorted(paths) if p.suffix in (".json", ".csv", ".md")]
    for commit, path in set(CITED_AT_COMMIT.findall(text)):
        shown = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=root, capture_output=True, text=True,
                               errors="ignore")
        texts += [shown.stdout] if shown.returncode == 0 else []
        if shown.returncode == 0 and path.endswith("/"):  # a folder at that commit: its files
            names = subprocess.run(["git", "ls-tree", "-r", "--name-only", commit, path], cwd=root,
                                   capture_output=True, text=True, errors="ignore").stdout.split()
            texts += [subprocess.run(["git", "show", f"{commit}:{n}"], cwd=root, capture_output=True, errors="ignore",
                                     text=True).stdout for n in names]
    return texts


def half_up(value: float, places: int) -> Decimal:
    """``value`` rounded as a reader rounds it (1.815 to 1.82), not as binary floating point does."""
    return Decimal(repr(round(value, 12))).quantize(Decimal(1).scaleb(-places), ROUND_HALF_UP)


def unsourced_numbers(page: Path, root: Path = ROOT) -> list[str]:
    """The numbers of ``page``'s prose and tables (not its code, comments or verbatim tables, which
    :func:`misquoted` checks whole) that report a result (a decimal, or a whole number followed by % or x; not one
    after =, <= or >=, a setting or a target) and are in none of the files it cites: neither as written, nor as a
    value of the file at the number's precision, nor as a rate of the file times 100."""
    values = set()
    for text in cited_texts(page, root):  # as written, and with thousands' separators dropped (44,150)
        for found in re.findall(r"\d+(?:\.\d+)?(?:e-?\d+)?", text + re.sub(r"(?<=\d),(?=\d{3})", "", text)):
            if float(found) < 1e9:  # counts and ids beyond are no result a page quotes
                values |= {float(found), -float(found)}
    wrong, code, quoted = [], False, False
    for n, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            code = not code
        quoted = bool(VERBATIM.search(line)) or (quoted and line.startswith("|"))  # checked whole, by misquoted
        if code or quoted or line.startswith(("<!--", "```")) or re.fullmatch(r"\|[ :|-]+\|", line):
            continue
        line = re.sub(r"\]\([^)]*\)", "]", re.sub(r"`[^`]*`", "", line))
        for found in PROSE_NUMBER.finditer(line):
            token, after = found.group().replace(",", ""), line[found.end():found.end() + 1]
            if "." not in token and after not in ("%", "x"):
                continue
            if re.search(r"(=|<=|>=|<|>) ?$", line[:found.start()]):  # a setting or a target, not a result
                continue
            places, number = len(token.partition(".")[2]), Decimal(token)
            if not any(half_up(v, places) == number or half_up(100 * v, places) == number for v in values):
                wrong.append(f"{page.relative_to(root)}:{n}: {found.group()}")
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
    # right for a CPU machine as written (PyPI's torch on Linux is the CUDA build), and CI installs the same way
    cpu_torch = "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"
    assert head.count(cpu_torch) == 2 and "Python >= 3.11" in head
    assert cpu_torch.replace("pip install", "pip install --quiet") in (ROOT / ".ci" / "run").read_text()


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


def test_the_quote_check_sees_a_changed_number_a_dropped_or_moved_row_and_a_missing_table(tmp_path):
    (tmp_path / "made.md").write_text("| a | b |\n|---|---|\n| 1 | 2 |\n| 3 | 4 |\n")
    page = tmp_path / "page.md"
    head = "| a | b |\n|---|---|\n"
    page.write_text(f"<!-- verbatim: made.md -->\n{head}| 1 | 2 |\n| 3 | 4 |\n")
    assert misquoted(page, tmp_path) == []
    for body in ("| 1 | 2 |\n| 3 | 5 |\n", "| 1 | 2 |\n", "| 3 | 4 |\n| 1 | 2 |\n"):  # changed, dropped, moved
        page.write_text(f"<!-- verbatim: made.md -->\n{head}{body}")
        assert misquoted(page, tmp_path) == ["page.md:1: the table is not one of made.md's, whole and in order"]
    page.write_text("<!-- verbatim: made.md -->\n\n")
    assert misquoted(page, tmp_path) == ["page.md:1: no table after the marker"]


def test_every_number_of_the_results_prose_is_in_a_file_the_page_cites():
    wrong = [w for page in [ROOT / "README.md", ROOT / "docs" / "deviations.md",
                            *sorted((ROOT / "docs" / "results").glob("*.md"))] for w in unsourced_numbers(page)]
    assert not wrong, wrong


def test_the_number_check_sees_a_number_of_no_cited_file(tmp_path):
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "made.json").write_text('{"escape_rate": 0.8861, "steps": 73.24}')
    page = tmp_path / "page.md"
    (tmp_path / "made.md").write_text("| a |\n| 99.9 |\n")
    page.write_text("From [made](results/made.json): 88.6% and 73.2 steps, 15 cells, k_b = 1.5.\n"
                    "<!-- verbatim: made.md -->\n| a |\n| 99.9 |\n")
    assert unsourced_numbers(page, tmp_path) == []
    page.write_text("From [made](results/made.json): 88.7% and 12x; `99.9` is code.\n| 73.3 | a table of its own |\n")
    assert unsourced_numbers(page, tmp_path) == ["page.md:1: 88.7", "page.md:1: 12", "page.md:2: 73.3"]


def test_the_deviation_count_of_the_readme_and_of_the_page_is_the_table_of_the_page():
    page = (ROOT / "docs" / "deviations.md").read_text()
    first = tables(page.splitlines())[0]  # the deviations; the re-measured rows quoted below it repeat numbers
    rows = [line for line in first if re.match(r"\| \d+ \|", line)]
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


def commands_of(page: Path) -> list[tuple[str, list[str]]]:
    """The cep commands of a commands page: (entry point, the overrides of its first job): Hydra's own keys left out,
    a swept key at its first value."""
    import shlex

    found = []
    for line in page.read_text().splitlines():
        if not line.startswith("python -m cep."):
            continue
        words = shlex.split(line, comments=True)
        overrides = [w.split(",")[0] for w in words[3:] if w != "-m" and not w.startswith(("hydra.", "hydra/"))]
        found.append((words[2].removeprefix("cep."), overrides))
    return found


def test_the_reproduction_s_recorded_commands_compose_as_written(compose):
    commands = commands_of(ROOT / "results" / "paper" / "commands.md")
    assert {entry for entry, _ in commands} == {"train", "evaluate"} and len(commands) >= 30
    for entry, overrides in commands:
        compose(*overrides, entry=entry)  # a key or a choice that no longer exists raises here, by name


#: a path of the machine a file was made on: the roots of this project's machines and of the usual others
MACHINE_PATH = re.compile(r"(?<![\w.])/(?:work|home|root|tmp|Users|mnt|scratch|opt)/[\w.\-]+")


def test_no_committed_result_page_or_readme_holds_a_machine_s_path():
    files = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")),
             *sorted(p for p in (ROOT / "results").rglob("*") if p.suffix in (".json", ".md", ".csv", ".yaml"))]
    found = {str(p.relative_to(ROOT)): hits for p in files if (hits := MACHINE_PATH.findall(p.read_text()))}
    assert not found, found
    assert MACHINE_PATH.findall('"model": "/work/main/outputs/x"') == ["/work/main"]  # the check sees one
