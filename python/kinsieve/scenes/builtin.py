"""The thesis's figures (chapter 4) as built-in scenes, and the built-in scenes beyond it.

Sizes follow the seed script (200 rows, k = 0.5) with larger ensembles; ``--quick`` runs use
100 rows and fewer columns. Fig. 4.14 uses k = 1 as the thesis does.

:data:`BEYOND_THESIS` names the built-in scenes the thesis has no figure for (remixing and
mixtures of three sizes, from the work that followed it); their titles say so, they quote no
thesis, and ``report.md`` marks their sections.
"""

from __future__ import annotations

from .model import ContinuumTable, GatesTable, QuickTable, Scene

_THREE = (0.3, 0.5, 0.8)
#: How the titles of the scenes beyond the thesis begin.
BEYOND_PREFIX = "Beyond the thesis: "

BUILTIN: dict[str, Scene] = {
    scene.name: scene
    for scene in (
        Scene(
            name="fig4_05",
            title="Fig. 4.5: Bagnold shear, φ0 = 32%",
            kind="evolution",
            profiles=("bagnold",),
            phi0=(0.32,),
            columns=20000,
            show_frequency=True,
            thesis=(
                "A shock at the bottom only; no robust definition of complete segregation "
                "at the top, where f = 0."
            ),
        ),
        Scene(
            name="fig4_06",
            title="Fig. 4.6: simple shear (f = k), φ0 = 30, 50, 80%",
            kind="evolution",
            profiles=("simple",),
            phi0=_THREE,
            columns=20000,
            thesis=(
                "Linear characteristics; the shocks move towards a triple point at fixed "
                "speed (at t = t_c, i.e. τ = 1, in the thesis's scaling)."
            ),
        ),
        Scene(
            name="fig4_07",
            title="Fig. 4.7: linear shear (f = k(1 - ζ)), φ0 = 30, 50, 80%",
            kind="evolution",
            profiles=("linear",),
            phi0=_THREE,
            columns=20000,
            thesis="One shock, at the bottom; full segregation takes an infinite time.",
        ),
        Scene(
            name="fig4_08",
            title="Fig. 4.8: shear band (f = kζ(1 - ζ)), φ0 = 30, 50, 80%",
            kind="evolution",
            profiles=("shear_band",),
            phi0=_THREE,
            columns=20000,
            thesis=(
                "No shock at the top or bottom; a sharp shock develops late; segregation "
                "never fully occurs."
            ),
        ),
        Scene(
            name="fig4_09",
            title="Fig. 4.9: Bagnold shear (f = k√(1 - ζ)), φ0 = 30, 50, 80%",
            kind="evolution",
            profiles=("bagnold",),
            phi0=_THREE,
            columns=20000,
            thesis="A concentration shock builds at the bottom of the flow only.",
        ),
        Scene(
            name="fig4_10",
            title="Fig. 4.10: simple against Bagnold shear, φ0 = 50%",
            kind="evolution",
            profiles=("simple", "bagnold"),
            phi0=(0.5,),
            columns=20000,
            surfaces=True,
            thesis=(
                "Simple shear: shocks at top and bottom. Bagnold: a shock at the bottom only, "
                "continuous at the top."
            ),
        ),
        Scene(
            name="fig4_11",
            title="Fig. 4.11: Bagnold shear, φ0 = 50%, and the slice at ζ = 0.5",
            kind="evolution",
            profiles=("bagnold",),
            phi0=(0.5,),
            columns=20000,
            slices_at=(0.5,),
            thesis=(
                "At ζ = 0.5 the small fraction drops before returning to its initial value; "
                "the thesis reads this as large particles moving faster than small ones."
            ),
        ),
        Scene(
            name="fig4_12",
            title="Fig. 4.12: 90% gate race (Bagnold), and the symmetry test for all shears",
            kind="gates",
            profiles=("bagnold", "simple", "shear_band", "linear"),
            height=100,
            columns=40000,
            gates=GatesTable(),
            quick=QuickTable(height=100, columns=4000),
            # cells unset: each gate time on a converged grid
            continuum=ContinuumTable(closures=("automaton", "mean_field")),
            thesis=(
                "For any distance moved, the small particles take longer to reach the gate: "
                "'large particles segregate faster'."
            ),
        ),
        Scene(
            name="fig4_14",
            title="Fig. 4.14: continuum shocks, simple shear, k = 1, φ0 = 30, 50, 80%",
            kind="continuum",
            profiles=("simple",),
            phi0=_THREE,
            k=1.0,
            tau_max=1.5,
            continuum=ContinuumTable(cells=400, closures=("mean_field", "automaton")),
            thesis=(
                "Shocks split the domain into three regions and meet at a triple point; "
                "with the thesis's flux φ(1 - φ) the meeting is at τ = 1, height φ0."
            ),
        ),
        Scene(
            name="fig4_16",
            title="Fig. 4.16: automaton against continuum, shear band f = ζ(1 - ζ), φ0 = 50%",
            kind="comparison",
            profiles=("shear_band",),
            phi0=(0.5,),
            k=1.0,
            columns=20000,
            continuum=ContinuumTable(cells=400, closures=("automaton", "mean_field")),
            thesis=(
                "Agreement within 5% until a discontinuity forms near (ζ = 1/2, τ = 1), "
                "where the finite-difference solver failed."
            ),
        ),
        Scene(
            name="fig2_08",
            title="Fig. 2.8 redone: Gray & Thornton's steady chute solutions, S_r = 1, "
            "φ0 = 50, 30%",
            kind="chute",
            profiles=("plug", "basal_slip", "simple", "bagnold"),
            phi0=(0.5, 0.3),
            law="constant",
            sr=1.0,
            slip=0.5,
            length=1.5,
            k=0.5,
            columns=16384,
            continuum=ContinuumTable(cells=400, closures=("automaton", "mean_field")),
            quick=QuickTable(height=100, columns=2048, cells=100),
            thesis=(
                "Plug flow, linear with basal slip, simple shear and Bagnold: every profile "
                "segregates fully at x = 1 for S_r = 1."
            ),
        ),
        *(
            Scene(
                name=f"{figure}_chute",
                title=f"{label} as a chute: {title}, inlet on the left",
                kind="chute",
                profiles=(velocity,),
                phi0=phi0,
                law="shear",
                length=length,
                k=0.5,
                columns=16384,
                continuum=ContinuumTable(cells=400, closures=("automaton", "mean_field")),
                quick=QuickTable(height=100, columns=2048, cells=100),
                thesis=(
                    "Bulk flow is from left to right; at the inlet more of the mixture enters "
                    "the chute and flows downslope."
                ),
            )
            # lengths: the Lagrangian figures' τ end times ψ(1)/k (x = τ ψ(1)/k, u′ = g)
            for figure, label, title, velocity, phi0, length in (
                ("fig4_05", "Fig. 4.5C", "Bagnold shear, φ0 = 32%", "bagnold", (0.32,), 2.4),
                ("fig4_06", "Fig. 4.6", "simple shear, φ0 = 30, 50, 80%", "simple", _THREE, 1.5),
                ("fig4_07", "Fig. 4.7", "linear shear, φ0 = 30, 50, 80%", "linear", _THREE, 5 / 3),
                (
                    "fig4_08",
                    "Fig. 4.8",
                    "shear band, φ0 = 30, 50, 80%",
                    "shear_band",
                    _THREE,
                    5 / 12,
                ),
                ("fig4_09", "Fig. 4.9", "Bagnold shear, φ0 = 30, 50, 80%", "bagnold", _THREE, 2.4),
            )
        ),
        Scene(
            name="remixing",
            title=BEYOND_PREFIX + "steady remixing profiles, simple shear, φ0 = 40%",
            kind="remixing",
            profiles=("simple",),
            phi0=(0.4,),
            remixes=(0.05, 0.15, 0.4, 0.9),
            k=0.05,
            height=100,
            columns=4000,
            tau_max=3.0,
            quick=QuickTable(height=20, columns=1024),
        ),
        Scene(
            name="mixture",
            title=BEYOND_PREFIX + "three sizes under simple shear, x = (30, 30, 40%)",
            kind="mixture",
            profiles=("simple",),
            fractions=(0.3, 0.3, 0.4),
            k=0.5,
            height=400,
            columns=16384,
            tau_max=1.2,
            continuum=ContinuumTable(cells=400, closures=("automaton", "mean_field")),
            quick=QuickTable(height=100, columns=2048, cells=100),
        ),
    )
}

#: The built-in scenes the thesis has no figure for, in :data:`BUILTIN`'s order.
BEYOND_THESIS: tuple[str, ...] = tuple(
    name for name, scene in BUILTIN.items() if scene.title.startswith(BEYOND_PREFIX)
)


def builtin(name: str) -> Scene:
    """The built-in scene ``name`` (one of :data:`BUILTIN`)."""
    try:
        return BUILTIN[name]
    except KeyError:
        raise ValueError(
            f"scene must be one of {', '.join(map(repr, BUILTIN))}; got {name!r}"
        ) from None
