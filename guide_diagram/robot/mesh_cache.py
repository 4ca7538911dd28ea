"""Mesh visuals Drake and Meshcat both display: Wavefront OBJ copies of COLLADA meshes.

The published descriptions ship their visual meshes as COLLADA (``.dae``), which Drake's
illustration (and so its Meshcat) does not read; OBJ it does. :func:`obj_for` converts a
mesh once into a cache folder (``$GUIDE_DIAGRAM_MESH_CACHE``, default
``~/.cache/guide_diagram/meshes``) and returns the OBJ, or None when the file cannot be
converted (the loader then leaves that visual out; the robot keeps its primitive shapes).

The converter reads what these descriptions use (Blender exports): every ``<triangles>``
or ``<polylist>`` of triangles of each ``<instance_geometry>`` in the visual scene, with
the node ``<matrix>`` transforms, the ``<unit meter>`` scale and the up axis; the colour is
the effect's diffuse colour, or its texture image (copied beside the OBJ) with the
texture coordinates. Other COLLADA features are ignored.
"""

import hashlib
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

_NS = {"c": "http://www.collada.org/2005/11/COLLADASchema"}


def cache_dir() -> Path:
    """The folder the OBJ copies are written to."""
    return Path(os.environ.get("GUIDE_DIAGRAM_MESH_CACHE",
                               Path.home() / ".cache" / "guide_diagram" / "meshes"))


def _floats(element: ET.Element | None) -> np.ndarray:
    return np.array((element.text or "").split(), float) if element is not None else np.zeros(0)


def _source(root: ET.Element, ref: str) -> np.ndarray:
    """The (n, stride) array of a ``<source>`` (or of the POSITION of a ``<vertices>``)."""
    sid = ref.lstrip("#")
    node = root.find(f".//c:vertices[@id='{sid}']", _NS)
    if node is not None:
        return _source(root, node.find("c:input[@semantic='POSITION']", _NS).get("source"))
    node = root.find(f".//c:source[@id='{sid}']", _NS)
    stride = int(node.find(".//c:accessor", _NS).get("stride", "1"))
    return _floats(node.find("c:float_array", _NS)).reshape(-1, stride)


def _diffuse(root: ET.Element, material_id: str, folder: Path) -> tuple[list[float], Path | None]:
    """(diffuse RGB, texture image or None) of a material."""
    material = root.find(f".//c:material[@id='{material_id}']", _NS)
    if material is None:
        return [0.6, 0.6, 0.6], None
    effect_id = material.find("c:instance_effect", _NS).get("url").lstrip("#")
    effect = root.find(f".//c:effect[@id='{effect_id}']", _NS)
    color = effect.find(".//c:diffuse/c:color", _NS) if effect is not None else None
    if color is not None:
        return _floats(color)[:3].tolist(), None
    for image in root.iterfind(".//c:image/c:init_from", _NS):
        path = folder / (image.text or "").strip()
        if path.exists():
            return [1.0, 1.0, 1.0], path
    return [0.6, 0.6, 0.6], None


def _node_transforms(root: ET.Element):
    """(geometry id, material symbol map, 4 x 4 transform) of each instance_geometry."""
    def visit(node: ET.Element, X: np.ndarray):
        matrix = node.find("c:matrix", _NS)
        if matrix is not None:
            X = X @ _floats(matrix).reshape(4, 4)
        for inst in node.findall("c:instance_geometry", _NS):
            symbols = {m.get("symbol"): m.get("target", "").lstrip("#")
                       for m in inst.iterfind(".//c:instance_material", _NS)}
            yield inst.get("url").lstrip("#"), symbols, X
        for child in node.findall("c:node", _NS):
            yield from visit(child, X)

    for scene in root.iterfind(".//c:visual_scene", _NS):
        for node in scene.findall("c:node", _NS):
            yield from visit(node, np.eye(4))


