"""Parameter sets (Table 3.1, 4.3) and their validation."""

from __future__ import annotations

import dataclasses
import math

import pytest

import embcore
from embcore import ParameterError, Params


def test_presets_match_the_tables() -> None:
    nominal, optimised = Params.nominal(), Params.optimised()
    assert (nominal.k1, nominal.k2, nominal.TC, nominal.mu_s) == (-3.54e-1, 3.52e1, 7.67e-2, 3.55e-5)
    assert (optimised.k1, optimised.k2, optimised.TC, optimised.Ts0) == (-2.98e-1, 3.29e1, 1.28e-1, 4.31e-2)
    assert (optimised.Tv, optimised.mu_s, optimised.omega_s) == (1.09e-3, 5.40e-5, 1.17e1)
    for p in (nominal, optimised):
        assert p.J == 2.91e-4 and p.Kt == 4.65e-2 and p.N == 2.63e-5
        assert p.Kb == pytest.approx(2.0 / 3.0 * p.Kt, rel=1e-15)
        assert (p.kcp, p.kci, p.current_loop_period) == (0.3385, 199.0, 2e-4)
        assert (p.Fcl_max, p.Tm_max, p.vq_max, p.omega_max) == (30_000.0, 3.0, 42.0, 300.0)


def test_time_constants_match_the_thesis() -> None:
    p = Params.optimised()
    assert p.mechanical_time_constant == pytest.approx(1.01e-2, rel=5e-3)  # docs/modelling/readings.md#back-emf-constant: 1.009e-2 s
    assert p.electrical_time_constant == pytest.approx(1.13e-3, rel=5e-3)


def test_params_are_immutable_and_replace_revalidates() -> None:
    p = Params.optimised()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.J = 1.0  # type: ignore[misc]
    q = p.replace(J=3e-4, eps=50)
    assert q.J == 3e-4 and q.eps == 50.0 and isinstance(q.eps, float)
    assert p.J == 2.91e-4


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("J", -1e-4, "> 0"),
        ("J", 0.0, "> 0"),
        ("Lm", math.nan, "finite"),
        ("Rm", math.inf, "finite"),
        ("Tm_max", 0.0, "> 0"),
        ("vq_max", -42.0, "> 0"),
        ("Fcl_max", -1.0, "> 0"),
        ("Tv", -1e-3, ">= 0"),
        ("k2", -1.0, "rises from"),
        ("k1", -1.0, "keeps increasing up to Fcl_max"),
    ],
)
def test_invalid_fields_name_the_field_and_range(field: str, value: float, allowed: str) -> None:
    with pytest.raises(ValueError, match=rf"`{field}`.*{allowed}"):
        Params.optimised().replace(**{field: value})


def test_stiffness_must_increase_up_to_fcl_max() -> None:
    # Fine with a lower force limit, invalid once the peak of the cubic is below Fcl_max.
    Params.optimised().replace(k1=-1.0, Fcl_max=5000.0)
    with pytest.raises(ParameterError, match="k1"):
        Params.optimised().replace(k1=-1.0, Fcl_max=6000.0)


def test_unknown_and_non_numeric_fields_are_rejected() -> None:
    with pytest.raises(ParameterError, match="unknown parameter.*inertia"):
        Params.optimised().replace(inertia=1.0)
    with pytest.raises(ParameterError, match="`J`.*real number"):
        Params.optimised().replace(J="big")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="`eps`"):
        Params.optimised().replace(eps=True)


def test_exception_family() -> None:
    assert issubclass(ParameterError, embcore.EmbcoreError)
    assert issubclass(ParameterError, ValueError)
    assert issubclass(embcore.OutOfRangeError, embcore.InputError)
    assert issubclass(embcore.IntegrationError, embcore.EmbcoreError)
