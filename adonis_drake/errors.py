"""The project's one error type for failures the user caused and can fix.

Every bad input (a dance, scenario, plan or log file; a command-line value), a busy, unwritable or
incomplete run folder, and a run that ended early raise an `AdonisError` whose message names the
file or folder and what to do. The command line prints it and exits 2 without a traceback; any
other exception is a bug and keeps its traceback.
"""


class AdonisError(Exception):
    """A user-caused failure: the message says where (file, folder, field) and what was expected."""


def interrupt_message(interrupt: KeyboardInterrupt) -> str:
    """What an interrupt says: its own message (SIGTERM's, or one that says where it stopped), or
    "interrupted by Ctrl-C (SIGINT)" for Python's bare one."""
    return str(interrupt) or "interrupted by Ctrl-C (SIGINT)"


def interrupted_while(interrupt: KeyboardInterrupt, where: str) -> KeyboardInterrupt:
    """The same kind of interrupt (SIGTERM's stays one), its message saying where it stopped."""
    return type(interrupt)(f"{interrupt_message(interrupt)} {where}")
