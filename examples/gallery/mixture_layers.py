"""
Three sizes layering
====================

A ternary mixture under simple shear: each species' fraction per row at one time, against the
closed-form solution with the automaton's exact current (dashed).
"""

import matplotlib.pyplot as plt

import kinsieve as ks

x = (0.3, 0.3, 0.4)
run = ks.simulate(
    100, 8192, fractions=x, profile="simple", k=0.5, seed=1, steps=300, record_every=150
)
tau = run.tau[1]
exact = ks.exact.ternary(run.zeta, tau, x, closure="automaton", k=0.5)
fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
for species, (name, colour) in enumerate(
    (("smallest", "tab:blue"), ("middle", "tab:green"), ("largest", "tab:red"))
):
    ax.plot(run.fractions[1, species], run.zeta, color=colour, lw=2, label=f"{name}, automaton")
    ax.plot(exact[species], run.zeta, "--", color="black", lw=0.8)
ax.plot([], [], "--", color="black", lw=0.8, label="closed form")
ax.set(xlabel="fraction", ylabel="ζ", title=f"x = {x}, τ = {tau:.2f}")
ax.legend(fontsize="small", loc="center right")
plt.show()
