"""Numba's compiled kernels, shipped inside the FMUs and valid wherever a host extracts them.

Numba compiles a ``@njit(cache=True)`` kernel on its first call (or, with an explicit
signature, on import) unless its cache holds it. The stock locators keep that cache
beside the source (``__pycache__``) or in a user folder, and accept an index only if its
source stamp matches the file: ``(st_mtime, st_size)`` up to numba 0.67 (which
``pyproject.toml`` allows, and which an extraction renews), a content hash from 0.68.
An FMU is extracted to a fresh folder for each host, so without help its first
BeltCVT/ChainCVT/CVTController instantiation compiled for 6-22 s.

Build side (:func:`cache_files`, called by :func:`fmu_build.build.build_fmu`): once per
build id and process, one subprocess imports each of the project's slave scripts from a
staging copy of the bundled code laid out as an FMU's ``resources/``, instantiates the
slave and steps it, so that numba writes the kernels those runs use into
``resources/numba_cache/`` of the staging copy. Every project FMU ships that whole
cache (about 0.7 MB compressed), Engine and Driver too: in a process running several
FMUs the first one instantiated supplies the code (and so the cache) of all of them
(docs/fmus.md, "Several FMUs in one process"), and the powertrain demo instantiates
Driver first. The cache is not part of the build id (:func:`fmu_build.build.bundle`).

Run side (:func:`install`, called by ``fmu_build/__init__.py`` only when that package
was imported from a folder holding ``build_id.txt``, i.e. an FMU's ``resources/``): puts
:class:`FmuCacheLocator` first in numba's locator list, at once if numba is loaded,
else by an import hook right after numba loads its caching module (Engine, Vehicle,
Driver and SteppedAT alone never load numba, and still do not). For source files under that
folder it keeps the cache in ``resources/numba_cache/<package>/`` and stamps a source by
the build id, its size and its content hash: never by its mtime or its path, so the
shipped index stays valid after any extraction. Every slave script does ``import
fmu_build`` before it imports a model module, so the locator is in place before the
first kernel is decorated (the cache path is fixed then).

What numba still checks: its own version (in the index), the Python version (file
names) and the CPU (``codegen.magic_tuple()`` in each index key). Another CPU, or a
changed file, misses and numba compiles and adds that entry, as it would without a
shipped cache. A cache folder that cannot be written (a read-only extraction) is copied
once per process to a private temporary folder, which then serves as the cache; if
even that fails the locator declines and numba's own locators decide.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import importlib
import importlib.abc
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

__all__ = ["CACHE_DIR", "DISABLE_ENV", "FmuCacheLocator", "cache_files", "install",
           "installed_roots"]

#: folder under an FMU's ``resources/`` holding the compiled kernels
CACHE_DIR = "numba_cache"
#: set to a non-empty value to build FMUs without compiling a kernel cache
DISABLE_ENV = "CVT_FMU_NO_KERNEL_CACHE"
#: the build id file at the root of an FMU's resources (``fmu_build.adapter.BUILD_ID_FILE``)
BUILD_ID_FILE = "build_id.txt"
#: first element of every source stamp this locator writes (another scheme never matches)
_STAMP_TAG = "cvt-fmu-kernel-cache/1"
#: communication steps of the build-time warm-up, and their size [s]
_WARM_UP_STEPS, _WARM_UP_DT_S = 5, 0.01
#: the subprocess that compiles (see :func:`_warm_up`)
_WARM_UP_CALL = ("import sys; sys.path.insert(0, sys.argv[1]); "
                 "from fmu_build import kernel_cache; "
                 "kernel_cache._warm_up(sys.argv[1], sys.argv[2:])")
_RESULT_PREFIX = "cvt-fmu-kernel-cache: "

#: realpath of an installed FMU resources folder -> its build id
_ROOTS: dict[str, str] = {}
#: realpath of a resources folder -> private writable copy of its cache (None: none made)
_PRIVATE_COPIES: dict[str, str | None] = {}
#: build id -> archive name -> bytes (one compile per build id and process)
_COMPILED: dict[str, dict[str, bytes]] = {}


# ------------------------------------------------------------------------ run side


def install(resources: str | os.PathLike) -> bool:
    """Make numba keep the kernels of the code under ``resources`` in its shipped cache.

    ``resources`` is an FMU's resources folder (it holds ``build_id.txt``). Numba is not
    imported for this: if it is not loaded yet, :class:`FmuCacheLocator` is put in place
    as soon as ``numba.core.caching`` has been executed (an FMU whose model uses no
    kernel never loads numba). Returns False, changing nothing, without a build id.
    """
    root = os.path.realpath(resources)
    try:
        build_id = Path(root, BUILD_ID_FILE).read_text().strip()
    except OSError:
        return False
    _ROOTS[root] = build_id
    caching = sys.modules.get("numba.core.caching")
    if caching is not None:
        _insert_locator(caching)
    elif not any(type(f).__name__ == _AfterNumbaCaching.__name__ for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterNumbaCaching())
    return True


def installed_roots() -> dict[str, str]:
    """The resources folders :func:`install` applies to, with their build ids."""
    return dict(_ROOTS)


def _insert_locator(caching) -> bool:
    """Put :class:`FmuCacheLocator` first in ``caching``'s locator list (once: a copy of
    it from a re-imported module is replaced). False if this numba's internals differ:
    the FMU then compiles as without a shipped cache."""
    global FmuCacheLocator
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    base = getattr(caching, "_CacheLocator", None)
    if not isinstance(classes, list) or not isinstance(base, type):
        return False
    FmuCacheLocator = _locator_class(base)
    classes[:] = [FmuCacheLocator] + [
        c for c in classes if (c.__module__, c.__name__) != (__name__, "FmuCacheLocator")]
    return True


class _AfterNumbaCaching(importlib.abc.MetaPathFinder):
    """Import hook: runs :func:`_insert_locator` right after ``numba.core.caching`` is
    executed (numba imports it with its dispatcher, before any kernel is decorated)."""

    def find_spec(self, fullname, path, target=None):
        if fullname != "numba.core.caching":
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        exec_module = loader.exec_module

        def exec_then_insert(module):
            exec_module(module)
            _insert_locator(module)
            if self in sys.meta_path:
                sys.meta_path.remove(self)

        loader.exec_module = exec_then_insert  # this spec's own loader instance
        return spec


def _root_of(py_file: str) -> str | None:
    real = os.path.realpath(py_file)
    for root in _ROOTS:
        if real.startswith(root + os.sep):
            return root
    return None


@functools.cache
def _content_hash(path: str, mtime_ns: int, size: int) -> str:
    # keyed by mtime and size too, so a file changed while the process runs is re-hashed
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _private_copy(root: str) -> str | None:
    """A writable copy of ``root``'s shipped cache in a private temporary folder, made
    once per process and removed at exit; None if it cannot be made."""
    if root not in _PRIVATE_COPIES:
        try:
            tmp = tempfile.mkdtemp(prefix="cvt-fmu-numba-")
            atexit.register(shutil.rmtree, tmp, True)
            dest = os.path.join(tmp, CACHE_DIR)
            shipped = os.path.join(root, CACHE_DIR)
            os.makedirs(dest)
            for folder, _, names in os.walk(shipped):
                target = os.path.join(dest, os.path.relpath(folder, shipped))
                os.makedirs(target, exist_ok=True)
                for name in names:  # copyfile: the copies are writable whatever the modes
                    shutil.copyfile(os.path.join(folder, name), os.path.join(target, name))
            _PRIVATE_COPIES[root] = dest
        except OSError:
            _PRIVATE_COPIES[root] = None
    return _PRIVATE_COPIES[root]


#: the locator class, made from numba's ``_CacheLocator`` once numba is loaded
FmuCacheLocator: type | None = None


@functools.cache
def _locator_class(base: type) -> type:
    class FmuCacheLocator(base):
        """Numba cache locator for the kernels of an FMU's bundled code.

        Applies only to source files under a resources folder passed to
        :func:`install`; any other file is left to numba's own locators. The cache path
        is ``<resources>/numba_cache/<the source's folder relative to resources>``, and
        the source stamp ``(tag, build id, size, sha256 of the file)``: it depends
        neither on where the FMU was extracted nor on the extracted files' mtimes.
        """

        def __init__(self, py_func, py_file: str, root: str, cache_dir: str):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._build_id = _ROOTS[root]
            source_dir = os.path.dirname(os.path.realpath(py_file))
            self._cache_path = os.path.join(cache_dir, os.path.relpath(source_dir, root))

        def get_cache_path(self) -> str:
            return self._cache_path

        def get_source_stamp(self):
            st = os.stat(self._py_file)
            return (_STAMP_TAG, self._build_id, st.st_size,
                    _content_hash(self._py_file, st.st_mtime_ns, st.st_size))

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            root = _root_of(py_file) if os.path.isfile(py_file) else None
            if root is None:
                return None

            def cache_dirs() -> Iterator[str | None]:
                yield os.path.join(root, CACHE_DIR)
                yield _private_copy(root)  # asked for only if the shipped one is read-only

            for cache_dir in cache_dirs():
                if cache_dir is None:
                    continue
                locator = cls(py_func, py_file, root, cache_dir)
                try:
                    locator.ensure_cache_path()  # numba's: makes it, tries a temporary file
                except OSError:
                    continue
                return locator
            return None

    return FmuCacheLocator


# ---------------------------------------------------------------------- build side


def cache_files(script: Path, code) -> dict[str, bytes]:
    """Archive name -> bytes of the compiled kernels to ship in the FMU of ``script``.

    The same files for every one of the project's slaves (``fmu_build.build.FMU_SCRIPTS``);
    empty for any other script, when :data:`DISABLE_ENV` is set, or when the warm-up
    failed (a warning says why). The first call for a build id compiles the kernels of
    all the project's slaves at once (:func:`compile_kernels`); later calls for that
    build id in the process reuse them, and so do later build processes on this machine
    (kept in the temporary folder, :func:`_kept_folder`).
    """
    from .build import FMU_SCRIPTS, SLAVE_DIR

    script = Path(script).resolve()
    if script.parent != SLAVE_DIR.resolve() or script.name not in FMU_SCRIPTS.values():
        return {}
    if os.environ.get(DISABLE_ENV):
        return {}
    if code.build_id not in _COMPILED:
        kept = _kept_compilation(code.build_id)
        if kept is None:
            scripts = [SLAVE_DIR / name for name in FMU_SCRIPTS.values()]
            kept = compile_kernels(code, scripts)
            if kept:
                _keep_compilation(code.build_id, kept)
        _COMPILED[code.build_id] = kept
    return _COMPILED[code.build_id]


def _kept_folder(build_id: str) -> Path:
    """Where a build's compiled kernels are kept between build processes: the system's
    temporary folder, one folder per build id, Python, numba and CPU (what numba's
    compiled code depends on; the build id covers every line of the bundled code)."""
    import hashlib
    import importlib.metadata
    import platform

    try:
        cpu = next((line for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name")), platform.processor())
    except OSError:
        cpu = platform.processor()
    key = hashlib.sha256("|".join((
        build_id, sys.version, importlib.metadata.version("numba"), platform.machine(), cpu,
    )).encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / "cvt-fmu-kernels" / key


def _kept_compilation(build_id: str) -> dict[str, bytes] | None:
    folder = _kept_folder(build_id)
    index = folder / "files.txt"
    if not index.is_file():
        return None
    try:
        names = index.read_text().splitlines()
        return {name: (folder / "files" / name).read_bytes() for name in names}
    except OSError:
        return None


def _keep_compilation(build_id: str, files: dict[str, bytes]) -> None:
    """Write the compiled kernels whole into a fresh folder, then rename it into place
    (a concurrent build that got there first wins; its files are the same build's)."""
    folder = _kept_folder(build_id)
    if folder.exists():
        return
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=folder.name + ".", dir=folder.parent))
        for name, data in files.items():
            path = staging / "files" / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        (staging / "files.txt").write_text("\n".join(files) + "\n")
        try:
            staging.rename(folder)
        except OSError:  # another build renamed its copy first
            shutil.rmtree(staging, ignore_errors=True)
    except OSError:
        pass  # keeping is an optimisation; the FMUs have their cache either way


