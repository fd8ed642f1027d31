"""Numbers in the prose: fixed notation in the middle range, powers of ten outside it."""

import pytest

from agv.prose import readable


@pytest.mark.parametrize(
    ("value", "significant", "text"),
    [
        (0.0, 2, "0"),
        (0.0143, 2, "0.014"),
        (-0.0143, 2, "−0.014"),
        (3.2, 3, "3.20"),
        (12345.0, 2, "12000"),
        (4.4e-15, 2, "4.4 × 10⁻¹⁵"),
        (2.0e-12, 2, "2 × 10⁻¹²"),
        (-1.0e6, 1, "−10⁶"),
        (1.5e6, 2, "1.5 × 10⁶"),
        (9.96e-4, 3, "9.96 × 10⁻⁴"),
    ],
)
def test_readable_writes_numbers_as_a_reader_would(value, significant, text):
    assert readable(value, significant) == text


def test_no_exponent_letter_ever_appears():
    for exponent in range(-20, 20):
        assert "e" not in readable(3.7 * 10.0**exponent)


def test_readable_names_a_bad_argument():
    with pytest.raises(ValueError, match="value"):
        readable(float("nan"))
    with pytest.raises(TypeError, match="significant"):
        readable(1.0, 2.5)
