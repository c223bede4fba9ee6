"""The model's right-hand side and its Jacobians, compiled once to C and kept on disk.

`kernels(model)` returns the two functions every integrator of the fit calls:
rhs(t, x, p, lit) -> xdot and rhs_var(t, x, p, lit, S) -> (xdot, J_x S + [0 | J_p]), the
right-hand side with its Jacobians J_x = dxdot/dx, J_p = dxdot/dp applied to a sensitivity
S (8 x (8 + n_p)) as the variational equations need them (S = [dx/dx0 | dx/dp]).
Compiled, they are CasADi's generated C for the SX model built with the system C compiler
(`final_flags`: -O2 for this CPU, else -O1), loaded with `casadi.external`; the integrators then
build MX graphs calling them. On the virtual machine (no compiler, `--no-compile`,
GGFIT_NO_COMPILE=1) they are the SX functions, which the integrators inline into SX graphs.

The shared library is cached in `cache_dir()` under a SHA-256 of the generated source, the
compiler flags, the CasADi version, the platform and the CPU, so a second process only loads it. A
sidecar file holds the SHA-256 of the library's bytes; a library that does not match it (a
truncated or corrupt file) is rebuilt, never loaded. Both are written to temporary files in
the cache folder and renamed into place, so concurrent processes never load half a file.

A warm process need not build the SX kernels or generate their C to find the library: a small
index file, named by a SHA-256 of the model's serialized SX right-hand side, its unknowns, this
module's own code (the kernels' recipe), the flags, the compiler, CasADi and the platform, holds
the library's file name (issue 10: 0.1 s per process). A cold process can start gcc early
(`prepare`, before the truth is simulated) and collect the library when the fit first needs it.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ggfit.model.dynamics import N_STATES, Model
from ggfit.support.errors import GGFitError
from ggfit.support.model_cache import ModelCache


def cpu_identity() -> str:
    """SHA-256 of this CPU's model name and instruction-set flags (Linux's /proc/cpuinfo), or "" where unknown."""
    try:
        lines = Path("/proc/cpuinfo").read_text(errors="replace").splitlines()
    except OSError:
        return ""
    wanted = [line for line in lines if line.split(":")[0].strip() in ("model name", "flags", "Features", "CPU part")]
    return hashlib.sha256("\n".join(dict.fromkeys(wanted)).encode()).hexdigest() if wanted else ""


CPU = cpu_identity()
# -O1: 0.68x the CPU of -O2 to compile, results bit-identical, kernels within 4% (issue 10)
CFLAGS = ("-O1", "-fPIC", "-shared")
# The fit's own models (up to ten unknowns): -O2 for this very CPU, with no fused multiply-adds so that every
# operation rounds as on the virtual machine (results bit-identical to -O1's; the settle's Jacobian 0.84x the time
# of -O1's, compiling 1.5x longer; FMA would give 0.82x but differ by 4e-11). Keyed by the CPU (`CPU`), so another
# machine sharing the cache folder builds its own; -O1 where the CPU cannot be named (issue 10).
FAST_CFLAGS = ("-O2", "-march=native", "-ffp-contract=off", "-fPIC", "-shared") if CPU else CFLAGS
FAST_MAX_UNKNOWNS = 10  # the consider analysis's 35-unknown model (one sweep a fit) keeps -O1: -O2 took 2x longer
# a cold cache's first library: 0.36x the compile CPU of -O1, bit-identical results, fits 2.1x slower (issue 10)
FIRST_CFLAGS = ("-O0", "-fPIC", "-shared")
UPGRADE_STALE_S = 600.0  # an upgrade's lock file older than this is taken to be left by a killed build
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
_PENDING: dict = {}  # (cache folder, model key) -> _Build started by prepare()
_RECIPE: list = []  # this module's SHA-256, once read
_QUEUED: list = []  # upgrades to start when this process exits (`_upgrade`)


def final_flags(model: Model) -> tuple:
    """The flags of a model's final library: FAST_CFLAGS for the fit's own models, CFLAGS for larger ones."""
    return FAST_CFLAGS if model.n_unknowns <= FAST_MAX_UNKNOWNS else CFLAGS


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


def prepare(model: Model) -> None:
    """Start compiling the model's kernels in the background if they are requested and not cached.

    gcc runs as a child process at FIRST_CFLAGS while this one goes on (e.g. simulating the truth on
    the other core); `kernels` collects the library when first asked and has the final one built for
    the next process. For a process of one fit (`ggfit fit`). Does nothing when warm or not compiling.
    """
    compiler = find_compiler() if compile_requested() else None
    if compiler is None:
        return
    folder = cache_dir()
    key = model_key(model, compiler)
    if (str(folder), key) in _PENDING or _indexed_library(folder, key) is not None:
        return
    try:
        _PENDING[(str(folder), key)] = _Build(generate_source(symbolic_kernels(model)), folder, compiler, FIRST_CFLAGS)
    except OSError:
        return  # kernels() builds in the foreground and reports what fails


def _build(model: Model, want: bool, folder: Path) -> Kernels:
    """The kernels: from the indexed library; else the library prepare() started at FIRST_CFLAGS, with the
    final one (`final_flags`) left building in a detached process for the next (`_upgrade`); else the final one
    built now (a campaign or study that did not call prepare() keeps its kernels for long); else the VM."""
    if not want:
        _say_once("ggfit: --no-compile / GGFIT_NO_COMPILE: the model runs on CasADi's SX virtual machine (slower)")
        return symbolic_kernels(model)
    compiler = find_compiler()
    if compiler is None:
        _say_once("ggfit: no C compiler (gcc or cc) found: the model runs on CasADi's SX virtual machine (slower)")
        return symbolic_kernels(model)
    key, flags = model_key(model, compiler), final_flags(model)
    try:
        found = _indexed_library(folder, key)
        if found is None:
            build = _PENDING.pop((str(folder), key), None)  # prepare()'s quick first build, if it started one
            if build is None:
                build = _Build(generate_source(symbolic_kernels(model)), folder, compiler, flags)
            library = build.finish()
            final = build.flags == flags
            again = _indexed_library(folder, key)  # another process may have finished the final one meanwhile
            if again is None:
                _write_index(folder, key, library, final)
            elif again[1]:
                library, final = again
            if not final:
                _upgrade(lambda: build.source, folder, compiler, key, flags)
        else:
            library, final = found
            if not final:
                _upgrade(lambda: generate_source(symbolic_kernels(model)), folder, compiler, key, flags)
    except (OSError, subprocess.SubprocessError, GGFitError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        _say_once(f"ggfit: compiling the model failed ({reason}): it runs on CasADi's SX virtual machine (slower)")
        return symbolic_kernels(model)
    options = {"enable_fd": True}  # nlpsol builds nlp_grad at start; the fit never evaluates it
    return Kernels(ca.external(RHS, str(library), options), ca.external(RHS_VAR, str(library), options), compiled=True)


_UPGRADE_SCRIPT = """
import hashlib, os, shutil, subprocess, sys
work, library, index, lock, compiler, *flags = sys.argv[1:]
done = False
try:
    if subprocess.run([compiler, *flags, "ggfit_kernels.c", "-o", "kernels.so", "-lm"], cwd=work,
                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0:
        built, digest, listed = (os.path.join(work, n) for n in ("kernels.so", "kernels.sha256", "index"))
        with open(built, "rb") as f, open(digest, "w") as out:
            out.write(hashlib.sha256(f.read()).hexdigest() + "\\n")
        with open(listed, "w") as out:
            out.write(os.path.basename(library) + " final\\n")
        os.chmod(listed, 0o644)
        os.replace(built, library)
        os.replace(digest, library[:-3] + ".sha256")
        os.replace(listed, index)
        done = True
finally:
    shutil.rmtree(work, ignore_errors=True)
    if done:  # a failed build keeps its lock: the next try comes only once the lock is stale
        os.unlink(lock)
"""


def _upgrade(source_of, folder: Path, compiler: str, key: str, flags: tuple) -> None:
    """Queue the final library's build for the next process; it starts when this process exits (or at
    `start_upgrades`), so that its compiler does not compete with this process's fit for the cores."""
    if not _QUEUED:
        atexit.register(start_upgrades)
    _QUEUED.append((source_of, Path(folder), compiler, key, flags))


