"""
Remixing: steady profiles
=========================

With remixing q the column does not segregate fully: its steady profile is the exact canonical
stationary state of the rule, close to Gray & Chugunov's logistic at the same Péclet number.
The lower panel shows each residual from the exact state.
"""

import matplotlib.pyplot as plt

import kinsieve as ks

height, columns, phi0, k = 40, 4096, 0.4, 0.5
fig, (top, bottom) = plt.subplots(
    2, 1, figsize=(5, 5), sharex=True, layout="constrained", height_ratios=(2, 1)
)
for q, colour in ((0.05, "tab:blue"), (0.2, "tab:orange")):
    run = ks.simulate(
        height,
        columns,
        phi0=phi0,
        profile="simple",
        k=k,
        remix=q,
        seed=1,
        steps=1000,
        record_every=1000,
    )
    exact = ks.exact.remix_stationary(height, columns, phi0=phi0, profile="simple", k=k, remix=q)
    pe = ks.exact.peclet(height, k=k, remix=q)
    gray = ks.exact.gray_chugunov(run.zeta, phi0, peclet=pe)
    top.plot(run.zeta, run.phi[-1], "o", ms=3, color=colour, label=f"automaton, q = {q}")
    top.plot(run.zeta, exact, "-", lw=1, color=colour, label=f"exact, Pe = {pe:.0f}")
    top.plot(run.zeta, gray, ":", lw=1.5, color=colour, label="Gray–Chugunov")
    bottom.plot(run.zeta, run.phi[-1] - exact, "o", ms=3, color=colour)
    bottom.plot(run.zeta, gray - exact, ":", color=colour)
top.set(ylabel="φ", title=f"simple shear, k = {k}, N = {height}, {columns} columns")
top.legend(fontsize="x-small", ncols=2, loc="upper right")
bottom.axhline(0, color="grey", lw=0.5)
bottom.set(xlabel="ζ", ylabel="minus exact")
plt.show()
