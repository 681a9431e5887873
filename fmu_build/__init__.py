"""The project's FMI 2.0 co-simulation FMUs, built with pythonfmu.

``fmu_build.build_fmus(out_dir, names=None) -> {name: path}`` writes BeltCVT.fmu,
ChainCVT.fmu, Engine.fmu, Vehicle.fmu, Driver.fmu, CVTController.fmu and SteppedAT.fmu
(:data:`FMU_NAMES`). Each slave (``fmu_build/slaves/cvtfmu_<name>.py``) is a tiny
subclass of the generic :class:`fmu_build.adapter.ModelAdapter` over a
:class:`cvt_fmu.dynamic.DynamicModel`; ``units`` and ``variables`` add the units and
ranges pythonfmu's variables lack. See docs/fmus.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = ["FMU_NAMES", "build_fmus"]

if (Path(__file__).resolve().parents[1] / "build_id.txt").is_file():  # in an FMU's resources:
    from .kernel_cache import install as _install_kernel_cache  # its numba kernels ship in it

    _install_kernel_cache(Path(__file__).resolve().parents[1])

#: the FMUs ``cvt-fmu build`` writes, in this order (same as fmu_build.build.FMU_NAMES)
FMU_NAMES: tuple[str, ...] = (
    "BeltCVT",
    "ChainCVT",
    "Engine",
    "Vehicle",
    "Driver",
    "CVTController",
    "SteppedAT",
)


def build_fmus(out_dir: Path, names: Sequence[str] | None = None) -> dict[str, Path]:
    """Build the named FMUs (all by default) into ``out_dir``; return name -> .fmu path."""
    from .build import build_fmus as _build_fmus  # pythonfmu only when building

    return _build_fmus(Path(out_dir), names)
