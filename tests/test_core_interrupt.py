"""A long core call with no progress callback stops on a signal: the bindings poll for
pending signals on a wall-clock interval (the minimisers and MD) or every few million pairs
(the contact-angle histogram), so KeyboardInterrupt (SIGINT) or the exception a Python-level
SIGTERM handler raises ends the call within a fraction of a second."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

CHILD = """
import signal, sys
import numpy as np
import forcehet as fh

class Terminated(Exception):
    pass

def on_term(signum, frame):
    raise Terminated("SIGTERM")

signal.signal(signal.SIGTERM, on_term)
# Ctrl-C as in a terminal: a shell that starts the tests in the background without job
# control leaves SIGINT ignored, and Python then keeps it ignored in this child.
signal.signal(signal.SIGINT, signal.default_int_handler)
rng = np.random.default_rng(0)
n = 4000
radii = np.full(n, 0.5)
box = np.full(3, (n * np.pi / 6 / 0.7) ** (1 / 3))
p = fh.Packing(rng.uniform(0, box[0], (n, 3)), radii, box, (True, True, True))
method = sys.argv[1]
# Four spheres wider than their box touch 61,255 periodic images between them: the contact
# angle histogram has 1.9e9 pairs of contacts to bin, far longer than the test waits.
wide = fh.Packing(
    np.array([[0.335, 0, 0], [0.1, 0.2, 0.3], [0.4, 0.1, 0.2], [0.7, 0.5, 0.1]]),
    np.full(4, 4.1686),
    np.array([1.0171, 0.62367, 0.49999]),
    True,
)
wide_contacts = fh.contacts(wide) if method == "angles" else None
print("ready", flush=True)
try:
    if method == "md":
        fh.run_md(p, 10**9, progress_every=10**9)
    elif method == "angles":
        fh.analysis.contact_angles(wide_contacts)
    else:
        # force_tol far below round-off: the run would go on for 1e9 steps
        fh.minimize(p, method, force_tol=1e-290, max_steps=10**9, progress_every=10**9)
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
    sys.exit(3)
except Terminated:
    print("Terminated", flush=True)
    sys.exit(4)
print("returned", flush=True)
"""


def interrupt(method: str, sig: int) -> tuple[str, float]:
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(CHILD), method],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        assert proc.poll() is None, "the run ended before the signal"
        t0 = time.monotonic()
        os.kill(proc.pid, sig)
        try:
            out, err = proc.communicate(timeout=2.0)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{method}: still running 2 s after the signal")
        return out.strip() + " rc=" + str(proc.returncode) + " " + err[-500:], (
            time.monotonic() - t0
        )
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        proc.stdout.close()
        proc.stderr.close()


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs", "md", "angles"])
def test_sigint_stops_a_run_without_callback(method):
    out, seconds = interrupt(method, signal.SIGINT)
    assert out.startswith("KeyboardInterrupt rc=3"), out
    assert seconds < 2.0


def test_sigterm_handler_exception_propagates():
    out, seconds = interrupt("fire", signal.SIGTERM)
    assert out.startswith("Terminated rc=4"), out
    assert seconds < 2.0
