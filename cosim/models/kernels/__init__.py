"""The compiled physics kernels: one C source per model, shared with the C FMUs.

``drive.c`` (motor-winch drive: ``motor_winch`` and the ``force_observer``'s model copy),
``vessel.c`` (``heave_vessel``), ``wave_sine.c``, ``lookup_mooring.c``, ``force_ring.c``
and ``force_controller.c`` hold each model's state and parameters in a C struct and step
it.  Compiled steps (``cstep.h``, :class:`CStep`): every one of these components also
has one C function ``fn(ctx, v, t, dt)`` that steps it on a value block ``v`` (one
double per variable); its own Python ``do_step`` calls that same function through a
:class:`Block`, and a C executor may call it directly (``components.c`` holds the
functions of the drive and vessel kernels).  The native components call them through cffi (ABI mode, the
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

import copy
import hashlib
import os
import re
import struct as struct_
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from ...errors import UserError

HERE = Path(__file__).resolve().parent
SOURCES = ("drive.c", "vessel.c", "components.c", "wave_sine.c",
           "lookup_mooring.c", "force_ring.c", "force_controller.c")
#: the headers cffi reads (in this order); cosim_expm.h is internal to drive.c
CDEF_HEADERS = ("cstep.h", "drive.h", "vessel.h", "components.h", "wave_sine.h",
                "lookup_mooring.h", "force_ring.h", "force_controller.h")
HEADERS = ("cosim_expm.h",) + CDEF_HEADERS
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
    """The headers without preprocessor lines, #define'd sizes substituted (for cffi).

    Headers missing from ``src`` are skipped (an older checkout's kernels)."""
    text = "\n".join((src / h).read_text() for h in CDEF_HEADERS if (src / h).exists())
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
           *[str(src / s) for s in sources if (src / s).exists()], "-o", tmp, "-lm"]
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
    ``out`` array (the outputs in the order the C header documents; None if it has none).
    ``buffers``: the ``double[]`` arrays that pointer members of the struct point to
    (:meth:`attach`), owned here.  A deep copy copies the struct and its buffers, so a
    component's ``get_state``/``set_state`` snapshot covers the kernel; :meth:`restore`
    copies a snapshot back in place (the struct keeps its address).
    """

    __slots__ = ("ctype", "ptr", "out", "buffers")

    def __init__(self, ctype: str):
        ffi, _ = load()
        self.ctype = ctype
        self.ptr = ffi.new(ctype + " *")
        out = getattr(self.ptr, "out", None)
        self.out = None if out is None else memoryview(ffi.buffer(out)).cast("d")
        self.buffers = {}

    def attach(self, member: str, values) -> None:
        """Point ``member`` (a ``double *``) at a new array owned here: ``values`` is a
        length or a sequence of floats."""
        ffi, _ = load()
        arr = ffi.new("double[]", values)
        self.buffers[member] = arr
        setattr(self.ptr, member, arr)

    def restore(self, other: "Kernel") -> None:
        """Make this struct (and its buffers) a copy of ``other``'s, in place."""
        ffi, _ = load()
        ffi.memmove(self.ptr, other.ptr, ffi.sizeof(self.ctype))
        for member in [m for m in self.buffers if m not in other.buffers]:
            del self.buffers[member]      # the copied pointer is other's (not attached: NULL)
        for member, arr in other.buffers.items():
            mine = self.buffers.get(member)
            if mine is None or len(mine) != len(arr):
                self.attach(member, len(arr))
                mine = self.buffers[member]
            else:
                setattr(self.ptr, member, mine)
            ffi.memmove(mine, arr, ffi.sizeof(arr))

    def __deepcopy__(self, memo):
        k = Kernel(self.ctype)
        k.restore(self)
        return k

    def __copy__(self):
        return self.__deepcopy__({})

    def __getstate__(self):
        ffi, _ = load()
        return {"ctype": self.ctype, "bytes": bytes(ffi.buffer(self.ptr)),
                "buffers": {m: list(a) for m, a in self.buffers.items()}}

    def __setstate__(self, state):
        ffi, _ = load()
        self.__init__(state["ctype"])
        ffi.memmove(self.ptr, state["bytes"], len(state["bytes"]))
        for member, values in state.get("buffers", {}).items():
            self.attach(member, values)


def field(kernel: Kernel, name: str):
    """Pointer to the member ``name`` of ``kernel``'s struct (e.g. its ``cosim_drive``)."""
    ffi, _ = load()
    return ffi.addressof(kernel.ptr[0], name)


