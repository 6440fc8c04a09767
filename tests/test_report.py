import json


from cep.analysis.report import (ablation_rows, ablation_table, add_paired, collect_cells, convergence_episode,
                                 default_cell_table, first_episode_reaching, generalisation_table, headline,
                                 headline_table, markdown_table, paper_table1, shortfalls, table1_grid, table1_rows,
                                 write_table1)
from cep.runs.episodes import Episode
from cep.runs.records import write_rows


def fake_cell(folder, v, r, m, escape, capture=None, steps=90.0, n=1000, escaped=None):
    """A cell's evaluation.json; with ``escaped`` (one flag per seed 0, 1, ...) its episodes.csv too."""
    capture = 1 - escape if capture is None else capture
    folder.mkdir(parents=True)
    if escaped is not None:
        write_rows([Episode(k, 80, e, not e, False, -8.0).__dict__ for k, e in enumerate(escaped)],
                   folder / "episodes.csv")
    (folder / "evaluation.json").write_text(json.dumps({
        "agent": "x", "cell": {"pursuers": m, "speed_ratio": v, "sensing_ratio": r, "arena": {}},
        "metrics": {"escape_rate": escape, "escape_rate_ci95": [escape - 0.02, min(1.0, escape + 0.02)],
                    "capture_rate": capture, "timeout_rate": 1 - escape - capture, "mean_escape_steps": steps,
                    "mean_reward_per_step": -0.1, "episodes": n}}))


def test_paper_table_is_the_reference_copy():
    paper = paper_table1()
    assert len(paper) == 25
    assert paper[(1.0, 1.0, 50)] == {"escape_pct": 77.0, "escape_time": 199.2}
    assert paper[(1.5, 1.5, 30)] == {"escape_pct": 100.0, "escape_time": 100.4}


#: 40 paired episodes: the planner escapes the first 34; the policy 24 of those and 2 of the others (b = 2, c = 10)
PFM_ESCAPED = [True] * 34 + [False] * 6
POLICY_ESCAPED = [True] * 24 + [False] * 10 + [True] * 2 + [False] * 4


def test_table_from_fixture_sweeps(tmp_path):
    fake_cell(tmp_path / "sr2l" / "a", 1.0, 1.0, 50, 0.65, escaped=POLICY_ESCAPED)  # below PFM, beats the paper's 77?
    fake_cell(tmp_path / "sr2l" / "b", 1.5, 1.5, 30, 0.95, escaped=[True] * 40)  # below the paper's 100, tied with PFM
    fake_cell(tmp_path / "pfm" / "a", 1.0, 1.0, 50, 0.85, escaped=PFM_ESCAPED)
    fake_cell(tmp_path / "pfm" / "b", 1.5, 1.5, 30, 0.90, escaped=[True] * 39 + [False])
    results = {"sr2l": collect_cells(tmp_path / "sr2l"), "pfm": collect_cells(tmp_path / "pfm")}
    assert set(results["sr2l"]) == {(1.0, 1.0, 50), (1.5, 1.5, 30)}
    rows = add_paired(table1_rows(results))
    assert len(rows) == 50
    row = next(r for r in rows if r["agent"] == "sr2l" and (r["speed_ratio"], r["pursuers"]) == (1.0, 50)
               and r["sensing_ratio"] == 1.0)
    assert row["escape_pct"] == 65.0 and row["paper_sr2l_escape_pct"] == 77.0 and row["escape_time"] == 90.0
    # McNemar's exact test by hand: 2 of 12 discordant pairs, P(X <= 2) for Bin(12, 1/2) = 79 / 4096, doubled
    assert (row["only_ours"], row["only_pfm"], row["vs_pfm"]) == (2, 10, "below")
    assert row["p_vs_pfm"] == round(2 * 79 / 4096, 6)
    tied = next(r for r in rows if r["agent"] == "sr2l" and r["pursuers"] == 30 and r["speed_ratio"] == 1.5)
    assert (tied["only_ours"], tied["only_pfm"], tied["p_vs_pfm"], tied["vs_pfm"]) == (1, 0, 1.0, "tied")
    notes = shortfalls(rows)
    assert any("V'=1.5, R'=1.5, 30 pursuers: sr2l 95.0%" in n and "< paper 100%" in n for n in notes)
    assert any("V'=1, R'=1, 50 pursuers: sr2l 65.0% < pfm 85.0% (escaped only by sr2l 2, only by pfm 10 episodes; "
               "p = 0.039)" in n for n in notes)
    assert sum("not evaluated" in n for n in notes) == 23
    csv_path, md_path = write_table1(rows, tmp_path / "out", {"sr2l": "the policy", "pfm": "the planner"})
    md = md_path.read_text()
    assert "| 1, 1 |" in md and "65 (63-67) / 77" in md and "95 (93-97) / 100" in md and "90 / 199.2" in md
    assert "2 cells: 0 meet the paper's escape rate, 0 strictly above PFM, 1 tied, 1 strictly below, 2 have a " in md
    assert "| sr2l | - | 2 | 0 | 0 | 1 | 1 | 2 |" in md and "| pfm | - | 2 | 1 | - | - | - | 2 |" in md
    assert "- `sr2l`: the policy" in md and "## Where `pfm` falls short" not in md  # PFM is the reference
    assert csv_path.read_text().splitlines()[0].startswith("agent,seed,speed_ratio,sensing_ratio,pursuers,escape_pct")
    assert csv_path.read_text().splitlines()[0].endswith("only_ours,only_pfm,p_vs_pfm,vs_pfm")


