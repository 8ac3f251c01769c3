"""Importers of other tools' model formats: each translates a file into the IR (and so
into ``.ha`` text through hyauto's printer); none is a second engine."""
