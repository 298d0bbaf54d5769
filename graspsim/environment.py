"""The environment a result was made in: packages, MuJoCo's build, the CPU and its SIMD paths.

Simulated rows are reproducible bit for bit only on the same software *and* the same
instructions: MuJoCo's x86-64 wheels are compiled for AVX (its ``libmujoco`` uses the 256-bit
``ymm`` registers and no FMA, read with ``objdump -d``), so its arithmetic is fixed by the
library file, but the C library's maths functions (``sin``, ``exp``, ...) and numpy pick
variants by the CPU's features at run time (glibc's ifuncs, numpy's dispatch), and OpenBLAS picks
a kernel per CPU family. :func:`environment` records each of these; :func:`bitwise_differences`
names the ones that differ between two records (an empty list: the same bits can be expected).

Datasets record it in their manifest (:mod:`graspsim.data.provenance`) and the pinned outputs
of ``tests/test_pinned_behaviour.py`` beside them. No MuJoCo import: the library file is found
from the package metadata, so ``graspsim.learn`` can read a record without loading MuJoCo.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import platform
import re
import sys
from pathlib import Path

#: The packages whose versions a result depends on (the numerical stack, the simulator, the
#: meshes, the learners and the files), recorded and compared.
PACKAGES = ("mujoco", "mujoco-core", "dm-control", "numpy", "scipy", "trimesh", "manifold3d",
            "coacd", "rtree", "networkx", "scikit-learn", "mapie", "pyarrow", "threadpoolctl",
            "dask", "distributed")
#: The CPU features that decide which SIMD variant numpy, glibc's libm and OpenBLAS run.
SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl", "neon", "asimd")


def package_versions(names=PACKAGES) -> dict[str, str | None]:
    """Installed versions of ``names`` (None when not installed)."""
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()


@functools.cache
def mujoco_build() -> dict:
    """MuJoCo's version, its wheel's platform tags and the SHA-256 of ``libmujoco`` (the exact
    binary, hence its compiled SIMD path), from the installed distributions' files."""
    out = {"version": None, "library": None, "library_sha256": None, "wheel_tags": []}
    for dist_name in ("mujoco-core", "mujoco"):
        try:
            dist = importlib.metadata.distribution(dist_name)
        except importlib.metadata.PackageNotFoundError:
            continue
        out["version"] = out["version"] or dist.version
        for file in dist.files or ():
            name = Path(str(file)).name
            if re.fullmatch(r"(lib)?mujoco(\.so(\.[\d.]+)?|[\d.]*\.dylib|\.dll)", name):
                path = Path(dist.locate_file(file))
                if path.is_file() and not path.is_symlink():
                    out["library"] = name
                    out["library_sha256"] = _file_sha256(path)
        wheel = dist.read_text("WHEEL") or ""
        tags = [line.split(":", 1)[1].strip() for line in wheel.splitlines()
                if line.startswith("Tag:")]
        if out["library"] and not out["wheel_tags"]:
            out["wheel_tags"] = tags
    return out


def _cpuinfo() -> dict:
    """Vendor, model and SIMD flags of the first CPU (Linux ``/proc/cpuinfo``; elsewhere what
    :mod:`platform` says)."""
    vendor, model, flags = None, None, set()
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if key == "vendor_id" and vendor is None:
            vendor = value
        elif key in ("model name", "Model", "CPU part") and model is None:
            model = value
        elif key in ("flags", "Features") and not flags:
            flags = set(value.split())
    return {"vendor": vendor or platform.processor() or None,
            "model": model or platform.processor() or None,
            "simd_flags": sorted(flags & set(SIMD_FLAGS))}


def _numpy_simd() -> dict:
    import numpy as np

    simd = (getattr(np, "__config__", None) and
            np.__config__.CONFIG.get("SIMD Extensions")) or {}
    return {"baseline": list(simd.get("baseline", [])), "dispatched": list(simd.get("found", []))}


def _blas() -> list[dict]:
    """The BLAS libraries loaded in this process and the kernel family each chose."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return []
    import numpy  # noqa: F401 - load numpy's and scipy's BLAS, so that threadpoolctl sees them

    try:
        import scipy.linalg  # noqa: F401
    except ImportError:
        pass

    return sorted(({"library": i.get("internal_api"), "version": i.get("version"),
                    "architecture": i.get("architecture")}
                   for i in threadpool_info() if i.get("user_api") == "blas"),
                  key=lambda i: (str(i["library"]), str(i["version"]), str(i["architecture"])))


@functools.cache
def _environment() -> dict:
    libc = platform.libc_ver()
    return {
        "python": platform.python_version(),
        "implementation": sys.implementation.name,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "libc": f"{libc[0]} {libc[1]}".strip() or None,
        "cpu": _cpuinfo(),
        "mujoco": mujoco_build(),
        "numpy_simd": _numpy_simd(),
        "blas": _blas(),
        "packages": package_versions(),
    }


def environment() -> dict:
    """The environment of this process (a fresh copy of a value computed once): ``python``,
    ``implementation``, ``platform``, ``machine``, ``libc``, ``cpu`` (``vendor``, ``model``,
    ``simd_flags``), ``mujoco`` (:func:`mujoco_build`), ``numpy_simd`` (``baseline``,
    ``dispatched``), ``blas`` (library, version, kernel ``architecture``) and ``packages``."""
    import copy

    return copy.deepcopy(_environment())


#: What must be equal for bit-for-bit equal results (``platform`` is left out: the kernel's
#: release string does not change a result; ``libc`` and ``machine`` do).
BITWISE_KEYS = ("python", "implementation", "machine", "libc", "cpu", "mujoco", "numpy_simd",
                "blas", "packages")


def _flatten(value, path: str, out: dict) -> dict:
    if isinstance(value, dict):
        for key in value:
            _flatten(value[key], f"{path}.{key}" if path else str(key), out)
    else:
        out[path] = value
    return out


def bitwise_differences(recorded: dict, current: dict | None = None) -> list[str]:
    """What differs between a recorded environment and ``current`` (default: this process's)
    among :data:`BITWISE_KEYS`, as ``"key: recorded -> current"`` lines; empty when results can
    be expected to match bit for bit."""
    current = environment() if current is None else current
    before = _flatten({k: recorded.get(k) for k in BITWISE_KEYS}, "", {})
    after = _flatten({k: current.get(k) for k in BITWISE_KEYS}, "", {})
    out = []
    for key in sorted(set(before) | set(after)):
        if before.get(key) != after.get(key):
            a, b = before.get(key), after.get(key)
            if key.endswith("sha256"):
                a, b = (str(a)[:12] if a else a), (str(b)[:12] if b else b)
            out.append(f"{key}: {a} -> {b}")
    return out
