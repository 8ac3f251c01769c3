"""Importers of other tools' model formats: each translates a file into the IR (and so
into ``.ha`` text through hyauto's printer); none is a second engine."""

from __future__ import annotations

from pathlib import Path

# the suffixes of files that hyauto.lang.load translates on load (the SpaceEx importer's)
FOREIGN_SUFFIXES = (".xml",)


def foreign_source(path: str | Path) -> str:
    """The ``.ha`` text of the foreign model file ``path`` (a SpaceEx ``.xml``, read with
    the ``.cfg`` of the same name next to it when there is one)."""
    from hyauto.formats.spaceex import import_spaceex, to_ha

    cfg = Path(path).with_suffix(".cfg")
    return to_ha(import_spaceex(path, cfg if cfg.is_file() else None))
