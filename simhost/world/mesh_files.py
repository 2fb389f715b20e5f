"""Environment meshes from files: OBJ, PLY, GLB and glTF, read with trimesh (the `mesh` extra:
pip install -e '.[mesh]'), as arrays the GL camera draws and pybullet collides with.

One mesh a file: a file with several meshes (a glTF scene graph, an OBJ with groups) is flattened
into one, its nodes' transforms applied. Kept per vertex: position, normal, and either colour
(vertex colours, or a material's single colour) or texture coordinates with the material's
image (one image a file; a file whose parts use several is drawn with their mean colours).

Axes: the world is z-up. OBJ and PLY are read as they are (z-up, as pybullet reads OBJ); glTF
is y-up by its specification, so GLB and glTF are turned +90° about x (y up becomes z up).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MESH_SUFFIXES = (".obj", ".ply", ".glb", ".gltf")
MESH_HINT = "pip install -e '.[mesh]' (trimesh)"
_Y_UP_SUFFIXES = (".glb", ".gltf")


@dataclass(frozen=True)
class MeshData:
    vertices: np.ndarray  # (n, 3) float64 [m], world frame
    faces: np.ndarray  # (m, 3) int64
    normals: np.ndarray  # (n, 3) float64, unit
    colors: np.ndarray | None  # (n, 3) float in [0, 1]
    uvs: np.ndarray | None  # (n, 2) float, with `image`
    image: np.ndarray | None  # (h, w, 3) uint8, row 0 = v 0

    @property
    def extent(self) -> np.ndarray:
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)


def load_mesh(path: str | Path) -> MeshData:
    """The mesh in `path` (module doc); ValueError naming the file when it cannot be read."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ValueError(f"{path}: expected a mesh file ({', '.join(MESH_SUFFIXES)}), got {suffix or 'no suffix'}")
    if not path.exists():
        raise ValueError(f"{path}: file not found")
    try:
        import trimesh
    except ImportError:
        raise ValueError(f"{path}: reading {suffix} meshes needs trimesh: {MESH_HINT}") from None
    try:
        loaded = trimesh.load(str(path), process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds
        raise ValueError(f"{path}: trimesh could not read it ({type(exc).__name__}: {exc})") from None
    meshes = _meshes_of(loaded, trimesh)
    if not meshes:
        raise ValueError(f"{path}: no triangles in it")
    data = _concatenate(meshes)
    if suffix in _Y_UP_SUFFIXES:
        data = _y_up_to_z_up(data)
    if len(data.faces) == 0:
        raise ValueError(f"{path}: no triangles in it")
    return data


def _meshes_of(loaded, trimesh) -> list:
    if isinstance(loaded, trimesh.Scene):
        return [m for m in loaded.dump(concatenate=False) if isinstance(m, trimesh.Trimesh) and len(m.faces)]
    if isinstance(loaded, trimesh.Trimesh):
        return [loaded] if len(loaded.faces) else []
    return []


def _visual_of(mesh) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """(colours, uvs, image) of one trimesh mesh."""
    visual = mesh.visual
    n = len(mesh.vertices)
    if getattr(visual, "kind", None) == "texture":
        uv = getattr(visual, "uv", None)
        material = getattr(visual, "material", None)
        image = getattr(material, "image", None) if material is not None else None
        if image is None and material is not None:
            image = getattr(material, "baseColorTexture", None)
        if uv is not None and len(uv) == n and image is not None:
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)
            return None, np.asarray(uv, dtype=np.float64), rgb
        main = getattr(material, "main_color", None) if material is not None else None
        if main is not None:
            return np.tile(np.asarray(main[:3], np.float64) / 255.0, (n, 1)), None, None
        return None, None, None
    if getattr(visual, "kind", None) in ("vertex", "face"):
        colours = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
        return colours, None, None
    return None, None, None


def _concatenate(meshes: list) -> MeshData:
    vertices, faces, normals, colours, uvs, images = [], [], [], [], [], []
    offset = 0
    for m in meshes:
        v = np.asarray(m.vertices, dtype=np.float64)
        vertices.append(v)
        faces.append(np.asarray(m.faces, dtype=np.int64) + offset)
        normals.append(vertex_normals(v, np.asarray(m.faces, dtype=np.int64)))
        c, uv, img = _visual_of(m)
        colours.append(c)
        uvs.append(uv)
        images.append(img)
        offset += len(v)
    distinct = {id(i) for i in images if i is not None}
    textured = len(distinct) == 1 and all(u is not None for u in uvs)
    if textured:
        image = next(i for i in images if i is not None)
        return MeshData(np.concatenate(vertices), np.concatenate(faces), np.concatenate(normals), None,
                        np.concatenate(uvs), image)
    if any(c is not None for c in colours) or any(i is not None for i in images):
        filled = []
        for v, c, img in zip(vertices, colours, images):
            if c is None:
                mean = img.reshape(-1, 3).mean(axis=0) / 255.0 if img is not None else np.full(3, 0.7)
                c = np.tile(mean, (len(v), 1))
            filled.append(c)
        return MeshData(np.concatenate(vertices), np.concatenate(faces), np.concatenate(normals),
                        np.concatenate(filled), None, None)
    return MeshData(np.concatenate(vertices), np.concatenate(faces), np.concatenate(normals), None, None, None)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals: the area-weighted mean of the faces' around each vertex (numpy; trimesh's
    own falls back to a slow loop without scipy)."""
    tri = vertices[faces]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 × area
    out = np.zeros_like(vertices, dtype=np.float64)
    for k in range(3):
        np.add.at(out, faces[:, k], face)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.tile([0.0, 0.0, 1.0], (len(out), 1)), where=length > 0)


def _y_up_to_z_up(data: MeshData) -> MeshData:
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # +90° about x
    return MeshData(data.vertices @ turn.T, data.faces, data.normals @ turn.T, data.colors, data.uvs, data.image)


def save_obj(data: MeshData, path: str | Path) -> None:
    """Write `data` as an OBJ (positions, normals, and colours as the common `v x y z r g b`
    extension): how pybullet's TinyRenderer and its collision get a PLY or glTF mesh."""
    path = Path(path)
    with open(path, "w", encoding="ascii") as f:
        f.write("# written by simhost.world.mesh_files\n")
        if data.colors is not None:
            rows = np.hstack([data.vertices, data.colors])
            np.savetxt(f, rows, fmt="v %.6f %.6f %.6f %.4f %.4f %.4f")
        else:
            np.savetxt(f, data.vertices, fmt="v %.6f %.6f %.6f")
        np.savetxt(f, data.normals, fmt="vn %.5f %.5f %.5f")
        one = data.faces + 1
        np.savetxt(f, np.repeat(one, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
