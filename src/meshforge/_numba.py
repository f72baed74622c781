"""The one decorator for meshforge's numba kernels, the choice of a writable cache folder, and the
first-compile notice.

numba writes compiled kernels next to their source by default; in a read-only install with no
writable HOME that fails at *import*.  Before numba is imported we therefore pick a folder:
``$NUMBA_CACHE_DIR`` if set, else the user cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``)
under ``meshforge/numba``, else a per-user temporary folder.  Kernels compiled once are then
loaded from that folder by every later process (about 0.4 s instead of tens of seconds).

numba invalidates a cached kernel only when *its own* source file changes, not when an inner
kernel it inlined from another file does.  The kernels therefore live in a sub-folder named
after a fingerprint of the contents of all of meshforge's source files: an upgrade or an edit
anywhere gives a fresh cache instead of stale machine code.  Inside it a kernel's cache is found
by its package-relative path (not, as numba's own locators do, by the absolute folder of its
source and that file's modification time), so kernels compiled in one copy of the package load
in another.  A wheel built from the source tree ships the kernels compiled at build time
(``setup.py``, in ``meshforge/_kernels``); a fresh cache folder adopts them when they were
compiled for this source, Python, machine, numpy, numba and numba settings
(``MESHFORGE_SHIPPED_KERNELS=0``: never), so a fresh install's first run loads instead of
compiling.

numba itself (0.2-0.3 s to import) is imported by the first kernel *call*, not by this module or
by a kernel's definition, and each kernel's numba dispatcher (about 1-3 ms to make, with its disk
cache) is made on its first call: importing a module costs nothing for the kernels a command does
not run, and ``import meshforge`` and the command line's argument parsing stay cheap.

A kernel that is not in the cache compiles on its first call, which takes seconds.  With
:func:`compile_notice` switched on (the command line does it unless ``--json`` is given; library
code stays silent unless asked), the first such compilation in the process prints one line on
standard error, so a first run does not look hung.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import tempfile
import threading
import types
from collections.abc import Callable, Iterator
from typing import Any, TypeVar, overload

__all__ = ["kernel", "LazyKernel", "KERNELS", "cache_dir", "compile_notice"]


def _writable(folder: str) -> bool:
    try:
        os.makedirs(folder, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=folder, prefix=".probe", delete=True)
        probe.close()
        return True
    except OSError:
        return False


def _choose_cache_dir() -> str | None:
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen and _writable(chosen):
        return chosen
    candidates = []
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        candidates.append(os.path.join(xdg, "meshforge", "numba"))
    home = os.path.expanduser("~")
    if home and home != "~":
        candidates.append(os.path.join(home, ".cache", "meshforge", "numba"))
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    try:
        candidates.append(os.path.join(tempfile.gettempdir(), f"meshforge-numba-{uid}"))
    except FileNotFoundError:  # no usable temporary folder at all
        pass
    for folder in candidates:
        if _writable(folder):
            return folder
    return None


PACKAGE = os.path.dirname(os.path.abspath(__file__))
"""The folder of the meshforge package (its source files and, in a built wheel, its shipped kernels)."""

SHIPPED = os.path.join(PACKAGE, "_kernels")
"""Kernels compiled when the wheel was built (``setup.py``), adopted by a fresh cache folder."""

SHIPPED_MANIFEST = "MANIFEST.json"  # in SHIPPED: the fingerprint and the versions they were compiled with
_ADOPTED = ".shipped"  # in a versioned cache folder: the shipped kernels were considered (the verdict inside)
_MEMO = "fingerprints"  # in the cache folder: (file stamps -> content fingerprint) of recent sources


def _source_files() -> list[tuple[str, str]]:
    """(path relative to the package, absolute path) of every source file of meshforge, sorted."""
    found = []
    for folder, subfolders, files in os.walk(PACKAGE):
        subfolders[:] = [d for d in subfolders if d != "__pycache__" and not (folder == PACKAGE and d == "_kernels")]
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                found.append((os.path.relpath(path, PACKAGE).replace(os.sep, "/"), path))
    return sorted(found)


def _content_fingerprint(files: list[tuple[str, str]]) -> str:
    """A digest of the names and contents of ``files`` (what pip installs: it does not keep mtimes)."""
    digest = hashlib.sha1()
    for relative, path in files:
        with open(path, "rb") as source:
            content = source.read()
        digest.update(f"{relative}\0{len(content)}\0".encode())
        digest.update(content)
    return digest.hexdigest()[:12]


def _source_fingerprint(memo_folder: str | None = None) -> str:
    """A fingerprint of the contents of all of meshforge's source files.

    Hashing the contents (1.7 MB) costs about 8 ms; the files' stamps (names, sizes, modification
    times) about 1.5 ms.  With ``memo_folder``, the content fingerprint of recently seen stamps is
    kept there, so a warm process stats the files and reads the memo only.
    """
    files = _source_files()
    stamps = hashlib.sha1()
    for relative, path in files:
        stat = os.stat(path)
        stamps.update(f"{relative}:{stat.st_size}:{stat.st_mtime_ns}\n".encode())
    key = stamps.hexdigest()[:16]
    memo = os.path.join(memo_folder, _MEMO) if memo_folder else None
    lines: list[str] = []
    if memo is not None:
        try:
            with open(memo, encoding="ascii") as remembered:
                lines = remembered.read().splitlines()
        except (OSError, ValueError):
            lines = []
        for line in lines:
            stamp, _, fingerprint = line.partition(" ")
            if stamp == key and len(fingerprint) == 12:
                return fingerprint
    fingerprint = _content_fingerprint(files)
    if memo is not None:
        try:
            temporary = f"{memo}.{os.getpid()}.tmp"
            with open(temporary, "w", encoding="ascii") as remembered:
                remembered.write("\n".join([*lines[-15:], f"{key} {fingerprint}"]) + "\n")
            os.replace(temporary, memo)
        except OSError:
            pass
    return fingerprint


def _versioned(folder: str | None) -> str | None:
    global fingerprint
    if folder is None:
        fingerprint = _source_fingerprint()
        return None
    if os.path.basename(os.path.normpath(folder)).startswith("src-"):
        # $NUMBA_CACHE_DIR set to a versioned folder by a parent meshforge process (pool and Dask
        # workers inherit it): version its parent again, not a folder inside it (an empty cache:
        # every kernel compiled again in every worker).
        folder = os.path.dirname(os.path.normpath(folder))
    fingerprint = _source_fingerprint(folder)
    versioned = os.path.join(folder, f"src-{fingerprint}")
    fresh = not os.path.isdir(versioned)
    if not _writable(versioned):
        return None
    if fresh:
        _prune_old_caches(folder, keep=versioned)
    if (os.path.isdir(SHIPPED) and os.environ.get("MESHFORGE_SHIPPED_KERNELS", "1") != "0"
            and not os.path.exists(os.path.join(versioned, _ADOPTED))):
        _adopt_shipped(versioned)
    return versioned


def shipped_manifest() -> dict[str, str]:
    """What shipped kernels must match to be used: meshforge's source fingerprint, Python, the
    machine, numpy, numba and numba's settings from the environment (``NUMBA_BOUNDSCHECK``,
    ``NUMBA_OPT`` …: none when the wheel is built).  numba's own index also keys each kernel on
    numba's version and the CPU's name and features, so a different CPU compiles as without
    shipped kernels."""
    import platform
    from importlib.metadata import version

    import numpy

    settings = sorted(f"{name}={value}" for name, value in os.environ.items()
                      if name.startswith("NUMBA_") and name != "NUMBA_CACHE_DIR")
    return {"fingerprint": fingerprint, "python": f"{sys.implementation.cache_tag}{getattr(sys, 'abiflags', '')}",
            "machine": platform.machine(), "numpy": numpy.__version__, "numba": version("numba"),
            "numba settings": " ".join(settings)}


def _adopt_shipped(versioned: str) -> str:
    """Put the kernels shipped in the wheel into the fresh cache folder ``versioned`` if they were
    compiled for this source, Python, machine, numpy and numba (hard links, else copies; files of
    the folder are kept); returns the verdict, also written to ``versioned/.shipped``."""
    import json

    try:
        with open(os.path.join(SHIPPED, SHIPPED_MANIFEST), encoding="utf-8") as manifest_file:
            manifest = json.load(manifest_file)
        here = shipped_manifest()
        differ = [name for name in here if manifest.get(name) != here[name]]
        verdict = "used" if not differ else "not used: built for another " + ", ".join(differ)
        if not differ:
            _link_tree(SHIPPED, versioned)
    except (OSError, ValueError, ImportError) as error:
        verdict = f"not used: {error}"
    try:
        with open(os.path.join(versioned, _ADOPTED), "w", encoding="utf-8") as mark:
            mark.write(verdict + "\n")
    except OSError:
        pass
    return verdict


def _link_tree(source: str, target: str) -> None:
    """Every file under ``source`` (but its manifest) at the same place under ``target`` unless one is
    there: data files before index files, each put in place atomically, so that a process reading the
    cache meanwhile finds either nothing or a complete kernel."""
    files = []
    for folder, _, names in os.walk(source):
        for name in names:
            if folder != source or name != SHIPPED_MANIFEST:
                files.append(os.path.relpath(os.path.join(folder, name), source))
    for relative in sorted(files, key=lambda f: (f.endswith(".nbi"), f)):
        destination = os.path.join(target, relative)
        if os.path.exists(destination):
            continue
        os.makedirs(os.path.dirname(destination), exist_ok=True)
        temporary = f"{destination}.{os.getpid()}.tmp"
        try:
            os.link(os.path.join(source, relative), temporary)  # numba replaces files, never writes into them
        except OSError:
            import shutil

            shutil.copyfile(os.path.join(source, relative), temporary)
        os.replace(temporary, destination)


def _prune_old_caches(folder: str, *, keep: str, newest: int = 3, older_than: float = 3600.0) -> None:
    """Drop caches of earlier sources: all but the ``newest`` few, and only those unused for an hour
    (a process of the earlier version may still be running)."""
    import shutil
    import time

    try:
        entries = [os.path.join(folder, n) for n in os.listdir(folder) if n.startswith("src-")]
        entries = sorted((e for e in entries if e != keep), key=os.path.getmtime, reverse=True)
        for entry in entries[newest - 1:]:
            if time.time() - os.path.getmtime(entry) > older_than:
                shutil.rmtree(entry, ignore_errors=True)
    except OSError:
        pass


fingerprint = ""
"""The fingerprint of meshforge's source files: the cache sub-folder ``src-<fingerprint>``."""

