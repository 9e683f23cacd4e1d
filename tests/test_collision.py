"""Specification of brachio.collision: link capsules, their clearance to spheres, its gradient."""

import numpy as np
import pytest

from brachio import LinkParams, ParamsError, Robot, RobotParams
from brachio.collision import Clearance, capsules, plant_clearance, trajectory_clearance
from brachio.controllers import ZeroTorque
from brachio.line import Gripper, Line, Sphere
from brachio.plant_steps import plant_steps
from brachio.travel import travel


@pytest.fixture(scope="module")
def robot():
    params = RobotParams(
        links=(
            LinkParams("support_arm", 1.5, 0.9, 0.1, radius=0.04),
            LinkParams("swing_arm", 1.4, 1.1, 0.1, radius=0.025),
            LinkParams("body", 2.0, 1.4, 0.4),
        )
    )
    return Robot(params)


def _segments(params, q):
    """The links' segments from the geometry of docs/design.md, written out: (3, 2, 2)."""
    l1, l2, l3 = (link.length for link in params.links)
    shoulder = l1 * np.array([np.cos(q[0]), np.sin(q[0])])
    hand = shoulder + l2 * np.array([np.cos(q[0] + q[1]), np.sin(q[0] + q[1])])
    tip = shoulder + l3 * np.array([np.cos(q[0] + q[2]), np.sin(q[0] + q[2])])
    return np.array([[np.zeros(2), shoulder], [shoulder, hand], [shoulder, tip]])


def test_capsules_follow_the_links_with_their_radii(robot):
    """One capsule per link, from its joint to its tip, with the link's radius (3 cm by default)."""
    found = capsules(robot)
    assert [c.name for c in found] == ["support_arm_0", "swing_arm_0", "body_0"]
    assert [c.radius for c in found] == [0.04, 0.025, 0.03]
    for capsule, link in zip(found, robot.params.links):
        np.testing.assert_allclose(capsule.a, 0.0, atol=1e-12)
        np.testing.assert_allclose(capsule.b, [link.length, 0.0, 0.0], atol=1e-12)


def test_distances_match_a_brute_force_sampling_of_each_capsule(robot):
    """The clearance equals the sampled minimum distance along each segment, less both radii."""
    rng = np.random.default_rng(0)
    spheres = [Sphere(0.8, 0.0, 0.455), Sphere(-1.2, -0.3, 0.255), Sphere(0.1, -2.0, 0.3)]
    clearance = Clearance(robot, spheres)
    s = np.linspace(0.0, 1.0, 20001)[:, None]
    radii = [c.radius for c in clearance.capsules]
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 3)
        expected = []
        for (a, b), r in zip(_segments(robot.params, q), radii):
            points = a + s * (b - a)
            for sphere in spheres:
                expected.append(np.min(np.linalg.norm(points - sphere.center, axis=1)) - r - sphere.radius)
        np.testing.assert_allclose(clearance.distances(q), expected, atol=1e-7)


def test_gradient_meets_central_differences(robot):
    """∂d/∂θ from the joint Jacobians meets central differences of d, clipped ends and interior alike."""
    rng = np.random.default_rng(1)
    clearance = Clearance(robot, [Sphere(0.7, 0.0, 0.455), Sphere(-0.5, -1.5, 0.2)])
    h = 1e-6
    for _ in range(30):
        q = rng.uniform(-np.pi, np.pi, 3)
        d, grad = clearance.distances_and_jacobian(q)
        np.testing.assert_allclose(d, clearance.distances(q), atol=1e-14)
        numeric = np.column_stack(
            [(clearance.distances(q + h * e) - clearance.distances(q - h * e)) / (2 * h) for e in np.eye(3)]
        )
        np.testing.assert_allclose(grad, numeric, atol=1e-6)


def test_rows_are_capsule_major(robot):
    """Row k·S + s is capsule k against sphere s."""
    spheres = [Sphere(0.5), Sphere(-0.5)]
    q = np.array([-np.pi / 2, 0.3, 0.1])
    both = Clearance(robot, spheres).distances(q)
    for s, sphere in enumerate(spheres):
        alone = Clearance(robot, [sphere]).distances(q)
        np.testing.assert_array_equal(both[s::2], alone)