def compile_kernels(code, scripts: Sequence[Path]) -> dict[str, bytes]:
    """Compile the kernels the slave ``scripts`` use, in one subprocess over a staging
    copy of ``code`` (a :class:`fmu_build.build.Bundle`); return archive name -> bytes.

    Prints the time it took to stderr. A failed warm-up is a warning, not an error: the
    FMUs are then built without a cache (and compile on first use, as before).
    """
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cvt-fmu-kernels-") as tmp:
        root = Path(os.path.realpath(tmp)) / "resources"
        for arcname, data in code.files.items():
            path = root / Path(arcname).relative_to("resources")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        (root / BUILD_ID_FILE).write_text(code.build_id)
        for script in scripts:
            shutil.copyfile(script, root / Path(script).name)
        try:
            proc = subprocess.run(
                [sys.executable, "-B", "-c", _WARM_UP_CALL, str(root),
                 *(Path(s).stem for s in scripts)],
                cwd=tmp, capture_output=True, text=True, timeout=1800, check=False)
            if proc.returncode != 0 or _RESULT_PREFIX not in proc.stdout:
                tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                raise RuntimeError(f"exit status {proc.returncode}: {tail}")
        except (OSError, RuntimeError, subprocess.TimeoutExpired) as exc:
            print(f"cvt-fmu build: warning: no numba kernel cache in the FMUs, the warm-up "
                  f"failed ({exc}); they compile their kernels on first use", file=sys.stderr)
            return {}
        cache = root / CACHE_DIR
        files = {f"resources/{CACHE_DIR}/{path.relative_to(cache).as_posix()}": path.read_bytes()
                 for path in sorted(cache.rglob("*")) if path.suffix in (".nbi", ".nbc")}
    print(f"cvt-fmu build: numba kernels compiled for the FMUs' cache in "
          f"{time.perf_counter() - start:.1f} s ({len(files)} files, "
          f"{sum(map(len, files.values())) / 1e6:.1f} MB in each FMU before compression)",
          file=sys.stderr)
    return files


