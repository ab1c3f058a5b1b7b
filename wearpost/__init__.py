"""wearpost: multidirectional wear of UHMWPE bearings from FE contact histories.

The scripted pipeline::

    import wearpost
    history = wearpost.read("case.frd")            # a ContactHistory (arrays)
    result = wearpost.analyze(history, cycles=1e6)   # per-node fields, wear per law
    result.wear["sigma_linear"].depth               # numpy array [length]
    wearpost.load("out/case.h5") == result          # a saved result, field for field

The names below are imported on first use, so that ``import wearpost.kernel`` (or a reader)
loads numpy and numba only, not the analysis, HDF5 and plotting stacks.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: the public names and the modules that define them
_PUBLIC = {
    "ContactHistory": "model",
    "Law": "laws",
    "Options": "results",
    "Surface": "model",
    "Units": "model",
    "WearResult": "results",
    "WearpostError": "errors",
    "analyze": "analysis",
    "load": "results",
    "preset": "laws",
    "read": "readers",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> object:
    """A public name, imported from its module the first time it is asked for."""
    if name not in _PUBLIC:
        raise AttributeError(f"module 'wearpost' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_PUBLIC})


if TYPE_CHECKING:
    from .analysis import analyze as analyze
    from .errors import WearpostError as WearpostError
    from .laws import Law as Law
    from .laws import preset as preset
    from .model import ContactHistory as ContactHistory
    from .model import Surface as Surface
    from .model import Units as Units
    from .readers import read as read
    from .results import Options as Options
    from .results import WearResult as WearResult
    from .results import load as load
