"""The user's own files, read once and checked the same way everywhere: the file exists, is a
file, can be read and is UTF-8 text; the message names the argument (the option on the command
line) and the file.  And the TOML tables the bench writes for them (parameter sets, test specs)."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path


def read_text(path, name: str, what: str = "file") -> str:
    """The text of the user's file ``path`` given as argument ``name`` (a ``what``, e.g.
    "parameter file"); ``ValueError`` naming both if it is missing, not a file, unreadable or
    not UTF-8, ``TypeError`` if ``path`` is not a path."""
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} = {path!r} must be a path (str or pathlib.Path) to a {what}")
    p = Path(path)
    if not p.exists():
        raise ValueError(f"{name} = {str(p)!r}: no such file")
    if not p.is_file():
        raise ValueError(f"{name} = {str(p)!r} is not a file (a {what} is expected)")
    try:
        return p.read_text(encoding="utf-8-sig")  # a byte-order mark (Windows editors write one) dropped
    except UnicodeDecodeError as err:
        raise ValueError(
            f"{name} = {str(p)!r} is not UTF-8 text (byte {err.start}: {err.reason}); save the {what} as UTF-8"
        ) from None
    except OSError as err:
        raise ValueError(f"{name} = {str(p)!r} cannot be read: {err.strerror}") from None


def parse_toml(text: str, where: str) -> dict:
    """The tables of the TOML ``text``; ``ValueError`` starting with ``where`` (which names the
    file) if it is not TOML, or nests deeper than the parser's recursion allows."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where} is not valid TOML: {err}") from None
    except RecursionError:  # tomllib recurses per level of [[[...]]]
        raise ValueError(f"{where} nests arrays or tables too deeply to be read") from None


def toml_value(v) -> str:
    """``v`` (bool, int, float, str, or a list/tuple of them) as a TOML value that ``tomllib``
    reads back to the same value: a float by ``repr``, so every bit survives."""
    if isinstance(v, (bool, str)):
        return json.dumps(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"{v!r} ({type(v).__name__}) has no TOML form here")


def toml_table(name: str, table: dict) -> list[str]:
    """The lines of the TOML table ``[name]`` holding ``table`` (None values left out: TOML
    has no null, and a field left out takes its default)."""
    return [f"[{name}]"] + [f"{k} = {toml_value(v)}" for k, v in table.items() if v is not None]
