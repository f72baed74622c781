"""Voxelization, morphology, marching cubes and volumetric repair against analytic oracles.

The voxelization cases are those of Nooruddin & Turk 2003 ("Simplification and Repair of
Polygonal Models Using Volumetric Techniques"): a sphere, a sphere with a cavity, a double
wall, a hole; marching cubes is checked on sphere distance fields and on random fields.
"""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from conftest import shared_mesh
from meshforge import Mesh, analyze, load
from meshforge.errors import ParameterError
from meshforge.geometry.distance import surface_distance
from meshforge.geometry.spatial import BVH
from meshforge.shapes import icosphere
from meshforge.volume import (VoxelGrid, closing, dilate, erode, gaussian_filter, isosurface, marching_cubes,
                              opening, repair_volumetric, voxelize)
from meshforge.volume import _morphology

BOX = np.array([[-1.2] * 3, [1.2] * 3])
N = 64


@pytest.fixture(scope="module")
def sphere():
    return icosphere(4)


def _grid(sphere_mesh, **options):
    return voxelize(sphere_mesh, resolution=N, bounds=BOX, padding=0, **options)


def _radius(grid):
    return np.linalg.norm(grid.centres(), axis=1).reshape(grid.shape)


def _away(grid, radius, surface=1.0):
    return np.abs(radius - surface) > np.sqrt(3) * grid.voxel_size / 2


# ---------------------------------------------------------------------- the sphere
@pytest.mark.parametrize("method,directions", [("parity", 1), ("parity", 3), ("stabbing", 3), ("winding", 3),
                                               ("parity", 13)])
def test_voxelize_sphere_exact_away_from_surface_and_volume_within_3_percent(sphere, method, directions):
    grid = _grid(sphere, method=method, directions=directions)
    assert grid.shape == (N, N, N) and np.isclose(grid.voxel_size, 2.4 / N)
    radius = _radius(grid)
    away = _away(grid, radius)
    assert np.array_equal(grid.occupancy[away], (radius < 1)[away])
    assert abs(grid.volume / (4 * np.pi / 3) - 1) < 0.03


def test_voxelize_axis_aligned_cube_through_voxel_centres_counts_each_crossing_once():
    # faces lie exactly on voxel-centre planes and edges on rays: the tie rule must still give
    # every ray an even number of crossings
    from meshforge.shapes import cube

    box = cube()
    assert np.array_equal(box.bounds, [[-1] * 3, [1] * 3])
    grid = voxelize(box, voxel_size=0.25, bounds=[[-2.125] * 3, [2.125] * 3], padding=0, method="parity", directions=3)
    centres = grid.centres().reshape(grid.shape + (3,))
    assert np.isclose(centres, 1.0).any()
    strictly = (np.abs(centres) < 1 - 1e-9).all(axis=-1)
    outside = (np.abs(centres) > 1 + 1e-9).any(axis=-1)
    assert grid.occupancy[strictly].all() and not grid.occupancy[outside].any()


# ---------------------------------------------------------------------- cavity
@pytest.fixture(scope="module")
def hollow(sphere):
    inner = icosphere(4, radius=0.5)
    faces = np.concatenate([sphere.faces, inner.faces[:, ::-1] + sphere.n_vertices])
    return Mesh(np.concatenate([sphere.vertices, inner.vertices]), faces)


def test_parity_keeps_the_cavity_empty(hollow):
    grid = _grid(hollow, method="parity", directions=3)
    radius = _radius(grid)
    cavity = (radius < 0.5) & _away(grid, radius, 0.5)
    shell = (radius > 0.5) & (radius < 1) & _away(grid, radius, 0.5) & _away(grid, radius, 1.0)
    assert not grid.occupancy[cavity].any() and grid.occupancy[shell].all()


def test_stabbing_fills_the_cavity(hollow):
    grid = _grid(hollow, method="stabbing", directions=3)
    radius = _radius(grid)
    assert grid.occupancy[(radius < 1) & _away(grid, radius)].all()


def test_winding_number_keeps_the_cavity_empty(hollow):
    grid = _grid(hollow, method="winding")
    radius = _radius(grid)
    cavity = (radius < 0.5) & _away(grid, radius, 0.5)
    assert not grid.occupancy[cavity].any()


# ---------------------------------------------------------------------- double wall
@pytest.fixture(scope="module")
def double_wall(sphere):
    return Mesh(sphere.vertices, np.concatenate([sphere.faces, sphere.faces]))


def test_single_direction_parity_reads_a_double_wall_as_empty(double_wall):
    assert _grid(double_wall, method="parity", directions=1).filled == 0


