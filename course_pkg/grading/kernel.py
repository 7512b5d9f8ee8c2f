"""A student's kernel as the grader sees it: run code with a time limit, survive what it does.

:class:`KernelSession` starts :mod:`course_pkg.grading.sandbox_kernel` through nbclient in a
scratch folder, runs code cells one at a time with a deadline, caps how much output it keeps, and
restarts the kernel when a cell kills it or will not stop.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from jupyter_core.utils import run_sync
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError

KERNEL_NAME = "course-grading-sandbox"
#: Output a notebook may produce in all (bytes of text and data); the rest is dropped.
MAX_OUTPUT_BYTES = 2_000_000
#: Outputs with this MIME type carry the probe's results back; they are never dropped.
PROBE_MIME = "application/x-course-probe+json"


@dataclass
class CellRun:
    status: str  # ok | error | timeout | dead
    elapsed: float
    outputs: list = field(default_factory=list)
    error: str = ""


class _CappedClient(NotebookClient):
    """nbclient with a budget on the output it keeps (a notebook that floods stdout cannot fill the
    grader's memory)."""

    output_bytes = 0
    dropped = False
    last_reply = None

    async def _check_raise_for_error(self, cell, cell_index, exec_reply):
        self.last_reply = exec_reply
        return await super()._check_raise_for_error(cell, cell_index, exec_reply)

    def output(self, outs, msg, display_id, cell_index):
        content = msg.get("content", {})
        if PROBE_MIME in content.get("data", {}):
            return super().output(outs, msg, display_id, cell_index)
        size = len(json.dumps(content, default=str))
        self.output_bytes += size
        if self.output_bytes > MAX_OUTPUT_BYTES:
            self.dropped = True
            return None
        return super().output(outs, msg, display_id, cell_index)


_NAMESPACES = None


def namespaces_available() -> bool:
    """Whether kernels can run in their own mount/PID/network namespaces (root and util-linux's
    ``unshare``, as on the course's machines). Elsewhere the sandbox is the resource limits alone."""
    global _NAMESPACES
    if _NAMESPACES is None:
        _NAMESPACES = False
        unshare = shutil.which("unshare")
        if unshare and hasattr(os, "geteuid") and os.geteuid() == 0:
            probe = subprocess.run([unshare, *_UNSHARE_FLAGS, "true"], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, timeout=30)
            _NAMESPACES = probe.returncode == 0
    return _NAMESPACES


# Private mount propagation: the read-only remount inside never reaches the host.
_UNSHARE_FLAGS = ["--mount", "--propagation", "private", "--pid", "--net", "--fork", "--kill-child", "--mount-proc"]


def _write_kernelspec(folder: Path, scratch: Path) -> None:
    argv = [sys.executable, "-m", "course_pkg.grading.sandbox_kernel", str(scratch), "-f", "{connection_file}"]
    env = {"COURSE_GRADE_NAMESPACES": "0"}
    if namespaces_available():
        argv = [shutil.which("unshare"), *_UNSHARE_FLAGS] + argv
        env["COURSE_GRADE_NAMESPACES"] = "1"
    spec = {"argv": argv, "env": env, "display_name": "course grading sandbox", "language": "python",
            "metadata": {"debugger": False}}
    (folder / KERNEL_NAME).mkdir(parents=True, exist_ok=True)
    (folder / KERNEL_NAME / "kernel.json").write_text(json.dumps(spec))


class KernelSession:
    """One sandboxed kernel with its working directory ``cwd``."""

    def __init__(self, cwd: Path, startup_timeout: float = 60.0):
        self.cwd = Path(cwd)
        self.startup_timeout = startup_timeout
        self._specdir = tempfile.TemporaryDirectory(prefix="course-kernelspec-")
        _write_kernelspec(Path(self._specdir.name), self.cwd)
        self._client = None
        self._ctx = None
        self.restarts = 0

    # --- lifecycle -------------------------------------------------------------------------
    def start(self) -> None:
        ksm = KernelSpecManager(kernel_dirs=[self._specdir.name], ensure_native_kernel=False)
        # IPC sockets in the scratch folder: no TCP ports to collide when notebooks run in parallel.
        km = AsyncKernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=ksm, transport="ipc",
                                ip=str(self.cwd / ".kernel"))
        nb = nbformat.v4.new_notebook()
        self._client = _CappedClient(nb, km=km, timeout=30, startup_timeout=int(self.startup_timeout),
                                     allow_errors=True, interrupt_on_timeout=False, record_timing=False,
                                     resources={"metadata": {"path": str(self.cwd)}},
                                     shutdown_kernel="immediate", iopub_timeout=5,
                                     raise_on_iopub_timeout=False)
        # The kernel's own stdout/stderr (not the cells' output, which comes over ZMQ) is discarded.
        self._ctx = self._client.setup_kernel(cwd=str(self.cwd), stdout=subprocess.DEVNULL,
                                              stderr=subprocess.DEVNULL)
        self._ctx.__enter__()

    def _stop_kernel(self) -> None:
        """Kill the kernel and everything it started. nbclient leaves a kernel manager it was
        given alone, so this is done here."""
        client, self._client = self._client, None
        if self._ctx is not None:
            try:
                self._ctx.__exit__(None, None, None)
            except Exception:
                pass
            self._ctx = None
        if client is None:
            return
        km = client.km
        try:
            if client.kc is not None:
                client.kc.stop_channels()
        except Exception:
            pass
        try:
            if km.has_kernel:
                run_sync(km.shutdown_kernel)(now=True)
        except Exception:
            pass
        finally:
            try:
                run_sync(km.cleanup_resources)()
            except Exception:
                pass

    def shutdown(self) -> None:
        self._stop_kernel()
        self._specdir.cleanup()

    def restart(self) -> None:
        """A fresh kernel in the same folder (the old one is killed, whatever state it was in)."""
        self._stop_kernel()
        self.restarts += 1
        self.start()

    @property
    def output_dropped(self) -> bool:
        return bool(self._client and self._client.dropped)

    # --- running code ------------------------------------------------------------------------
    def run(self, source: str, timeout: float) -> CellRun:
        """Run ``source`` as one cell, waiting at most ``timeout`` seconds."""
        cell = nbformat.v4.new_code_cell(source)
        self._client.nb.cells.append(cell)
        index = len(self._client.nb.cells) - 1
        self._client.timeout = max(1, int(round(timeout)))
        start = time.monotonic()
        self._client.last_reply = None
        try:
            self._client.execute_cell(cell, index)
        except CellTimeoutError:
            return CellRun("timeout", time.monotonic() - start, list(cell.outputs), f"did not finish within {timeout:.0f} s")
        except DeadKernelError:
            return CellRun("dead", time.monotonic() - start, list(cell.outputs), "the kernel died (os._exit, a crash or the memory limit)")
        except Exception as exc:  # a broken kernel connection: treat like a dead kernel
            return CellRun("dead", time.monotonic() - start, list(cell.outputs), f"{type(exc).__name__}: {exc}")
        finally:
            # Keep the notebook the client holds small: only the last cell matters.
            self._client.nb.cells = [cell]
        elapsed = time.monotonic() - start
        reply = (self._client.last_reply or {}).get("content", {})
        if any(p.get("source") == "ask_exit" and not p.get("keepkernel") for p in reply.get("payload", [])):
            # exit() / quit(): the kernel stops a moment after this reply; blame this cell, not the next.
            return CellRun("dead", elapsed, list(cell.outputs), "the notebook shut its kernel down (exit/quit)")
        errors = [o for o in cell.outputs if o.get("output_type") == "error"]
        if errors:
            e = errors[-1]
            return CellRun("error", elapsed, list(cell.outputs), f"{e.get('ename', 'Error')}: {str(e.get('evalue', ''))[:200]}")
        return CellRun("ok", elapsed, list(cell.outputs))
