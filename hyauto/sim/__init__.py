"""The hybrid simulator: ``simulate(model, t_end=...) -> Trace``.

Modules: ``analysis`` (what each mode's flows, guards and invariants are, from the IR),
``family`` (one template's expressions evaluated over all its instances as numpy
arrays), ``events`` (closed-form crossing times, root location, condition trees),
``flow`` (continuous evolution and the integrator), ``run`` (the main loop and the run
status), ``trace`` (the result), ``plot`` and ``explain``.
"""

from hyauto.sim.run import simulate
from hyauto.sim.trace import STATUSES, Event, Trace

__all__ = ["simulate", "Trace", "Event", "STATUSES"]
