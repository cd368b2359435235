"""
The automaton against both closures
===================================

The same scene solved by the continuum with the thesis's mean-field flux and with the
automaton's exact current, beside the automaton: the profiles at τ = 0.75 and the mean L1
distance of each over the run. The continuum is drawn dashed so that the data stays visible.
"""

import matplotlib.pyplot as plt

import kinsieve as ks

run = ks.simulate(100, 8192, phi0=0.5, profile="bagnold", k=0.5, seed=1, steps=800, record_every=40)
fig, (left, right) = plt.subplots(1, 2, figsize=(8, 3.5), layout="constrained")
i = 8  # τ = 0.8, where the two closures differ most
left.plot(run.phi[i], run.zeta, color="black", lw=2, label="automaton")
for closure, colour in (("mean_field", "tab:orange"), ("automaton", "tab:blue")):
    comparison = ks.compare.compare(run, ks.compare.continuum_for(run, closure=closure))
    left.plot(
        comparison.continuum[i],
        comparison.zeta,
        "--",
        color=colour,
        lw=1,
        label=f"continuum, {closure}",
    )
    right.plot(comparison.tau, comparison.l1, color=colour, label=closure)
left.set(xlabel="φ", ylabel="ζ", title=f"τ = {run.tau[i]:.2f}")
left.legend(loc="upper right", fontsize="small")
right.set(xlabel="τ", ylabel="L1 distance to the automaton")
right.legend(fontsize="small")
plt.show()
