"""The release's version is one number: pyproject.toml, the package's ``__version__``, package.xml and the changelog."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import contourfollow

ROOT = Path(__file__).resolve().parents[3]


def test_the_version_agrees_everywhere() -> None:
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    package_xml = re.search(r"<version>([^<]+)</version>", (ROOT / "package.xml").read_text())
    assert package_xml is not None
    assert pyproject == contourfollow.__version__ == package_xml.group(1) == "0.2.0"


def test_the_changelog_has_an_entry_for_the_version() -> None:
    text = (ROOT / "CHANGELOG.md").read_text()
    versions = re.findall(r"^## \[(\d+\.\d+\.\d+)\]", text, flags=re.MULTILINE)
    assert versions[0] == contourfollow.__version__
    assert versions == sorted(versions, key=lambda v: tuple(int(p) for p in v.split(".")), reverse=True)