def struct(ctype: str, values: dict):
    """A new C struct ``ctype`` (cffi pointer) initialised from ``values``."""
    ffi, _ = load()
    return ffi.new(ctype + " *", values)


def ffi():
    """The kernels' cffi FFI (compiled on first use)."""
    return load()[0]


def lib():
    """The kernels' library (cffi ``dlopen``), compiled on first use."""
    return load()[1]


def address(cdata) -> int:
    """The address of a cffi pointer, array or function as an int (for another library)."""
    return int(ffi().cast("uintptr_t", cdata))


@dataclass
class CStep:
    """A component stepped from C (the compiled-step contract, ``cstep.h``).

    ``fn(ctx, block, t, dt)`` steps the component over [t, t + dt] [s] on its value block
    ``block`` (``double[]``; ``index``: variable name -> slot, for every input, output and
    local the function reads or writes); ``ctx`` is its C struct.  The component keeps
    ``ctx`` and ``block`` alive at fixed addresses.  ``load(n_steps)`` copies the
    component's Python attributes into the block (and refills what ``n_steps`` C steps
    consume, e.g. noise); ``store()`` copies the outputs and locals back.  Between the two
    the caller owns the block.
    """

    fn: Any
    ctx: Any
    block: Any
    index: dict[str, int]
    load: Callable[[int], None]
    store: Callable[[], None]

    @property
    def fn_address(self) -> int:
        return address(self.fn)

    @property
    def ctx_address(self) -> int:
        return address(self.ctx)

    @property
    def block_address(self) -> int:
        return address(self.block)


def _block_code(slots: tuple[str, ...], n_read: int, first_write: int) -> str:
    """Source of ``make(...) -> (step, load, store)`` for a block: ``step(d, t, dt)``,
    ``load(d)`` and ``store(d)`` on a component's attributes ``d``, each slot named in
    the code (no loop, closure variables: the component's hot path)."""
    def items(names):
        return "".join(f"d[{n!r}], " for n in names)
    reads, writes = slots[:n_read], slots[first_write:]
    offset = 8 * first_write
    if len(reads) <= 3:           # a few: item by item is faster than a struct call
        put = [f"        mv[{i}] = d[{n!r}]" for i, n in enumerate(reads)] or ["        pass"]
    else:
        put = [f"        pack(buf, 0, {items(reads)})"]
    return "\n".join([
        "def make(pack, pack_all, unpack, buf, mv, fn, ptr, v):",
        "    def step(d, t, dt):",
        *put,
        "        fn(ptr, v, t, dt)",
        f"        {items(writes)}= unpack(buf, {offset})" if writes else "        pass",
        "    def load(d):",
        f"        pack_all(buf, 0, {items(slots)})",
        "    def store(d):",
        f"        {items(writes)}= unpack(buf, {offset})" if writes else "        pass",
        "    return step, load, store"])