def start_upgrades() -> None:
    """Start every queued upgrade now (`_start_upgrade`); called at exit, and by `wait_for_upgrades`."""
    while _QUEUED:
        _start_upgrade(*_QUEUED.pop(0))


def _start_upgrade(source_of, folder: Path, compiler: str, key: str, flags: tuple) -> None:
    """Have the final library (`flags`) built for the next process, by a detached Python of the standard library alone.

    It compiles in a private temporary folder, writes the sidecar hash and renames the library,
    the hash and then the index naming it into place, as `_Build` does, and removes its lock file;
    this process does not wait for it. A lock file (created exclusively; stale after
    UPGRADE_STALE_S, and left in place by a failed build so that it is not retried by every
    process) keeps two processes from building the same upgrade at once. If the final library is
    already there, only the index is rewritten.
    """
    folder = Path(folder)
    lock = _index_path(folder, key).with_suffix(".upgrading")
    try:
        if time.time() - lock.stat().st_mtime < UPGRADE_STALE_S:
            return
        lock.unlink()
    except OSError:
        pass
    source = source_of()
    final = library_path(source, folder, compiler, flags)
    if verified(final):
        _write_index(folder, key, final, True)
        return
    try:
        os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
    except FileExistsError:
        return
    work = Path(tempfile.mkdtemp(dir=folder, prefix=".build-"))
    try:
        (work / _SOURCE_NAME).write_text(source)
        command = [sys.executable, "-I", "-c", _UPGRADE_SCRIPT, str(work), str(final), str(_index_path(folder, key)),
                   str(lock), compiler, *flags]
        # through a shell that leaves it running in the background and exits at once: no child of ours to reap
        subprocess.run(["/bin/sh", "-c", '"$@" &', "sh", *command], stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, check=True)
    except (OSError, subprocess.SubprocessError):  # no shell, a full disk: this process keeps its first library
        shutil.rmtree(work, ignore_errors=True)
        lock.unlink(missing_ok=True)


