"""The formatting decision (issue 10): no auto-formatter, so no formatter markers either.

The project is linted (`ruff check`, 100 columns, in CI) but not auto-formatted: the hand
layout of tables, argument lists and aligned comments is part of how the code reads. The 462
formatter markers (`fmt: skip` comments) that once asked a formatter to leave lines alone
were removed, since nothing read them; this test keeps them from coming back one by one.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_no_formatter_markers_in_the_code():
    marker = "# fmt: " + "skip"  # split, so this file does not match itself
    found = [f"{path.relative_to(ROOT)}:{n}"
             for folder in ("src", "tests")
             for path in sorted((ROOT / folder).rglob("*.py"))
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
             if marker in line or ("# fmt: " + "off") in line]
    assert found == []
