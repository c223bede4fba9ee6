"""The model's right-hand side and its Jacobians, compiled once to C and kept on disk.

`kernels(model)` returns the two functions every integrator of the fit calls:
rhs(t, x, p, lit) -> xdot and rhs_var(t, x, p, lit, S) -> (xdot, J_x S + [0 | J_p]), the
right-hand side with its Jacobians J_x = dxdot/dx, J_p = dxdot/dp applied to a sensitivity
S (8 x (8 + n_p)) as the variational equations need them (S = [dx/dx0 | dx/dp]).
Compiled, they are CasADi's generated C for the SX model built by the system C compiler at
`CFLAGS` and loaded with `casadi.external`; the integrators then build MX graphs calling them.
On the virtual machine (no compiler, `--no-compile`, GGFIT_NO_COMPILE=1, or a build that
fails) they are the SX functions, which the integrators inline into SX graphs.

The library is cached in `cache_dir()` under a SHA-256 of what its C is generated from (the
serialized SX kernels and CasADi's version), the flags, the compiler and the platform. A sidecar file holds the library's size and
SHA-256; a library is loaded only from a private copy of bytes that match both and that hold
every segment their ELF header names, so a damaged or truncated file is compiled again, never
mapped. Files are written through `ggfit.support.files` (temporary name, then renamed).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import shutil
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca

from ggfit.model.dynamics import N_STATES, Model
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_file, write_text

# -O1: compiling the fit's model takes 1.3 s of CPU (-O2 1.7 s), the consider model's 2.2 s (-O2 4.4 s), and a
# warm fit of case I runs as fast as at -O2 (0.167 s against 0.175 s of CPU, medians of 5); bit-identical results.
CFLAGS = ("-O1", "-fPIC", "-shared")
ENV_CACHE_DIR = "GGFIT_CACHE_DIR"
ENV_NO_COMPILE = "GGFIT_NO_COMPILE"
RHS, RHS_VAR = "ggfit_rhs", "ggfit_rhs_var"
COMPILING = "ggfit: compiling the model for this machine, once"
_SOURCE_NAME = "ggfit_kernels.c"  # fixed name: the library's bytes depend on the source alone


@dataclass(frozen=True)
class Kernels:
    """The model's rhs and rhs_var, either compiled (call them from MX) or SX (inline them)."""

    rhs: ca.Function
    rhs_var: ca.Function
    compiled: bool
    library: str = ""  # the cache file the compiled kernels were loaded from

    @property
    def sym(self):
        """The symbol type of graphs that call these kernels: MX for compiled, SX for the VM."""
        return ca.MX if self.compiled else ca.SX

    @property
    def key(self) -> str:
        """What tells these kernels apart from others of the same model (the library, or "vm")."""
        return self.library if self.compiled else "vm"


@dataclass
class Settings:
    """The process's choice (the CLI's --no-compile and --cache-dir) and the notes it has given."""

    compile: bool | None = None  # None: compile unless GGFIT_NO_COMPILE is set
    cache_dir: str | None = None  # None: GGFIT_CACHE_DIR, else $XDG_CACHE_HOME/ggfit
    said: set = field(default_factory=set)  # the kinds of stderr note given ("compiling", "vm", "damaged")

    def say_once(self, kind: str, message: str) -> None:
        if kind not in self.said:
            self.said.add(kind)
            print(message, file=sys.stderr, flush=True)


SETTINGS = Settings()


def configure(compile: bool | None = None, cache_dir: str | None = None) -> None:
    """Set the process-wide choice; None restores the default."""
    SETTINGS.compile, SETTINGS.cache_dir = compile, cache_dir


@contextlib.contextmanager
def settings(compile: bool | None = None, cache_dir: str | None = None):
    """configure() for the duration of a with block."""
    old = (SETTINGS.compile, SETTINGS.cache_dir)
    configure(compile, cache_dir)
    try:
        yield
    finally:
        configure(*old)


def compile_requested() -> bool:
    if SETTINGS.compile is not None:
        return SETTINGS.compile
    return os.environ.get(ENV_NO_COMPILE, "").strip() in ("", "0")


