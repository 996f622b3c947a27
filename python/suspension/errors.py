"""The exceptions of the library. Each names the argument at fault and the expected form."""


class SuspensionError(Exception):
    """Base class of every error raised by ``suspension``."""


class ModelError(SuspensionError, ValueError):
    """Invalid physical parameters of a vehicle model or a mass schedule."""


class RoadError(SuspensionError, ValueError):
    """Invalid road input."""


class DelayError(SuspensionError, ValueError):
    """Invalid actuator delay: negative, above its bound, or samples not spanning the run."""


class ControllerError(SuspensionError, ValueError):
    """Invalid controller: a gain of the wrong shape, non-finite entries, a bad force limit."""


class SettingsError(SuspensionError, ValueError):
    """Invalid integration settings: duration, step, initial state, threads."""


class VehicleFileError(SuspensionError, ValueError):
    """Invalid vehicle file: not a readable regular UTF-8 TOML file of bounded size and
    nesting, or a key or value it may not hold (the message names the file and the key)."""


class SimulationError(SuspensionError, RuntimeError):
    """The closed loop diverged (attributes ``time``, ``state``, ``state_name``, ``value``)."""


class SynthesisError(SuspensionError, RuntimeError):
    """An LMI problem was infeasible, the solver failed, or the solution failed the
    independent verification (attribute ``status``: the solver's status or 'unverified')."""

    def __init__(self, message: str, status: str = ""):
        super().__init__(message)
        self.status = status


class FileFormatError(SuspensionError, ValueError):
    """A file that cannot be read or written as its format requires: not a regular file, too
    large, not UTF-8, not strict JSON, or a folder or symlink where the file should be
    (attribute ``source``: the file or text)."""

    def __init__(self, message: str, source: str = ""):
        super().__init__(message)
        self.source = source


class DesignFileError(FileFormatError):
    """A design file that does not hold a design this library would have written: malformed,
    or its numbers (gains, gamma, norms, certificate) disagree with what they claim
    (attributes ``field``: the field at fault, e.g. 'gamma' or 'certificate.P', and
    ``source``)."""

    def __init__(self, message: str, field: str = "", source: str = ""):
        super().__init__(message, source)
        self.field = field


class ResultFileError(FileFormatError):
    """A result file that does not hold a run this library would have written: not a
    readable NumPy archive within the size and memory limits, a member of the wrong type,
    shape or meaning (times not increasing, a trace of another length, statistics of other
    channels, a duration not positive), a missing or an unknown member (attributes
    ``field``: the member or header field at fault, e.g. 't' or 'stats_peak', and
    ``source``)."""

    def __init__(self, message: str, field: str = "", source: str = ""):
        super().__init__(message, source)
        self.field = field
