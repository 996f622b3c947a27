"""
Monte Carlo over random roads
=============================

Forty ISO 8608 class C roads at 25 km/h under the gain (4.33): one batch, run i seeded
``batch_seed(seed, i)`` (the same numbers for any thread count), summarised as a table.
"""

import matplotlib.pyplot as plt
import numpy as np

import suspension as s
from suspension import roads

K = np.array([[-26.1, 3888.6, -5262.0, -200.3]])  # (4.33)
road = roads.RandomRoad.iso("C", 25.0, seed=1)
batch = s.simulate_batch(s.QuarterCar(), s.StateFeedback(K, u_max=1500.0), road, 20.0, n_runs=40)
table = batch.to_frame()
print(batch.summary())

fig, ax = plt.subplots(figsize=(6, 3))
ax.hist(table["rms_body_acceleration"], bins=12)
ax.set_xlabel("RMS body acceleration over 20 s (m/s^2)")
ax.set_ylabel("roads")
fig.tight_layout()
