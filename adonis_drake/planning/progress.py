"""What a planner prints while it works: a progress bar on a terminal, one line per step otherwise."""

from __future__ import annotations

import sys

from adonis_drake.errors import interrupted_while


class PlanProgress:
    """Progress through `total` planning steps of `what` (e.g. "key postures of tasks/macarena.yaml"):
    a tqdm bar when stderr is a terminal, else one line per step on stderr."""

    def __init__(self, what: str, total: int):
        self.what, self.total, self.done, self.current = what, total, 0, ""
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=f"planning {what}", unit="step", leave=False)
        else:
            print(f"planning {what}: {total} steps", file=sys.stderr, flush=True)

    def step(self, text: str) -> None:
        """The next step begins (the one before it is done); `text` says which ("subtask 3: key posture")."""
        self.done += 1
        self.current = text
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update()
        else:
            print(f"  [{self.done}/{self.total}] {text}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __enter__(self) -> PlanProgress:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()
        if isinstance(exc, KeyboardInterrupt):  # say where planning stopped (nothing of it is stored)
            raise interrupted_while(exc, f"while planning {self.what}, step {self.done} of {self.total} "
                                         f"({self.current}); nothing of this plan is stored") from None
