"""Warps: affine maps, Barr's twist / taper / bend, Sederberg-Parry free-form deformation.

Oracles: the identity at zero amounts (bit for bit), rigid motions keeping lengths and angles,
volumes scaling by the determinant, Barr's closed forms on analytic points, the arc length of
a bent spine, a brute-force Bernstein sum for FFD, and finite differences for the Jacobians
that move the normals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import shapes, warps
from meshforge.errors import ParameterError


def _closed_bar():
    """A closed quad box [−0.5, 0.5]² × [0, 4] with 8 slices along z (a bar to twist and bend)."""
    from meshforge import subdivision

    box = warps.scale(shapes.cube(), factor=[0.5, 0.5, 2.0], center=[0, 0, 0])
    return warps.translate(subdivision.midpoint(box, levels=3), offset=[0, 0, 2.0])


BAR = _closed_bar()
SLICE = 0.5
"""Length of the bar's slices along z."""


# ---------------------------------------------------------------------- identity at zero
@pytest.mark.parametrize("warp, zero", [
    (warps.twist, {"angle": 0.0}), (warps.taper, {"factor": 0.0}), (warps.bend, {"angle": 0.0}),
    (warps.rotate, {"angle": 0.0}), (warps.translate, {"offset": [0, 0, 0]}), (warps.scale, {"factor": 1.0}),
])
@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_every_warp_by_zero_is_the_identity_bit_for_bit(warp, zero, axis):
    mesh = shapes.torus()
    kwargs = dict(zero)
    if warp in (warps.twist, warps.taper, warps.bend, warps.rotate):
        kwargs["axis"] = axis
    out = warp(mesh, **kwargs)
    assert np.array_equal(out.vertices, mesh.vertices)
    assert np.array_equal(out.face_indices, mesh.face_indices)


def test_ffd_with_an_undisplaced_lattice_is_the_identity():
    mesh = mf.data.load("spot")
    for degree in ((1, 1, 1), (2, 3, 4), (5, 5, 5)):
        lattice = warps.FFDLattice.around(mesh, degree=degree)
        out = warps.ffd(mesh, lattice)
        assert np.abs(out.vertices - mesh.vertices).max() <= 1e-12 * mesh.bbox_diagonal


# ---------------------------------------------------------------------- affine oracles
def _angles(mesh):
    p = mesh.vertices[mesh.faces]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return np.arccos(np.clip((a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1), -1, 1))


@given(angle=st.floats(-720, 720), axis=st.lists(st.floats(-1, 1), min_size=3, max_size=3)
       .filter(lambda v: np.linalg.norm(v) > 1e-3), center=st.lists(st.floats(-5, 5), min_size=3, max_size=3))
