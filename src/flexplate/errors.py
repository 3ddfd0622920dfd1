"""Exceptions for user mistakes: one clear line, no deep traceback."""


class FlexplateError(ValueError):
    """A user input or model error; the CLI prints its message and exits 2."""


class InputError(FlexplateError):
    """A value outside its allowed range, named with what is allowed."""


class MeshError(FlexplateError):
    """A malformed mesh: degenerate or inverted cells, bad connectivity."""


class SingularModelError(FlexplateError):
    """A static problem whose constraints leave rigid motions free."""
