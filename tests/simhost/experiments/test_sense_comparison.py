"""simhost.experiments.sense_comparison and sense_sweep: the correlations against a naive oracle, the
sweep's cells, and `senses-compare` on committed data and on bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol.helpers.cli_errors import UsageError
from simhost.experiments.sense_comparison import average_ranks, compare, pearson, spearman
from simhost.experiments.sense_sweep import distinct_senses, senses_key, summarise, sweep_cells, table_cells
from simhost.senses.settings import named_senses

ROOT = Path(__file__).resolve().parents[3]
BENCH = ROOT / "docs" / "results-data" / "bench_gl"


def naive_spearman(x: list[float], y: list[float]) -> float | None:
    """Spearman's rho by its definition over every pair's ranks (average ranks for ties)."""
    def ranks(v):
        return [sum(1 for w in v if w < a) + (sum(1 for w in v if w == a) + 1) / 2 for a in v]
    rx, ry = ranks(x), ranks(y)
    mx, my = sum(rx) / len(rx), sum(ry) / len(ry)
    num = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    den = math.sqrt(sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry))
    return None if den == 0 else num / den


@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=3, max_size=12))
@settings(max_examples=200, deadline=None)
def test_spearman_is_the_definition(pairs) -> None:
    x, y = [float(a) for a, _ in pairs], [float(b) for _, b in pairs]
    expected = naive_spearman(x, y)
    got = spearman(x, y)
    assert (got is None) == (expected is None)
    if got is not None:
        assert got == pytest.approx(expected, abs=1e-4)


def test_known_values() -> None:
    assert list(average_ranks([3.0, 1.0, 3.0, 2.0])) == [3.5, 1.0, 3.5, 2.0]
    assert spearman([1, 2, 3, 4], [10, 20, 30, 400]) == 1.0 and pearson([1, 2, 3, 4], [10, 20, 30, 400]) < 1.0
    assert spearman([1, 2, 3], [3, 2, 1]) == -1.0
    assert spearman([1, 2], [1, 2]) is None and pearson([1, 1, 1], [1, 2, 3]) is None


def test_a_bench_compared_with_itself_agrees_everywhere() -> None:
    from simhost.experiments.results_log import read_lines

    lines = read_lines(BENCH / "trials.jsonl")
    result = compare(lines, lines)
    assert set(result) == {"discrete", "velocity"}
    for r in result.values():
        assert r["episodes"] == 105
        assert all(v["ideal"] == v["typical"] for v in r["table"].values())
        assert r["correlations"]["variants_sr"]["spearman"] in (1.0, None)


def test_the_sweep_runs_each_setting_once_and_the_table_names_each_sense() -> None:
    for motor in ("discrete", "velocity"):
        cells = sweep_cells(motor)
        keys = [senses_key(s.changes()) for s in distinct_senses(cells)]
        assert len(keys) == len(set(keys)) < len(cells)  # shared zeros run once
        table = table_cells(motor)
        assert table[0].senses == named_senses("typical", motor)
        assert {c.value for c in table if c.axis == "alone"} == {"odometry", "bumpers", "camera", "actuation"}
        for cell in cells:
            cell.senses.check_motor(motor)  # every cell applies to its robot


def test_summarise_groups_lines_by_their_senses() -> None:
    cells = sweep_cells("discrete")
    noisy = next(c for c in cells if c.axis == "pixel noise" and c.value == 0.1)
    lines = [{"motor": "discrete", "senses": noisy.senses.changes(), "trial": t, "success": t == 2, "spl": 0.5 * (t == 2),
              "collisions": 3} for t in (1, 2)] + \
            [{"motor": "discrete", "senses": {}, "trial": 1, "success": True, "spl": 0.9, "collisions": 0}]
    rows = {(r["axis"], r["value"]): r for r in summarise(lines, cells, "discrete")}
    assert rows[("pixel noise", 0.1)]["sr_first"] == 0.0 and rows[("pixel noise", 0.1)]["sr_last"] == 1.0
    assert rows[("ideal", "ideal")]["spl_first"] == 0.9 and rows[("pixel noise", 0.0)]["episodes"] == 1  # noise 0 is ideal
    assert rows[("gyro drift [deg/min]", 5)]["episodes"] == 0


def test_senses_compare_refuses_what_is_not_a_bench(tmp_path) -> None:
    from simhost.__main__ import main

    with pytest.raises(UsageError, match="no trials.jsonl"):
        main(["senses-compare", "--ideal", str(tmp_path), "--typical", str(BENCH), "--out", str(tmp_path / "o")])
    sweep = ROOT / "docs" / "results-data" / "sweep_house"
    with pytest.raises(UsageError, match="expected a bench directory"):
        main(["senses-compare", "--ideal", str(sweep), "--typical", str(BENCH), "--out", str(tmp_path / "o")])


def test_the_table_cells_are_ideal_and_the_one_in_one_out_table() -> None:
    for motor in ("discrete", "velocity"):
        cells = sweep_cells(motor, "table")
        assert [c.axis for c in cells[:2]] == ["ideal", "typical"] and cells[0].senses.changes() == {}
        assert cells[1:] == table_cells(motor)
        every = {senses_key(s.changes()) for s in distinct_senses(sweep_cells(motor))}
        assert {senses_key(s.changes()) for s in distinct_senses(cells)} <= every  # the same jobs, fewer of them
    with pytest.raises(ValueError, match="cells: expected one of all, table"):
        sweep_cells("discrete", "axes")
