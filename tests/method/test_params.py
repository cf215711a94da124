"""The controller's parameters: every declared bound, unit and choice is enforced, driven from the
declarations themselves, so that a new field is tested without a new test."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fpmpc.cli import main
from fpmpc.errors import ParameterError, ScenarioError
from fpmpc.method.params import (
    UNITS,
    WEIGHT_AXES,
    WEIGHT_TERMS,
    Bounds,
    ControllerParams,
    Group,
    Spec,
    param,
    parameter_table,
    validate_declarations,
)
from fpmpc.method.qp import HorizonWeights
from fpmpc.scenarios.scenario import scenario_from_dict

DOCS = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
FIELDS = dataclasses.fields(ControllerParams)
NUMERIC = [f for f in FIELDS if f.metadata["fpmpc.spec"].bounds is not None]
CHOICE = [f for f in FIELDS if f.metadata["fpmpc.spec"].choices is not None]
#: the one relation between fields that no single declaration holds
CROSS = "controller.control_period: must not exceed horizon / steps"


def _spec(f: dataclasses.Field[Any]) -> Spec:
    return f.metadata["fpmpc.spec"]


def _bounds(f: dataclasses.Field[Any]) -> Bounds:
    b = _spec(f).bounds
    assert b is not None
    return b


def _error(name: str, value: Any) -> str | None:
    """The message of ``ControllerParams(name=value)``, None if it is accepted."""
    try:
        ControllerParams(**{name: value})
    except ParameterError as exc:
        return str(exc)
    return None


def _outside(f: dataclasses.Field[Any]) -> list[tuple[Any, str]]:
    """Values just beyond each finite end of ``f``'s bounds, with the start of their message."""
    b, spec = _bounds(f), _spec(f)
    out = []
    for end, text, closed, down in ((b.low, b.low_text, b.low_closed, True),
                                    (b.high, b.high_text, b.high_closed, False)):
        if math.isinf(end):
            continue
        if f.type == "int":
            value: Any = (math.ceil(end) - 1 if down else math.floor(end) + 1) if closed else int(end)
            out.append((value, f"controller.{f.name}: must be an integer "))
        else:
            value = math.nextafter(end, -math.inf if down else math.inf) if closed else float(end)
            relation = (">=" if closed else ">") if down else ("<=" if closed else "<")
            out.append((value, f"controller.{f.name}: must be {relation} {text}{spec.unit_text}"))
    return out


def _inside(f: dataclasses.Field[Any]) -> list[Any]:
    """The ends of ``f``'s bounds where they are allowed, else the nearest allowed values."""
    b = _bounds(f)
    values: list[Any] = []
    for end, closed, up in ((b.low, b.low_closed, True), (b.high, b.high_closed, False)):
        if math.isinf(end) and not closed:
            continue
        if f.type == "int":
            values.append(int(end) if closed else int(end) + (1 if up else -1))
        else:
            values.append(end if closed else math.nextafter(end, math.inf if up else -math.inf))
    return values


def test_every_field_is_declared_with_a_known_group_and_unit() -> None:
    assert len(FIELDS) == 42
    for f in FIELDS:
        spec = _spec(f)
        assert isinstance(spec.group, Group) and spec.unit in UNITS and spec.doc, f.name
    assert {s.group for s in map(_spec, FIELDS)} == set(Group)  # no group is empty


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
def test_just_outside_each_bound_is_refused_naming_the_field(f: dataclasses.Field[Any]) -> None:
    outside = _outside(f)
    assert outside  # every numeric field has a finite lower end
    for value, expected in outside:
        message = _error(f.name, value)
        assert message is not None and message.startswith(expected), (value, message)
        assert message.endswith(f"got {value!r}"), message


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
def test_each_allowed_end_is_accepted(f: dataclasses.Field[Any]) -> None:
    for value in _inside(f):
        message = _error(f.name, value)
        assert message is None or message.startswith(CROSS), (value, message)


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
def test_inf_is_accepted_exactly_where_declared(f: dataclasses.Field[Any]) -> None:
    b, spec = _bounds(f), _spec(f)
    assert b.admits_inf == (spec.inf is not None)
    message = _error(f.name, math.inf)
    if b.admits_inf:
        assert message is None
    else:
        assert message is not None and message.startswith(f"controller.{f.name}: must be "), message
    negative = _error(f.name, -math.inf)
    assert negative is not None and negative.startswith(f"controller.{f.name}: must be "), negative


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
@pytest.mark.parametrize("value", [math.nan, True, False, "1", "inf", None, [1.0], 10**400, -(10**400)],
                         ids=repr)
