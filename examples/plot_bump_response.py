"""
A bump, passive and active
==========================

The thesis's quarter car (Table 2.1) over Section 3.3's bump, passive and under the printed
gain (4.33) with a force limit of 1500 N and an actuator delay of 1 + 4|sin t| ms.
"""

import matplotlib.pyplot as plt
import numpy as np

import suspension as s
from suspension import delays, roads

car = s.QuarterCar()
bump = roads.Bump(height=0.06, length=5.0, speed_kmh=30.0)
K = np.array([[-26.1, 3888.6, -5262.0, -200.3]])  # (4.33)
passive = s.simulate(car, s.Passive(), bump, duration=2.5)
active = s.simulate(
    car,
    s.StateFeedback(K, u_max=1500.0),
    bump,
    duration=2.5,
    delay=delays.Sinusoidal(1e-3, 4e-3, 1.0, absolute=True),
)
print("peak body acceleration, passive:", passive.peak()["body_acceleration"], "m/s^2")
print("peak body acceleration, active: ", active.peak()["body_acceleration"], "m/s^2")

fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(passive.t, passive.z1[:, 0], label="passive")
ax.plot(active.t, active.z1[:, 0], label="K of (4.33), delayed")
ax.set_xlabel("time (s)")
ax.set_ylabel("body acceleration (m/s^2)")
ax.legend()
fig.tight_layout()
