"""A friction law as the compiled kernels take it: its kernel id and a float parameter array.

The one packing of every model (the multibody chain, the reduced variators, the
oscillator): the slots are the law's fields in the order of its row of
:data:`cvt_fmu.friction.ids.LAW_KINDS`, which :mod:`cvt_fmu.friction.kernels` reads.
"""

from __future__ import annotations

import numpy as np

from .ids import N_PARAMETERS_MAX, law_kind

__all__ = ["LAW_ARRAY_SIZE", "kernel_args", "law_array"]

LAW_ARRAY_SIZE = 1 + N_PARAMETERS_MAX
"""Length of :func:`law_array`: the id, then the longest parameter array (LuGre's six)."""


def kernel_args(law) -> tuple[int, np.ndarray]:
    """``(law_id, parameters)``: the law's kernel id and its fields as float64, in slot order.

    Raises ``ParameterError`` for an object that is none of the law classes.
    """
    kind = law_kind(law)
    return kind.law_id, np.array([getattr(law, f) for f in kind.parameter_fields], dtype=float)


def law_array(law) -> np.ndarray:
    """The law as one float array of :data:`LAW_ARRAY_SIZE`: ``[law_id, parameters...]``,
    zero-padded, for kernels that carry everything in one buffer (the reduced variator,
    the oscillator). ``kernels.unpack(arr)`` splits it back inside numba."""
    law_id, fp = kernel_args(law)
    out = np.zeros(LAW_ARRAY_SIZE)
    out[0] = law_id
    out[1 : 1 + fp.size] = fp
    return out