cache_dir = _versioned(_choose_cache_dir())
if cache_dir is not None:
    os.environ["NUMBA_CACHE_DIR"] = cache_dir

_numba: types.ModuleType | None = None  # the numba module, once the first kernel needed it

_F = TypeVar("_F", bound=Callable[..., Any])


def _import_numba() -> types.ModuleType:
    """numba, imported on first use, pointed at the cache folder and listening for compilations."""
    global _numba
    if _numba is None:
        import numba
        from numba.core import event

        if cache_dir is not None:
            # numba may have been imported before meshforge and read its config already.
            numba.config.CACHE_DIR = cache_dir  # type: ignore[attr-defined]  # numba ships no type information
        from numba.extending import typeof_impl

        event.register("numba:compile", _first_compile_listener(event.Listener))  # type: ignore[no-untyped-call]  # numba is unannotated
        _locate_kernels_by_package_path()
        _load_cached_kernels_lightly()

        @typeof_impl.register(LazyKernel)
        def _typeof_lazy_kernel(value: LazyKernel, context: Any) -> Any:  # a kernel passed to or reached from another kernel
            return typeof_impl(value.dispatcher, context)

        _numba = numba
    return _numba


_ENSURED: set[str] = set()  # cache sub-folders found writable in this process


def _locate_kernels_by_package_path() -> None:
    """Cache meshforge's kernels under their package-relative path, stamped with the source fingerprint.

    numba's own locators put a kernel's cache in a folder named after the absolute folder of its
    source file and stamp it with that file's modification time and size (its contents too, from
    numba 0.61): a wheel's kernels, compiled in a build folder, would never be found in
    site-packages, and pip does not keep modification times.  For kernels of meshforge's own
    files this locator (tried before numba's) uses ``<cache>/meshforge/<sub-package>`` and the
    content fingerprint of the whole source (which the versioned folder is named after already),
    so the cache is the same wherever the package is installed.  numba still keys every compiled
    signature on numba's version, the CPU's name and features and the function's bytecode: a
    different machine or numba compiles as without the cache.
    """
    try:
        from numba.core import caching
    except ImportError:
        return
    implementation = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    base = getattr(caching, "_CacheLocator", None)
    locators = getattr(implementation, "_locator_classes", None)
    if base is None or not isinstance(locators, list) or any(
            getattr(locator, "meshforge_locator", False) for locator in locators):
        return

    class PackageLocator(base):  # type: ignore[misc, valid-type]  # numba's class, known at run time
        meshforge_locator = True

        def __init__(self, py_func: Callable[..., Any], py_file: str, root: str):
            self._lineno = py_func.__code__.co_firstlineno
            relative = os.path.relpath(os.path.dirname(os.path.abspath(py_file)), PACKAGE)
            self._cache_path = os.path.normpath(os.path.join(root, "meshforge", relative))

        def ensure_cache_path(self) -> None:
            if self._cache_path not in _ENSURED:
                super().ensure_cache_path()
                _ENSURED.add(self._cache_path)

        def get_cache_path(self) -> str:
            return self._cache_path

        def get_source_stamp(self) -> str:
            return f"meshforge-source-{fingerprint}"

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Callable[..., Any], py_file: str) -> PackageLocator | None:
            root = cache_dir
            path = os.path.abspath(py_file)
            if root is None or not path.startswith(PACKAGE + os.sep) or not os.path.isfile(path):
                return None
            locator = cls(py_func, path, root)
            try:
                locator.ensure_cache_path()
            except OSError:
                return None
            return locator

    locators.insert(0, PackageLocator)


