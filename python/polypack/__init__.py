"""polypack from Python: jammed packings of frictionless spheres of any size distribution,
bit for bit reproducible.

    import polypack
    p = polypack.pack(particles=500, alpha=2, force=True)
    print(p.positions.shape, p.radii.shape, p.state_hash)

``pack`` runs ``host run`` in-process (the same code and bits as the command line) and
``read`` loads a finished packing's ``packing.npz`` and ``result.csv``.
"""

from __future__ import annotations

import csv
import dataclasses
import pathlib
import tempfile
import tomllib
from typing import Any

import numpy as np

from . import _native

__all__ = ["Packing", "PolypackError", "pack", "read", "run_cli"]
__version__ = _native.__version__


class PolypackError(RuntimeError):
    """A command was refused (bad input: exit code 2) or a packing failed (exit code 1)."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


@dataclasses.dataclass(frozen=True)
class Packing:
    """A finished packing: arrays in SI units, as in its ``packing.npz``."""

    directory: pathlib.Path
    """The packing's directory."""
    positions: np.ndarray
    """Centres, m, shape (N, 3); z from the bottom wall."""
    radii: np.ndarray
    """Radii, m, shape (N,)."""
    classes: np.ndarray
    """Size class of each particle, shape (N,)."""
    contact_number: np.ndarray
    """Contacts of each particle (walls included), shape (N,)."""
    class_diameters: np.ndarray
    """Diameter of each class, m."""
    box: np.ndarray
    """Box lengths L_x, L_y and the top wall's height, m."""
    periodic: np.ndarray
    """Periodicity of x, y, z (z is walled)."""
    pairs: np.ndarray
    """Contacts, shape (M, 2): i and j, j = -1 the bottom wall, -2 the top wall."""
    overlap: np.ndarray
    """Overlap of each contact, m."""
    normal_force: np.ndarray
    """Normal force of each contact, N."""
    d_min: float
    """Smallest diameter, m."""
    alpha: float
    """Size ratio d_max / d_min."""
    seed: int
    """Placement seed."""
    state_hash: str
    """FNV-1a 64 of the final state, hex: equal to the CLI's for the same inputs."""
    summary: dict[str, Any]
    """The packing's summary row (phi, z_mech, rattler_fraction, ...), typed."""


def run_cli(*args: str) -> str:
    """Runs ``host ARGS...`` in-process; returns its stdout, raises PolypackError on failure."""
    code, stdout, stderr = _native.execute([str(a) for a in args])
    if code != 0:
        raise PolypackError(code, stderr.strip() or f"host exited with code {code}")
    return stdout


def _flag(name: str, value: Any) -> list[str]:
    flag = "--" + name.replace("_", "-")
    if value is True:
        return [flag]
    if value is False or value is None:
        return []
    return [flag, str(value)]


def pack(out: str | pathlib.Path | None = None, *, alpha: float | None = None,
         particles: int | None = None, seed: int = 1, psd: str | pathlib.Path | None = None,
         threads: int = 1, **flags: Any) -> Packing:
    """Builds one packing, as ``host run`` does, and returns it.

    ``out`` is the output directory (a new temporary one by default). Every flag of
    ``host run --help`` is a keyword, with ``_`` for ``-``: ``sigma=1e5``, ``force=True``,
    ``relax="damped"``, ``psd_classes=4``, ``quiet=True``. ``psd`` is a CSV curve's path or
    ``"lognormal:d50=...,sigma=..."``. Progress goes to stderr; Ctrl-C stops at the next check
    with a checkpoint (a rerun into the same ``out`` resumes) and raises KeyboardInterrupt.
    """
    out = pathlib.Path(tempfile.mkdtemp(prefix="polypack-")) if out is None else pathlib.Path(out)
    args = ["run", "--out", str(out), "--seed", str(seed), "--threads", str(threads)]
    args += _flag("alpha", alpha) + _flag("particles", particles)
    args += _flag("psd", None if psd is None else str(psd))
    for name, value in flags.items():
        args += _flag(name, value)
    run_cli(*args)
    return read(out)


def _typed(value: str) -> Any:
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def read(directory: str | pathlib.Path) -> Packing:
    """Reads a finished packing: its own directory, or a run's output directory that holds
    exactly one packing."""
    path = pathlib.Path(directory)
    if not (path / "packing.npz").is_file():
        record = path / "sweep.toml"
        if not record.is_file():
            raise FileNotFoundError(f"{path}: neither a packing (packing.npz) nor a run (sweep.toml)")
        dirs = [p["dir"] for p in tomllib.loads(record.read_text()).get("packing", [])]
        if len(dirs) != 1:
            raise ValueError(f"{path} holds {len(dirs)} packings: read one of {dirs}")
        path = path / dirs[0]
    with np.load(path / "packing.npz") as z:
        arrays = {name: z[name] for name in z.files}
    with open(path / "result.csv", newline="") as f:
        summary = {k: _typed(v) for k, v in next(csv.DictReader(f)).items()}
    summary["state_hash"] = str(arrays["state_hash"])
    return Packing(
        directory=path,
        positions=arrays["positions"],
        radii=arrays["radii"],
        classes=arrays["class"],
        contact_number=arrays["contact_number"],
        class_diameters=arrays["class_diameters"],
        box=arrays["box"],
        periodic=arrays["periodic"],
        pairs=arrays["pairs"],
        overlap=arrays["overlap"],
        normal_force=arrays["normal_force"],
        d_min=float(arrays["d_min"]),
        alpha=float(arrays["alpha"]),
        seed=int(arrays["seed"]),
        state_hash=str(arrays["state_hash"]),
        summary=summary,
    )
