"""Generated text compared by its numbers (cosim.generated_text)."""

import pytest

import numpy as np

from cosim.generated_text import format_exact, format_number, numeric_mismatches


@pytest.mark.parametrize("value, text", [(0.30380000000000007, "0.3038"), (3.0, "3.0"), (-0.0, "-0.0"),
                                         (1e-5, "1e-05"), (169.13895023955945, "169.13895024"),
                                         (240310.4585191963, "240310.458519")])
def test_format_number_writes_twelve_significant_digits(value, text):
    assert format_number(value) == text
    assert abs(float(text) - value) <= 5e-12 * abs(value)


@pytest.mark.parametrize("value", [float("inf"), float("nan")])
def test_format_number_refuses_what_modelica_cannot_write(value):
    with pytest.raises(ValueError, match="no Modelica literal"):
        format_number(value)


def test_numbers_that_round_the_other_way_agree():
    # the 12th digit flipped, a noise-level entry next to 1.0, a 4-decimal frequency equal
    assert numeric_mismatches("x = {0.303800000001, 1e-18, 1.0}; f = 4.7175 Hz",
                              "x = {0.3038, -3e-18, 1.0}; f = 4.7175 Hz") == []


@pytest.mark.parametrize("written, expected, reason", [
    ("x = 0.3038003038;", "x = 0.3038;", "line 1: 0.3038003038 != 0.3038"),   # 1e-6 relative
    ("x[2] = 1.0;", "x[1] = 1.0;", "line 1: 2 != 1"),                        # integers exact
    ("K = {0.0010024, 240310.4}", "K = {0.001, 240310.4}", "line 1: 0.0010024 != 0.001"),  # small entry
    ("K = {2e-06, 240310.4}", "K = {0.0, 240310.4}", "line 1: 2e-06 != 0.0"),            # next to a big one
    ("y = 1.0;", "x = 1.0;", "line 1: text differs"),
    ("x = 1.0;\n", "x = 1.0;\ny = 2.0;\n", "1 lines written, 2 expected"),
])
def test_real_differences_are_found(written, expected, reason):
    problems = numeric_mismatches(written, expected)
    assert problems and problems[0].startswith(reason)


def test_format_exact_reads_back_bit_for_bit():
    """Lossless: every double, from subnormal to huge, reads back as itself (same machine)."""
    rng = np.random.default_rng(7)
    values = np.concatenate([rng.standard_normal(500) * 10.0 ** rng.integers(-300, 300, 500),
                             [5e-324, 1.7976931348623157e308, -0.0, 0.1 + 0.2, 1e-5]])
    assert all(float(format_exact(v)) == v and np.signbit(float(format_exact(v))) == np.signbit(v) for v in values)
    assert format_exact(0.1 + 0.2) == "0.30000000000000004" and format_exact(3) == "3.0"
    for bad in (float("inf"), float("nan")):
        with pytest.raises(ValueError, match="no exact decimal literal"):
            format_exact(bad)


def test_a_table_with_a_diverged_case_is_written_whole(tmp_path):
    """A NaN or Inf metric (a run that diverged) is a cell, not an exception halfway through."""
    from cosim.generated_text import format_cell
    from cosim.reports.flexible import COLUMNS, write_table

    assert [format_cell(v) for v in (0.1, float("nan"), float("inf"), True, None)] == ["0.1", "nan", "inf",
                                                                                      "true", ""]
    write_table({"a": {k: 1.0 for k in COLUMNS}, "b": {k: float("nan") for k in COLUMNS}}, tmp_path)
    lines = (tmp_path / "kb_fig10_table.csv").read_text().splitlines()
    assert lines[2] == "b," + ",".join(["nan"] * len(COLUMNS))
