"""Numbers for people: the digits an uncertainty allows."""

import numpy as np
import pytest

from stereo_uq.report.numfmt import interval, latex_escape, number, value_se


@pytest.mark.parametrize("v,se,text", [
    (0.94812, 0.00091, "0.9481(9)"),  # leading digit >= 3: one digit of s.e.
    (0.9481, 0.0023, "0.9481(23)"),  # leading digit 1 or 2: two
    (0.0999, 0.00999, "0.10(1)"),  # rounding the s.e. up to the next place
    (-3.06e-07, 9.5e-09, "-3.1(1)e-7"),
    (2.92e-09, 9.5e-09, "0(1)e-8"),  # a value within its own noise of zero
    (3.35, 1.54, "3.4(15)"),
    (12345.0, 230.0, "12340 +- 230"),
    (27.31, 2e-05, "27.31"),  # the s.e. is below the 4th digit: the digits shown are exact
    (0.5, float("nan"), "0.500"),
    (float("nan"), 0.1, "--"),
])
def test_value_with_standard_error(v, se, text):
    assert value_se(v, se, latex=False) == text


def test_latex_forms():
    assert value_se(-3.06e-07, 9.5e-09) == r"$-3.1(1)\times10^{-7}$"
    assert number(1955588.2) == r"$1.96\times10^{6}$"
    assert number(np.int64(7)) == "$7$" and number(9.996, 3, False) == "10.0"
    assert interval(11.9018, 11.199, 12.69) == "$11.9$ [$11.2$, $12.7$]"
    assert latex_escape("a_b 5% {x} #1 $ <|>") == r"a\_b 5\% \{x\} \#1 \$ $<$$|$$>$"


def test_never_more_than_four_significant_digits():
    rng = np.random.default_rng(3)
    for v, se in zip(10 ** rng.uniform(-9, 6, 500) * rng.choice([-1, 1], 500), 10 ** rng.uniform(-12, 5, 500)):
        mantissa = value_se(v, se, latex=False).split("(")[0].split(" ")[0].split("e")[0]
        digits = mantissa.lstrip("-").replace(".", "").lstrip("0")
        assert len(digits) <= 4 or mantissa.replace("-", "").isdigit(), (v, se, value_se(v, se, latex=False))
