"""Every test that ``slow_tests.txt`` marks slow still exists (a renamed test would otherwise
silently run in ``make test-fast``)."""

from pathlib import Path

from conftest import SLOW_TESTS

ROOT = Path(__file__).resolve().parents[1]


def test_every_listed_slow_test_exists():
    missing = []
    for test_id in sorted(SLOW_TESTS):
        path, _, name = test_id.partition("::")
        if f"def {name}(" not in (ROOT / path).read_text():
            missing.append(test_id)
    assert SLOW_TESTS and not missing, missing
