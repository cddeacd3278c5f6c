"""``pip install .`` (not editable) gives a working command line from any folder: the data files
(printed tables, stored coefficient reference) ship as package data."""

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
    for name in ("reduced/data/paper_tables.json", "validation/data/coefficients_reference.json"):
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
