"""docvo's layers, lowest first, and what each may import: the layer rule, written once.

Each folder of ``docvo`` is one layer, and a layer imports only layers listed before it here (of
those, only the ones its entry names). Annotations count: an import under ``if TYPE_CHECKING:`` is
part of the design and obeys the same table. docs/CONVENTIONS.md ("Layers") prints this table, the
docstring of :mod:`docvo` lists the layers in this order, and ``tests/layers/test_import_directions.py``
checks every module's imports and both texts against it. No imports, so reading it costs nothing.
"""

from __future__ import annotations

#: Layer -> the layers it may import, lowest layer first (a layer may always import its own modules).
LAYERS: dict[str, tuple[str, ...]] = {
    "geometry": (),
    "correction": ("geometry",),
    "metrics": ("geometry",),
    "synthetic": ("geometry",),
    "data": ("geometry", "metrics"),
    "networks": ("geometry", "data"),
    "viz": ("geometry", "correction", "metrics", "data"),
    "vo": ("geometry", "correction", "metrics", "synthetic", "data", "networks", "viz"),
    "training": ("geometry", "correction", "metrics", "synthetic", "data", "networks"),
    "study": ("geometry", "correction", "metrics", "synthetic", "data", "networks", "viz", "vo"),
    "testing": ("geometry", "correction", "metrics", "synthetic", "data", "networks", "viz", "vo", "training", "study"),
    "cli": ("geometry", "correction", "metrics", "synthetic", "data", "networks", "viz", "vo", "training", "study", "testing"),
}

#: The top-level modules beside the layers (each imports nothing of docvo) -> the layers that may
#: import them: every layer ``errors``, the ones that run whole commands ``threads`` and ``memory``,
#: none this table.
TOP_LEVEL_MODULES: dict[str, tuple[str, ...]] = {
    "errors": tuple(LAYERS),
    "threads": ("vo", "training", "study", "testing", "cli"),
    "memory": ("vo", "training", "study", "testing", "cli"),
    "layers": (),
}
