"""The compiled physics kernels: one C source per model, shared with the C FMUs.

``drive.c`` (motor-winch drive: ``motor_winch`` and the ``force_observer``'s model copy)
and ``vessel.c`` (``heave_vessel``) hold each model's state and parameters in a C
struct and step it.  The native components call them through cffi (ABI mode, the
library opened with ``dlopen``); ``cosim.fmi.build`` compiles the same files into the
FMUs (``fmu.json``: ``kernels``), with the same flags (:data:`CFLAGS`), so native and
FMU runs of a model are the same code and agree bit for bit.

Compilation: on first use, into a cache (``$COSIM_KERNEL_CACHE``, else
``$XDG_CACHE_HOME/cosim/kernels``, else ``~/.cache/cosim/kernels``), one shared library
per content hash of the sources, flags and compiler, built under a file lock and moved
into place atomically.  Why not at install time (a setup.py extension): the install is
editable (``pip install -e``), so C sources edited or merged later would silently run
against a stale binary; the hash key rebuilds exactly when they change, and several
checkouts can share one cache.  ABI mode needs no Python headers, only the C compiler
the FMU build already uses (``$CC``, else ``gcc``, else ``cc``); without one the first
kernel use raises a :class:`~cosim.errors.UserError` saying so.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ...errors import UserError

HERE = Path(__file__).resolve().parent
SOURCES = ("drive.c", "vessel.c")
HEADERS = ("cosim_expm.h", "drive.h", "vessel.h")
#: compiler flags of the kernels and the FMUs: no fused multiply-add, so the same source
#: gives the same bits in both forms
CFLAGS = ("-O3", "-std=c99", "-ffp-contract=off", "-fPIC", "-Wall", "-Wno-unused-parameter",
          "-Wno-unused-variable", "-Wno-unused-function")

_ffi = None
_lib = None


def compiler() -> str:
    """The C compiler to use: ``$CC``, else ``gcc``, else ``cc`` (UserError if none)."""
    for cc in (os.environ.get("CC"), "gcc", "cc"):
        if cc and shutil.which(cc.split()[0]):
            return cc
    raise UserError("no C compiler found: cosim compiles its physics kernels on first use "
                    "(install gcc, e.g. apt-get install gcc, or set CC)", str(HERE))


def cache_dir() -> Path:
    env = os.environ.get("COSIM_KERNEL_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cosim" / "kernels"


def _cdef(src: Path = HERE) -> str:
    """The headers without preprocessor lines, #define'd sizes substituted (for cffi)."""
    text = "\n".join((src / h).read_text() for h in ("drive.h", "vessel.h"))
    consts = dict(re.findall(r"^#define\s+(\w+)\s+(\d+)", text, re.M))
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    for name, value in consts.items():
        text = re.sub(rf"\b{name}\b", value, text)
    return text


def _build(cc: str, target: Path, src: Path = HERE, sources=SOURCES, includes=(),
           what: str = "the physics kernels") -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=target.stem, suffix=".so.tmp", dir=target.parent)
    os.close(fd)
    cmd = [*cc.split(), "-shared", *CFLAGS, f"-I{src}", *[f"-I{i}" for i in includes],
           *[str(src / s) for s in sources], "-o", tmp, "-lm"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise UserError(f"compiling {what} failed (exit {res.returncode}):\n"
                            f"{res.stderr.strip()}\ncommand: {' '.join(cmd)}", str(src))
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def library_path() -> Path:
    """Path of the compiled kernel library, building it first if needed."""
    return shared_library("cosim_kernels", HERE, SOURCES, HEADERS)


def shared_library(stem: str, src: Path, sources, headers=(), includes=(),
                   what: str = "the physics kernels") -> Path:
    """Path of the shared library ``stem_<hash>.so`` compiled from ``sources`` (names in
    ``src``) with :data:`CFLAGS` and ``-I`` ``src`` and ``includes``, building it first if
    needed: one per content hash of the sources, ``headers`` (names in ``src`` or paths),
    flags and compiler, in :func:`cache_dir`, under a file lock, moved in atomically.
    ``what`` names it in a compile error."""
    cc = compiler()
    h = hashlib.sha256()
    for name in (*sources, *headers):
        h.update(str(name).encode() + b"\0" + (Path(src) / name).read_bytes())
    h.update(repr((cc, CFLAGS, sys.platform, [str(i) for i in includes])).encode())
    target = cache_dir() / f"{stem}_{h.hexdigest()[:16]}.so"
    if target.exists():
        return target
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create the kernel cache: {e.strerror} "
                        "(set COSIM_KERNEL_CACHE)", str(target.parent)) from None
    try:
        import fcntl
    except ImportError:                     # no flock: the atomic rename still makes it safe
        fcntl = None
    with open(target.with_suffix(".lock"), "w") as lock:
        if fcntl:
            fcntl.flock(lock, fcntl.LOCK_EX)
        if not target.exists():             # another process may have built it meanwhile
            _build(cc, target, Path(src), tuple(sources), tuple(includes), what)
    return target


def load():
    """(ffi, lib) of the kernels, compiled on first use."""
    global _ffi, _lib
    if _lib is None:
        import cffi
        ffi = cffi.FFI()
        ffi.cdef(_cdef())
        _lib = ffi.dlopen(str(library_path()))
        _ffi = ffi
    return _ffi, _lib


class Kernel:
    """One kernel struct (``ctype``, e.g. ``"cosim_winch"``) owned by a component.

    ``ptr`` is the cffi pointer passed to the C functions, ``out`` a memoryview of its
    ``out`` array (the outputs in the order the C header documents).  A deep copy copies
    the struct, so a component's ``get_state``/``set_state`` snapshot covers the kernel.
    """

    __slots__ = ("ctype", "ptr", "out")

    def __init__(self, ctype: str):
        ffi, _ = load()
        self.ctype = ctype
        self.ptr = ffi.new(ctype + " *")
        self.out = memoryview(ffi.buffer(self.ptr.out)).cast("d")

    def __deepcopy__(self, memo):
        ffi, _ = load()
        k = Kernel(self.ctype)
        ffi.memmove(k.ptr, self.ptr, ffi.sizeof(self.ctype))
        return k

    def __copy__(self):
        return self.__deepcopy__({})

    def __getstate__(self):
        ffi, _ = load()
        return {"ctype": self.ctype, "bytes": bytes(ffi.buffer(self.ptr))}

    def __setstate__(self, state):
        ffi, _ = load()
        self.__init__(state["ctype"])
        ffi.memmove(self.ptr, state["bytes"], len(state["bytes"]))


def field(kernel: Kernel, name: str):
    """Pointer to the member ``name`` of ``kernel``'s struct (e.g. its ``cosim_drive``)."""
    ffi, _ = load()
    return ffi.addressof(kernel.ptr[0], name)


def struct(ctype: str, values: dict):
    """A new C struct ``ctype`` (cffi pointer) initialised from ``values``."""
    ffi, _ = load()
    return ffi.new(ctype + " *", values)


__all__ = ["CFLAGS", "HERE", "Kernel", "SOURCES", "compiler", "field", "load", "shared_library",
           "struct"]
