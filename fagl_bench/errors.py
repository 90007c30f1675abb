"""The suite's own exceptions. The CLI turns each into one short error line and a non-zero exit."""


class FaglError(Exception):
    """Base class: a problem the user can fix (bad input, missing file, incompatible data)."""


class ObjectSetError(FaglError):
    """An unknown object set, a missing folder, or a file that is not a usable mesh."""


class ObjectSetWarning(UserWarning):
    """A file in a user's folder that is skipped (not a usable part); its message is one line."""


class ScenarioError(FaglError):
    """An unknown scenario, a malformed scenario file, or a scene that cannot be built."""