@pytest.mark.parametrize(
    "field, kwargs",
    [("sphere.radius", {"x": 0.0, "radius": 0.0}), ("sphere.x", {"x": float("nan")}), ("sphere.y", {"x": 0.0, "y": "a"})],
)
def test_a_bad_sphere_is_refused_naming_the_field(field, kwargs):
    """A non-positive radius or a non-finite coordinate is a ParamsError naming it."""
    with pytest.raises(ParamsError, match=field.replace(".", r"\.")):
        Sphere(**kwargs)


def test_link_radius_is_checked_and_read_from_toml(tmp_path):
    """links[i].radius must be > 0, and a TOML file may set it."""
    with pytest.raises(ParamsError, match=r"link\.radius"):
        LinkParams("arm", 1.0, 1.0, radius=-0.01)
    text = RobotParams.paper().to_toml_string().replace("radius = 0.03", "radius = 0.05", 1)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    assert RobotParams.from_toml(path).links[0].radius == 0.05


def test_distances_from_a_moved_root_are_those_of_the_spheres_moved_back(robot):
    """With the root at g, the clearance to a sphere at c is that of the root at 0 to c − g."""
    q = np.array([-2.0, 0.4, 0.6])
    g = np.array([1.3, 0.0])
    moved = Clearance(robot, [Sphere(2.0, 0.0, 0.3)]).distances(q, origin=g)
    np.testing.assert_allclose(moved, Clearance(robot, [Sphere(0.7, 0.0, 0.3)]).distances(q), atol=1e-14)


def test_the_clearance_of_every_plant_step_sees_a_link_nearer_a_sphere_between_samples():
    """At every RK4 substep: a sphere grazed by the swinging hand between two samples shows a minimum
    below the samples' one, equal to the clearance of that substep's pose; at the samples it is theirs."""
    params, line = RobotParams.paper(), Line.regular(1.0, 4)
    run = travel(params, line, ZeroTorque(), 1.5, gripper=Gripper(capture_radius=1.1, capture_speed=10.0))
    robot, substeps = Robot(params), run.meta["substeps"]
    h = run.meta["dt"] / substeps
    # Substep 4·50 + 2, half-way between samples 50 and 51: the free swing's hand moves at 8 m/s there.
    x = np.concatenate([run.q[50], run.v[50]])
    for _ in range(2):
        x = robot.rk4_step(x, run.u[50], h)
    hand = run.grip[50] + robot.end_effector(x[:3])
    sphere = Sphere(float(hand[0]), float(hand[1]), 0.01)  # off the line: a Line would centre it on the line
    steps = plant_steps(run, params, line)
    clearance = trajectory_clearance(steps, (robot, robot), [sphere])
    sampled = trajectory_clearance(run, (robot, robot), [sphere])
    expected = Clearance(robot, [sphere]).distances(x[:3], origin=run.grip[50]).min()
    np.testing.assert_allclose(clearance[50 * substeps + 2], expected, atol=1e-12)
    np.testing.assert_array_equal(clearance[::substeps], sampled)
    assert clearance.min() < sampled.min() - 0.01


def test_plant_clearance_is_that_of_every_plant_step_to_the_line_s_spheres():
    """plant_clearance replays the run and measures every substep against the line's spheres."""
    params = RobotParams.paper()
    line = Line((0.0, 1.0, 2.0, 3.0), obstacles=(Sphere(1.5, radius=0.3),))
    run = travel(params, line, ZeroTorque(), 1.5, gripper=Gripper(capture_radius=1.1, capture_speed=10.0))
    times, clearance = plant_clearance(run, params, line)
    steps = plant_steps(run, params, line)
    robot = Robot(params)
    np.testing.assert_array_equal(times, steps.t)
    np.testing.assert_array_equal(clearance, trajectory_clearance(steps, (robot, robot), line.obstacles))
    assert np.all(np.isfinite(clearance))
