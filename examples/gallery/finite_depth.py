"""
Finite depth
============

An automaton of N rows passes its gates earlier than the N → ∞ continuum; the finite-depth
continuum predicts the lead from the rule alone (the exact law of a step at constant f).
"""

import matplotlib.pyplot as plt
import numpy as np

import kinsieve as ks

gates = np.linspace(0.1, 0.9, 9)
fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
infinite = ks.gate_times(
    gates,
    species="large",
    profile="simple",
    k=0.5,
    method="continuum",
    closure="automaton",
    cells=200,
)
for height, colour in ((50, "tab:blue"), (100, "tab:green")):
    automaton = ks.gate_times(
        gates,
        species="large",
        profile="simple",
        k=0.5,
        height=height,
        columns=4096,
        seed=height,
        replicas=4,
    )
    deep = ks.gate_times(
        gates,
        species="large",
        profile="simple",
        k=0.5,
        height=height,
        method="continuum",
        closure="automaton",
        cells=200,
        finite_height=True,
    )
    lead = 100 * (1 - automaton.tau / infinite.tau)
    error = 100 * automaton.tau_sem / infinite.tau
    ax.errorbar(gates, lead, yerr=error, fmt="o", color=colour, label=f"automaton, N = {height}")
    ax.plot(
        gates,
        100 * (1 - deep.tau / infinite.tau),
        "--",
        color=colour,
        label=f"finite-depth continuum, N = {height}",
    )
ax.set(xlabel="gate height d", ylabel="lead over N → ∞ (%)")
ax.legend(fontsize="small")
plt.show()