def _load_cached_kernels_lightly() -> None:
    """Load meshforge's cached kernels without initialising numba's whole CPU target first.

    numba refreshes its target context before it loads any cached kernel: it imports every
    implementation module it has (``numba.np.arraymath`` among them, which imports
    ``scipy.linalg`` to check for BLAS) and installs their registries, about 0.4 s of CPU in
    every process, although a cached kernel's machine code needs none of it: only numba's
    runtime (NRT) must be initialised, for kernels that allocate arrays.  For the kernels
    :func:`kernel` makes (their caches are marked when their dispatchers are made) the lookup therefore initialises the runtime alone; a kernel that does have
    to compile still refreshes the whole context first (numba's compiler does, before typing),
    and other packages' numba functions load as numba loads them.  If numba's internals are not
    the ones this was written against (numba 0.5x-0.6x), numba's own loading is left in place.
    """
    try:
        from numba.core.caching import Cache
        from numba.core.runtime import rtsys  # type: ignore[attr-defined]  # numba ships no type information
    except ImportError:  # a numba without these internals: keep its own loading
        return
    standard = Cache.load_overload
    if getattr(standard, "meshforge_light", False) or not all(
            hasattr(Cache, name) for name in ("_load_overload", "_guard_against_spurious_io_errors")):
        return

    def load_overload(self: Cache, sig: object, target_context: object) -> object:
        if not getattr(self, "meshforge_kernel", False):
            return standard(self, sig, target_context)  # type: ignore[no-untyped-call]  # numba is unannotated
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)  # type: ignore[no-untyped-call]  # numba is unannotated
        return None  # the guard swallowed a spurious I/O error: compile instead (as numba does)

    load_overload.meshforge_light = True  # type: ignore[attr-defined]
    Cache.load_overload = load_overload  # type: ignore[method-assign]


