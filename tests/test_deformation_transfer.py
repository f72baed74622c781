"""Detail transfer (coating), blending and zero right-hand-side hole filling in the Laplacian framework.

Oracles: transferring onto the base itself or onto a rigid motion of it (exact), the detail
amplitude kept on a scaled base, blend weights 0 and 1 (exact), a seam between two parallel
planes (planar, monotone), and Liepa's hole filler on the same hole.
"""

import numpy as np
import pytest

from meshforge import shapes
from meshforge.deformation import blend, detail_transfer, fair
from meshforge.errors import ParameterError
from meshforge.geometry.normals import vertex_normals
from meshforge.smoothing import implicit_fairing


def bumpy_sphere(seed=0):
    sphere = shapes.icosphere(3)
    rng = np.random.default_rng(seed)
    v = sphere.vertices * (1 + 0.03 * rng.standard_normal(sphere.n_vertices))[:, None]
    bumpy = sphere.copy_with(vertices=v)
    return bumpy, implicit_fairing(bumpy, time_step=20)


def rotation():
    a, b = 0.7, -0.4
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return rz @ rx


def test_detail_transfer_onto_its_own_base_gives_the_mesh_back():
    bumpy, smooth = bumpy_sphere()
    np.testing.assert_allclose(detail_transfer(bumpy, base=smooth, target=smooth).vertices, bumpy.vertices,
                               atol=1e-10)


def test_detail_transfer_follows_a_rigid_motion_of_the_base_exactly():
    bumpy, smooth = bumpy_sphere()
    r, t = rotation(), np.array([0.5, -1.0, 2.0])
    moved = smooth.copy_with(vertices=smooth.vertices @ r.T + t)
    out = detail_transfer(bumpy, base=smooth, target=moved)
    np.testing.assert_allclose(out.vertices, bumpy.vertices @ r.T + t, atol=1e-9)


def test_detail_transfer_keeps_the_detail_size_on_a_scaled_base():
    bumpy, smooth = bumpy_sphere()
    big = smooth.copy_with(vertices=2.0 * smooth.vertices)
    out = detail_transfer(bumpy, base=smooth, target=big)
    normals = vertex_normals(smooth, weights="area")
    before = np.einsum("ij,ij->i", bumpy.vertices - smooth.vertices, normals)
    after = np.einsum("ij,ij->i", out.vertices - big.vertices, normals)
    assert np.std(after) == pytest.approx(np.std(before), rel=0.1)       # not doubled with the base
    assert np.corrcoef(before, after)[0, 1] > 0.95


def test_blend_weights_zero_and_one_give_the_two_shapes():
    bumpy, smooth = bumpy_sphere()
    for method in ("naive", "lse"):
        np.testing.assert_allclose(blend(bumpy, smooth, weight=0.0, method=method).vertices, bumpy.vertices)
        np.testing.assert_allclose(blend(bumpy, smooth, weight=1.0, method=method).vertices, smooth.vertices)


def test_blend_seam_between_two_parallel_planes_is_planar_and_monotone():
    plane = shapes.grid(20, 6, size=(1.0, 0.3))
    lifted = plane.copy_with(vertices=plane.vertices + (0.0, 0.0, 1.0))
    x = plane.vertices[:, 0]
    out = blend(plane, lifted, weight=(x > 0.5).astype(float), region=(x > 0.3) & (x < 0.7), weights="uniform")
    z = out.vertices[:, 2]
    np.testing.assert_allclose(out.vertices[:, :2], plane.vertices[:, :2], atol=1e-10)   # δ and targets lie in-plane
    assert np.all(z[x <= 0.3] == 0) and np.all(z[x >= 0.7] == 1)
    columns = np.unique(x)
    heights = np.array([z[np.isclose(x, c)].mean() for c in columns])
    assert np.all(np.diff(heights) >= -1e-12)
    assert np.abs(heights - np.interp(columns, [0.3, 0.7], [0, 1])).max() < 0.15


def test_blend_refuses_different_connectivity_and_bad_weights():
    bumpy, _ = bumpy_sphere()
    with pytest.raises(ParameterError, match="same vertices and faces"):
        blend(bumpy, shapes.icosphere(2))
    with pytest.raises(ParameterError, match="weight"):
        blend(bumpy, bumpy, weight=1.5)


@pytest.mark.parametrize("order", [1, 2])
def test_zero_rhs_filling_agrees_with_liepas_filler_on_a_sphere_cap(order):
    from meshforge.geometry.distance import surface_distance
    from meshforge.repair import fill_holes

    sphere = shapes.icosphere(3)
    cap = sphere.vertices[:, 2] > 0.75
    # the same hole two ways: Liepa's filler on the cut mesh, and L^k x = 0 on the cap's vertices
    keep = ~np.any(cap[sphere.faces], axis=1)
    used = np.unique(sphere.faces[keep])
    remap = np.full(sphere.n_vertices, -1)
    remap[used] = np.arange(len(used))
    cut = sphere.copy_with(vertices=sphere.vertices[used], faces=remap[sphere.faces[keep]])
    liepa, _ = fill_holes(cut, fair="C1" if order == 2 else "C0")
    flattened = np.array(sphere.vertices)
    flattened[cap] = flattened[cap] * (1, 1, 0) + (0, 0, 0.8)
    faired = fair(sphere.copy_with(vertices=flattened), cap, order=order)
    # both patches lie close to each other (two triangulations of the same variational surface)
    gap = surface_distance(faired, liepa).overall
    assert gap.hausdorff_relative < 0.01
    # the thin plate bulges out like the sphere it replaces, the membrane spans the rim flat (z <= rim)
    top, liepa_top = faired.vertices[cap, 2].max(), liepa.vertices[:, 2].max()
    assert abs(top - liepa_top) < 0.02
    assert (top > 0.9) if order == 2 else (top < sphere.vertices[~cap, 2].max())
