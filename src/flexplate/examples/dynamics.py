"""Dynamic examples (generalized-alpha): defined in a later step."""

EXAMPLES = ()
