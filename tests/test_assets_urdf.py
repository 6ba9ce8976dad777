"""The one-link URDF cpsdsl writes around a mesh (assets.mesh_urdf) names the mesh's file as it
is, whatever characters its path has: PyBullet reads the attribute back through an XML parser."""

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from cpsdsl.assets import mesh_urdf

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("name", ["plain.obj", "it's.obj", 'a "quoted" name.obj', "a&b<c>d.obj",
                                  "tab\there.obj", "new\nline\r.obj", "ünïcode ✓.obj"])
def test_a_mesh_file_name_reaches_the_urdf_as_it_is(name):
    mesh = Path("/meshes") / name
    text = mesh_urdf("thing", mesh, 0.5, 0.2, (1e-4, 1e-4, 1e-4), (0.0, 0.0, 0.01), (1.0, 0.0, 0.0, 1.0))
    files = {el.get("filename") for el in ET.fromstring(text).iter("mesh")}
    assert str(mesh) in files
