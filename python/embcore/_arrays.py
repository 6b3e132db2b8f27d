"""Turning user input into the contiguous float64 arrays the Rust core takes."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from embcore.errors import InputError


def as_float_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as a float64 array, or an :class:`InputError` naming ``name``."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"input `{name}` is invalid: {exc}") from None
    if array.dtype == object or not (
        np.issubdtype(array.dtype, np.floating)
        or np.issubdtype(array.dtype, np.integer)
        or array.dtype == np.bool_
    ):
        raise InputError(
            f"input `{name}` is invalid: dtype {array.dtype} is not real-valued; "
            "allowed float or integer arrays"
        )
    return np.asarray(array, dtype=np.float64, order="C")


def as_vector(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """A 1-D float64 array (shape checked), or an :class:`InputError`."""
    array = as_float_array(name, value)
    if array.ndim != 1:
        raise InputError(
            f"input `{name}` is invalid: shape {array.shape}; allowed a 1-D array"
        )
    return array


def vectorised(name: str, value: ArrayLike) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """Flatten an n-D input for the core; the shape to restore afterwards."""
    array = as_float_array(name, value)
    return array.reshape(-1), array.shape


def restore(result: NDArray[np.float64], shape: tuple[int, ...]) -> Any:
    """Give the result the input's shape; a Python float for a scalar input."""
    if shape == ():
        return float(result[0])
    return result.reshape(shape)