def cache_dir() -> Path:
    """--cache-dir, else $GGFIT_CACHE_DIR, else $XDG_CACHE_HOME/ggfit (default ~/.cache/ggfit)."""
    if SETTINGS.cache_dir:
        return Path(SETTINGS.cache_dir)
    if os.environ.get(ENV_CACHE_DIR):
        return Path(os.environ[ENV_CACHE_DIR])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ggfit"


def symbolic_kernels(model: Model) -> Kernels:
    """The SX rhs and rhs_var of a model (the virtual-machine path, and the source of the C)."""
    n_p = model.n_unknowns
    t, x, p, lit = ca.SX.sym("t"), ca.SX.sym("x", N_STATES), ca.SX.sym("p", n_p), ca.SX.sym("lit")
    s = ca.SX.sym("s", N_STATES, N_STATES + n_p)
    xdot = model.f_lit(t, x, p, lit)
    ds = ca.jacobian(xdot, x) @ s + ca.horzcat(ca.SX(N_STATES, N_STATES), ca.jacobian(xdot, p))
    rhs = ca.Function(RHS, [t, x, p, lit], [xdot], ["t", "x", "p", "lit"], ["xdot"])
    rhs_var = ca.Function(RHS_VAR, [t, x, p, lit, s], [xdot, ds], ["t", "x", "p", "lit", "s"], ["xdot", "sdot"])
    return Kernels(rhs, rhs_var, compiled=False)


def kernels(model: Model, allow_compile: bool = True) -> Kernels:
    """The model's kernels, compiled when requested and possible (kept on the model, per setting)."""
    want = allow_compile and compile_requested()
    folder = str(cache_dir()) if want else ""
    return model.memo.get(("kernels", want, folder), lambda: _build(model, want, Path(folder)))


