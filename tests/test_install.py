"""``pip install .`` (not editable) gives a working command line from any folder: the data files
(printed tables, stored coefficient reference, stored full-study summary) ship as package data."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.slow
def test_installed_package_runs_tables_from_another_folder(tmp_path):
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                        "--no-build-isolation", "--target", str(target), ROOT],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    for name in ("reduced/data/paper_tables.json", "validation/data/coefficients_reference.json",
                 "validation/data/full_summary.json"):
        assert (target / name).exists(), name
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(target)  # ahead of the editable install of the checkout
    where = subprocess.run([sys.executable, "-c", "import validation; print(validation.__file__)"],
                           capture_output=True, text=True, env=env, cwd=work, timeout=120)
    assert where.stdout.strip().startswith(str(target)), where.stdout
    r = subprocess.run([sys.executable, "-m", "validation", "tables", "--json", "--quick",
                        "--serial", "--quiet", "--no-files"], capture_output=True, text=True,
                       env=env, cwd=work, timeout=600)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["lambda_c0"]["paper"]["Present"]["slope"] == 3.89  # read from the package data
    assert "corrected" in d["lambda_c0"]
    # the stored verdict the report quotes comes from the package data, not from data/
    r = subprocess.run([sys.executable, "-c", _STORED_VERDICT], capture_output=True, text=True,
                       env=env, cwd=work, timeout=300)
    assert r.returncode == 0, r.stderr
    with open(os.path.join(ROOT, "data", "full_summary.json")) as fh:
        verdict = json.load(fh)["verdict"]
    shown = json.loads(r.stdout)
    assert shown["file"].startswith(str(target))
    for key in ("lambda_c0", "lambda_cinf"):
        assert f"- stored: {verdict[key]}" in shown["short"]


#: run from another folder against the installed package: where the stored summary is read from
#: and what the short study's report says with it
_STORED_VERDICT = """
import json
from validation.studies import summary
from validation.studies.full import short_study_markdown
res = {"angles": {"degree": 6, "convergence": []}, "settings": {"lc_degree": 6}, "lambda_c": []}
print(json.dumps({"file": str(summary.STORED_SUMMARY),
                  "short": short_study_markdown(res, summary.load_stored_summary())}))
"""