def _warm_up(root: str, stems: Sequence[str]) -> None:
    """The build-time subprocess: run each slave script's FMU for a few steps from the
    staging folder ``root``, all in this one process as a host running them together
    would. ``fmu_build`` (this package, imported from ``root``) installed the locator, so
    numba writes the kernels into ``root/numba_cache``."""
    from pythonfmu.enums import Fmi2Status

    root = os.path.realpath(root)
    if root not in _ROOTS:
        raise RuntimeError(f"the kernel cache locator is not installed for {root}")
    for stem in stems:
        module = importlib.import_module(stem)
        cvt_file = os.path.realpath(sys.modules["cvt_fmu"].__file__)
        if not cvt_file.startswith(root + os.sep):
            raise RuntimeError(f"cvt_fmu was imported from {cvt_file}, not from {root}")
        slave_class = next(v for v in vars(module).values()
                           if isinstance(v, type) and v.__module__ == stem
                           and hasattr(v, "fmu_name"))
        slave = slave_class(instance_name="kernel-cache", resources=root)
        slave.setup_experiment(0.0, None, None)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        for k in range(_WARM_UP_STEPS):
            slave.do_step(k * _WARM_UP_DT_S, _WARM_UP_DT_S)
        errors = [m.msg for m in slave.log_queue if m.status >= Fmi2Status.error]
        if errors:
            raise RuntimeError(f"{stem}: {errors[0]}")
    print(_RESULT_PREFIX + "done", flush=True)
