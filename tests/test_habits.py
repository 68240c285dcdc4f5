"""The test suite's own habits: tests wait on conditions through the one poll helper, never
on a fixed sleep, and take their helpers from ``tests/utils``, never from a conftest file."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.utils.services import ROOT

TESTS = ROOT / "tests"
#: The one place that sleeps: between two looks at a condition.
POLL_HELPER = TESTS / "utils" / "wait.py"


def _modules() -> list[Path]:
    return sorted(TESTS.rglob("*.py"))


def sleeps(source: str) -> list[int]:
    """Lines of ``source`` that call ``sleep`` (``time.sleep``, ``asyncio.sleep``, a bare one)."""
    return [
        node.lineno
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.Call)
        and (
            (isinstance(node.func, ast.Attribute) and node.func.attr == "sleep")
            or (isinstance(node.func, ast.Name) and node.func.id == "sleep")
        )
    ]


def conftest_imports(source: str) -> list[int]:
    """Lines of ``source`` that import from a conftest module."""
    out = []
    for node in ast.walk(ast.parse(source)):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        if any(name.split(".")[-1] == "conftest" for name in names):
            out.append(node.lineno)
    return out


def test_the_checks_can_fail() -> None:
    assert sleeps("import time\ntime.sleep(1.5)\n") == [2]
    assert sleeps("from time import sleep\nsleep(1)\n") == [2]
    assert sleeps("wait_for(lambda: done())\n") == []
    assert conftest_imports("from tests.service.conftest import Api\n") == [1]
    assert conftest_imports("from tests.utils.api import Api\n") == []


def test_no_test_sleeps_for_a_fixed_time() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in _modules()
        if path != POLL_HELPER
        for line in sleeps(path.read_text())
    ]
    assert not found, "sleep instead of tests.utils.wait.wait_for: " + ", ".join(found)


def test_helpers_come_from_tests_utils() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in _modules()
        for line in conftest_imports(path.read_text())
    ]
    assert not found, "imports from a conftest file (helpers live in tests/utils): " + ", ".join(
        found
    )
