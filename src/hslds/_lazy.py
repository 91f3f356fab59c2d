"""Attributes of a package imported on first use (PEP 562), so that importing the package
does not load (and compile) the layers below it that a session may never use."""

from __future__ import annotations

import importlib


def lazy_attributes(package: str, names: dict[str, str]):
    """The module-level ``__getattr__`` and ``__dir__`` of ``package`` that import each name
    of ``names`` (name -> relative module) from its module on first access."""

    def __getattr__(name):
        if name in names:
            return getattr(importlib.import_module(names[name], package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(list(vars(importlib.import_module(package))) + list(names))

    return __getattr__, __dir__
