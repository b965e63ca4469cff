"""The project's one error type for failures the user caused and can fix.

Every bad input (a dance, scenario, plan or log file; a command-line value), a busy, unwritable or
incomplete run folder, and a run that ended early raise an `AdonisError` whose message names the
file or folder and what to do. The command line prints it and exits 2 without a traceback; any
other exception is a bug and keeps its traceback.
"""


class AdonisError(Exception):
    """A user-caused failure: the message says where (file, folder, field) and what was expected."""