def test_several_training_seeds_are_shown_as_mean_and_range_and_counted_per_seed(tmp_path):
    for seed, escape in ((0, 0.80), (1, 0.70)):
        fake_cell(tmp_path / f"sr2l{seed}" / "a", 1.0, 1.0, 50, escape, steps=90.0 + 10 * seed)
    fake_cell(tmp_path / "pfm" / "a", 1.0, 1.0, 50, 0.75)
    rows = table1_rows({"pfm": collect_cells(tmp_path / "pfm")})
    for seed in (0, 1):
        rows += table1_rows({"sr2l": collect_cells(tmp_path / f"sr2l{seed}")}, seed=seed)
    csv_path, md_path = write_table1(rows, tmp_path / "out")
    md = md_path.read_text()
    assert "## `sr2l` (training seeds 0, 1)" in md and "| 1, 1 | - / 100 |" in md
    assert "75.0 [70-80] / 77 | 95.0 / 199.2" in md
    assert "| sr2l | 0 | 1 | 1 | 0 | 0 | 0 | 1 |" in md and "| sr2l | 1 | 1 | 0 | 0 | 0 | 0 | 1 |" in md
    assert "Seed 0: 1 cells: 1 meet the paper's escape rate, 0 strictly above PFM" in md
    assert "Seed 1: 1 cells: 0 meet the paper's escape rate, 0 strictly above PFM" in md
    lines = csv_path.read_text().splitlines()
    assert sum(line.startswith("sr2l,1,1.0,1.0,50,70.0") for line in lines) == 1
    assert sum(line.startswith("pfm,,1.0,1.0,50,75.0") for line in lines) == 1


def test_the_headline_counts_strict_wins_and_losses_per_seed_with_an_interval_over_seeds(tmp_path):
    fake_cell(tmp_path / "pfm" / "a", 1.0, 1.0, 50, 0.85, escaped=PFM_ESCAPED)
    rows = table1_rows({"pfm": collect_cells(tmp_path / "pfm")})
    for seed, escape, escaped in ((0, 0.65, POLICY_ESCAPED), (1, 1.0, [True] * 40)):
        fake_cell(tmp_path / f"s{seed}" / "a", 1.0, 1.0, 50, escape, steps=80.0 + 10 * seed, escaped=escaped)
        rows += table1_rows({"sr2l": collect_cells(tmp_path / f"s{seed}")}, seed=seed)
    add_paired(rows)
    heads = headline(rows, (1.0, 1.0, 50), {"sr2l": "SR2L deployed", "pfm": "PFM"})
    sr2l, pfm = heads
    low, high = sr2l["mean_escape_pct_ci95"]
    assert sr2l["seeds"] == [0, 1] and sr2l["mean_escape_pct"] == 82.5 and 65.0 <= low < 82.5 < high <= 100.0
    # seed 1 escapes all 40: b = 6, c = 0, p = 2 / 64 < 0.05, strictly above; seed 0 is strictly below
    assert (sr2l["above"], sr2l["tied"], sr2l["below"]) == ([0, 1], [0, 0], [1, 0])
    assert (sr2l["default_escape_time"], sr2l["default_reward_per_step"]) == (85.0, -0.1)
    assert pfm["seeds"] == [] and pfm["above"] == [None] and pfm["mean_escape_pct"] == 85.0
    table = headline_table(heads)
    assert sr2l["seed_mean_escape_pct"] == [65.0, 100.0]  # each seed's mean over its cells
    assert table[2].startswith(
        f"| SR2L deployed | 2 | 82.5 ({low:.1f}-{high:.1f}) | 65.0 / 100.0 | 0 / 1 | 1 / 0 | 85.0 | -0.1000 |")
    assert table[3] == "| PFM | - | 85.0 | - | - | - | 90.0 | -0.1000 |"
    assert headline(rows, (1.0, 1.0, 50), {"sr2l": "x"}) == headline(rows, (1.0, 1.0, 50), {"sr2l": "x"})  # repeats


