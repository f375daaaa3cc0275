"""The Wilson score interval against published values (Newcombe 1998, Stat. Med. 17:857, Table I, method 3)."""
import pytest

from assembly_service.campaigns.stats import count_events, rate, wilson_interval


@pytest.mark.parametrize("k, n, low, high", [
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0000, 0.1611),
    (1, 29, 0.0061, 0.1718),
])
def test_wilson_matches_newcombe(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=6e-5) and hi == pytest.approx(high, abs=6e-5)


def test_wilson_is_symmetric_and_bounded():
    lo, hi = wilson_interval(95, 100)
    lo2, hi2 = wilson_interval(5, 100)
    assert lo == pytest.approx(1 - hi2) and hi == pytest.approx(1 - lo2)
    assert 0.0 < lo < 0.95 < hi < 1.0
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0) and wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_rate_and_event_counts():
    r = rate([True] * 8 + [False] * 2)
    assert (r["n"], r["successes"], r["success_rate"]) == (10, 8, 0.8)
    assert r["wilson95_low"] == pytest.approx(0.4902, abs=1e-4) and r["wilson95_high"] == pytest.approx(0.9433, abs=1e-4)
    assert count_events(["stalled", None, "timeout", "stalled"]) == {"stalled": 2, "timeout": 1}
