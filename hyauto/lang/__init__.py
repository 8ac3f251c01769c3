"""The .ha language: grammar, parser, checks and printer."""
