"""The files of a released package agree with the package: licence, citation, changelog, ``repik --version``.

CITATION.cff is validated against the CFF schema by cffconvert in ``make package-check`` (CI); here its version is
checked against the package's.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

import repik
from repik.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_licence_is_the_declared_one() -> None:
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"]["text"]
    assert declared == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def test_citation_and_changelog_name_this_version() -> None:
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(rf"^version: {re.escape(repik.__version__)}$", cff, re.M)
    assert "Suboptimal approximations in repeatable inverse kinematics" in cff
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert f"## {repik.__version__}" in changelog and "## Unreleased" in changelog


def test_version_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"repik {repik.__version__}"
