"""The stored Fig. 1 borders (data/full_phase_diagram_043.json, ``python
scripts/full_phase_diagram.py``, see its docstring) pinned: each stored VB/TB border is the
middle of a bracket its own stored classifications justify, the docs print it, and the reduced
model's borders are recomputed (seconds). The full points are not rerun here: one costs about
20 minutes (λ_c at p = 8 and 6 and a bisection of motions)."""

import json
import math
from pathlib import Path

import pytest

from validation.studies.phase_diagram import reduced_vbtb_border

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "full_phase_diagram_043.json"


def _stored():
    with open(DATA) as fh:
        return json.load(fh)


def _bracket_is_justified(row):
    """The bracket [lo, hi] of a located border: lo classified VB, hi TB, no classification
    inside it, and the border its middle."""
    lo, hi = row["bracket"]
    kinds = {e["lam"]: e["kind"] for e in row["evaluations"]}
    inside = [lam for lam in kinds if lo < lam < hi]
    return (kinds.get(lo) == "VB" and kinds.get(hi) == "TB" and not inside
            and math.isclose(row["lambda"], 0.5 * (lo + hi), rel_tol=1e-12)
            and math.isclose(row["error_estimate"], 0.5 * (hi - lo), rel_tol=1e-12))


def test_stored_borders_rest_on_their_classifications():
    st = _stored()
    located = [r for r in st["vb_tb_points"] if r["lambda"] is not None]
    assert located, "the stored study has no located VB/TB border"
    for row in located:
        assert _bracket_is_justified(row), row["ca"]
        assert row["error_estimate"] <= st["settings"]["lam_tol"] + 1e-12
        # the VB band lies above the TT border
        assert row["tt"]["lambda_c"] < row["bracket"][0]


def test_a_perturbed_border_is_rejected():
    row = next(r for r in _stored()["vb_tb_points"] if r["lambda"] is not None)
    assert not _bracket_is_justified(dict(row, **{"lambda": row["lambda"] + 1e-6}))
    evals = [dict(e, kind="TB") if e["lam"] == row["bracket"][0] else e
             for e in row["evaluations"]]
    assert not _bracket_is_justified(dict(row, evaluations=evals))


def test_docs_print_the_stored_borders():
    text = (ROOT / "docs" / "fig1.md").read_text()
    for row in _stored()["vb_tb_points"]:
        if row["lambda"] is not None:
            assert f"{row['lambda']:.2f}" in text, row["ca"]
            assert f"{row['tt']['lambda_c']:.3f}" in text, row["ca"]


@pytest.mark.slow
def test_reduced_borders_recomputed():
    """The reduced model's VB/TB border (paper's constraint) at the first stored Ca, again."""
    st = _stored()
    ca = st["reduced_constraints"]["paper"]["vb_tb_border"][0]["ca"]
    again = reduced_vbtb_border(st["delta"], ca, area_f4=False,
                                lam_span=st["settings"]["lam_span"])
    stored = st["reduced_constraints"]["paper"]["vb_tb_border"][0]
    assert again["lambda"] == stored["lambda"] and again["reason"] == stored["reason"]
