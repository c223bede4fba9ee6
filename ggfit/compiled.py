"""The model's right-hand side and its Jacobians, compiled once to C and kept on disk.

`kernels(model)` returns the two functions every integrator of the fit calls:
rhs(t, x, p, lit) -> xdot and rhs_var(t, x, p, lit, S) -> (xdot, J_x S + [0 | J_p]), the
right-hand side with its Jacobians J_x = dxdot/dx, J_p = dxdot/dp applied to a sensitivity
S (8 x (8 + n_p)) as the variational equations need them (S = [dx/dx0 | dx/dp]).
Compiled, they are CasADi's generated C for the SX model built with the system C compiler at
-O1, loaded with `casadi.external`; the integrators then build MX graphs calling them. On the
virtual machine (no compiler, `--no-compile`, GGFIT_NO_COMPILE=1) they are the SX functions,
which the integrators inline into SX graphs as before.

The shared library is cached in `cache_dir()` under a SHA-256 of the generated source, the
compiler flags, the CasADi version and the platform, so a second process only loads it. A
sidecar file holds the SHA-256 of the library's bytes; a library that does not match it (a
truncated or corrupt file) is rebuilt, never loaded. Both are written to temporary files in
the cache folder and renamed into place, so concurrent processes never load half a file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .dynamics import N_STATES, Model
from .errors import GGFitError
from .model_cache import ModelCache

# -O1: 0.68x the CPU of -O2 to compile, results bit-identical, kernels within 4% (issue 10)
CFLAGS = ("-O1", "-fPIC", "-shared")
ENV_CACHE_DIR = "GGFIT_CACHE_DIR"
ENV_NO_COMPILE = "GGFIT_NO_COMPILE"
RHS, RHS_VAR = "ggfit_rhs", "ggfit_rhs_var"
_SOURCE_NAME = "ggfit_kernels.c"  # fixed name: the library's bytes depend on the source alone


@dataclass(frozen=True)
class Kernels:
    """The model's rhs and rhs_var, either compiled (call them from MX) or SX (inline them)."""

    rhs: ca.Function
    rhs_var: ca.Function
    compiled: bool

    @property
    def sym(self):
        """The symbol type of graphs that call these kernels: MX for compiled, SX for the VM."""
        return ca.MX if self.compiled else ca.SX

    @property
    def key(self) -> str:
        return "compiled" if self.compiled else "vm"


@dataclass
class _Settings:
    compile: bool | None = None  # None: compile unless GGFIT_NO_COMPILE is set
    cache_dir: str | None = None  # None: GGFIT_CACHE_DIR, else $XDG_CACHE_HOME/ggfit


_SETTINGS = _Settings()
_KERNELS = ModelCache()
_SAID = set()  # stderr notes already given in this process


def configure(compile: bool | None = None, cache_dir: str | None = None) -> None:
    """Set the process-wide choice (the CLI's --no-compile and --cache-dir); None restores the default."""
    _SETTINGS.compile, _SETTINGS.cache_dir = compile, cache_dir


@contextlib.contextmanager
def settings(compile: bool | None = None, cache_dir: str | None = None):
    """configure() for the duration of a with block."""
    old = (_SETTINGS.compile, _SETTINGS.cache_dir)
    configure(compile, cache_dir)
    try:
        yield
    finally:
        configure(*old)


def compile_requested() -> bool:
    if _SETTINGS.compile is not None:
        return _SETTINGS.compile
    return os.environ.get(ENV_NO_COMPILE, "").strip() in ("", "0")


def cache_dir() -> Path:
    """--cache-dir, else $GGFIT_CACHE_DIR, else $XDG_CACHE_HOME/ggfit (default ~/.cache/ggfit)."""
    if _SETTINGS.cache_dir:
        return Path(_SETTINGS.cache_dir)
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
    """The model's kernels, compiled when requested and possible (built once per model and setting)."""
    want = allow_compile and compile_requested()
    folder = str(cache_dir()) if want else ""
    return _KERNELS.get(model, (want, folder), lambda: _build(model, want, Path(folder)))


def _build(model: Model, want: bool, folder: Path) -> Kernels:
    sx = symbolic_kernels(model)
    if not want:
        _say_once("ggfit: --no-compile / GGFIT_NO_COMPILE: the model runs on CasADi's SX virtual machine (slower)")
        return sx
    compiler = find_compiler()
    if compiler is None:
        _say_once("ggfit: no C compiler (gcc or cc) found: the model runs on CasADi's SX virtual machine (slower)")
        return sx
    try:
        library, _ = kernel_library(generate_source(sx), folder, compiler)
    except (OSError, subprocess.SubprocessError, GGFitError) as exc:
        _say_once("ggfit: compiling the model failed "
                  f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}): "
                  "it runs on CasADi's SX virtual machine (slower)")
        return sx
    options = {"enable_fd": True}  # nlpsol builds nlp_grad at start; the fit never evaluates it
    return Kernels(ca.external(RHS, str(library), options), ca.external(RHS_VAR, str(library), options), compiled=True)


def _say_once(message: str) -> None:
    if message not in _SAID:
        _SAID.add(message)
        print(message, file=sys.stderr)


def find_compiler() -> str | None:
    """The system C compiler: gcc, else cc; None if neither is on PATH."""
    return shutil.which("gcc") or shutil.which("cc")


def generate_source(sx: Kernels) -> str:
    """CasADi's C for rhs and rhs_var, one translation unit."""
    gen = ca.CodeGenerator(_SOURCE_NAME, {"with_header": False, "verbose": False})
    gen.add(sx.rhs)
    gen.add(sx.rhs_var)
    return gen.dump()


def cache_key(source: str, compiler: str) -> str:
    """SHA-256 of what determines the library: source, flags, compiler, CasADi version, platform."""
    parts = (source, " ".join(CFLAGS), os.path.basename(compiler), ca.__version__, platform.platform(),
             platform.machine())
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def verified(library: Path) -> bool:
    """True if the library exists and its bytes match the SHA-256 in its sidecar file."""
    sidecar = library.with_suffix(".sha256")
    try:
        return sidecar.read_text().strip() == file_sha256(library)
    except OSError:
        return False


def kernel_library(source: str, folder: Path, compiler: str) -> tuple[Path, bool]:
    """(path of the verified shared library for this source, whether it was built now)."""
    library = Path(folder) / f"ggfit-{cache_key(source, compiler)[:32]}.so"
    if verified(library):
        return library, False
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as work:
        work = Path(work)
        (work / _SOURCE_NAME).write_text(source)
        run = subprocess.run([compiler, *CFLAGS, _SOURCE_NAME, "-o", "kernels.so", "-lm"], check=False, cwd=work,
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise GGFitError(f"{compiler} exited with {run.returncode}: {run.stderr.strip()[:200]}")
        built = work / "kernels.so"
        digest = work / "kernels.sha256"
        digest.write_text(file_sha256(built) + "\n")
        os.replace(built, library)
        os.replace(digest, library.with_suffix(".sha256"))
    if not verified(library):
        raise GGFitError(f"the compiled model at {library} does not match its hash after writing")
    return library, True
