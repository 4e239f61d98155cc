"""Read an mca VTK series with an independent reader (meshio) and print what it found.

Usage: python3 vtk_readback.py SERIES.pvd
Prints lines "key value" for the Rust test to compare with the simulation's own numbers.
"""
import sys
import os
import xml.etree.ElementTree as ET

import meshio

pvd = sys.argv[1]
root = ET.parse(pvd).getroot()
sets = root.find("Collection").findall("DataSet")
print("frames", len(sets))
last = os.path.join(os.path.dirname(pvd), sets[-1].get("file"))
print("time", float(sets[-1].get("timestep")))
m = meshio.read(last)
print("points", len(m.points))
ncell = {c.type: len(c.data) for c in m.cells}
print("vertices", ncell.get("vertex", 0))
print("lines", ncell.get("line", 0))
print("x_sum", float(m.points[:, 0].sum()))
print("von_mises_sum", float(m.point_data["von_mises"].sum()))
print("stress_xx_sum", float(m.point_data["stress"][:, 0].sum()))
print("bonds_sum", float(m.point_data["bonds"].sum()))
print("body_max", float(m.point_data["body"].max()))
print("scene_index_first", float(m.point_data["scene_index"].ravel()[0]))
print("scene_index_sum", float(m.point_data["scene_index"].sum()))
