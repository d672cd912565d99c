#!/usr/bin/env bash
# Copies into robots/example-robot-data/ the files of the example-robot-data 6.0.0 wheel (PyPI,
# BSD 2-Clause; each description's README names its upstream and licence) that the shipped
# robot files and `safezones robot fit-capsules` read: each URDF, and for each of its links the
# collision meshes (a link without collision geometry: its visual meshes, which the fitter then
# encloses). Files are copied unchanged. Needs pip and python3; run from the repository root.
set -euo pipefail
version=6.0.0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pip download --quiet --no-deps "example-robot-data==$version" -d "$work"
python3 -m zipfile -e "$work"/example_robot_data-$version-*.whl "$work/x"
src="$work/x/cmeel.prefix/share/example-robot-data/robots"
dst=robots/example-robot-data
cp "$src/../../doc/example-robot-data/LICENSE" "$dst/LICENSE" 2>/dev/null || true
python3 - "$src" "$dst" <<'PY'
import os, shutil, sys, xml.etree.ElementTree as ET
src, dst = sys.argv[1:]
urdfs = [
    "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf",
    "ur_description/urdf/ur3_robot.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "kinova_description/robots/kinova.urdf",
    "z1_description/urdf/z1.urdf",
]
prefix = "package://example-robot-data/robots/"
copied = set()
def copy(rel):
    if rel in copied:
        return
    copied.add(rel)
    os.makedirs(os.path.dirname(os.path.join(dst, rel)), exist_ok=True)
    shutil.copyfile(os.path.join(src, rel), os.path.join(dst, rel))
for u in urdfs:
    copy(u)
    copy(u.split("/")[0] + "/README.md")
    for link in ET.parse(os.path.join(src, u)).getroot().iter("link"):
        elements = link.findall("collision") or link.findall("visual")
        for e in elements:
            for mesh in e.iter("mesh"):
                name = mesh.get("filename")
                assert name.startswith(prefix), name
                copy(name[len(prefix):])
print("\n".join(sorted(copied)))
PY