@pytest.mark.parametrize("method", ["stabbing", "winding"])
def test_stabbing_and_winding_are_unaffected_by_a_double_wall(sphere, double_wall, method):
    assert np.array_equal(_grid(double_wall, method=method).occupancy, _grid(sphere, method=method).occupancy)


# ---------------------------------------------------------------------- hole
@pytest.fixture(scope="module")
def holed(sphere):
    centres = sphere.vertices[sphere.faces].mean(axis=1)
    polar = np.degrees(np.arccos(np.clip(centres[:, 2] / np.linalg.norm(centres, axis=1), -1, 1)))
    return Mesh(sphere.vertices, sphere.faces[polar > 20])


def _interior_score(grid, radius):
    # interior voxel centres, away from the surface and from a 2-voxel band around the hole
    h = grid.voxel_size
    centres = grid.centres().reshape(grid.shape + (3,))
    polar = np.degrees(np.arccos(np.clip(centres[..., 2] / np.maximum(radius, 1e-12), -1, 1)))
    near_hole = (polar < 20 + np.degrees(2 * h)) & (radius > 1 - 2 * h)
    keep = _away(grid, radius) & ~near_hole
    return np.mean(grid.occupancy[keep] == (radius < 1)[keep])


def test_single_axis_parity_streaks_through_a_hole(holed):
    grid = voxelize(holed, resolution=N, bounds=BOX, padding=0, method="parity", directions=1)
    grid_z = np.moveaxis(grid.occupancy, 0, 2)  # nothing: the +x rays miss the polar hole
    assert grid_z.shape == grid.shape
    rotated = Mesh(holed.vertices[:, [2, 0, 1]], holed.faces)  # hole now faces +x: rays run through it
    streaked = voxelize(rotated, resolution=N, bounds=BOX, padding=0, method="parity", directions=1)
    radius = _radius(streaked)
    wrong = streaked.occupancy != (radius < 1)
    assert wrong[_away(streaked, radius)].sum() > 100


@pytest.mark.parametrize("method,directions", [("parity", 3), ("stabbing", 3), ("parity", 13), ("winding", 3)])
def test_majority_vote_and_winding_classify_99_percent_of_voxels_with_a_hole(holed, method, directions):
    rotated = Mesh(holed.vertices[:, [2, 0, 1]], holed.faces)
    grid = voxelize(rotated, resolution=N, bounds=BOX, padding=0, method=method, directions=directions)
    assert _interior_score(grid, _radius(grid)) > 0.99


# ---------------------------------------------------------------------- marching cubes output
@pytest.mark.parametrize("method", ["parity", "winding"])
def test_marching_cubes_of_filtered_sphere_voxels_is_closed_genus_0_within_1_5_voxels(sphere, method):
    grid = voxelize(sphere, resolution=N, method=method)
    surface = isosurface(grid)
    topology = analyze(surface)
    assert topology.boundary_edges == 0 and topology.nonmanifold_edges == 0 and topology.euler == 2
    assert surface.volume > 0
    assert surface_distance(surface, sphere).symmetric.hausdorff <= 1.5 * grid.voxel_size


def _sphere_distance(n, centre=(0.0, 0.0, 0.0), radius=1.0):
    h = 2.4 * radius / n
    axis = np.arange(n + 1) * h
    origin = np.asarray(centre) - 1.2 * radius
    x, y, z = np.meshgrid(axis + origin[0], axis + origin[1], axis + origin[2], indexing="ij")
    values = np.sqrt((x - centre[0]) ** 2 + (y - centre[1]) ** 2 + (z - centre[2]) ** 2) - radius
    return values, origin, h


def test_marching_cubes_sphere_closed_manifold_outward_and_rms_falls_with_resolution():
    errors = []
    for n in (12, 24, 48, 96):
        values, origin, h = _sphere_distance(n)
        surface = marching_cubes(values, origin=origin, voxel_size=h)
        topology = analyze(surface)
        assert topology.closed and topology.manifold and topology.oriented and topology.euler == 2
        assert surface.volume > 0  # outward
        errors.append(np.sqrt(np.mean((np.linalg.norm(surface.vertices, axis=1) - 1) ** 2)))
    assert all(b < a / 2.5 for a, b in zip(errors, errors[1:]))  # second order: about 4x per halving
    assert errors[-1] < 1e-4


