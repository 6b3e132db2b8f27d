"""The thesis' printed equations and numbers that must be read differently
(docs/modelling/errata.md#printed-equations-and-numbers-read-differently), for the
report's errata. Numbers that simulation does not reproduce are recorded by each reproduction
(:meth:`~embcore.reproduce.Reproduction.erratum`); this list holds what no run measures: typos
and equation readings, each with where embcore applies the reading."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["READINGS", "Reading"]


@dataclass(frozen=True)
class Reading:
    """One printed item, how it is read, and why."""

    where: str
    printed: str
    read_as: str
    reason: str


READINGS: tuple[Reading, ...] = (
    Reading("Sec. 3.3, back-EMF", "Kb not stated separately", "Kb = (2/3)·Kt",
            "gives t_mech = 1.009e-2 s as printed; Kb = Kt would give 6.7e-3 s"),
    Reading("Sec. 3.4", "750 kN", "≈ 750 N", "typo: the brake's range is 0–30 kN"),
    Reading("Sec. 5.1, Fig. 5.1", "822 kN", "822 N", "typo: Fcl(5.12 rad) = 822.5 N with Table 4.3"),
    Reading("Sec. 5.1, Assumption 5.2", "a_r = 4300 rad/s", "a_r = 4300 rad/s²", "a unit typo: a_r is an acceleration"),
    Reading("Sec. 5.2, worst-case authority", "at ωm = −300 rad/s²", "at ω = +300 rad/s",
            "N·Fcl + Tf_bar = 1.25 N·m at 30 kN there, a_p ≈ 6000 rad/s²"),
    Reading("Fig. 5.14, 5.27 legends", "γ = 0.2 / 0.3", "γ = 0.02 / 0.03", "the gains of the text (Sec. 5.2.4)"),
    Reading("(5.37) gain mapping", "γ = 0.03 → ω_sat = 50 rad/s; γ = 0.001 → negative",
            "the literal mapping (≈ 88 rad/s at γ = 0.03)",
            "no reading gives both printed numbers (a γ typo); the experimental gains ks = 2, s_sat = 4, ω_sat = 50 are the default"),
    Reading("Table 4.3", "mu_s = 5.40e-5", "kept as printed (the simulation truth)",
            "every other entry is the PEM mean × nominal; mu_s is 1.52× nominal while PEM gave 0.87× and OEM 1.05×"),
    Reading("Sec. 4.4, sums of variances", "0.0048 / 0.0039 / 0.0073", "not used",
            "they are not the sums of Tables 4.1/4.2 (0.127 / 0.115 / 0.092)"),
    Reading("(5.42)", "force error without a unit", "errors in units of 100 N",
            "in N the move weight W_R does nothing; in kN W_R = 30 freezes small steps; 100 N reproduces Fig. 5.25–5.26"),
    Reading("(6.1)", "kd = b/ω_sat + b·ks·ξ(0)/s_sat", "kd = b/ω_sat − b·ks·ξ(0)/s_sat", "derived from (5.37)"),
    Reading("(6.37)", "Kx = R⁻¹BᵀP", "Kx = −R⁻¹BᵀP", "u_bar = Kx·x_hat must be stabilising"),
    Reading("(6.33)", "observer driven by Bu·Fcl_r", "driven by Bu·u_bar in x_bar coordinates", "as the A_c after (6.34) has it"),
    Reading("(6.38)", "LᵀL as the observer gain; A_aug,1 = A_aug,2", "LᵀL weighs the estimation error; the vertices at the lowest and highest speed",
            "the printed form is non-convex and its two vertices identical"),
    Reading("(7.3)", "x_bar1 = e_b − Dew·w/(2·mu_hat·rd·k_bar)", "x_bar1 = (e_b − Dew·w)/(2·mu_hat·rd·k_bar) (and x_bar2 alike)",
            "brackets missing; (7.4)–(7.6) hold only so"),
    Reading("Procedure 7.1, step 3", "feasible → lower the upper bound", "feasible → raise the lower bound; P normalised (P ⪰ I)",
            "assignments reversed; with a non-strict LMI P must be normalised"),
)