class Block:
    """A component's value block and its compiled step ``fn`` (``cstep.h``) on ``kernel``.

    Slots: the attributes ``reads`` (inputs, tunable parameters, outputs that carry
    state) are copied from the component into the block before each step, ``writes``
    (outputs, locals) back after it; a name in both has one slot.  ``step(d, t, dt)`` is
    the component's Python step on its attributes ``d`` (its ``__dict__``); ``load(d)``
    copies every slot in, ``store(d)`` the writes out (generated code, struct packing);
    :meth:`cstep` hands the same function to a C executor.
    """

    __slots__ = ("fn_name", "kernel", "slots", "index", "n_read", "first_write", "v", "buf",
                 "fn", "step", "load", "store", "_writes")

    def __init__(self, fn_name: str, kernel: Kernel, reads: Sequence[str],
                 writes: Sequence[str]):
        both = [n for n in reads if n in writes]
        slots = ([n for n in reads if n not in writes] + both
                 + [n for n in writes if n not in reads])
        self.fn_name, self.kernel, self.slots = fn_name, kernel, tuple(slots)
        self.index = {n: i for i, n in enumerate(slots)}
        self.n_read = len(reads)
        self.first_write = len(reads) - len(both)
        self._writes = self.slots[self.first_write:]
        ffi, lib = load()
        self.v = ffi.new("double[]", max(len(slots), 1))
        self.buf = ffi.buffer(self.v)
        self.fn = getattr(lib, fn_name)
        scope = {}
        exec(_block_code(self.slots, self.n_read, self.first_write), scope)
        self.step, self.load, self.store = scope["make"](
            struct_.Struct(f"{self.n_read}d").pack_into,
            struct_.Struct(f"{len(slots)}d").pack_into,
            struct_.Struct(f"{len(self._writes)}d").unpack_from, self.buf,
            memoryview(self.buf).cast("d"), self.fn, ffi.cast("void *", kernel.ptr),
            ffi.cast("double *", self.v))     # cast: cffi converts these arguments fastest

    def call(self, fn_name: str, d: dict, *args) -> None:
        """Call another function ``fn_name(ctx, v, *args)`` of the kernel (e.g. its
        initialization) on the block, with every slot copied in and the writes out."""
        self.load(d)
        getattr(lib(), fn_name)(self.kernel.ptr, self.v, *args)
        self.store(d)

    def cstep(self, d: dict, before_load: Callable[[int], None] | None = None,
              after_store: Callable[[], None] | None = None) -> CStep:
        """The :class:`CStep` of this block for the component attributes ``d``;
        ``before_load(n_steps)`` runs first in its ``load``, ``after_store()`` last in
        its ``store``."""
        def load_(n_steps: int) -> None:
            if before_load is not None:
                before_load(n_steps)
            self.load(d)

        def store_() -> None:
            self.store(d)
            if after_store is not None:
                after_store()
        return CStep(fn=self.fn, ctx=self.kernel.ptr, block=self.v, index=dict(self.index),
                     load=load_, store=store_)

    def restore(self, other: "Block") -> None:
        """Make this block and its kernel a copy of ``other``'s, in place."""
        ffi, _ = load()
        self.kernel.restore(other.kernel)
        ffi.memmove(self.v, other.v, ffi.sizeof(self.v))

    def __deepcopy__(self, memo):
        b = Block(self.fn_name, copy.deepcopy(self.kernel, memo), self.slots[:self.n_read],
                  self._writes)
        ffi, _ = load()
        ffi.memmove(b.v, self.v, ffi.sizeof(self.v))
        return b

    def __getstate__(self):
        return {"fn_name": self.fn_name, "kernel": self.kernel, "reads": self.slots[:self.n_read],
                "writes": self._writes, "values": list(self.v)}

    def __setstate__(self, state):
        self.__init__(state["fn_name"], state["kernel"], state["reads"], state["writes"])
        for i, x in enumerate(state["values"]):
            self.v[i] = x


class Compiled:
    """Mixin (before ``NativeComponent``) for a component stepped by its :class:`Block`
    ``self._block`` (set in ``initialize``): ``do_step`` calls the block's C step,
    ``compiled_step()`` hands it out, ``set_state`` restores the kernel and block in
    place.  ``_before_load(n_steps)``, if set, runs first in the CStep's ``load``,
    ``_after_store()`` last in its ``store``."""

    _before_load = _after_store = None
    _block = None

    def do_step(self, t, dt):
        d = self.__dict__
        block = d["_block"]
        if block is None:             # not compiled in this configuration: its own step
            self.step(t, dt)
        else:
            block.step(d, t, dt)      # the generated step of the block (not a method)
        d["time"] = t + dt

    def step(self, t, dt):
        self._block.step(self.__dict__, t, dt)

    def compiled_step(self) -> CStep | None:
        block = self.__dict__.get("_block")
        if block is None:
            return None
        return block.cstep(self.__dict__, self._before_load, self._after_store)

    def set_state(self, state):
        restore_in_place(self, state)


def restore_in_place(comp, state: dict) -> None:
    """``set_state`` for a component holding :class:`Kernel`/:class:`Block` attributes:
    those are restored in place (a :class:`CStep` handed out keeps its addresses), the
    rest of ``state`` replaces the attributes (as ``NativeComponent.set_state``)."""
    state = copy.deepcopy(state)
    d = comp.__dict__
    for key, value in list(state.items()):
        cur = d.get(key)
        if isinstance(value, Kernel) and isinstance(cur, Kernel) and cur.ctype == value.ctype \
                or isinstance(value, Block) and isinstance(cur, Block) and (
                    cur.fn_name, cur.slots) == (value.fn_name, value.slots):
            cur.restore(value)
            del state[key]
    d.update(state)


__all__ = ["Block", "CFLAGS", "Compiled", "CStep", "HERE", "Kernel", "SOURCES", "address",
           "compiler", "ffi", "field", "lib", "load", "restore_in_place", "shared_library",
           "struct"]
