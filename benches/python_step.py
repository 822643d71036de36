"""Python overhead of Controller.step over the Rust step.

Same state and desired change as `benches/controller_step.rs` (the nominal
start state, dq_des = [0.05, 0.05]). Run after `pip install ./crates/limb-py`:

    python benches/python_step.py
"""

import statistics
import timeit

import numpy as np

import limb_mpc

model = limb_mpc.leg()
q = np.array([0.2, -0.1])
s = model.support(q)
x = model.contact_positions(q)
f, x_eq = s["forces_n"], s["x_eq"]
dq = np.array([0.05, 0.05])
ctl = limb_mpc.Controller(model, limb_mpc.MpcParams())
ctl.step(q, x, f, x_eq, dq)  # sets Clarabel up

n = 2000
py_us, rust_us = [], []
for _ in range(15):
    # Interleaved, so that both see the same machine state.
    py_us.append(timeit.timeit(lambda: ctl.step(q, x, f, x_eq, dq), number=n) / n * 1e6)
    rust_us.append(ctl.time_rust_steps((q, x, f, x_eq, dq), n) * 1e6)
over = [a - b for a, b in zip(py_us, rust_us)]
print(f"Controller.step from Python: median {statistics.median(py_us):.1f} us; the same step inside Rust: "
      f"median {statistics.median(rust_us):.1f} us; Python overhead: median {statistics.median(over):.1f} us "
      f"(15 interleaved batches of {n} calls)")
