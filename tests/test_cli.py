"""The command line rejects bad input clearly and parses the capillary-number limits."""

import argparse
import math

import pytest

from validation.cli import build_parser, main, parse_capillary


def test_parse_capillary_limits_and_numbers():
    assert parse_capillary("0") == 0.0
    assert parse_capillary("inf") == math.inf
    assert parse_capillary("12.5") == 12.5


@pytest.mark.parametrize("bad", ["-1", "nan", "abc"])
def test_parse_capillary_rejects(bad):
    with pytest.raises(argparse.ArgumentTypeError):
        parse_capillary(bad)


@pytest.mark.parametrize("delta", ["-0.3", "0", "nan", "inf"])
def test_lambda_c_rejects_bad_delta(delta, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["lambda-c", "--delta", delta, "--ca", "1"])
    assert exc.value.code == 2
    assert "delta" in capsys.readouterr().err


def test_lambda_c_rejects_excess_area_beyond_sphere(capsys):
    # 0 < delta is accepted by the parser; delta >= 4*pi is refused by the model, with a message
    assert main(["lambda-c", "--delta", "13", "--ca", "1", "--json"]) == 2
    assert "4*pi" in capsys.readouterr().err
