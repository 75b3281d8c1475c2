"""Importers of published panoramic image databases (and the ``moeller-db`` exporter).

One module per layout parses the layout's files into a
:class:`~vpr.data.importers.base.SourceDatabase`; :func:`import_dataset` writes it as a panonav
grid dataset through the same writer as ``panonav dataset generate`` (:mod:`vpr.data.store`), so
``dataset info`` / ``verify`` and ``panonav evaluate`` take it unchanged. Layouts (:data:`LAYOUTS`):

- ``moeller-db`` (:mod:`~vpr.data.importers.moeller_db`): ``<base>_<suffix>.db`` + variant folders
  of ``cv_<x>_<y>_bw<bw>.pgm`` (clockwise azimuth, mirrored);
- ``vardy`` (:mod:`~vpr.data.importers.vardy`): ``<i>_<j>.pgm|png|jpg``;
- ``tiltsearch`` (:mod:`~vpr.data.importers.tiltsearch`): ``<name>.pgm`` + ``<name>.txt``;
- ``bob-grid`` (:mod:`~vpr.data.importers.bob_grid`): ``database_metadata.yaml`` +
  ``database_entries.csv``;
- ``folder`` (:mod:`~vpr.data.importers.folder`): any images + a CSV of poses.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from vpr.data.importers.base import ImportOptions, SourceDatabase, check_new_output
from vpr.data.importers.bob_grid import read_bob_grid
from vpr.data.importers.convert import ImportResult, write_imported
from vpr.data.importers.folder import read_folder
from vpr.data.importers.moeller_db import export_moeller_db, read_moeller_db
from vpr.data.importers.tiltsearch import read_tiltsearch
from vpr.data.importers.vardy import read_vardy

__all__ = ["LAYOUTS", "EXPORTS", "ImportOptions", "ImportResult", "import_dataset", "layout_names",
           "export_dataset"]

#: layout name -> parser ``(src, options) -> SourceDatabase``
LAYOUTS: dict[str, Callable[[Path, ImportOptions], SourceDatabase]] = {
    "moeller-db": read_moeller_db,
    "vardy": read_vardy,
    "tiltsearch": read_tiltsearch,
    "bob-grid": read_bob_grid,
    "folder": read_folder,
}

#: layouts panonav datasets can be exported to
EXPORTS = ("moeller-db",)


def layout_names() -> list[str]:
    """Names of the importable layouts."""
    return list(LAYOUTS)


def import_dataset(layout: str, src: str | Path, out: str | Path,
                   options: ImportOptions | None = None) -> ImportResult:
    """Import the database at ``src`` in ``layout`` as a panonav dataset in the new folder ``out``.

    Raises:
        ValueError: unknown layout (listing the valid ones), or what the source gets wrong (one
            message naming the file); ``out`` is then left as it was.
    """
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    opts = options or ImportOptions()
    check_new_output(Path(out))
    db = LAYOUTS[layout](Path(src), opts)
    return write_imported(db, Path(out), opts)


def export_dataset(layout: str, dataset: str | Path, out: str | Path, fmt: str | None = None,
                   heading: int | None = None, suffix: str = "unf", bw: int = 0) -> list[Path]:
    """Export the panonav dataset ``dataset`` in ``layout`` (see :data:`EXPORTS`) into ``out``."""
    if layout not in EXPORTS:
        raise ValueError(f"unknown export layout {layout!r}; expected one of {', '.join(EXPORTS)}")
    check_new_output(Path(out))
    return export_moeller_db(Path(dataset), Path(out), fmt, heading, suffix, bw)