NOTICE = "meshforge: compiling kernels for the first run (cached afterwards) …"
NOTICE_NO_CACHE = ("meshforge: compiling kernels (no writable cache folder: they compile again in every "
                   "process) …")

_notice = {"enabled": False, "shown": False}


def compile_notice(enabled: bool = True) -> bool:
    """Print one line on standard error when a kernel first compiles in this process (``enabled``);
    returns the previous setting.

    Off by default: library code stays silent.  The command line switches it on (unless ``--json``
    is given) for the run of one command.  The line is shown at most once per process.
    """
    previous = _notice["enabled"]
    _notice["enabled"] = bool(enabled)
    return previous


def _first_compile_listener(listener_base: Any) -> Any:
    class FirstCompile(listener_base):  # type: ignore[misc]  # numba's Listener, known at run time
        def on_start(self, event: Any) -> None:
            if _notice["enabled"] and not _notice["shown"]:
                _notice["shown"] = True
                print(NOTICE if cache_dir is not None else NOTICE_NO_CACHE, file=sys.stderr, flush=True)

        def on_end(self, event: Any) -> None:
            pass

    return FirstCompile()


KERNELS: list[LazyKernel] = []
"""Every entry-point kernel made by :func:`kernel`, so ``meshforge precompile`` can check it compiled all."""