def test_non_numbers_are_refused_naming_the_field(f: dataclasses.Field[Any], value: Any) -> None:
    message = _error(f.name, value)
    assert message is not None and message.startswith(f"controller.{f.name}: "), message
    if isinstance(value, int) and not isinstance(value, bool):
        assert "number out of range" in message


@pytest.mark.parametrize("f", [f for f in NUMERIC if f.type == "int"], ids=lambda f: f.name)
def test_integer_fields_refuse_floats_even_integral_ones(f: dataclasses.Field[Any]) -> None:
    for value in (float(f.default), f.default + 0.5):
        message = _error(f.name, value)
        assert message is not None and message.startswith(f"controller.{f.name}: must be an integer"), message


@pytest.mark.parametrize("f", CHOICE, ids=lambda f: f.name)
def test_choices_accept_each_name_and_nothing_else(f: dataclasses.Field[Any]) -> None:
    choices = _spec(f).choices
    assert choices is not None and f.default in choices
    for name in choices:
        assert _error(f.name, name) is None
    expected = f"controller.{f.name}: must be one of {', '.join(choices)}, got "
    for value in (choices[0].upper(), f" {choices[0]}", "", True, 0, None, 1.0):
        message = _error(f.name, value)
        assert message is not None and message.startswith(expected), message


