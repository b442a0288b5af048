"""Start-up of the compiled core (uavlaunch.startup, docs/engine.md): where
numba caches, a read-only install, and the compile notice.

A read-only install is made as a copy of the package whose compiled
modules' ``__pycache__`` directories are regular files, so that nothing can
be written next to the sources even by root (CI runs as root, for whom
file permissions do not apply); the copy is also made read-only for other
users. The subprocesses compile only one small function, so they are quick.
"""

import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from uavlaunch import startup

SRC = Path(startup.__file__).resolve().parent

PROBE = """
import os, sys, tempfile
if len(sys.argv) > 1:  # no writable temporary directory either
    tempfile.gettempdir = lambda: sys.argv[1]
from uavlaunch import startup
from uavlaunch.physics.gas import critical_ratio
startup.watch_compiles()
print(critical_ratio(1.4))
print(startup.CACHE, os.environ.get("NUMBA_CACHE_DIR"))
"""


def _unwritable(tmp_path):
    """A directory path that cannot be made: it lies under a regular file."""
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    return blocker / "cache"


def _read_only_copy(tmp_path):
    site = tmp_path / "site"
    pkg = site / "uavlaunch"
    shutil.copytree(SRC, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for sub in ("physics", "engine"):
        (pkg / sub / "__pycache__").write_text("")  # not a directory: nothing is cached here
    for path in [pkg, *pkg.rglob("*")]:
        mode = path.stat().st_mode
        path.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return site


def _probe(site, *args, **env):
    environ = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    environ.update(PYTHONPATH=str(site), **env)
    return subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                          env=environ, timeout=300)


def test_a_user_cache_dir_that_cannot_be_written_falls_back(tmp_path, monkeypatch):
    directory, cache, notice = startup.choose_cache({"NUMBA_CACHE_DIR": str(
        _unwritable(tmp_path))})
    assert cache and "not writable" in notice
    monkeypatch.setattr(startup, "PACKAGE", _unwritable(tmp_path))
    xdg = tmp_path / "xdg"
    directory, cache, notice = startup.choose_cache({"XDG_CACHE_HOME": str(xdg)})
    folder = f"numba-{startup.source_hash()}"
    assert (directory, cache, notice) == (str(xdg / "uavlaunch" / folder), True, None)


def test_nothing_writable_runs_without_cache(tmp_path, monkeypatch):
    bad = _unwritable(tmp_path)
    monkeypatch.setattr(startup, "PACKAGE", bad)
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(bad))
    directory, cache, notice = startup.choose_cache({"XDG_CACHE_HOME": str(bad)})
    assert directory is None and not cache
    assert "without a cache" in notice and "\n" not in notice


@pytest.fixture(scope="module")
def read_only_site(tmp_path_factory):
    site = _read_only_copy(tmp_path_factory.mktemp("install"))
    yield site
    for path in [site, *site.rglob("*")]:  # let pytest remove it
        path.chmod(path.stat().st_mode | stat.S_IWUSR)


def test_read_only_install_caches_in_the_user_cache_dir(read_only_site, tmp_path):
    xdg = tmp_path / "xdg"
    first = _probe(read_only_site, XDG_CACHE_HOME=str(xdg))
    assert first.returncode == 0, first.stderr
    assert "Traceback" not in first.stderr
    folder = xdg / "uavlaunch" / f"numba-{startup.source_hash(read_only_site / 'uavlaunch')}"
    assert first.stdout.split()[-1] == str(folder)
    assert startup.NOTICE in first.stderr  # it compiled, and said so
    assert list(folder.rglob("*.nbi"))  # the cache index is there
    second = _probe(read_only_site, XDG_CACHE_HOME=str(xdg))
    assert second.returncode == 0 and startup.NOTICE not in second.stderr  # loaded, not compiled


def test_read_only_install_with_no_writable_place_runs_uncached(read_only_site, tmp_path):
    bad = _unwritable(tmp_path)
    res = _probe(read_only_site, str(bad), XDG_CACHE_HOME=str(bad), HOME=str(bad))
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert "compiling without a cache" in res.stderr
    assert res.stdout.split()[-2:] == ["False", "None"]
    assert float(res.stdout.split()[0]) == pytest.approx(0.528282, rel=1e-5)


@pytest.mark.parametrize("given, expected", [(None, "__all__"), ("", ""), ("1", "1")])
def test_the_command_line_skips_pydantic_plugins_unless_told(given, expected, monkeypatch):
    """The console script turns pydantic's plugin scan off for its own process
    (docs/engine.md, Start-up) and keeps a value the user set, even empty."""
    import importlib

    import uavlaunch.__main__ as entry

    command_line = importlib.import_module("uavlaunch.cli.main")  # the module, not its main
    seen = []
    monkeypatch.setattr(command_line, "main",
                        lambda: seen.append(os.environ.get("PYDANTIC_DISABLE_PLUGINS")))
    if given is None:
        # set first, so that monkeypatch records the variable and undoes what
        # main() sets (a delenv of an absent variable records nothing)
        monkeypatch.setenv("PYDANTIC_DISABLE_PLUGINS", "placeholder")
        monkeypatch.delenv("PYDANTIC_DISABLE_PLUGINS")
    else:
        monkeypatch.setenv("PYDANTIC_DISABLE_PLUGINS", given)
    entry.main()
    assert seen == [expected]
