"""Version and provenance: one version (git tags via setuptools-scm), the commit recorded at build time."""

import re
import subprocess
import tomllib
from importlib.metadata import version
from pathlib import Path

import sandsim
from sandsim import _version, io

REPO = Path(__file__).resolve().parents[1]


def test_the_version_is_typed_nowhere_but_comes_from_the_build():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert "version" not in project and project["dynamic"] == ["version"]
    assert not re.search(r"""__version__\s*=\s*["'][0-9]+\.[0-9]""", (REPO / "sandsim" / "_version.py").read_text())
    assert sandsim.__version__ == version("sandsim")  # the installed metadata and the package agree


def test_the_build_records_its_commit():
    built = REPO / "sandsim" / "_build.py"
    if built.is_file():  # an installed (or editable) build
        assert re.fullmatch(r"[0-9a-f]{7,40}", _version.BUILD_COMMIT), _version.BUILD_COMMIT
    else:
        assert _version.BUILD_COMMIT == "unknown"


def test_git_commit_in_the_checkout_and_without_git(monkeypatch):
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode == 0:
        io.git_commit.cache_clear()
        assert io.git_commit().removesuffix("+dirty") == head.stdout.strip()

    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(io.subprocess, "run", no_git)
    io.git_commit.cache_clear()
    try:
        assert io.git_commit() == _version.BUILD_COMMIT  # a wheel install: the commit it was built from
        assert f"(git {_version.BUILD_COMMIT})" in io.provenance_attrs("t")["source"]
    finally:
        io.git_commit.cache_clear()


def test_git_commit_is_read_once_per_process(monkeypatch):
    """Every dataset records the commit, but git runs only for the first: later datasets of the process
    (a study chunk writes dozens) take the same value without three more git calls each."""
    calls = []
    real_run = io.subprocess.run

    def counting_run(*args, **kwargs):
        calls.append(args[0])
        return real_run(*args, **kwargs)

    io.git_commit.cache_clear()
    monkeypatch.setattr(io.subprocess, "run", counting_run)
    try:
        first = io.git_commit()
        n_first = len(calls)
        assert io.provenance_attrs("a")["source"] == io.provenance_attrs("b")["source"]
        assert io.git_commit() == first and len(calls) == n_first
    finally:
        io.git_commit.cache_clear()
