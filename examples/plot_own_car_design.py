"""
A design for one's own car
==========================

An SUV's quarter car: the state-feedback design of Corollary 4.2 under its own force and
stroke limits, verified, then simulated on the same bump as the design carries its plant
and limits.
"""

import matplotlib.pyplot as plt

import suspension as s
from suspension import roads, synthesis

suv = s.QuarterCar(m_s=1850.0, m_u=160.0, k_s=62000.0, k_t=250000.0, c_s=3500.0)
design = synthesis.state_feedback(suv, u_max=3000.0, stroke_limit=0.1)
print(design.theorem, "gamma =", round(design.gamma, 3), "verified:", design.verified)

bump = roads.Bump(height=0.08, length=4.0, speed_kmh=25.0)
run = design.simulate(bump, duration=2.0)
report = run.constraints_ok(u_max=3000.0)
print("constraints met:", report.limits_kept, "| in the certified unclipped loop:", bool(report))

fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(run.t, run.u_applied[:, 0])
ax.set_xlabel("time (s)")
ax.set_ylabel("actuator force (N)")
fig.tight_layout()