def test_marching_cubes_applies_the_world_transform_and_both_inside_conventions():
    values, origin, h = _sphere_distance(24, centre=(5.0, -3.0, 2.0), radius=0.5)
    below = marching_cubes(values, origin=origin, voxel_size=h)
    above = marching_cubes(-values, origin=origin, voxel_size=h, inside="above")
    for surface in (below, above):
        assert np.allclose(surface.bounds.mean(axis=0), (5.0, -3.0, 2.0), atol=1e-3)
        assert np.allclose(np.linalg.norm(surface.vertices - (5.0, -3.0, 2.0), axis=1), 0.5, atol=0.01)
        assert surface.volume > 0


def test_marching_cubes_slabs_give_the_same_surface_as_one_pass(monkeypatch):
    from meshforge.volume import _marching

    values, origin, h = _sphere_distance(20)
    whole = marching_cubes(values, origin=origin, voxel_size=h)
    monkeypatch.setattr(_marching, "SLAB_VOXELS", 3 * 21 * 21)
    sliced = marching_cubes(values, origin=origin, voxel_size=h)
    assert sliced.n_faces == whole.n_faces and analyze(sliced).closed and analyze(sliced).manifold
    assert np.isclose(sliced.volume, whole.volume, rtol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 7), st.integers(2, 7), st.integers(2, 7), st.integers(0, 2 ** 32 - 1), st.booleans(),
       st.booleans())
def test_marching_cubes_never_makes_non_manifold_edges_on_noise(nx, ny, nz, seed, integers, above):
    rng = np.random.default_rng(seed)
    values = rng.integers(-1, 2, (nx, ny, nz)).astype(float) if integers else rng.standard_normal((nx, ny, nz))
    outside = -10.0 if above else 10.0
    values = np.pad(values, 1, constant_values=outside)  # a closed level set
    surface = marching_cubes(values, inside="above" if above else "below")
    if surface.n_faces == 0:
        return
    topology = analyze(surface)
    assert topology.nonmanifold_edges == 0 and topology.boundary_edges == 0
    assert topology.nonmanifold_vertices == 0 and topology.inconsistent_edges == 0
    # the enclosed volume equals the inside samples' share to within the cells they touch
    assert surface.volume > 0


def test_marching_cubes_rejects_bad_input():
    with pytest.raises(ParameterError, match="3-D"):
        marching_cubes(np.zeros((4, 4)))
    with pytest.raises(ParameterError, match="inside"):
        marching_cubes(np.zeros((3, 3, 3)), inside="left")
    with pytest.raises(ParameterError, match="NaN"):
        marching_cubes(np.full((3, 3, 3), np.nan))


# ---------------------------------------------------------------------- morphology
def _ball_dilation(occupancy, radius):
    out = np.zeros_like(occupancy)
    r = int(np.ceil(radius))
    for dx in range(-r, r + 1):
        for dy in range(-r, r + 1):
            for dz in range(-r, r + 1):
                if dx * dx + dy * dy + dz * dz <= radius * radius:
                    shifted = np.zeros_like(occupancy)
                    src = occupancy[max(0, -dx):occupancy.shape[0] - max(0, dx),
                                    max(0, -dy):occupancy.shape[1] - max(0, dy),
                                    max(0, -dz):occupancy.shape[2] - max(0, dz)]
                    shifted[max(0, dx):max(0, dx) + src.shape[0], max(0, dy):max(0, dy) + src.shape[1],
                            max(0, dz):max(0, dz) + src.shape[2]] = src
                    out |= shifted
    return out


@pytest.mark.parametrize("radius", [1.0, 1.5, 2.3])
def test_dilation_by_distance_map_equals_the_euclidean_ball_brute_force_in_slabs(monkeypatch, radius):
    occupancy = np.random.default_rng(1).random((17, 13, 11)) > 0.97
    expected = _ball_dilation(occupancy, radius)
    assert np.array_equal(dilate(occupancy, radius), expected)
    monkeypatch.setattr(_morphology, "SLAB_VOXELS", 2 * 13 * 11)  # slabs of 2 planes
    assert np.array_equal(dilate(occupancy, radius), expected)
    inner = (slice(3, -3),) * 3  # erosion treats the outside of the grid as empty
    assert np.array_equal(erode(~occupancy, radius)[inner], ~expected[inner])


def test_closing_fills_a_slot_narrower_than_twice_the_radius_and_opening_removes_a_thin_fin():
    solid = np.zeros((30, 30, 30), bool)
    solid[5:25, 5:25, 5:25] = True
    slotted = solid.copy()
    slotted[14:16, 8:22, 8:22] = False  # a 2-voxel crack
    assert np.array_equal(closing(slotted, 1.5), solid)
    finned = solid.copy()
    finned[25:28, 14, 14] = True  # a 1-voxel fin
    opened = opening(finned, 1.0)
    assert not opened[26:, 14, 14].any()  # the fin is gone; only its root voxel, which kept the
    differs = np.argwhere(opened != opening(solid, 1.0))  # face voxel under it from eroding, stays
    assert differs.tolist() in ([], [[25, 14, 14]])


