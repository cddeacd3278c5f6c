"""validation.studies.phase_diagram: the bisection on the kind and the collection of a study's
finished points from its store (the full study itself takes hours: scripts/full_phase_diagram.py).
"""

import pytest

from validation.engine.sweep import Sweeper
from validation.studies.phase_diagram import (
    PHASE_STUDY,
    _bisect,
    phase_diagram_markdown,
    phase_diagram_study,
)


def _kinds(border, below="VB"):
    """A synthetic classification: ``below`` under ``border``, TB above."""
    return lambda lam: below if lam < border else "TB"


def test_bisection_brackets_the_border_to_the_tolerance():
    lam, (lo, hi), evals, why = _bisect(_kinds(11.37), 9.0, 3.0, 0.05, 4)
    assert why == "" and lo < 11.37 <= hi and hi - lo <= 0.1
    assert lam == pytest.approx(11.37, abs=0.05)
    assert [e["kind"] for e in evals[:2]] == ["VB", "TB"]


def test_bisection_widens_and_reports_a_closed_band():
    lam, (lo, hi), _, _ = _bisect(_kinds(17.2), 9.0, 3.0, 0.05, 4)  # 9 -> 12 -> 18 (widened)
    assert lam == pytest.approx(17.2, abs=0.05)
    lam, _, evals, why = _bisect(_kinds(5.0), 9.0, 3.0, 0.05, 4)  # TB at the start
    assert lam is None and "a VB band, if any, ends below it" in why and len(evals) == 1
    lam, _, _, why = _bisect(lambda lm: "undetermined", 9.0, 3.0, 0.05, 4)
    assert lam is None and "undetermined" in why


@pytest.mark.slow
def test_finished_points_come_from_the_store(tmp_path):
    """One Ca computed into a store (p = 6, 8 strain units: undetermined, a real task); a study
    over two Ca with finished_only takes it and lists the other as missing, computing nothing of
    the full equations."""
    st = dict(PHASE_STUDY, cas=(10.0,), degree=6, check_degree=6, lam_lo=11.0, t_max=8.0,
              lam_tol=1.0)
    with Sweeper(store=tmp_path / "s", serial=True, progress=False) as sw:
        done = phase_diagram_study(0.43, sweeper=sw, settings=st)
    with Sweeper(store=tmp_path / "s", serial=True, progress=False) as sw:
        got = phase_diagram_study(0.43, sweeper=sw, settings=dict(st, cas=(10.0, 30.0)),
                                  finished_only=True)
        assert sw.stats["computed"] == 0
    assert got["missing"] == [30.0]
    [row] = got["vb_tb_points"]
    assert row["current_code"] is True
    assert {k: row[k] for k in ("lambda", "reason")} == \
        {k: done["vb_tb_points"][0][k] for k in ("lambda", "reason")}
    assert "Not finished (left out): Ca = 30" in phase_diagram_markdown(got)
