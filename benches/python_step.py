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
per_call = [t / n * 1e6 for t in timeit.repeat(lambda: ctl.step(q, x, f, x_eq, dq), number=n, repeat=15)]
print(f"Controller.step from Python: median {statistics.median(per_call):.1f} us "
      f"(min {min(per_call):.1f}, max {max(per_call):.1f}) over 15 x {n} calls")
