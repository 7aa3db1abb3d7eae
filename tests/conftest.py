"""The test session's set-up: a pytest-xdist worker gives the compiled kernels
its share of the cores, as brdfkit's own worker processes do (brdfkit.parallel.share_cores):
two workers on the two cores of the CI machine would otherwise run four threads and stall
each other."""

import os

if os.environ.get("PYTEST_XDIST_WORKER"):
    from brdfkit.parallel import share_cores

    share_cores(int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
