"""The kernel the grader starts for a student's notebook: an IPython kernel in a sandbox.

Run as ``python -m course_pkg.grading.sandbox_kernel SCRATCH -f CONNECTION_FILE``. Before IPython
starts it

* caps the address space (``COURSE_GRADE_MEMORY_MB``, default 4096), the size of any file written
  (``COURSE_GRADE_FILE_MB``, default 64) and core dumps, and pins numerical libraries to one thread;
* when the grader started it inside new mount, PID and network namespaces (``unshare``, as root),
  makes the whole file system read-only except the scratch folder: the notebook cannot delete or
  rewrite the submissions, the course or anything else, cannot see or signal the grader's processes,
  has no network, and every process it starts dies with it.
"""

import os
import resource
import subprocess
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


def confine_filesystem(scratch):
    """Inside a private mount namespace: everything read-only except ``scratch``. Returns success."""
    steps = [["mount", "--bind", scratch, scratch], ["mount", "-o", "remount,bind,ro", "/"]]
    for cmd in steps:
        if subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode != 0:
            return False
    return True


def private_dirs(scratch):
    """Home, IPython profile, matplotlib cache and TMPDIR inside the scratch folder."""
    for name, var in ((".home", "HOME"), (".ipython", "IPYTHONDIR"), (".matplotlib", "MPLCONFIGDIR"),
                      (".tmp", "TMPDIR")):
        path = os.path.join(scratch, name)
        os.makedirs(path, exist_ok=True)
        os.environ[var] = path


if __name__ == "__main__":
    scratch = os.path.abspath(sys.argv.pop(1))
    private_dirs(scratch)
    if os.environ.get("COURSE_GRADE_NAMESPACES") == "1" and not confine_filesystem(scratch):
        sys.exit("sandbox: could not make the file system read-only")
    apply_limits()
    from ipykernel import kernelapp

    sys.argv[0] = "ipykernel_launcher"
    kernelapp.launch_new_instance()