def convert(source: Path, target: Path) -> None:
    """Writes ``target`` (OBJ, with an MTL beside it) from the COLLADA file ``source``."""
    root = ET.parse(source).getroot()
    unit = root.find("c:asset/c:unit", _NS)
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    up = root.find("c:asset/c:up_axis", _NS)
    R_up = np.eye(4)
    if up is not None and (up.text or "").strip() == "Y_UP":
        R_up = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    lines, mtl, nv, nt = [f"mtllib {target.stem}.mtl"], [], 0, 0
    for k, (geometry_id, symbols, X) in enumerate(_node_transforms(root)):
        mesh = root.find(f".//c:geometry[@id='{geometry_id}']/c:mesh", _NS)
        if mesh is None:
            continue
        primitives = mesh.findall("c:triangles", _NS) + mesh.findall("c:polylist", _NS)
        for j, prims in enumerate(primitives):
            counts = _floats(prims.find("c:vcount", _NS))
            if counts.size and np.any(counts != 3):
                continue  # only triangles
            inputs = prims.findall("c:input", _NS)
            stride = 1 + max(int(i.get("offset", "0")) for i in inputs)
            p = _floats(prims.find("c:p", _NS)).astype(int).reshape(-1, stride)
            by = {i.get("semantic"): i for i in inputs}
            vertices = _source(root, by["VERTEX"].get("source"))
            ones = np.ones((len(vertices), 1))
            V = (R_up @ X @ np.hstack([vertices, ones]).T).T[:, :3] * scale
            lines += [f"v {a:.6g} {b:.6g} {c:.6g}" for a, b, c in V]
            idx_v = p[:, int(by["VERTEX"].get("offset", "0"))] + 1 + nv
            name = f"m{k}_{j}"
            rgb, image = _diffuse(root, symbols.get(prims.get("material"), ""), source.parent)
            mtl += [f"newmtl {name}", "Kd {:.4g} {:.4g} {:.4g}".format(*rgb)]
            lines.append(f"usemtl {name}")
            if image is not None and "TEXCOORD" in by:
                uv = _source(root, by["TEXCOORD"].get("source"))[:, :2]
                lines += [f"vt {s:.6g} {t:.6g}" for s, t in uv]
                idx_t = p[:, int(by["TEXCOORD"].get("offset", "0"))] + 1 + nt
                nt += len(uv)
                shutil.copyfile(image, target.parent / image.name)
                mtl.append(f"map_Kd {image.name}")
                faces = np.column_stack([idx_v, idx_t]).reshape(-1, 3, 2)
                lines += [" ".join(["f"] + [f"{a}/{b}" for a, b in tri]) for tri in faces]
            else:
                lines += ["f {} {} {}".format(*tri) for tri in idx_v.reshape(-1, 3)]
            nv += len(V)
    if nv == 0:
        raise ValueError(f"{source}: no triangles")
    target.with_suffix(".mtl").write_text("\n".join(mtl) + "\n")
    target.write_text("\n".join(lines) + "\n")


def obj_for(source: Path) -> Path | None:
    """An OBJ file showing the mesh ``source`` (converted once, then cached), or None."""
    source = Path(source)
    if not source.exists():
        return None
    if source.suffix.lower() == ".obj":
        return source
    if source.suffix.lower() != ".dae":
        return None
    digest = hashlib.sha1(str(source.resolve()).encode()).hexdigest()[:12]
    folder = cache_dir() / f"{source.stem}-{digest}"
    target = folder / f"{source.stem}.obj"
    if target.exists():
        return target
    partial = cache_dir() / f".{folder.name}.{os.getpid()}.partial"
    try:
        partial.mkdir(parents=True, exist_ok=True)
        convert(source, partial / target.name)
        partial.replace(folder)  # atomic: a folder is complete or absent
    except (ET.ParseError, ValueError, KeyError, AttributeError, IndexError, OSError):
        shutil.rmtree(partial, ignore_errors=True)
        return target if target.exists() else None
    return target