@settings(max_examples=40, deadline=None)
def test_a_rotation_keeps_edge_lengths_angles_and_volume(angle, axis, center):
    mesh = shapes.icosphere(1)
    out = warps.rotate(mesh, angle=angle, axis=axis, center=center)
    np.testing.assert_allclose(out.edge_lengths, mesh.edge_lengths, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(_angles(out), _angles(mesh), atol=1e-7)
    assert out.volume == pytest.approx(mesh.volume, rel=1e-12)
    # the axis through the centre is fixed
    c = np.asarray(center)
    k = np.asarray(axis) / np.linalg.norm(axis)
    probe = mf.Mesh(np.array([c, c + k, c + 2 * k, c + [1.0, 0, 0]]), [[0, 1, 3], [1, 2, 3]])
    moved = warps.rotate(probe, angle=angle, axis=axis, center=center).vertices
    np.testing.assert_allclose(moved[:3], probe.vertices[:3], atol=1e-12)


def test_a_quarter_turn_about_z_is_exact_and_counter_clockwise():
    mesh = mf.Mesh([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [[0, 1, 2]])
    out = warps.rotate(mesh, angle=90, axis="z", center=[0, 0, 0])
    assert np.array_equal(out.vertices, [[0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]])


@given(factors=st.lists(st.floats(0.1, 10) | st.floats(-10, -0.1), min_size=3, max_size=3))
@settings(max_examples=40, deadline=None)
def test_scale_multiplies_the_volume_by_the_absolute_determinant_and_keeps_it_positive(factors):
    mesh = shapes.icosphere(1)
    out = warps.scale(mesh, factor=factors)
    assert out.volume == pytest.approx(mesh.volume * abs(np.prod(factors)), rel=1e-12)
    assert out.volume > 0


@pytest.mark.parametrize("axis", ["x", "y", "z", [1.0, 2.0, -0.5]])
def test_mirror_keeps_outward_orientation(axis):
    mesh = mf.data.load("spot")
    out = warps.mirror(mesh, axis=axis)
    assert out.volume == pytest.approx(mesh.volume, rel=1e-12) and out.volume > 0
    out.halfedges  # still consistently oriented
    # the faces' normals are the mirror images of the old ones (outward, not inward)
    n = np.asarray(axis if not isinstance(axis, str) else np.eye(3)["xyz".index(axis)], float)
    n /= np.linalg.norm(n)
    H = np.eye(3) - 2 * np.outer(n, n)
    np.testing.assert_allclose(out.face_normals, mesh.face_normals @ H.T, atol=1e-9)


def test_mirror_reverses_corner_attributes_with_their_faces():
    mesh = mf.data.load("spot")  # per-corner uv
    assert "uv" in mesh.corner_attributes
    out = warps.mirror(mesh, axis="x")
    f = 7
    corners = np.arange(mesh.face_offsets[f], mesh.face_offsets[f + 1])
    reversed_order = np.roll(corners[::-1], 1)  # (a, b, c, d) -> (a, d, c, b): the first corner stays first
    np.testing.assert_array_equal(out.face(f), mesh.face_indices[reversed_order])
    np.testing.assert_array_equal(out.corner_attributes["uv"][corners], mesh.corner_attributes["uv"][reversed_order])


def test_affine_moves_normals_by_the_inverse_transpose():
    mesh = shapes.icosphere(2)
    mesh = mesh.copy_with(vertex_attributes={"normal": mesh.vertices.copy()})  # the sphere's exact normals
    A = np.array([[2.0, 0.3, 0], [0, 0.5, 0.1], [0.2, 0, 1.5]])
    out = warps.affine(mesh, A)
    # the ellipsoid x'ᵀ (A Aᵀ)⁻¹ x' = 1 has gradient (A Aᵀ)⁻¹ x'
    gradient = out.vertices @ np.linalg.inv(A @ A.T).T
    gradient /= np.linalg.norm(gradient, axis=1, keepdims=True)
    np.testing.assert_allclose(out.vertex_attributes["normal"], gradient, atol=1e-12)


def test_a_mirror_normal_attribute_still_points_outward():
    mesh = shapes.icosphere(2)
    mesh = mesh.copy_with(vertex_attributes={"normal": mesh.vertices.copy()})
    out = warps.mirror(mesh, axis="y", center=[0, 0, 0])
    np.testing.assert_allclose(out.vertex_attributes["normal"], out.vertices, atol=1e-12)


# ---------------------------------------------------------------------- Barr's closed forms
def test_twist_turns_each_cross_section_by_the_linear_angle():
    out = warps.twist(BAR, angle=90, axis="z", center=[0, 0, 2])
    z = BAR.vertices[:, 2]
    theta = np.radians(90) * (z - 2) / 4
    x, y = BAR.vertices[:, 0], BAR.vertices[:, 1]
    expected = np.stack([x * np.cos(theta) - y * np.sin(theta), x * np.sin(theta) + y * np.cos(theta), z], axis=1)
    np.testing.assert_allclose(out.vertices, expected, atol=1e-12)
    assert out.volume == pytest.approx(BAR.volume, rel=2e-2)  # det J = 1 (faces are flat chords)


def test_taper_scales_cross_sections_linearly_and_keeps_the_centre_section():
    out = warps.taper(BAR, factor=-0.5, axis="z")
    z = BAR.vertices[:, 2]
    r = 1 - 0.5 * (z - 2) / 4
    np.testing.assert_allclose(out.vertices[:, :2], BAR.vertices[:, :2] * r[:, None], atol=1e-12)
    np.testing.assert_array_equal(out.vertices[:, 2], z)
    # the volume of a linearly tapered prism: A ∫ r(z)² dz
    exact = 1.0 * np.trapezoid((1 - 0.5 * (np.linspace(0, 4, 100001) - 2) / 4) ** 2, np.linspace(0, 4, 100001))
    assert out.volume == pytest.approx(exact, rel=1e-6)


def test_bend_maps_the_spine_onto_an_arc_of_radius_one_over_k():
    spine = mf.Mesh(np.stack([np.zeros(41), np.linspace(0, 4, 41), np.zeros(41)], axis=1)
                    + [[0.0, 0, 0]], [[0, 1, 2]])
    # Barr's own frame: bend the y axis toward z, region [1, 3], centre y0 = 2
    out = warps.bend(spine, angle=90, axis="y", toward="z", center=[0, 2, 0], region=[1, 3]).vertices
    k = np.radians(90) / 2
    y = spine.vertices[:, 1]
    inside = (y >= 1) & (y <= 3)
    centre = np.array([2.0, 1 / k])  # (y0, 1/k) in the (y, z) plane
    radius = np.linalg.norm(out[inside][:, 1:] - centre, axis=1)
    np.testing.assert_allclose(radius, 1 / k, atol=1e-12)
    # arc length is kept along the spine, and beyond the region it stays straight (rigid ends)
    lengths = np.linalg.norm(np.diff(out, axis=0), axis=1)
    np.testing.assert_allclose(lengths.sum(), 4.0, rtol=1e-3)
    beyond = out[y >= 3]
    direction = np.diff(beyond, axis=0)
    np.testing.assert_allclose(np.linalg.norm(np.cross(direction[1:], direction[:-1]), axis=1), 0, atol=1e-12)
    # the ends turned by the full angle against each other: ± 45° about x
    end_direction = direction[0] / np.linalg.norm(direction[0])
    np.testing.assert_allclose(end_direction, [0, math.cos(math.pi / 4), math.sin(math.pi / 4)], atol=1e-12)
    np.testing.assert_array_equal(out[:, 0], spine.vertices[:, 0])


def test_bend_matches_barrs_formula_on_the_bar():
    out = warps.bend(BAR, angle=75, axis="z", toward="x", center=[0, 0, 2], region=[1, 3.5]).vertices
    k = np.radians(75) / 2.5
    y = BAR.vertices[:, 2] - 2  # Barr's y: along the axis, from y0
    z = BAR.vertices[:, 0]      # Barr's z: the direction bent toward
    y_hat = np.clip(y, -1, 1.5)
    t = k * y_hat
    Y = -np.sin(t) * (z - 1 / k) + np.cos(t) * (y - y_hat)
    Z = np.cos(t) * (z - 1 / k) + 1 / k + np.sin(t) * (y - y_hat)
    np.testing.assert_allclose(out[:, 2] - 2, Y, atol=1e-12)
    np.testing.assert_allclose(out[:, 0], Z, atol=1e-12)
    np.testing.assert_array_equal(out[:, 1], BAR.vertices[:, 1])


def test_warps_keep_the_mesh_closed_manifold_and_outward():
    for out in (warps.twist(BAR, angle=180), warps.taper(BAR, factor=1.0), warps.bend(BAR, angle=120),
                warps.ffd(BAR, _bulge(BAR))):
        he = out.halfedges
        assert he.is_closed and he.euler_characteristic == 2
        assert out.volume > 0


def test_a_bend_that_would_fold_the_mesh_is_refused_with_the_accepted_range():
    with pytest.raises(ParameterError, match=r"bend angle .* accepted .* < angle < "):
        warps.bend(BAR, angle=500, axis="z", toward="x")
    warps.bend(BAR, angle=450, axis="z", toward="x")  # the limit is 4 / 0.5 rad = 458°


def test_a_taper_that_collapses_a_cross_section_is_refused_with_the_accepted_range():
    with pytest.raises(ParameterError, match=r"taper factor .* accepted: -2 < factor < 2"):
        warps.taper(BAR, factor=2.5)
    warps.taper(BAR, factor=1.99)


@pytest.mark.parametrize("call, match", [
    (lambda: warps.twist(BAR, angle=float("nan")), "twist angle"),
    (lambda: warps.twist(BAR, angle=10, axis="w"), "axis"),
    (lambda: warps.scale(BAR, factor=0), "scale factor"),
    (lambda: warps.scale(BAR, factor=[1, 2]), "scale factor"),
    (lambda: warps.affine(BAR, np.zeros((3, 3))), "invertible"),
    (lambda: warps.bend(BAR, angle=10, axis="z", toward="z"), "toward"),
    (lambda: warps.bend(BAR, angle=10, region=[2, 1]), "region"),
    (lambda: warps.rotate(BAR, angle=10, axis=[0, 0, 0]), "axis"),
    (lambda: warps.FFDLattice.box([0, 0, 0], [1, 1, 1], degree=(0, 2, 2)), "degree"),
    (lambda: warps.ffd(BAR, "lattice"), "FFDLattice"),
])
def test_bad_parameters_raise_parameter_errors_naming_them(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


# ---------------------------------------------------------------------- FFD against a brute-force sum
def _bulge(mesh):
    lattice = warps.FFDLattice.around(mesh, degree=(3, 3, 3))
    moved = lattice.points.copy()
    moved[1:3, 1:3, 1:3] *= [1.3, 1.3, 1.0]  # push the inner control points outwards
    return lattice.with_points(moved)


def test_ffd_equals_sederberg_and_parrys_bernstein_sum():
    mesh = shapes.icosphere(2)
    lattice = warps.FFDLattice.box([-0.9, -1.1, -0.8], [1.1, 0.7, 1.0], degree=(2, 3, 1))
    rng = np.random.default_rng(7)
    lattice = lattice.displaced(rng.normal(scale=0.2, size=lattice.points.shape))
    out = warps.ffd(mesh, lattice).vertices
    l, m, n = lattice.degree
    stu = (mesh.vertices - lattice.origin) / np.diag(lattice.axes)
    inside = np.all((stu >= 0) & (stu <= 1), axis=1)
    expected = mesh.vertices.copy()
    for v in np.flatnonzero(inside):
        s, t, u = stu[v]
        total = np.zeros(3)
        for i in range(l + 1):
            for j in range(m + 1):
                for k in range(n + 1):
                    total += (math.comb(l, i) * s**i * (1 - s) ** (l - i) * math.comb(m, j) * t**j * (1 - t) ** (m - j)
                              * math.comb(n, k) * u**k * (1 - u) ** (n - k)) * lattice.points[i, j, k]
        expected[v] = total
    assert inside.sum() > 100 and (~inside).sum() > 0
    np.testing.assert_allclose(out, expected, atol=1e-12)


def test_ffd_of_a_parallelepiped_lattice_moved_affinely_is_that_affine_map():
    mesh = mf.data.load("spot")
    axes = np.array([[1.5, 0.2, 0.0], [0.1, 1.4, 0.3], [0.0, -0.2, 1.6]]) * 2 * mesh.bbox_diagonal
    origin = mesh.bounds.mean(axis=0) - 0.5 * axes.sum(axis=0)
    lattice = warps.FFDLattice.parallelepiped(origin, axes, degree=(3, 2, 2))
    assert np.all((lattice.local_coordinates(mesh.vertices) > 0) & (lattice.local_coordinates(mesh.vertices) < 1))
    A = np.array([[1.1, 0.2, 0.0], [0.0, 0.9, -0.1], [0.05, 0.0, 1.2]])
    b = np.array([0.3, -0.2, 0.1])
    moved = lattice.with_points(lattice.points @ A.T + b)
    np.testing.assert_allclose(warps.ffd(mesh, moved).vertices, mesh.vertices @ A.T + b, atol=1e-12)


# ---------------------------------------------------------------------- Jacobians against finite differences
@pytest.mark.parametrize("warp", [
    lambda m: warps.twist(m, angle=120, axis="y"),
    lambda m: warps.taper(m, factor=0.7, axis="x"),
    lambda m: warps.bend(m, angle=70, axis="z", toward="y", region=[-0.5, 0.6]),
    lambda m: warps.ffd(m, _bulge(m)),
])
def test_normal_attributes_follow_the_inverse_transpose_of_the_jacobian(warp):
    # A tiny triangle at each probe point: its moved normal is J⁻ᵀ n to first order.
    rng = np.random.default_rng(3)
    centres = rng.uniform(-0.8, 0.8, size=(30, 3))
    normals = rng.normal(size=(30, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    e1 = np.cross(normals, rng.normal(size=(30, 3)))
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(normals, e1)
    h = 1e-6
    vertices = np.concatenate([centres, centres + h * e1, centres + h * e2])
    faces = np.arange(90).reshape(3, 30).T
    frame = shapes.cube()  # gives the warps the same bounding box
    mesh = mf.Mesh(np.concatenate([vertices, frame.vertices]), faces,
                   vertex_attributes={"normal": np.concatenate([normals, normals, normals, np.zeros((8, 3))])})
    out = warp(mesh)
    moved_normals = out.vertex_attributes["normal"][:30]
    triangle_normals = out.face_normals
    np.testing.assert_allclose(moved_normals, triangle_normals, atol=1e-5)


@given(angle=st.floats(-720, 720), axis=st.sampled_from("xyz"))
@settings(max_examples=30, deadline=None)
def test_twisting_back_by_the_opposite_angle_restores_the_mesh(angle, axis):
    mesh = shapes.torus(n_major=16, n_minor=8)
    back = warps.twist(warps.twist(mesh, angle=angle, axis=axis), angle=-angle, axis=axis)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-12 * (1 + abs(angle)))


@given(angle=st.floats(-400, 400), lo=st.floats(0.0, 1.5), width=st.floats(0.5, 2.5))
@settings(max_examples=30, deadline=None)
def test_an_accepted_bend_keeps_the_bar_closed_and_outward(angle, lo, width):
    region = (lo, lo + width)
    try:
        out = warps.bend(BAR, angle=angle, axis="z", toward="x", region=region)
    except ParameterError as error:  # refused only when the centre of curvature falls inside the bar
        k = np.radians(angle) / width
        assert abs(k) * 0.5 >= 1 - 1e-12, error
        return
    assert out.halfedges.is_closed and out.volume > 0
    # Barr's bend keeps the volume of the solid (its Jacobian determinant 1 − k x averages to 1
    # across the bar); the polygon bar loses what its chords cut off: each slice of length h
    # turns by φ = |k| h, and a chord-polygon keeps sin(φ)/φ of an annular sector.
    k = np.radians(angle) / width
    kept = np.sinc(abs(k) * SLICE / np.pi)
    assert BAR.volume * kept * (1 - 1e-3) <= out.volume <= BAR.volume * (1 + 1e-3)