@settings(max_examples=25, deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("f", [f for f in NUMERIC if f.type == "float"], ids=lambda f: f.name)
def test_random_numbers_are_refused_exactly_outside_the_bounds(f: dataclasses.Field[Any], data: Any) -> None:
    b = _bounds(f)
    value = data.draw(st.floats(allow_nan=False, allow_infinity=True))
    message = _error(f.name, value)
    if b.contains(value):
        assert message is None or message.startswith(CROSS), message
    else:
        assert message is not None and message.startswith(f"controller.{f.name}: must be "), message


@settings(max_examples=25, deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("f", [f for f in NUMERIC if f.type == "int"], ids=lambda f: f.name)
def test_random_integers_are_refused_exactly_outside_the_bounds(f: dataclasses.Field[Any], data: Any) -> None:
    b = _bounds(f)
    value = data.draw(st.integers(min_value=-(2**63), max_value=2**63))
    message = _error(f.name, value)
    if b.contains(value):
        assert message is None or message.startswith(CROSS), message
    else:
        assert message is not None and message.startswith(f"controller.{f.name}: must be an integer"), message


@pytest.mark.parametrize("f", NUMERIC, ids=lambda f: f.name)
def test_a_scenario_file_gets_the_same_checks(f: dataclasses.Field[Any]) -> None:
    for value, expected in _outside(f) or [(math.nan, f"controller.{f.name}: must be ")]:
        with pytest.raises(ScenarioError, match=f"^{re.escape(expected)}"):
            scenario_from_dict({"name": "p", "start": {"position": [0.0, 0.0]},
                                "goal": {"position": [1.0, 0.0]}, "controller": {f.name: value}})


def test_the_horizon_relation_names_control_period_and_the_step_time() -> None:
    with pytest.raises(ParameterError, match=r"^controller\.control_period: must not exceed horizon / "
                                             r"steps \(0\.035 s\), got 0\.05$"):
        ControllerParams(steps=100)
    assert ControllerParams(steps=100, control_period=0.035).step_time == pytest.approx(0.035)


def test_names_are_flat_and_unchanged() -> None:
    assert ControllerParams.field_names() == [
        "control_period", "horizon", "steps", "S_r", "Q_r", "R_r", "P_r", "S_t", "Q_t", "R_t", "P_t",
        "omega_r_max", "omega_t_max", "alpha_r_max", "alpha_t_max", "attitude_ref_rate",
        "attitude_motion_samples", "rot_goal_grade", "rot_dip_halfwidth", "trans_goal_opposite",
        "rot_influence", "trans_influence", "prohibit_distance", "margin", "escape_angle",
        "far_prohibitions", "passage_gain", "passage_arc_max", "passage_lookahead", "static_speed",
        "channel_enough", "wall_view_distance", "uncertainty_sigmas", "fallback", "brake_decel",
        "resume_accel", "separation", "stop_margin", "relax_penalty", "safe_attitude_samples",
        "qp_tolerance", "qp_iter_limit"]
    p = ControllerParams(margin=0.1)
    assert p.margin == 0.1 and p.replace(margin=0.2).margin == 0.2
    assert dataclasses.replace(p, fallback="brake").fallback == "brake"
    with pytest.raises(ParameterError, match=r"^controller\.margn: unknown parameter$"):
        p.replace(margn=0.2)
    with pytest.raises(ParameterError, match=r"^controller\.margin: must be >= 0 m, got -0\.1$"):
        dataclasses.replace(p, margin=-0.1)


def test_the_weights_are_the_horizon_qps_weights() -> None:
    assert list(WEIGHT_TERMS) == [f.name for f in dataclasses.fields(HorizonWeights)]
    p = ControllerParams(S_r=2.0, P_t=3.0)
    assert p.rotation_weights == HorizonWeights(S=2.0, Q=p.Q_r, R=p.R_r, P=p.P_r)
    assert p.translation_weights == HorizonWeights(S=p.S_t, Q=p.Q_t, R=p.R_t, P=3.0)
    weights = {f.name for f in FIELDS if _spec(f).group is Group.WEIGHTS}
    assert weights == {f"{t}_{a}" for t in WEIGHT_TERMS for a in WEIGHT_AXES}
    for name in weights:
        assert _spec(next(f for f in FIELDS if f.name == name)).unit == WEIGHT_TERMS[name[0]][0]


@pytest.mark.parametrize(("declare", "problem"), [
    (lambda: param(1.0, Group.TIMING, "meter", "x", bounds="(0, 1]"), "unknown unit"),
    (lambda: param(1.0, Group.TIMING, "s", "x", bounds="(0, 1"), "unreadable bounds"),
    (lambda: param(1.0, Group.TIMING, "s", "x", bounds="[1, 0]"), "not an interval"),
    (lambda: param(1.0, Group.TIMING, "s", "x", bounds="(0, inf]"), "say what inf means"),
    (lambda: param(1.0, Group.TIMING, "s", "x", bounds="(0, inf)", inf="off"), "say what inf means"),
    (lambda: param(1.0, Group.TIMING, "s", " ", bounds="(0, 1]"), "meaning"),
    (lambda: param(1.0, Group.TIMING, "s", "x"), "either bounds"),
    (lambda: param("a", Group.TIMING, "-", "x", choices=("a",), high_reason="y"), "reasons"),
    (lambda: param(1.0, "timing", "s", "x", bounds="(0, 1]"), "Group"),
])
def test_a_malformed_declaration_is_an_error(declare: Any, problem: str) -> None:
    with pytest.raises((TypeError, ValueError), match=problem):
        declare()


@pytest.mark.parametrize(("fields", "problem"), [
    ({"a": (float, dataclasses.field(default=1.0))}, "declare it with param"),
    ({"a": (float, param(2.0, Group.TIMING, "s", "x", bounds="(0, 1]"))}, "default is not allowed"),
    ({"a": (int, param(1.0, Group.TIMING, "s", "x", bounds="(0, 1]"))}, "is not a int"),
    ({"a": (str, param(1.0, Group.TIMING, "s", "x", bounds="(0, 1]"))}, "needs choices"),
    ({"a": (int, param(1, Group.TIMING, "s", "x", bounds="[0, inf]", inf="off"))}, "integer bounds"),
])
def test_a_field_that_does_not_fit_its_declaration_is_an_error(fields: dict[str, Any], problem: str) -> None:
    cls = dataclasses.make_dataclass("Bad", [(n, t.__name__, f) for n, (t, f) in fields.items()])
    with pytest.raises(TypeError, match=problem):
        validate_declarations(cls)


def test_the_committed_parameter_table_is_generated_from_the_declarations(capsys: Any) -> None:
    assert DOCS.read_text(encoding="utf-8") == parameter_table(), "run: fpmpc params > docs/parameters.md"
    assert main(["params"]) == 0
    assert capsys.readouterr().out == parameter_table()
    rows = [line for line in parameter_table().splitlines() if line.startswith("| ") and "`" in line]
    assert len(rows) == len(FIELDS)
    for f, row in zip(sorted(FIELDS, key=lambda f: list(Group).index(_spec(f).group)), rows, strict=True):
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        assert cells[:2] == [_spec(f).group.value, f"`{f.name}`"] and cells[3] == _spec(f).unit
