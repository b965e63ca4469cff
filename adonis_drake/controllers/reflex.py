"""The reflex-rate pattern: a controller that thinks slower than the plant steps.

Spinal reflex loops in people run at tens of milliseconds; the plant steps every millisecond. A
`ReflexRateSystem` thinks once a period (its subclass's `think`, a periodic unrestricted update)
and between thoughts serves each of its signals from its own named state:

- a **linear** signal moves from the previous thought's value to the latest over one period (a
  first-order hold, one period behind the thought), so nothing the plant feels steps at the
  controller's rate and the jerk integral measures the motion, not the rate;
- a **held** signal is the latest thought's value (readings that are logged, such as which subtask
  is danced), served by Drake from the state without calling Python.

The state of each signal is two discrete groups, its `previous` and `next` value, plus one
`update_time_s` for all: the served value is a function of the context alone. An initialization
event thinks once at the context's actual initial state and starts every signal there (previous =
next), so a simulation or a test that sets another initial state needs nothing patched.
"""

import numpy as np
from pydrake.systems.framework import Context, LeafSystem, OutputPort, State

from adonis_drake.tasks import TaskError

INTERPOLATIONS = ("linear", "held")


def reflex_period_s(rate_hz: float, time_step_s: float, field: str) -> float:
    """The period of a controller thinking at `rate_hz`, checked to be a whole number of plant steps;
    TaskError naming the config's `field` otherwise."""
    steps = (1.0 / rate_hz) / time_step_s if time_step_s > 0 else 0.0
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-9:
        raise TaskError(None, field, f"1 / {rate_hz:g} Hz must be a whole number of plant steps of {time_step_s:g} s "
                        "(e.g. 1000, 500, 250, 200 or 100 Hz at 1 ms)")
    return round(steps) * time_step_s


class ReflexRateSystem(LeafSystem):
    """A LeafSystem that thinks every `period_s` and serves its signals held or linearly
    interpolated between thoughts (module docstring). Subclasses declare signals and implement `think`."""

    def __init__(self, period_s: float):
        super().__init__()
        self.period_s = period_s
        self._previous: dict[str, int] = {}  # signal name -> discrete group (linear signals only)
        self._next: dict[str, int] = {}  # signal name -> discrete group
        self._sizes: dict[str, int] = {}
        self._update_time = self.DeclareDiscreteState(1)  # update_time_s: when `next` was thought
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._on_update)

    # ----- for subclasses -----
    def declare_signal(self, name: str, size: int, interpolation: str = "linear") -> None:
        """A signal the system serves; its value comes from `think` (zeros until initialization)."""
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, got {interpolation!r}")
        if interpolation == "linear":
            self._previous[name] = self.DeclareDiscreteState(size)
        self._next[name] = self.DeclareDiscreteState(size)
        self._sizes[name] = size

    def declare_signal_output_port(self, name: str) -> OutputPort:
        """An output port `name` serving the signal of that name: a held one straight from the state
        (no Python), a linear one interpolated at each evaluation (depends on time and state only)."""
        if name not in self._previous:
            return self.DeclareStateOutputPort(name, self._next[name])
        def calc(context, output):
            output.SetFromVector(self.served(context, name))

        return self.DeclareVectorOutputPort(name, self._sizes[name], calc,
                                            prerequisites_of_calc={self.time_ticket(), self.xd_ticket()})

    def think(self, context: Context, state: State, *, initializing: bool) -> dict[str, np.ndarray]:
        """The signals' new values (every declared signal, by name) from the system's inputs in
        `context`; may also update the subclass's own state in `state`. `initializing`: the first
        thought, at the initial state (a subclass may then leave its own state as it is)."""
        raise NotImplementedError

    # ----- reading the signals -----
    def served(self, context: Context, name: str) -> np.ndarray:
        """The signal's value at the context's time: held, or linear from previous to next over one period."""
        state = context.get_discrete_state()
        latest = state.value(self._next[name])
        if name not in self._previous:
            return latest.copy()
        since = context.get_time() - state.value(self._update_time)[0]
        fraction = min(max(since / self.period_s, 0.0), 1.0)
        previous = state.value(self._previous[name])
        return previous + fraction * (latest - previous)

    def latest(self, context: Context, name: str) -> np.ndarray:
        """The signal's value at the last thought (what a linear signal reaches one period later)."""
        return context.get_discrete_state(self._next[name]).get_value().copy()

    # ----- the events -----
    def _store(self, context: Context, state: State, values: dict[str, np.ndarray], *, initializing: bool) -> None:
        missing = set(self._next) - set(values)
        if missing:
            raise KeyError(f"think() gave no value for the signal(s) {sorted(missing)}")
        for name, group in self._next.items():
            if name in self._previous:
                start = values[name] if initializing else context.get_discrete_state(group).get_value()
                state.get_mutable_discrete_state(self._previous[name]).set_value(start)
            state.get_mutable_discrete_state(group).set_value(values[name])
        state.get_mutable_discrete_state(self._update_time).set_value([context.get_time()])

    def _on_initialize(self, context: Context, state: State) -> None:
        self._store(context, state, self.think(context, state, initializing=True), initializing=True)

    def _on_update(self, context: Context, state: State) -> None:
        self._store(context, state, self.think(context, state, initializing=False), initializing=False)
