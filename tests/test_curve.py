from cep.runs.curve import training_curve


def test_a_training_curve_is_written_with_and_without_take_overs(tmp_path):
    rows = [{"episode": k, "reward_per_step": -0.1 * k, "escaped": k % 2 == 0, "captured": k % 2 == 1,
             "timed_out": False} for k in range(1, 31)]
    plain = training_curve(rows, tmp_path / "a.png", "IAC")
    sr2l = training_curve([{**r, "takeover_rate": 0.5} for r in rows], tmp_path / "b.png", "SR2L")
    for path in (plain, sr2l):
        assert path.is_file() and path.stat().st_size > 10_000 and path.read_bytes()[:4] == b"\x89PNG"
    assert sr2l.read_bytes() != plain.read_bytes()