_MAKING = threading.RLock()
_BEING_MADE = object()  # LazyKernel._dispatcher while its callees are resolved (a kernel may call itself)


class LazyKernel:
    """A meshforge kernel: ``function`` compiled by ``numba.njit(**options)`` when first called.

    Calling it, or reading any attribute of numba's dispatcher (``signatures``, ``compile`` …),
    makes the dispatcher.  Before that, the kernels ``function`` calls (module globals, attributes
    of modules, closure cells) are made too and put in place of their ``LazyKernel``, so numba
    compiles ``function`` against real dispatchers (and inlines ``inline=True`` ones).
    """

    def __init__(self, function: Callable[..., Any], options: dict[str, Any]):
        functools.update_wrapper(self, function)
        self.py_func = function
        self._options = options
        self._dispatcher: Any = None

    @property
    def dispatcher(self) -> Any:
        """numba's dispatcher of this kernel (made now if it was not)."""
        dispatcher = self._dispatcher
        if dispatcher is None or dispatcher is _BEING_MADE:
            with _MAKING:  # another thread making it: wait for it
                if self._dispatcher is None:
                    self._dispatcher = _make_dispatcher(self)
                dispatcher = self._dispatcher
        return dispatcher

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name in ("_dispatcher", "_options", "py_func"):
            raise AttributeError(name)
        return getattr(self.dispatcher, name)

    def __repr__(self) -> str:
        state = "compiled on first call" if self._dispatcher is None else repr(self._dispatcher)
        return f"<meshforge kernel {self.py_func.__module__}.{self.py_func.__qualname__}: {state}>"


def _make_dispatcher(lazy: LazyKernel) -> Any:
    function = lazy.py_func
    lazy._dispatcher = _BEING_MADE  # a recursive reference to itself is left alone
    try:
        _resolve_callees(function)
        dispatcher = _import_numba().njit(**lazy._options)(function)
        cache = getattr(dispatcher, "_cache", None)
        if cache is not None:
            cache.meshforge_kernel = True  # loaded lightly (_load_cached_kernels_lightly)
        # numba runs every installed numba extension's entry point before a dispatcher's first
        # compile or cache load (importlib.metadata scans every installed package: 30 ms here, more
        # with heavy extensions installed).  meshforge's kernels take and return plain numpy arrays
        # and numbers, whose types need no extension: skip it for them (other numba functions of
        # the process still run it on their first call).
        dispatcher._compilation_chain_init_hook = _no_extensions
    except BaseException:
        lazy._dispatcher = None
        raise
    if function.__globals__.get(function.__name__) is lazy:
        function.__globals__[function.__name__] = dispatcher  # the module's own calls skip the wrapper
    return dispatcher


