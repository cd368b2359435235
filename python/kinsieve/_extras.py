"""How to install an optional extra of kinsieve, worded once for every message that needs it."""

from __future__ import annotations


def install_hint(extra: str) -> str:
    """The command that installs the optional dependencies of ``extra``.

    Parameters
    ----------
    extra : str
        The name of the extra in ``pyproject.toml`` (``"dask"``, ``"peers"``, ``"docs"``, ...).

    Returns
    -------
    str
        Both spellings: the package from an index, and the source tree from its root.

    Examples
    --------
    >>> install_hint("dask")
    'pip install "kinsieve[dask]" (in a source tree: pip install ".[dask]")'
    """
    return f'pip install "kinsieve[{extra}]" (in a source tree: pip install ".[{extra}]")'