def test_the_default_cell_table_checks_the_reward_claim_per_seed(tmp_path):
    fake_cell(tmp_path / "pfm" / "a", 1.5, 1.5, 30, 0.99)
    fake_cell(tmp_path / "sr2l" / "a", 1.5, 1.5, 30, 1.0)
    rows = table1_rows({"pfm": collect_cells(tmp_path / "pfm")}) + table1_rows(
        {"sr2l": collect_cells(tmp_path / "sr2l")}, seed=2)
    next(r for r in rows if r["agent"] == "sr2l" and "escape_pct" in r)["reward_per_step"] = -0.2
    lines = default_cell_table(rows, (1.5, 1.5, 30))
    assert lines[0] == "# The default environment (V'=1.5, R'=1.5, 30 pursuers), 1000 paired episodes"
    assert "| paper SR2L | - | 100.0 | - | - | - | 100.4 | - | - |" in lines
    assert "| sr2l | 2 | 100.0 | 98-100 | 0.0 | 0.0 | 90.0 | -0.2 | - |" in lines
    assert lines[-1] == "- seed 2: SR2L deployed -0.2 vs PFM -0.1 reward per step: the paper's claim does not hold"
    assert default_cell_table(rows, (2.0, 2.0, 10)) == ["# The default environment (V'=2, R'=2, 10 pursuers): "
                                                        "not evaluated"]


def test_convergence_measures():
    rewards = [-1.0] * 100 + [-0.1] * 300  # a step change at episode 101
    # threshold -0.11: a window holding k episodes at -1 has mean -0.1 - 0.9 k / 50, within only for k = 0
    assert convergence_episode(rewards, window=50, tolerance=0.1) == 150
    assert convergence_episode(rewards[:60], window=50) is None
    evals = [{"episode": 25, "escape_rate": 0.5}, {"episode": 50, "escape_rate": 0.9}]
    assert first_episode_reaching(evals, 0.85) == 50 and first_episode_reaching(evals, 0.95) is None


def test_the_markdown_writer():
    assert markdown_table(["a", "b"], [[1, None], ["x", 2.5]]) == ["| a | b |", "|---|---|", "| 1 | - |",
                                                                    "| x | 2.5 |"]


def test_the_grid_is_the_papers():
    rows, pursuers = table1_grid()
    assert rows == [(1.0, 1.0), (1.0, 2.0), (1.5, 1.5), (2.0, 1.0), (2.0, 2.0)] and pursuers == [10, 20, 30, 40, 50]


def test_generalisation_table_lists_the_arenas_found():
    def result(kind, escape):
        return {"cell": {"arena": {"kind": kind}}, "metrics": {
            "escape_rate": escape, "escape_rate_ci95": [0, 1], "capture_rate": 1 - escape, "timeout_rate": 0.0,
            "mean_escape_steps": 50.0, "mean_reward_per_step": -0.1, "episodes": 300}}
    lines = generalisation_table({"sr2l": [result("circle", 0.9), result("star", 0.8)], "pfm": [result("star", 1.0)]})
    assert lines[0].endswith("(300 episodes each)")
    assert "| circle | 90.0 | 10.0 | 50.0 | - | - | - |" in lines
    assert "| star | 80.0 | 20.0 | 50.0 | 100.0 | 0.0 | 50.0 |" in lines


def test_ablation_rows_average_over_seeds():
    def run(escape, wall):
        return {"policy": "sr2l", "train": {"wall_s": wall}, "metrics": {
            "escape_rate": escape, "escape_rate_ci95": [0, 1], "capture_rate": 1 - escape, "timeout_rate": 0.0,
            "mean_escape_steps": 80.0, "mean_reward_per_step": -0.1, "episodes": 100}}
    rows = ablation_rows({"baseline": [run(0.9, 10.0), run(0.8, 20.0)], "empty": []})
    assert rows == [{"ablation": "baseline", "seeds": 2, "policy": "sr2l", "escape_pct": 85.0, "capture_pct": 15.0,
                     "escape_time": 80.0, "train_wall_s": 15.0}]
    assert ablation_table(rows, "T")[-1] == "| baseline | 2 | sr2l | 85.0 | 15.0 | 80.0 | 15.0 |"


def test_the_papers_precision():
    from cep.analysis.report import meets_paper

    row = {"paper_sr2l_escape_pct": 100.0, "escape_pct": 99.5, "escape_pct_ci95": [98.8, 99.8]}
    assert meets_paper(row)  # rounds to 100
    assert not meets_paper({**row, "escape_pct": 99.4})
    assert meets_paper({"paper_sr2l_escape_pct": 85.0, "escape_pct": 83.0, "escape_pct_ci95": [80.6, 85.2]})  # in CI
    half = {"paper_sr2l_escape_pct": 97.0, "escape_pct": 96.5, "escape_pct_ci95": [95.2, 96.9]}
    assert meets_paper(half)  # a half rounds up, not to the even 96
    assert not meets_paper({**half, "escape_pct": 96.4})
