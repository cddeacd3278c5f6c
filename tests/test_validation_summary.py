"""The headline verdict as library code (validation.studies.summary, area_constraint): the
package copy of the stored summary is the data file byte for byte, the report quotes it (or
says it is absent and how to make it), the reduced model's κ̄ limits, and the generated
reading of the stored two-constraint study."""

import json
from pathlib import Path

import pytest

from validation.studies import area_constraint, summary

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"


def test_package_copy_is_the_stored_summary_byte_for_byte():
    """validation/data/full_summary.json (package data) is what scripts/full_summary.py wrote
    to data/: a remake that updates one and not the other fails here."""
    assert summary.STORED_SUMMARY.read_bytes() == (DATA / summary.SUMMARY_NAME).read_bytes()


def test_stored_summary_holds_the_verdicts_and_names_its_command():
    stored = summary.load_stored_summary()
    assert stored["command"] == summary.SUMMARY_COMMAND
    assert set(stored["verdict"]) >= {"lambda_c0", "lambda_cinf"}
    for key in ("lambda_c0", "lambda_cinf"):
        fx = stored["fits"][key]["fixed_slope"]
        assert f"{fx['offset']:.3f} ± {fx['offset_error']:.2g}" in stored["verdict"][key]


def test_an_absent_summary_is_none(tmp_path):
    assert summary.load_stored_summary(tmp_path / "none.json") is None


def _short_result():
    return {"angles": {"degree": 6, "convergence": []}, "settings": {"lc_degree": 6},
            "lambda_c": []}


def test_short_study_quotes_the_stored_verdict_or_says_it_is_absent():
    from validation.studies.full import short_study_markdown

    stored = summary.load_stored_summary()
    text = short_study_markdown(_short_result(), stored)
    assert f"- stored: {stored['verdict']['lambda_c0']}" in text
    absent = short_study_markdown(_short_result(), None)
    assert "absent" in absent and summary.SUMMARY_COMMAND in absent
    assert "- stored:" not in absent


@pytest.mark.slow
def test_summary_rebuilt_from_the_stored_studies_is_the_stored_file():
    """build_summary on data/ (the reduced model's points: a few minutes) gives the stored
    file's bytes: the library is the script that wrote it."""
    out, md, _ = summary.build_summary(DATA)
    assert json.dumps(out, indent=1, default=float).encode() == \
        (DATA / summary.SUMMARY_NAME).read_bytes()
    assert out["verdict"]["lambda_c0"] in md


def test_area_constraint_limits_are_the_reduced_models():
    from reduced.stability import KAPPA_BAR_CA0, KAPPA_BAR_CAINF

    k1, k2 = KAPPA_BAR_CA0
    # λ(κ̄) = λ∞ + A/κ̄² exactly: the Ca → 0 limit returns λ∞
    assert area_constraint.reduced_limit("ca0", KAPPA_BAR_CA0,
                                         [5.0 + 3.0 / k1**2, 5.0 + 3.0 / k2**2]) == \
        pytest.approx(5.0, abs=1e-12)
    kb = KAPPA_BAR_CAINF
    assert area_constraint.reduced_limit("cainf", kb, [7.0 + 2.0 * k + 9.0 * k * k
                                                       for k in kb]) == \
        pytest.approx(7.0, abs=1e-9)
    assert area_constraint.reduced_limit("cainf", kb, [1.0, None, 2.0]) is None


def test_area_constraint_reading_is_generated_from_the_stored_numbers():
    with open(DATA / "reduced_area_constraint.json") as fh:
        stored = json.load(fh)
    assert area_constraint.sentences(stored) == stored["sentences"]
    md = area_constraint.markdown(stored)
    assert md.startswith("# The reduced model with the f4 part")
    assert all(s in md for s in stored["sentences"])
