"""Errors that the command line reports as one line and exit status 2."""


class UsageError(Exception):
    """Bad input from the user: unknown names, invalid configuration, foreign files."""


class CheckpointError(UsageError):
    """A checkpoint that is missing, corrupt, or from another run."""


class UpdateProcessError(RuntimeError):
    """The process running a learner's updates failed or is gone: one line and exit status 1
    (the run resumes from its newest checkpoint)."""


class TrainingDiverged(RuntimeError):
    """The networks went non-finite: one line naming the episode and exit status 1 (the run keeps
    its last finite checkpoint)."""
