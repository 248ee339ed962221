"""Old names kept working for one release (0.2): each use warns with the name that replaces it.

Renamed in 0.2 (issue 17): ``gaussqp.constraints.SurfaceContact`` → ``gaussqp.contacts.SurfaceContact``
(also ``gaussqp.SurfaceContact``); a contact's or closure's ``size`` (its force components) →
``n_forces``, so that ``SoleContact(size=(length, width))`` no longer reads back as ``6``.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

#: the release that removes the old names
REMOVED_IN = "0.3"


def warn(old: str, new: str) -> None:
    """A :class:`DeprecationWarning` pointing at the caller's caller: ``old`` is now ``new``."""
    warnings.warn(f"{old} is deprecated and goes in gaussqp {REMOVED_IN}: use {new}", DeprecationWarning, stacklevel=3)


class renamed:  # noqa: N801 - used as a decorator-like descriptor, spelled as one
    """A class attribute read under its old name: warns, then gives the new one's value."""

    def __init__(self, new: str) -> None:
        self.new = new

    def __set_name__(self, owner: type, name: str) -> None:
        self.old = name

    def __get__(self, obj: Any, owner: type) -> Any:
        warn(f"{owner.__name__}.{self.old}", f"{owner.__name__}.{self.new}")
        return getattr(owner if obj is None else obj, self.new)


def moved(module: str, names: dict[str, str]):
    """A module ``__getattr__`` for names that moved: ``names`` maps an old name to the module it
    now lives in; reading it there warns and gives the new object."""

    def __getattr__(name: str) -> Any:
        if name in names:
            warn(f"{module}.{name}", f"{names[name]}.{name}")
            return getattr(importlib.import_module(names[name]), name)
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
