"""Start-up of the compiled core (docs/engine.md, "numba cache and start-up").

Where numba keeps the machine code it compiles, chosen once, before any
compiled module is imported (``uavlaunch/__init__.py`` imports this module
first; it uses only the standard library).

numba's own cache checks only the file that defines a compiled function: a
caller in ``engine/integrators.py`` that inlines ``physics/dynamics.py`` is
not recompiled when ``dynamics.py`` changes. So the cache is a folder named
after a hash of the source of every compiled module (``physics/``,
``engine/``, :func:`source_hash`): any edit selects a new, empty folder and
the next run compiles afresh; a fresh clone never meets old machine code.
That folder, ``numba-<hash>``, is made in the first writable one of:

1. ``NUMBA_CACHE_DIR`` if the user set it;
2. ``$XDG_CACHE_HOME/uavlaunch`` (default ``~/.cache/uavlaunch``);
3. ``<temporary directory>/uavlaunch-cache-<user>``;
4. none writable: compile without caching (every process compiles again),
   with a one-line notice on stderr.

So a read-only install works. Folders of older sources stay until
:func:`clear_cache` (or ``rm -r ~/.cache/uavlaunch``) removes them.

:data:`CACHE` says whether caching is on (when it is off, ``njit(cache=True)``
compiles in memory only). :func:`watch_compiles` prints, on stderr, one
notice when the first compile of the process starts (piped or not) and
counts the seconds spent compiling, so that they are never reported as
solver time (:func:`compile_seconds`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
# CPU seconds of the cold compile of `uavlaunch run` on the benchmark
# machine (benchmarks/startup.py), quoted in the notice
COMPILE_SECONDS = 35
NOTICE = (f"uavlaunch: compiling the simulation core, one time, about {COMPILE_SECONDS} s "
          "(cached for later runs)")


def writable(directory: Path) -> bool:
    """True if files can be created in ``directory`` (made if missing)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".uavlaunch-probe-"):
            pass
    except OSError:
        return False
    return True


def _user() -> str:
    try:
        return str(os.getuid())
    except AttributeError:  # Windows
        return os.environ.get("USERNAME", "user")


COMPILED_PACKAGES = ("physics", "engine")
"""Subpackages whose modules hold numba-compiled functions."""