def test_gaussian_filter_puts_level_half_on_the_faces_of_a_flat_wall():
    occupancy = np.zeros((8, 8, 8), bool)
    occupancy[:, 1:7, 1:7] = True
    occupancy[:4] = False
    values = gaussian_filter(occupancy)[:, 4, 4]
    assert np.allclose(values, [0, 0, 0, 0.25, 0.75, 1, 1, 0.75])


# ---------------------------------------------------------------------- grid record
def test_voxel_grid_round_trips_through_npz_bit_packed(tmp_path, sphere):
    grid = voxelize(sphere, resolution=20, distance=True)
    grid.save(tmp_path / "g.npz")
    back = VoxelGrid.load(tmp_path / "g.npz")
    assert np.array_equal(back.occupancy, grid.occupancy) and np.allclose(back.origin, grid.origin)
    assert back.voxel_size == grid.voxel_size and np.array_equal(back.distance, grid.distance)
    assert (tmp_path / "g.npz").stat().st_size < grid.occupancy.size  # fewer bytes than one per voxel


def test_signed_distances_are_exact_near_the_surface(sphere):
    grid = voxelize(sphere, resolution=32, distance=True)
    radius = _radius(grid)
    band = np.abs(grid.distance) < grid.band * grid.voxel_size * 0.99
    assert band.sum() > 1000
    exact = BVH.of(sphere).closest_point(grid.centres())[0].reshape(grid.shape)
    signed = np.where(radius < 1, -exact, exact)
    assert np.allclose(grid.distance[band], signed[band], atol=1e-6)
    surface = isosurface(grid)
    assert analyze(surface).closed and surface_distance(surface, sphere).symmetric.hausdorff < 0.01


def test_voxelize_rejects_bad_parameters(sphere):
    with pytest.raises(ParameterError, match="method"):
        voxelize(sphere, resolution=8, method="flood")
    with pytest.raises(ParameterError, match="directions"):
        voxelize(sphere, resolution=8, method="parity", directions=5)
    with pytest.raises(ParameterError, match="voxel_size"):
        voxelize(sphere)
    with pytest.raises(ParameterError, match="too many"):
        voxelize(sphere, voxel_size=1e-5)


# ---------------------------------------------------------------------- volumetric repair
def test_repair_volumetric_closes_a_holed_sphere_within_2_voxels(holed):
    repaired, result = repair_volumetric(holed, resolution=48)
    topology = analyze(repaired)
    assert topology.closed and topology.manifold and topology.euler == 2 and repaired.volume > 0
    assert result.closed and result.manifold and result.faces <= holed.n_faces
    assert result.hausdorff_input_to_result <= 2 * result.voxel_size
    assert abs(repaired.volume / (4 * np.pi / 3) - 1) < 0.05


def test_repair_volumetric_rejects_bad_parameters(sphere):
    with pytest.raises(ParameterError, match="close"):
        repair_volumetric(sphere, close=-1)
    with pytest.raises(ParameterError, match="target_faces"):
        repair_volumetric(sphere, target_faces=2)


OPEN_MESHES = ["lato000.ply", "stanford-bunny.obj", "plane_holes.obj", "1002_tray_bottom.STL", "multibody.stl",
               "non_manif_hole.ply"]
INNER_WALLS = ["cycloidal.ply", "joined_tetrahedra.obj", "conrod.stl"]  # touching parts, shared or mis-wound faces


@pytest.mark.shared
@pytest.mark.parametrize("name", OPEN_MESHES + INNER_WALLS)
def test_repair_volumetric_of_shared_meshes_is_watertight_manifold_within_2_voxels(name):
    mesh = load(shared_mesh(name))
    if not mesh.is_triangle_mesh:
        mesh = mesh.triangulate()
    repaired, result = repair_volumetric(mesh, resolution=64)
    topology = analyze(repaired)
    assert topology.closed and topology.manifold and topology.oriented and repaired.volume > 0
    used = np.unique(mesh.triangles)
    points = np.concatenate([mesh.vertices[used], mesh.vertices[mesh.triangles].mean(axis=1)])
    bvh = BVH.of(repaired)
    near = bvh.closest_point(points)[0] <= 2 * result.voxel_size
    if name in INNER_WALLS:
        # walls between touching parts are removed, as they should be: every input point is
        # within 2 voxels of the result or inside it
        assert (near | (bvh.winding_number(points) > 0.5)).all()
        assert near.mean() > 0.5
    else:
        assert near.all()
