"""xacro files to URDF text, for :meth:`singid.Robot.from_urdf`.

The optional ``xacro`` package (PyPI ``xacro``) expands the macros; it is imported when a
``.xacro`` file is loaded.
"""

from __future__ import annotations

import errno
import importlib
import os
from collections.abc import Mapping
from typing import Any

from ._singid import MissingFileError, UrdfParseError


def _xacro() -> Any:
    """The ``xacro`` module, or a ``ModuleNotFoundError`` that says how to install it."""
    try:
        return importlib.import_module("xacro")
    except ImportError as err:
        raise ModuleNotFoundError(
            "singid needs the 'xacro' package to read .xacro files, and it is not installed "
            "(pip install xacro)",
            name="xacro",
        ) from err


def urdf_text(path: str | os.PathLike[str], args: Mapping[str, str] | None = None) -> str:
    """The URDF text of the xacro file at ``path``, its macros expanded with ``args``.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.xacro`` file.
    args : mapping of str to str, optional
        Values of the file's ``<xacro:arg>`` arguments (xacro's ``name:=value``).

    Returns
    -------
    str
        The expanded document.

    Raises
    ------
    ModuleNotFoundError
        If the ``xacro`` package is not installed.
    MissingFileError
        If ``path`` does not exist.
    UrdfParseError
        If xacro cannot expand the file (malformed XML, an undefined macro or argument, a
        missing include).
    TypeError
        If ``args`` is not a mapping of strings to strings.
    """
    path = os.fspath(path)
    mappings = dict(args or {})
    for key, value in mappings.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(
                f"xacro_args must map str to str, got {type(key).__name__} -> "
                f"{type(value).__name__}"
            )
    if not os.path.exists(path):
        raise MissingFileError(errno.ENOENT, os.strerror(errno.ENOENT), path)
    xacro = _xacro()
    try:
        document = xacro.process_file(path, mappings=mappings)
    except Exception as err:  # xacro raises XacroException, XML parse errors, OSError, ...
        raise UrdfParseError(f"xacro cannot expand '{path}': {err}") from err
    return str(document.toxml())