def source_hash(package: Path = PACKAGE) -> str:
    """Short hash of the source of every compiled module below ``package``
    (and of this module, which decides how they compile)."""
    h = hashlib.sha256(Path(__file__).read_bytes())
    for sub in COMPILED_PACKAGES:
        for path in sorted((package / sub).glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_bases(environ=os.environ) -> list[Path]:
    """The folders that may hold the ``numba-<hash>`` cache, in order."""
    bases = [Path(environ["NUMBA_CACHE_DIR"])] if environ.get("NUMBA_CACHE_DIR") else []
    xdg = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return [*bases, Path(xdg) / "uavlaunch",
            Path(tempfile.gettempdir()) / f"uavlaunch-cache-{_user()}"]


def choose_cache(environ=os.environ, package: Path = PACKAGE
                 ) -> tuple[str | None, bool, str | None]:
    """(directory to put in NUMBA_CACHE_DIR or None; caching on; notice to
    print or None)."""
    notice = None
    given = environ.get("NUMBA_CACHE_DIR")
    folder = f"numba-{source_hash(package)}"
    if given and Path(given).name == folder and writable(Path(given)):
        return given, True, None  # chosen by the parent process (dask workers, subprocesses)
    for base in cache_bases(environ):
        if writable(base / folder):
            return str(base / folder), True, notice
        if given and base == Path(given):
            notice = f"uavlaunch: NUMBA_CACHE_DIR={given} is not writable"
    return None, False, ("uavlaunch: no writable cache directory (NUMBA_CACHE_DIR, "
                         "$XDG_CACHE_HOME, temporary directory); compiling without a cache, "
                         "so every run compiles again")


def _configure() -> bool:
    directory, cache, notice = choose_cache()
    if directory is not None:
        os.environ["NUMBA_CACHE_DIR"] = directory
        numba = sys.modules.get("numba")
        if numba is not None:  # numba read its configuration already
            numba.core.config.CACHE_DIR = directory
    elif os.environ.pop("NUMBA_CACHE_DIR", None) is not None and "numba" in sys.modules:
        sys.modules["numba"].core.config.CACHE_DIR = ""  # the unwritable one given
    if not cache:  # no locator can write: njit(cache=True) would raise at import
        from numba.core.dispatcher import Dispatcher

        Dispatcher.enable_caching = lambda self: None
    if notice:
        print(notice, file=sys.stderr)
    return cache


CACHE = _configure()


def cache_root() -> Path | None:
    """The writable folder that holds this installation's ``numba-<hash>``
    cache (the unit registry's parsed definitions go there too), or None
    when nothing could be written."""
    return Path(os.environ["NUMBA_CACHE_DIR"]).parent if CACHE else None

_compiling = {"depth": 0, "since": 0.0, "total": 0.0, "told": False, "installed": False}


def compile_seconds() -> float:
    """Wall seconds this process has spent compiling uavlaunch's core so far."""
    c = _compiling
    busy = time.perf_counter() - c["since"] if c["depth"] else 0.0
    return c["total"] + busy


def prepare(dispatcher, *args) -> float:
    """Load ``dispatcher``'s machine code for these argument types from the
    cache, or compile it, without running it; returns the wall seconds it
    took, so that a timed call after it measures the solve alone."""
    from numba import typeof

    watch_compiles()
    t0 = time.perf_counter()
    dispatcher.compile(tuple(typeof(a) for a in args))
    return time.perf_counter() - t0


def light_cache_loads() -> bool:
    """Load cached machine code without first loading numba's compiler.

    numba's cache refreshes the whole target context before each load: it
    imports and installs every typing and lowering registry (its NumPy,
    linear algebra, random, typed containers, cffi...), scipy.linalg among
    them, which is about 0.3 s of CPU, the largest part of a warm start. A
    function loaded from the cache needs none of it, only numba's runtime
    (NRT) to allocate arrays; the registries are for compiling, and a
    compile refreshes the context itself (numba's compiler does it before
    every compile), so a cache miss later in the process still compiles as
    before. Installed once (returns True) when numba's cache has the
    methods this relies on; otherwise, or if a light load fails, numba's own
    load runs. ``UAVLAUNCH_FULL_CACHE_LOAD=1`` keeps numba's own load."""
    if _light["installed"]:
        return True
    if os.environ.get("UAVLAUNCH_FULL_CACHE_LOAD"):
        return False
    try:
        from numba.core.caching import Cache
        from numba.core.runtime import rtsys
    except ImportError:
        return False
    full = Cache.load_overload
    if not all(hasattr(Cache, name) for name in ("_load_overload",
                                                  "_guard_against_spurious_io_errors")):
        return False

    def load_overload(self, sig, target_context):
        if getattr(target_context, "_uavlaunch_full_load", False):
            return full(self, sig, target_context)
        try:
            rtsys.initialize(target_context)
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)
        except Exception:  # noqa: BLE001  (whatever it is, numba's own load decides)
            target_context._uavlaunch_full_load = True
            return full(self, sig, target_context)

    Cache.load_overload = load_overload
    _light["installed"] = True
    return True


_light = {"installed": False}


def watch_compiles() -> None:
    """Install (once) the listener for numba's compile events: the notice
    on stderr at the first compile, and the count of compile seconds. A
    load from the cache is not a compile and prints nothing."""
    if _compiling["installed"]:
        return
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev):
            c = _compiling
            if c["depth"] == 0:
                c["since"] = time.perf_counter()
                if not c["told"]:
                    c["told"] = True
                    text = NOTICE if CACHE else NOTICE.replace("cached for later runs",
                                                               "not cached")
                    print(text, file=sys.stderr, flush=True)
            c["depth"] += 1

        def on_end(self, ev):
            c = _compiling
            c["depth"] -= 1
            if c["depth"] == 0:
                c["total"] += time.perf_counter() - c["since"]

    event.register("numba:compile", _Listener())
    _compiling["installed"] = True


def cache_directories() -> list[Path]:
    """Where this installation's compiled code may be cached: every
    ``numba-<hash>`` folder (of this and of older sources) in the bases of
    :func:`cache_bases`."""
    return [path for base in cache_bases() if base.is_dir() for path in base.glob("numba-*")]


def clear_cache() -> int:
    """Delete uavlaunch's cached machine code: every ``numba-<hash>`` folder
    of :func:`cache_directories` (this and older sources); returns how many
    files went. The next run compiles again."""
    removed = 0
    for folder in cache_directories():
        files = [path for path in folder.rglob("*") if path.is_file()]
        shutil.rmtree(folder, ignore_errors=True)
        removed += len(files)
    return removed
