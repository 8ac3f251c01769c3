"""The hybrid simulator: ``simulate(model, t_end=...) -> Trace``.

Modules: ``analysis`` (what each mode's flows, guards and invariants are, from the IR),
``family`` (one template's expressions evaluated over all its instances as numpy
arrays), ``events`` (closed-form crossing times, root location, condition trees),
``kinematics`` (the closed-form variables at any time), ``engine`` (crossing times per
component, which components may move), ``phase`` (one flow: the integrator and the
numeric atoms), ``run`` (the main loop and the run status), ``trace`` (the result),
``plot``, ``snapshot`` (arena pictures at chosen times), ``explain`` and ``follow``
(replaying a verifier's witness).
"""

from hyauto.sim.run import simulate
from hyauto.sim.trace import STATUSES, Event, Trace

__all__ = ["simulate", "Trace", "Event", "STATUSES"]
