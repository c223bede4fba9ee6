"""The model's right-hand side and its Jacobians, compiled once to C and kept on disk.

`kernels(model)` returns the two functions every integrator of the fit calls: rhs(t, x, p, lit)
-> xdot and rhs_var(t, x, p, lit, S) -> (xdot, J_x S + [0 | J_p]), the variational equations'
right-hand side for S = [dx/dx0 | dx/dp] (8 x (8 + n_p)). Compiled, they are CasADi's C for the SX
model built by the system C compiler at `CFLAGS`, loaded with `casadi.external` and called from MX
graphs; on the virtual machine (no compiler, `--no-compile`, GGFIT_NO_COMPILE=1, a build that
fails) they are the SX functions, inlined into SX graphs, with one note on stderr.

The library is cached in `cache_dir()` under `cache_key`, its size and SHA-256 beside it, and loaded only
from a private copy of bytes that match both and hold every segment their ELF header names: a damaged or
truncated file is compiled again, never mapped.
"""

from __future__ import annotations

import contextlib
import hashlib
import marshal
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

# -O1: builds in about half the CPU of -O2, runs the fit as fast, bit-identical results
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
    if model.environment is None:
        xdot = model.f_lit(t, x, p, lit)
        ds = ca.jacobian(xdot, x) @ s + ca.horzcat(ca.SX(N_STATES, N_STATES), ca.jacobian(xdot, p))
    else:  # differentiated with the table's values as an input, then read from the table once (no derivative of it)
        e = ca.SX.sym("e", model.environment.size1_out(0))
        xdot = model.f_lit_environment(t, x, p, lit, e)
        ds = ca.jacobian(xdot, x) @ s + ca.horzcat(ca.SX(N_STATES, N_STATES), ca.jacobian(xdot, p))
        xdot, ds = ca.substitute([xdot, ds], [e], [model.environment(t)])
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
    compiler = find_compiler() if want else None
    if compiler is not None:
        try:
            library, _ = kernel_library(cache_key(model, compiler), lambda: generate_source(symbolic_kernels(model)),
                                        folder, compiler)
            return _load(library)
        except (OSError, RuntimeError, subprocess.SubprocessError, GGFitError) as exc:
            reason = f"compiling the model failed ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
    elif want:
        reason = "no C compiler (gcc or cc) found"
    elif compile_requested():
        reason = "the exact Hessian differentiates the model twice, which the compiled kernels do not carry"
    else:
        reason = "--no-compile / GGFIT_NO_COMPILE"
    SETTINGS.say_once("vm", f"ggfit: {reason}: the model runs on CasADi's SX virtual machine (slower)")
    return symbolic_kernels(model)


def _load(library: Path) -> Kernels:
    """The kernels of a cached library, loaded from a private copy of its verified bytes (never the cache file)."""
    data = verified_bytes(library)
    if data is None:
        raise GGFitError(f"{library} does not match its size and SHA-256 file")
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


def _recipe() -> str:
    """SHA-256 of the code that turns a model into its kernels and their C (code objects: cheaper than source)."""
    return hashlib.sha256(b"".join(marshal.dumps(f.__code__) for f in (symbolic_kernels, generate_source))).hexdigest()


RECIPE = _recipe()  # part of every key, as the model is: a change to the recipe needs no version bumped


def cache_key(model: Model, compiler: str) -> str:
    """SHA-256 of what determines a model's library: what its C is generated from (the serialized SX right-hand
    side, its unknowns, `RECIPE`, CasADi's version; not the C itself, generated only on a miss), CFLAGS, the
    compiler (its resolved path names its version) and the platform (OS and machine)."""
    parts = (model.f_lit.serialize(), str(model.n_unknowns), RECIPE, ca.__version__,
             " ".join(CFLAGS), os.path.realpath(compiler), sys.platform, platform.machine())
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _sidecar(library: Path) -> Path:
    return Path(library).with_suffix(".sha256")


# ELF32 and ELF64: (word, offset of e_phoff (e_shoff follows), of e_phentsize (e_phnum, e_shentsize, e_shnum follow),
# of p_offset and of p_filesz in a program header)
_ELF = {1: ("I", 0x1C, 0x2A, 4, 16), 2: ("Q", 0x20, 0x36, 8, 32)}


def _whole_elf(data: bytes) -> bool:
    """True unless data is an ELF file whose section table or a loaded segment ends past its last byte."""
    if data[:4] != b"\x7fELF":
        return True
    try:
        word, at_phoff, at_sizes, at_offset, at_size = _ELF[data[4]]
        order = "<" if data[5] == 1 else ">"
        phoff, shoff = struct.unpack_from(order + 2 * word, data, at_phoff)
        phsize, phnum, shsize, shnum = struct.unpack_from(order + "HHHH", data, at_sizes)
        ends = [shoff + shsize * shnum] + [sum(struct.unpack_from(order + word, data, phoff + k * phsize + at)[0]
                                               for at in (at_offset, at_size)) for k in range(phnum)]
    except (KeyError, struct.error):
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


def kernel_library(key: str, source_of, folder: Path, compiler: str) -> tuple[Path, bool]:
    """(path of the verified library under key, whether it was compiled now, from the C that source_of() returns).

    A library with a sidecar but bytes that do not pass (`verified_bytes`) is damaged: one note, compiled again.
    Built in a temporary folder of the cache, then library and sidecar renamed into place (atomic for others).
    """
    library = Path(folder) / f"ggfit-{key[:32]}.so"
    if verified_bytes(library) is not None:
        return library, False
    if _sidecar(library).exists():
        SETTINGS.say_once("damaged", f"ggfit: the compiled model {library} is damaged: compiling it again")
    library.parent.mkdir(parents=True, exist_ok=True)
    SETTINGS.say_once("compiling", COMPILING)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as work:
        (Path(work) / _SOURCE_NAME).write_text(source_of())
        run = subprocess.run([compiler, *CFLAGS, _SOURCE_NAME, "-o", "kernels.so", "-lm"], cwd=work, check=False,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            raise GGFitError(f"{compiler} exited with {run.returncode}: {run.stderr.strip()[:200]}")
        data = (Path(work) / "kernels.so").read_bytes()
    write_file(library, lambda path: path.write_bytes(data))
    write_text(_sidecar(library), f"{hashlib.sha256(data).hexdigest()} {len(data)}\n")
    return library, True