def _no_extensions() -> None:
    """Stands in for numba's extension loading on meshforge's dispatchers (see _make_dispatcher)."""


def _resolve_callees(function: Callable[..., Any]) -> None:
    """Replace the LazyKernels ``function`` refers to by their dispatchers."""
    namespace = function.__globals__
    names = set(_code_names(function.__code__))
    for name in names:
        value = namespace.get(name)
        if isinstance(value, LazyKernel):
            if value._dispatcher is not _BEING_MADE:
                namespace[name] = value.dispatcher
        elif isinstance(value, types.ModuleType):
            for attribute in names:
                inner = getattr(value, attribute, None)
                if isinstance(inner, LazyKernel) and inner._dispatcher is not _BEING_MADE:
                    setattr(value, attribute, inner.dispatcher)
    for cell in function.__closure__ or ():
        try:
            value = cell.cell_contents
        except ValueError:  # an empty cell
            continue
        if isinstance(value, LazyKernel) and value._dispatcher is not _BEING_MADE:
            cell.cell_contents = value.dispatcher


def _code_names(code: types.CodeType) -> Iterator[str]:
    yield from code.co_names
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            yield from _code_names(constant)


@overload
def kernel(function: _F, *, inner: bool = ..., refcount: bool = ..., inline: bool = ...) -> _F: ...


@overload
def kernel(function: None = None, *, inner: bool = ..., refcount: bool = ..., inline: bool = ...) -> Callable[[_F], _F]: ...


def kernel(function: Any = None, *, inner: bool = False, refcount: bool = True, inline: bool = False) -> Any:
    """Compile ``function`` as a meshforge kernel: ``@kernel``, or ``@kernel(inner=..., refcount=..., inline=...)``.

    ``njit(cache=True, nogil=True, error_model="numpy")``: cached on disk, releases the GIL,
    numpy's floating point semantics (inf/NaN instead of exceptions, measured 1.3–1.5x faster).
    Without a writable cache folder the kernel still works but compiles in every process.
    The dispatcher is made on the first call (:class:`LazyKernel`).

    ``inner=True`` marks a kernel called only from other kernels: it is compiled into its
    callers, so ``meshforge precompile`` does not expect a signature of its own.
    ``refcount=False`` compiles without numba's reference counting (its private ``_nrt`` flag):
    for tiny kernels that never allocate and are called millions of times with many array
    arguments (the editing operators), where the increfs/decrefs cost more than the work.
    Such a kernel must not create arrays.
    ``inline=True`` (an inner kernel) inlines it into its callers at numba's level: for a kernel
    with many array arguments called in a hot loop, whose call (every array passed as its
    fields) LLVM would not inline by itself (the edge cost of the decimation engine: 10 % of a
    collapse).  It makes its callers slower to compile.
    """
    if function is None:
        return lambda f: kernel(f, inner=inner, refcount=refcount, inline=inline)
    # A function without a Python source file (defined by exec, as a docs example is) is not
    # cached: numba would find its entry again in the next process but not the module to load it in.
    source = function.__code__.co_filename
    cacheable = cache_dir is not None and source.endswith(".py") and os.path.isfile(source)
    options: dict[str, Any] = dict(cache=cacheable, nogil=True, error_model="numpy")
    if not refcount:
        options["_nrt"] = False
    if inline:
        options["inline"] = "always"
    lazy = LazyKernel(function, options)
    if not inner:
        KERNELS.append(lazy)
    return lazy
