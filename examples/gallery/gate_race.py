"""
The 90% gate race
=================

Large particles rising from the bottom against small particles sinking from the top under
simple shear: mirror images, an exact symmetry of the rule. Gate heights are measured from the
bottom for both; the ± 1 standard-error bars over four replicas are smaller than the markers.
"""

import matplotlib.pyplot as plt

import kinsieve as ks

gates = [0.2, 0.35, 0.5, 0.65, 0.8]
large = ks.gate_times(
    gates, species="large", profile="simple", height=50, columns=4096, seed=1, replicas=4
)
small = ks.gate_times(
    gates, species="small", profile="simple", height=50, columns=4096, seed=2, replicas=4
)
fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
large.plot(ax, label="large rising")
small.plot(ax, label="small sinking")
ax.legend()
plt.show()
