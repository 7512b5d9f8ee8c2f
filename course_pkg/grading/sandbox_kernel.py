"""The kernel the grader starts for a student's notebook: an IPython kernel under resource limits.

Run as ``python -m course_pkg.grading.sandbox_kernel -f CONNECTION_FILE``. Before IPython starts it
caps the address space (``COURSE_GRADE_MEMORY_MB``, default 4096), the size of any file the
notebook writes (``COURSE_GRADE_FILE_MB``, default 64) and core dumps, and pins numerical
libraries to one thread, so one notebook cannot take the machine from the others.
"""

import os
import resource
import sys


def _limit(which, value):
    soft, hard = resource.getrlimit(which)
    if hard != resource.RLIM_INFINITY:
        value = min(value, hard)
    resource.setrlimit(which, (value, hard if hard != resource.RLIM_INFINITY else value))


def apply_limits():
    mb = 1024 * 1024
    _limit(resource.RLIMIT_AS, int(os.environ.get("COURSE_GRADE_MEMORY_MB", "4096")) * mb)
    _limit(resource.RLIMIT_FSIZE, int(os.environ.get("COURSE_GRADE_FILE_MB", "64")) * mb)
    _limit(resource.RLIMIT_CORE, 0)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    os.environ["MPLBACKEND"] = "Agg"


if __name__ == "__main__":
    apply_limits()
    from ipykernel import kernelapp

    sys.argv[0] = "ipykernel_launcher"
    kernelapp.launch_new_instance()
