"""downswing's version: written once, in pyproject.toml, and read here from the installed
package's metadata (the API's OpenAPI document and ``downswing --version`` show it)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("downswing")
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"
