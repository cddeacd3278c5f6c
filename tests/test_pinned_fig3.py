"""The stored Fig. 3 (data/full_fig3.json, ``python scripts/full_fig3.py``) pinned: the reduced
curves are recomputed in full (seconds), one full point is rerun by the same branch scan at
the stored degree, the flags follow from the stored tails and eigenvalues, and the docs print
the stored gaps."""

import json
import math
from pathlib import Path

import pytest

from reduced.units import eps_from_delta, kappa_bar_from_ca
from validation.studies.fig3 import fig3_grid
from validation.studies.reduced_points import reduced_branch_scan
from validation.studies.shape import TAIL_TOL

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "full_fig3.json"
#: Newton's stopping tolerance is relative 1e-8 in the residual; the inclination of the same
#: computation on this machine agrees to far better, other BLAS builds to about this
INCLINATION_REPRO = 1e-7


def _stored():
    with open(DATA) as fh:
        return json.load(fh)


def test_grid_and_flags_follow_from_the_stored_numbers():
    st = _stored()
    assert [c["delta"] for c in st["curves"]] == list(st["settings"]["deltas"])
    for cur in st["curves"]:
        lams = [p["lam"] for p in cur["points"]]
        assert lams == pytest.approx(fig3_grid(cur["delta"], cur["ca"], st["settings"]["n"]),
                                     rel=1e-12, abs=1e-12)
        for p in cur["points"]:
            if p["full"] is None:
                continue
            assert p["resolved"] == (p["tail"] <= TAIL_TOL)
            assert p["stable"] == (p["leading_eigenvalue"][0] < 0)


def test_reduced_curves_are_recomputed():
    for cur in _stored()["curves"]:
        kb = kappa_bar_from_ca(cur["ca"], eps_from_delta(cur["delta"]))
        lams = [p["lam"] for p in cur["points"]]
        for name, a4 in (("paper", False), ("area_f4", True)):
            rows = {r["lam"]: r["inclination"]
                    for r in reduced_branch_scan(cur["delta"], kb, lams, area_f4=a4)["rows"]}
            for p in cur["points"]:
                got = rows.get(p["lam"])
                want = p[f"reduced_{name}"]
                assert (got is None) == (want is None), (cur["delta"], p["lam"], name)
                if want is not None:
                    assert got == pytest.approx(want, abs=1e-9), (cur["delta"], p["lam"])


@pytest.mark.slow
def test_one_full_point_is_rerun():
    """The second point of the Δ = 0.15 curve, by the same scan (λ = 0, then the short step,
    then the point) at the stored degree: about half a minute."""
    from validation.studies.full_points import full_branch_scan

    st = _stored()
    cur = st["curves"][0]
    pt = cur["points"][1]
    kb = kappa_bar_from_ca(cur["ca"], eps_from_delta(cur["delta"]))
    scan = full_branch_scan(cur["delta"], kb, cur["degree"], [0.0, pt["lam"]], classes=[0],
                            n_eigs=2)
    row = next(r for r in scan["rows"] if r["lam"] == pt["lam"])
    assert row["inclination"] == pytest.approx(pt["full"], abs=INCLINATION_REPRO)
    assert row["tail"] == pytest.approx(pt["tail"], rel=1e-3)
    assert (row["eigenvalues"][0][0] < 0) == pt["stable"]


def test_docs_print_the_stored_gaps():
    text = (ROOT / "docs" / "FINDINGS.md").read_text()
    for cur in _stored()["curves"]:
        if cur["max_gap_paper"] is not None:
            assert f"{math.degrees(cur['max_gap_paper']):.2f}°" in text, cur["delta"]
