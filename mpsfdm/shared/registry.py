"""Classes registered by name: the FDM's steppers and the MPS schemes."""
from __future__ import annotations

from typing import Callable


def registrar(table: dict[str, type]) -> Callable[[str], Callable[[type], type]]:
    """A decorator factory `register(name)` that sets cls.name and enters cls in `table`, in the
    order of registration."""
    def register(name: str) -> Callable[[type], type]:
        def deco(cls: type) -> type:
            cls.name = name
            table[name] = cls
            return cls
        return deco
    return register
