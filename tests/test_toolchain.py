"""The toolchain's promises: the lock covers pyproject.toml, one version string, the project's
own deprecations fail the tests."""

from __future__ import annotations

import re
import tomllib
import warnings
from importlib.metadata import version

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from tests.utils.services import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def locked() -> dict[str, str]:
    """Name -> pinned version of requirements.lock."""
    out = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line)
        if m:
            out[canonicalize_name(m[1])] = m[2]
    return out


def declared() -> list[Requirement]:
    project = PYPROJECT["project"]
    extras = [r for group in project["optional-dependencies"].values() for r in group]
    return [Requirement(r) for r in project["dependencies"] + extras]


def test_lock_pins_every_declared_dependency_within_its_range() -> None:
    """A dependency added to pyproject.toml without ``./dev lock`` fails here."""
    pins = locked()
    for req in declared():
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} is not in requirements.lock: run ./dev lock"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"requirements.lock pins {req.name}=={pins[name]}, outside {req.specifier}"
        )


def test_the_installed_versions_are_the_locked_ones() -> None:
    """The environment the tests run in is the locked one (./dev installs with the lock)."""
    pins = locked()
    for req in declared():
        name = canonicalize_name(req.name)
        assert version(req.name) == pins[name], req.name


def test_one_version_string() -> None:
    from sim.version import __version__

    assert __version__ == PYPROJECT["project"]["version"] == version("downswing")
    sources = [*ROOT.glob("sim/**/*.py"), *ROOT.glob("app/**/*.py"), *ROOT.glob("worker/**/*.py")]
    assert not [p for p in sources if f'"{__version__}"' in p.read_text()]


def test_own_deprecations_are_errors_others_stay_warnings() -> None:
    with pytest.raises(DeprecationWarning, match="old API"):
        warnings.warn_explicit("old API", DeprecationWarning, "sim/fit.py", 1, module="sim.fit")
    with pytest.raises(DeprecationWarning, match="old"):
        warnings.warn_explicit("old", DeprecationWarning, "app/db.py", 1, module="app.db")
    with pytest.warns(DeprecationWarning, match="theirs"):
        warnings.warn_explicit("theirs", DeprecationWarning, "x.py", 1, module="numpy.x")


def test_markers_are_registered() -> None:
    names = {m.split(":")[0] for m in PYPROJECT["tool"]["pytest"]["ini_options"]["markers"]}
    assert names == {"slow", "browser", "services"}
