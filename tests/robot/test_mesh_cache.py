"""COLLADA -> OBJ conversion of the published meshes (so Drake and Meshcat display them)."""

from __future__ import annotations

import numpy as np

from guide_diagram.robot import mesh_cache

DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_effects><effect id="e"><profile_COMMON><technique sid="c"><lambert>
    <diffuse><color>0.8 0.1 0.1 1</color></diffuse></lambert></technique></profile_COMMON>
  </effect></library_effects>
  <library_materials><material id="m"><instance_effect url="#e"/></material></library_materials>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1000 0 0 0 1000 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3"/></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles material="mat" count="1"><input semantic="VERTEX" source="#v" offset="0"/>
      <p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node>
    <matrix>1 0 0 0 0 1 0 0 0 0 1 2000 0 0 0 1</matrix>
    <instance_geometry url="#g"><bind_material><technique_common>
      <instance_material symbol="mat" target="#m"/></technique_common></bind_material>
    </instance_geometry></node></visual_scene></library_visual_scenes>
</COLLADA>
"""


def test_converts_a_triangle_with_its_transform_unit_and_colour(tmp_path, monkeypatch):
    monkeypatch.setenv("GUIDE_DIAGRAM_MESH_CACHE", str(tmp_path / "cache"))
    source = tmp_path / "tri.dae"
    source.write_text(DAE)
    obj = mesh_cache.obj_for(source)
    assert obj is not None and obj.suffix == ".obj"
    lines = obj.read_text().splitlines()
    V = np.array([line.split()[1:] for line in lines if line.startswith("v ")], float)
    assert np.allclose(V, [[0, 0, 2], [1, 0, 2], [0, 1, 2]])  # mm -> m, node matrix
    assert "f 1 2 3" in lines
    assert "Kd 0.8 0.1 0.1" in obj.with_suffix(".mtl").read_text()
    assert mesh_cache.obj_for(source) == obj  # cached


def test_unreadable_or_other_formats_give_none(tmp_path, monkeypatch):
    monkeypatch.setenv("GUIDE_DIAGRAM_MESH_CACHE", str(tmp_path / "cache"))
    bad = tmp_path / "bad.dae"
    bad.write_text("<COLLADA")
    assert mesh_cache.obj_for(bad) is None
    assert mesh_cache.obj_for(tmp_path / "absent.dae") is None
    stl = tmp_path / "x.stl"
    stl.write_text("solid")
    assert mesh_cache.obj_for(stl) is None
