"""Option sets through the core's serde schema (cspr._cspr.option_schema)."""

import pytest

import cspr


def test_schema_lists_every_group_field_type_and_default():
    schema = cspr._cspr.option_schema()
    assert {"controller", "simulation"} <= set(schema)
    ctrl = schema["controller"]
    assert ctrl["feedforward"]["choices"] == ["paper", "full"]
    assert ctrl["damping"]["choices"] == ["measured", "error"]
    assert ctrl["mass"]["choices"] == ["known", "nominal"]
    assert ctrl["kp"]["nullable"] and ctrl["kp"]["type"] == "float"
    assert "N m/rad" in ctrl["kp"]["doc"]
    # The defaults are the core's: the scenario's controller options.
    defaults = {name: f["default"] for name, f in ctrl.items()}
    assert defaults == cspr.Scenario.paper().controller
    sim = schema["simulation"]
    assert sim["substeps"]["type"] == "int"
    assert sim["on_slack"]["choices"] == ["flag", "stop"]
    assert sim["dt"]["default"] == 1e-3
    for group in schema.values():
        for name, field in group.items():
            assert field["type"] in {"float", "int", "bool", "str"}, name
            assert field["doc"], name


@pytest.mark.parametrize("bad", [1, True, b"paper", 2.5])
def test_a_choice_is_a_string(bad):
    with pytest.raises(TypeError):
        cspr.CascadePD(50.0, 0.2, feedforward=bad)


def test_a_bad_choice_names_group_field_and_value():
    with pytest.raises(cspr.InvalidInputError, match=r"controller\.mass.*'guess'.*'known', 'nominal'") as e:
        cspr.CascadePD(50.0, 0.2, mass="guess")
    assert e.value.field == "controller.mass"
