"""Specification of brachio.params: Table 1, validation, TOML round trips."""

import math

import pytest

from brachio import LinkParams, Limits, ParamsError, RobotParams


def test_paper_is_table_1():
    """RobotParams.paper() holds the masses, lengths and friction of the paper's Table 1."""
    params = RobotParams.paper()
    assert [link.mass for link in params.links] == [1.5, 1.5, 2.0]
    assert [link.length for link in params.links] == [1.0, 1.0, 1.5]
    assert [link.damping for link in params.links] == [0.1, 0.1, 0.4]
    assert params.gravity == 9.81
    assert params.limits == Limits(q_max=math.pi, v_max=20.0, tau_max=30.0)


def test_defaults_are_uniform_rods():
    """A link without com or inertia is a uniform slender rod: c = l/2, I = m l²/12."""
    link = LinkParams("rod", mass=2.0, length=1.5)
    assert link.com == 0.75
    assert link.inertia == pytest.approx(2.0 * 1.5**2 / 12)
    assert link.inertia_about_joint == pytest.approx(2.0 * 1.5**2 / 3)


def test_toml_round_trip_is_exact(tmp_path):
    """to_toml then from_toml gives back equal parameters, floats bit for bit."""
    params = RobotParams(
        links=(
            LinkParams("a", 1.234567890123, 0.7, 0.01, com=0.3, inertia=0.0123),
            LinkParams("b", 0.1, 1.1, 0.0),
            LinkParams("c", 3.3, 2.2, 1e-3, com=2.2, inertia=0.0),
        ),
        gravity=1.62,
        limits=Limits(q_max=2.5, v_max=7.0, tau_max=12.5),
    )
    path = tmp_path / "robot.toml"
    params.to_toml(path)
    assert RobotParams.from_toml(path) == params


def test_toml_of_design_md_loads(tmp_path):
    """The TOML layout of docs/design.md, optional keys omitted, loads into Table 1."""
    text = "\n".join(
        ["gravity = 9.81"]
        + [
            f'[[links]]\nname = "{name}"\nmass = {m}\nlength = {l}\ndamping = {b}'
            for name, m, l, b in (
                ("support_arm", 1.5, 1.0, 0.1),
                ("swing_arm", 1.5, 1.0, 0.1),
                ("body", 2.0, 1.5, 0.4),
            )
        ]
        + ["[limits]\nq_max = 3.141592653589793\nv_max = 20.0\ntau_max = 30.0"]
    )
    path = tmp_path / "paper.toml"
    path.write_text(text)
    assert RobotParams.from_toml(path) == RobotParams.paper()


def test_committed_paper_toml_is_table_1():
    """urdf/paper.toml, shipped with the repository, is Table 1."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "urdf" / "paper.toml"
    assert RobotParams.from_toml(path) == RobotParams.paper()


def _links(**changes):
    links = [
        {"name": "support_arm", "mass": 1.5, "length": 1.0, "damping": 0.1},
        {"name": "swing_arm", "mass": 1.5, "length": 1.0, "damping": 0.1},
        {"name": "body", "mass": 2.0, "length": 1.5, "damping": 0.4},
    ]
    for key, value in changes.items():
        index, field = key.split("__")
        links[int(index[1:])][field] = value
    return links


@pytest.mark.parametrize(
    "data, field, value",
    [
        ({"links": _links(l1__mass=-1.5)}, "links[1].mass", "-1.5"),
        ({"links": _links(l0__mass=0.0)}, "links[0].mass", "0.0"),
        ({"links": _links(l2__length=0)}, "links[2].length", "0"),
        ({"links": _links(l1__damping=-0.1)}, "links[1].damping", "-0.1"),
        ({"links": _links(l2__inertia=-0.01)}, "links[2].inertia", "-0.01"),
        ({"links": _links(l0__com=1.5)}, "links[0].com", "1.5"),
        ({"links": _links(l0__com=-0.1)}, "links[0].com", "-0.1"),
        ({"links": _links(l1__mass=math.nan)}, "links[1].mass", "nan"),
        ({"links": _links(l1__length=math.inf)}, "links[1].length", "inf"),
        ({"links": _links(l1__mass="heavy")}, "links[1].mass", "heavy"),
        ({"links": _links(l1__colour="red")}, "links[1].colour", "red"),
        ({"links": _links()[:2]}, "links", "2 links"),
        ({"links": _links() + _links()[:1]}, "links", "4 links"),
        ({"links": _links(), "gravity": -9.81}, "gravity", "-9.81"),
        ({"links": _links(), "gravity": math.inf}, "gravity", "inf"),
        ({"links": _links(), "limits": {"tau_max": 0.0}}, "limits.tau_max", "0.0"),
        ({"links": _links(), "limits": {"v_max": -20}}, "limits.v_max", "-20"),
        ({"links": _links(), "limits": {"q_mx": 3.0}}, "limits.q_mx", "3.0"),
        ({"links": _links(), "friction": 0.1}, "friction", "0.1"),
        ({"gravity": 9.81}, "links", "None"),
    ],
)
def test_bad_input_names_field_and_value(data, field, value):
    """Each refused value raises a ValueError whose message names the field and the value."""
    with pytest.raises(ValueError) as caught:
        RobotParams.from_dict(data)
    assert isinstance(caught.value, ParamsError)
    assert caught.value.field == field
    message = str(caught.value)
    assert message.startswith(field)
    assert value in message


def test_missing_link_key_is_named():
    """A link table without its mass is refused with the missing key's path."""
    links = _links()
    del links[2]["mass"]
    with pytest.raises(ParamsError, match=r"links\[2\]\.mass.*missing"):
        RobotParams.from_dict({"links": links})


def test_invalid_toml_is_a_params_error(tmp_path):
    """A file that is not TOML raises ParamsError naming the file."""
    path = tmp_path / "broken.toml"
    path.write_text("[[links]\nname = ")
    with pytest.raises(ParamsError, match="broken.toml"):
        RobotParams.from_toml(path)


def test_direct_construction_is_validated():
    """LinkParams and RobotParams built in Python are checked like TOML input."""
    with pytest.raises(ParamsError, match=r"link\.mass = -1"):
        LinkParams("bad", mass=-1, length=1.0)
    with pytest.raises(ParamsError, match="links"):
        RobotParams(links=RobotParams.paper().links[:2])
    with pytest.raises(ParamsError, match="distinct"):
        link = LinkParams("same", 1.0, 1.0)
        RobotParams(links=(link, link, link))


def test_replace_link_keeps_rod_defaults_consistent():
    """Changing a uniform rod's length moves its centre of mass and inertia with it."""
    params = RobotParams.paper().replace_link(2, length=2.0)
    body = params.links[2]
    assert body.com == 1.0
    assert body.inertia == pytest.approx(2.0 * 2.0**2 / 12)
    assert params.links[:2] == RobotParams.paper().links[:2]
