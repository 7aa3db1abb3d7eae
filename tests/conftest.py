"""The test session's set-up: a pytest-xdist worker gives the compiled kernels one thread,
as brdfkit's own worker processes do (brdfkit.parallel.one_thread_per_worker): two workers
on the two cores of the CI machine would otherwise run four threads and stall each other."""

import os

if os.environ.get("PYTEST_XDIST_WORKER"):
    from brdfkit.parallel import one_thread_per_worker

    one_thread_per_worker()
