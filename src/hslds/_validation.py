"""Input checks shared by every public entry point.

Every check raises :class:`ValueError` whose message names the parameter, the value
received and what is allowed, before any computation starts.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_real_array",
    "check_positive",
    "check_in_range",
    "describe",
    "check_frequencies",
]


def describe(value, limit: int = 60) -> str:
    """Short printable form of ``value`` for error messages."""
    try:
        arr = np.asarray(value)
        if arr.ndim > 0 and arr.size > 6:
            text = f"array of shape {arr.shape}"
        else:
            text = repr(value) if not isinstance(value, np.ndarray) else np.array2string(arr)
    except Exception:  # pragma: no cover - exotic objects
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_real_array(name: str, value, shape: tuple | None = None, *, allow_batch: bool = False):
    """Convert ``value`` to a finite float array of the given trailing ``shape``.

    ``shape`` entries of ``None`` match any length. With ``allow_batch`` extra
    leading axes are accepted (a batch of states).
    """
    try:
        # strings (e.g. "1.5" from a config file) and complex numbers are not silently
        # converted: numpy would parse the first and drop the imaginary part of the second
        raw = value if isinstance(value, np.ndarray) else np.asarray(value)
        if raw.dtype.kind in "USV" or np.iscomplexobj(raw):
            raise TypeError
        if raw.dtype.kind == "O" and any(v is None for v in raw.flat):
            raise TypeError
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"parameter '{name}' = {describe(value)}: must be a real number array"
            + (f" of shape {shape}" if shape is not None else "")
        ) from None
    if shape is not None:
        nd = len(shape)
        ok = arr.ndim == nd or (allow_batch and arr.ndim >= nd)
        if ok and nd:
            trailing = arr.shape[arr.ndim - nd :]
            ok = all(s is None or s == t for s, t in zip(shape, trailing, strict=True))
        if not ok:
            want = "(..., " + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            if not allow_batch:
                want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ValueError(
                f"parameter '{name}' has shape {arr.shape}: must have shape {want}"
            )
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise ValueError(
            f"parameter '{name}' = {describe(value)}: must be finite (NaN or inf at index {where})"
        )
    return arr


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, checking it is finite and > 0 (or >= 0)."""
    v = as_real_array(name, value, ())
    v = float(v)
    if (v < 0) if allow_zero else (v <= 0):
        raise ValueError(
            f"parameter '{name}' = {v!r}: must be {'>= 0' if allow_zero else '> 0'}"
        )
    return v


def check_in_range(
    name: str,
    value,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, checking ``low <= value <= high`` (open ends optional)."""
    v = float(as_real_array(name, value, ()))
    below = v <= low if low_open else v < low
    above = v >= high if high_open else v > high
    if below or above:
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        raise ValueError(f"parameter '{name}' = {v!r}: must be in {lo}{low}, {high}{hi}")
    return v


def check_frequencies(omega, name: str = "omega") -> np.ndarray:
    """Validate a frequency grid: 1-D, non-empty, finite, every entry > 0."""
    w = np.atleast_1d(as_real_array(name, omega))
    if w.ndim != 1:
        raise ValueError(f"parameter '{name}' has shape {w.shape}: must be a 1-D grid")
    if w.size == 0:
        raise ValueError(f"parameter '{name}' is empty: must hold at least one frequency")
    if np.any(w <= 0):
        bad = float(w[w <= 0][0])
        raise ValueError(f"parameter '{name}' contains {bad!r}: every frequency must be > 0")
    return w
