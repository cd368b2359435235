"""
A first run
===========

φ of small particles over time and height for Bagnold shear, from a balanced start: the small
sink to a pure layer at the base, the large rise to the surface, and the two shocks meet.
"""

import matplotlib.pyplot as plt

import kinsieve as ks

run = ks.simulate(100, 2048, phi0=0.32, profile="bagnold", k=0.5, seed=1, record_every=10)
fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
run.plot(ax)
ax.set_title(f"Bagnold shear, φ0 = 0.32, {run.spec.height} rows × {run.spec.columns} columns")
plt.show()
