"""Exceptions raised by embcore.

Every error the Rust core reports arrives as one of these; the parameter and input errors are
also ``ValueError`` so that generic validation code catches them.
"""

from __future__ import annotations

__all__ = [
    "EmbcoreError",
    "ParameterError",
    "InputError",
    "OutOfRangeError",
    "IntegrationError",
    "LogError",
    "LogExistsError",
    "RecordingError",
    "TableFileError",
    "TableMismatchError",
]


class EmbcoreError(Exception):
    """Base class of every embcore error."""


class ParameterError(EmbcoreError, ValueError):
    """A model parameter is non-finite or outside its allowed range."""


class InputError(EmbcoreError, ValueError):
    """An argument or array is malformed: NaN/inf, wrong shape or length, bad step size."""


class OutOfRangeError(InputError):
    """A value lies outside the envelope where the model is defined (e.g. a force above Fcl_max)."""


class IntegrationError(EmbcoreError, RuntimeError):
    """The integrator could not advance (Newton failure at the smallest step, event storm)."""


class LogError(EmbcoreError, ValueError):
    """A log file is not an embcore MCAP log, is corrupt, or cannot be written."""


class LogExistsError(LogError, FileExistsError):
    """A log would overwrite an existing file: logs are created exclusively, never overwritten."""


class RecordingError(InputError):
    """A rig recording or its channel map cannot be read as asked: a mapped channel missing, a
    unit that is not the quantity's, time that does not increase, an unreadable file."""


class TableFileError(EmbcoreError, ValueError):
    """An explicit-MPC table file is missing, not a table file, truncated, corrupt (checksum
    mismatch) or of an unknown format version."""


class TableMismatchError(TableFileError):
    """A table file was built for other parameters (its parameter hash differs from the expected one)."""
