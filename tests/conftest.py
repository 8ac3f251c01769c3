"""Settings for the whole test suite.

Hypothesis draws new examples on every run, so a property test can fail on one run and
pass on the next: useful where a developer runs the suite (each run explores further),
not in CI, whose verdict on a commit must not depend on luck.  Under CI (``CI`` set, as
in the CI job that runs ``.ci/run``) the ``ci`` profile derandomizes the draws: each
test's examples follow from the test itself, and the same commit gets the same verdict.
Recent Hypothesis releases load such a profile by themselves when ``CI`` is set; this
file makes it so for every release that pyproject.toml admits, and lets
``HYAUTO_HYPOTHESIS_PROFILE=ci`` (or ``dev``) choose by hand: ``ci`` reproduces a CI run
on a developer's machine.  Elsewhere the ``dev`` profile keeps the draws random.  Both
print the reproduction blob of a failing example.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYAUTO_HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))