def wait_for_upgrades(folder: Path, timeout_s: float = 120.0) -> bool:
    """Start the queued upgrades and wait until none is running in the cache folder (benchmarks, tests); True if none
    is left."""
    start_upgrades()
    end = time.time() + timeout_s
    while list(Path(folder).glob("ggfit-model-*.upgrading")):
        if time.time() > end:
            return False
        time.sleep(0.05)
    return True


def _recipe() -> str:
    """SHA-256 of this module's code: how the kernels are built from the model (read once)."""
    if not _RECIPE:
        _RECIPE.append(file_sha256(Path(__file__)))
    return _RECIPE[0]


def model_key(model: Model, compiler: str) -> str:
    """SHA-256 of what determines a model's library without generating its C: the serialized SX rhs, the
    unknowns, this module's code, the flags, the compiler, the CasADi version, the platform and the CPU."""
    parts = (model.f_lit.serialize(), str(model.n_unknowns), _recipe(), " ".join(final_flags(model)),
             os.path.basename(compiler), ca.__version__, platform.platform(), platform.machine(), CPU)
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _index_path(folder: Path, key: str) -> Path:
    return Path(folder) / f"ggfit-model-{key[:32]}.index"


def _indexed_library(folder: Path, key: str) -> tuple[Path, bool] | None:
    """(the verified library the index of this model key names, whether it is the final build), or None."""
    try:
        name, _, tier = _index_path(folder, key).read_text().strip().partition(" ")
    except (OSError, UnicodeDecodeError):
        return None
    library = Path(folder) / name
    if os.path.basename(name) != name or not name.endswith(".so") or not verified(library):
        return None
    return library, tier == "final"


def _write_index(folder: Path, key: str, library: Path, final: bool = True) -> None:
    """Record the library's file name and tier under the model key (temporary file, then renamed into place)."""
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".index-")
    with os.fdopen(fd, "w") as out:
        out.write(f"{Path(library).name} {'final' if final else 'first'}\n")
    os.chmod(tmp, 0o644)
    os.replace(tmp, _index_path(folder, key))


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


def cache_key(source: str, compiler: str, flags: tuple | None = None) -> str:
    """SHA-256 of what determines the library: source, flags (default CFLAGS), compiler, CasADi version, platform
    and CPU."""
    flags = CFLAGS if flags is None else flags
    parts = (source, " ".join(flags), os.path.basename(compiler), ca.__version__, platform.platform(),
             platform.machine(), CPU)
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


def library_path(source: str, folder: Path, compiler: str, flags: tuple | None = None) -> Path:
    """Where the library of this source and flags (default CFLAGS) lives in the cache folder."""
    return Path(folder) / f"ggfit-{cache_key(source, compiler, flags)[:32]}.so"


def kernel_library(source: str, folder: Path, compiler: str) -> tuple[Path, bool]:
    """(path of the verified shared library for this source, whether it was built now)."""
    library = library_path(source, folder, compiler)
    if verified(library):
        return library, False
    return _Build(source, folder, compiler).finish(), True


class _Build:
    """One run of the compiler on a source, started at once in a private temporary folder of the cache.

    `finish` waits for it, writes the sidecar hash and renames both into place (atomic, so two
    processes building the same library at once each install the same bytes).
    """

    def __init__(self, source: str, folder: Path, compiler: str, flags: tuple | None = None):
        self.flags = CFLAGS if flags is None else tuple(flags)
        self.source, self.compiler = source, compiler
        self.library = library_path(source, folder, compiler, self.flags)
        self._work = self._run = None
        if verified(self.library):
            return  # built before (e.g. by a process whose index was lost): nothing to run
        self.library.parent.mkdir(parents=True, exist_ok=True)
        self._work = tempfile.TemporaryDirectory(dir=self.library.parent, prefix=".build-")
        work = Path(self._work.name)
        (work / _SOURCE_NAME).write_text(source)
        self._run = subprocess.Popen([compiler, *self.flags, _SOURCE_NAME, "-o", "kernels.so", "-lm"], cwd=work,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def finish(self) -> Path:
        """The verified library, once the compiler is done; GGFitError if it failed."""
        if self._run is None:
            return self.library
        try:
            _, err = self._run.communicate()
            if self._run.returncode != 0:
                raise GGFitError(f"{self.compiler} exited with {self._run.returncode}: {err.strip()[:200]}")
            work = Path(self._work.name)
            built, digest = work / "kernels.so", work / "kernels.sha256"
            digest.write_text(file_sha256(built) + "\n")
            os.replace(built, self.library)
            os.replace(digest, self.library.with_suffix(".sha256"))
        finally:
            self._work.cleanup()
        if not verified(self.library):
            raise GGFitError(f"the compiled model at {self.library} does not match its hash after writing")
        return self.library