def _build(model: Model, want: bool, folder: Path) -> Kernels:
    """The compiled kernels from the cache (compiled now if missing or damaged), else the VM with one note."""
    vm = "ggfit: {}: the model runs on CasADi's SX virtual machine (slower)"
    if not want:
        SETTINGS.say_once("vm", vm.format("--no-compile / GGFIT_NO_COMPILE"))
        return symbolic_kernels(model)
    compiler = find_compiler()
    if compiler is None:
        SETTINGS.say_once("vm", vm.format("no C compiler (gcc or cc) found"))
        return symbolic_kernels(model)
    sx = symbolic_kernels(model)
    try:
        library, _ = kernel_library(sx, folder, compiler)
        return _load(library)
    except (OSError, RuntimeError, subprocess.SubprocessError, GGFitError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        SETTINGS.say_once("vm", vm.format(f"compiling the model failed ({reason})"))
        return sx


def _load(library: Path) -> Kernels:
    """The kernels of a cached library, loaded from a private copy of its verified bytes (never the cache file)."""
    data = verified_bytes(library)
    if data is None:
        raise GGFitError(f"{library} changed while it was loaded")
    fd, copy = tempfile.mkstemp(prefix="ggfit-kernels-", suffix=".so")
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        importer = ca.Importer(copy, "dll")
        options = {"enable_fd": True}  # nlpsol builds nlp_grad at start; the fit never evaluates it
        rhs, rhs_var = (ca.external(name, importer, options) for name in (RHS, RHS_VAR))
    finally:
        os.unlink(copy)  # the mapping keeps the copy's pages; nothing is left in the temporary folder
    return Kernels(rhs, rhs_var, compiled=True, library=str(library))


def find_compiler() -> str | None:
    """The system C compiler: gcc, else cc; None if neither is on PATH."""
    return shutil.which("gcc") or shutil.which("cc")


def generate_source(sx: Kernels) -> str:
    """CasADi's C for rhs and rhs_var, one translation unit."""
    gen = ca.CodeGenerator(_SOURCE_NAME, {"with_header": False, "verbose": False})
    gen.add(sx.rhs)
    gen.add(sx.rhs_var)
    return gen.dump()


def cache_key(sx: Kernels, compiler: str, flags: tuple | None = None) -> str:
    """SHA-256 of what determines the library: the serialized SX kernels (CasADi's generator writes the C from them
    alone, 0.07 s a model that a warm process need not spend), CasADi's version, the flags (default CFLAGS), the
    compiler (its resolved path names its version) and the platform."""
    parts = (sx.rhs.serialize(), sx.rhs_var.serialize(), ca.__version__, " ".join(CFLAGS if flags is None else flags),
             os.path.realpath(compiler), platform.platform(), platform.machine())
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def library_path(sx: Kernels, folder: Path, compiler: str) -> Path:
    """Where the library of these kernels lives in the cache folder."""
    return Path(folder) / f"ggfit-{cache_key(sx, compiler)[:32]}.so"


def _sidecar(library: Path) -> Path:
    return Path(library).with_suffix(".sha256")


def _whole_elf(data: bytes) -> bool:
    """True unless data is an ELF file whose section table or a loaded segment ends past its last byte."""
    if data[:4] != b"\x7fELF":
        return True
    wide, order = data[4] == 2, "<" if data[5] == 1 else ">"
    try:
        if wide:
            phoff, shoff = struct.unpack_from(order + "QQ", data, 0x20)
            phsize, phnum, shsize, shnum = struct.unpack_from(order + "HHHH", data, 0x36)
        else:
            phoff, shoff = struct.unpack_from(order + "II", data, 0x1C)
            phsize, phnum, shsize, shnum = struct.unpack_from(order + "HHHH", data, 0x2A)
        ends = [shoff + shsize * shnum, phoff + phsize * phnum]
        for k in range(phnum):
            at = phoff + k * phsize
            offset, filesz = (struct.unpack_from(order + "Q", data, at + 8)[0],
                              struct.unpack_from(order + "Q", data, at + 32)[0]) if wide else \
                struct.unpack_from(order + "I", data, at + 4) + struct.unpack_from(order + "I", data, at + 16)
            ends.append(offset + filesz)
    except struct.error:
        return False
    return max(ends) <= len(data)


def verified_bytes(library: Path) -> bytes | None:
    """The library's bytes if they match the size and SHA-256 of its sidecar and hold all their ELF header names."""
    try:
        digest, size = _sidecar(library).read_text().split()
        data = Path(library).read_bytes()
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if len(data) != int(size) or hashlib.sha256(data).hexdigest() != digest or not _whole_elf(data):
        return None
    return data


def verified(library: Path) -> bool:
    return verified_bytes(library) is not None


def kernel_library(sx: Kernels, folder: Path, compiler: str) -> tuple[Path, bool]:
    """(path of the verified library of the SX kernels, whether it was compiled now: their C generated, then built).

    A library whose sidecar was written but whose bytes do not pass (`verified_bytes`) is damaged: one note, and
    it is compiled again. gcc runs in a temporary folder of the cache; the library, then its sidecar, are renamed
    into place, so a concurrent process sees either none or the whole of each.
    """
    library = library_path(sx, folder, compiler)
    if verified(library):
        return library, False
    if _sidecar(library).exists():
        SETTINGS.say_once("damaged", f"ggfit: the compiled model {library} is damaged: compiling it again")
    library.parent.mkdir(parents=True, exist_ok=True)
    SETTINGS.say_once("compiling", COMPILING)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as work:
        (Path(work) / _SOURCE_NAME).write_text(generate_source(sx))
        run = subprocess.run([compiler, *CFLAGS, _SOURCE_NAME, "-o", "kernels.so", "-lm"], cwd=work, check=False,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            raise GGFitError(f"{compiler} exited with {run.returncode}: {run.stderr.strip()[:200]}")
        data = (Path(work) / "kernels.so").read_bytes()
    if not _whole_elf(data):
        raise GGFitError(f"{compiler} wrote an incomplete library")
    write_file(library, lambda path: path.write_bytes(data))
    write_text(_sidecar(library), f"{hashlib.sha256(data).hexdigest()} {len(data)}\n")
    if not verified(library):
        raise GGFitError(f"the compiled model at {library} does not match its hash after writing")
    return library, True
