"""The errors a program can catch by kind.

Both are :class:`ValueError` subclasses, so code that catches ``ValueError`` still catches
them, and their messages are the ones a plain ``ValueError`` carried.

:class:`CheckpointError`
    A checkpoint that cannot be read (:meth:`kinsieve.Automaton.load` and
    :meth:`~kinsieve.Automaton.from_bytes`, :meth:`kinsieve.continuum.Solver.load`, and
    unpickling either): not a kinsieve checkpoint, of another format version or kind,
    truncated or corrupted, or whose spec disagrees with its state. The message, which
    starts with ``checkpoint:``, says which. A valid checkpoint too large for the memory
    available is a :class:`MemoryError` instead: the file is not at fault.
:class:`ParameterError`
    A parameter out of its domain, from the Python checks or from the compiled core alike.
    :attr:`ParameterError.parameter` is the parameter's name as the caller spells it
    (``"phi0"``, ``"columns"``); the message says what is allowed. A parameter of the wrong
    type stays a :class:`TypeError`.

A damaged sweep store is a :class:`kinsieve.DamagedStoreError`, a ``ValueError`` but not a
``CheckpointError``: a store is a Zarr folder of results, not a checkpoint, and what to do
differs (run the sweep again with another store, where a bad checkpoint needs another file).

The classes are defined once, in the compiled extension, so that the core and the Python
package raise the same ones; this module is their public home.

>>> import kinsieve as ks
>>> try:
...     ks.simulate(1, 10, seed=1)
... except ks.ParameterError as err:
...     print(err.parameter)
height
"""

from __future__ import annotations

from ._core import CheckpointError, ParameterError

__all__ = ["CheckpointError", "ParameterError", "parameter_error"]


def parameter_error(name: str, message: str) -> ParameterError:
    """A :class:`ParameterError` with ``message`` as its text, naming ``name``.

    The class comes from the compiled extension, whose constructor takes only the message,
    so the name is set on the instance here (and kept by pickling, with the instance's
    other attributes).

    Parameters
    ----------
    name : str
        The parameter's name as the caller spells it.
    message : str
        What is wrong and what would be accepted.

    Returns
    -------
    ParameterError
        To be raised by the caller (``raise parameter_error(...)``).
    """
    error = ParameterError(message)
    error.parameter = name
    return error
