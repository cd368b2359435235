"""The boundary between the command line and the API: exit statuses, which errors are bad
input, and the API's messages in the command line's names (its flags)."""

from __future__ import annotations

import argparse
import re

EXIT_INTERRUPTED = 130
EXIT_USAGE = 2
#: Errors that bad input raises; anything else is a bug and keeps its traceback.
#: OverflowError is what the binding raises for an integer beyond 64 bits.
BAD_INPUT = (ValueError, TypeError, MemoryError, OSError, OverflowError)


def flag_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """API parameter name -> command-line flag, for every option of ``parser``."""
    return {
        action.dest: action.option_strings[-1]
        for action in parser._actions
        if action.option_strings and action.option_strings[-1].startswith("--")
    }


def cli_names(text: str, flags: dict[str, str]) -> str:
    """``text`` (an API message) with parameter names as the command-line flags that set them.

    ``pass steps= explicitly`` becomes ``pass --steps explicitly``, ``k must ...`` becomes
    ``--k must ...`` and ``'columns'`` becomes ``--columns``.
    """
    for name, flag in flags.items():
        word = re.escape(name)
        text = re.sub(rf"(?<![\w-]){word}=", flag, text)
        text = re.sub(rf"^{word} (must )", rf"{flag} \1", text)
        text = re.sub(rf"^{word} = ", f"{flag} ", text)
        text = re.sub(rf"'{word}'", flag, text)
    return text


def one_line(err: BaseException, flags: dict[str, str]) -> str:
    """The message of a bad-input error on one line, in the command line's names."""
    if isinstance(err, OSError) and err.strerror and err.filename:
        text = f"{err.filename}: {err.strerror}"
    elif isinstance(err, MemoryError) and not str(err):
        text = "out of memory; ask for a smaller run"
    else:
        text = str(err) or type(err).__name__
    text = " ".join([text, *getattr(err, "__notes__", ())])
    return cli_names(" ".join(text.split()), flags)
