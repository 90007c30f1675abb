"""The suite's own exceptions. The CLI turns each into one short error line and a non-zero exit."""


class FaglError(Exception):
    """Base class: a problem the user can fix (bad input, missing file, incompatible data)."""


class ObjectSetError(FaglError):
    """An unknown object set, a missing folder, or a file that is not a usable mesh."""


class SuiteWarning(UserWarning):
    """Something the suite skipped and went on without; the CLI prints it as one `warning:` line."""


class ObjectSetWarning(SuiteWarning):
    """A file in a user's folder that is skipped (not a usable part); its message is one line."""


class PluginWarning(SuiteWarning):
    """A method plugin that cannot be used (it fails to import, or is not a MethodSpec); the
    built-in methods still work."""


class ScenarioError(FaglError):
    """An unknown scenario, a malformed scenario file, or a scene that cannot be built."""
