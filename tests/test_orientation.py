"""Consistent and outward orientation of raw face lists: random flips, whole-patch flips,
multi-body, open surfaces, cavities, STL seams, and real meshes with known orientation."""

import numpy as np
import pytest

import meshforge as mf
from meshforge.orientation import flip_faces, orient
from conftest import shared_mesh


def scramble(mesh, share, seed=0):
    rng = np.random.default_rng(seed)
    return flip_faces(mesh, rng.random(mesh.n_faces) < share)


def agreement(a, b):
    """Share of faces of ``a`` whose normal points like the same face of ``b``."""
    return float(np.mean(np.einsum("ij,ij->i", a.face_normals, b.face_normals) > 0))


def merge(*meshes):
    offset, vertices, faces = 0, [], []
    for m in meshes:
        vertices.append(m.vertices)
        faces.append(m.faces + offset)
        offset += m.n_vertices
    return mf.Mesh(np.concatenate(vertices), np.concatenate(faces))


@pytest.mark.parametrize("share", [0.1, 0.5, 1.0])
def test_random_flips_are_undone_on_closed_surfaces(share):
    for mesh in (mf.shapes.icosphere(3), mf.shapes.torus()):
        out, report = orient(scramble(mesh, share))
        assert mf.analyze(out).oriented
        assert agreement(out, mesh) == 1.0
        assert report.closed_groups == 1 and report.non_orientable_patches == 0


def test_flip_faces_keeps_corner_attributes_with_their_corners():
    mesh = mf.shapes.icosphere(1)
    uv = np.arange(mesh.n_corners * 2, dtype=float).reshape(-1, 2)
    with_uv = mesh.copy_with(corner_attributes={"uv": uv})
    flipped = flip_faces(with_uv, np.ones(mesh.n_faces, bool))
    # every corner still carries the uv it had at the same vertex of the same face
    for f in range(5):
        before = dict(zip(with_uv.face(f).tolist(), map(tuple, uv[3 * f: 3 * f + 3])))
        after = dict(zip(flipped.face(f).tolist(), map(tuple, flipped.corner_attributes["uv"][3 * f: 3 * f + 3])))
        assert before == after


def test_multibody_parts_each_face_outward():
    a = mf.shapes.icosphere(2)
    b = a.copy_with(vertices=a.vertices * 0.5 + [3, 0, 0])
    both = merge(a, flip_faces(b, np.ones(b.n_faces, bool)))
    out, report = orient(both)
    assert report.groups == 2 and report.closed_groups == 2
    assert agreement(out, merge(a, b)) == 1.0


def test_cavity_wall_faces_into_the_cavity():
    outer = mf.shapes.icosphere(3)
    inner = outer.copy_with(vertices=outer.vertices * 0.5)
    hollow = merge(outer, inner)  # both outward: the inner wall is wrong for a hollow ball
    out, _ = orient(hollow)
    expected = merge(outer, flip_faces(inner, np.ones(inner.n_faces, bool)))
    assert agreement(out, expected) == 1.0
    assert out.volume == pytest.approx(outer.volume - inner.volume)


def test_open_surfaces_face_outward():
    sphere = mf.shapes.icosphere(3)
    keep = sphere.face_normals[:, 2] < 0.6  # a sphere with a cap cut off: open, one boundary loop
    bowl = mf.Mesh(sphere.vertices, sphere.faces[keep])
    out, report = orient(flip_faces(bowl, np.ones(bowl.n_faces, bool)))
    assert report.open_groups == 1 and report.undecided_groups == 0
    assert agreement(out, bowl) == 1.0
    cylinder = mf.shapes.cylinder()
    out, _ = orient(scramble(cylinder, 1.0))
    assert agreement(out, cylinder) == 1.0


def test_unwelded_seam_propagates_orientation_between_patches():
    # two halves of a sphere that share no vertices (an unwelded STL seam): one half flipped
    sphere = mf.shapes.icosphere(3)
    upper = sphere.face_normals[:, 2] >= 0
    halves = merge(mf.Mesh(sphere.vertices, sphere.faces[upper]),
                   flip_faces(mf.Mesh(sphere.vertices, sphere.faces[~upper]), np.ones((~upper).sum(), bool)))
    out, report = orient(halves)
    assert report.patches == 2 and report.groups == 1 and report.seam_links == 1
    assert out.volume == pytest.approx(sphere.volume)


def test_non_orientable_strip_is_reported():
    n = 12
    t = 2 * np.pi * np.arange(n) / n
    # a Möbius band: the cross segment turns by half a turn around the loop
    w = np.stack([np.cos(t / 2) * np.cos(t), np.cos(t / 2) * np.sin(t), np.sin(t / 2)], axis=1) * 0.3
    centre = np.stack([np.cos(t), np.sin(t), np.zeros(n)], axis=1)
    v = np.concatenate([centre + w, centre - w])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        a, b = (i, i + n)
        c, d = (j, j + n) if j else (j + n, j)  # the twist: top and bottom swap on closing
        faces += [[a, b, d], [a, d, c]]
    _, report = orient(mf.Mesh(v, faces))
    assert report.non_orientable_patches == 1


def test_conrod_matches_its_stored_facet_normals():
    path = shared_mesh("conrod.stl")
    raw = np.fromfile(path, dtype=np.uint8)
    count = int(np.frombuffer(raw[80:84].tobytes(), "<u4")[0])
    record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    stored = np.frombuffer(raw[84: 84 + 50 * count].tobytes(), dtype=record)["n"].astype(float)
    mesh = mf.load(path)
    out, report = orient(mesh)
    assert np.mean(np.einsum("ij,ij->i", out.face_normals, stored) > 0) > 0.999
    assert report.flipped_faces == 2170  # the facets wound against their stored facet normal
    assert mf.analyze(out).inconsistent_edges == 0


@pytest.mark.parametrize("name", ["multibody.stl", "stanford-bunny.obj", "plane_holes.obj", "bunny.obj"])
def test_shared_meshes_scrambled_come_back_consistent_and_outward(name):
    mesh = mf.load(shared_mesh(name))
    reference, _ = orient(mesh)
    out, _ = orient(scramble(mesh, 0.5, seed=3))
    assert mf.analyze(out).inconsistent_edges == 0
    assert agreement(out, reference) == 1.0
    if name != "multibody.stl":  # those two are outward in the file already
        assert agreement(out, mesh) == 1.0
