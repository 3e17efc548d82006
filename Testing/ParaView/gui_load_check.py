"""Run by the paraview GUI (paraview --script=... --exit, under Xvfb):
the plugin loads in the GUI and its representation is offered for an
unstructured grid. Writes 'ok' to the file named by FACELINKED_GUI_RESULT."""

import os

from paraview.simple import LoadPlugin, Show, XMLUnstructuredGridReader

result = os.environ["FACELINKED_GUI_RESULT"]
try:
    LoadPlugin(os.environ["FACELINKED_PLUGIN"], ns=globals())
    reader = XMLUnstructuredGridReader(FileName=[os.environ["FACELINKED_MESH"]])
    display = Show(reader)
    available = display.GetProperty("Representation").Available
    assert "Face-Linked Volume" in available, available
    assert "FaceLinkedGrid" in globals()
    with open(result, "w") as f:
        f.write("ok\n")
except Exception as e:  # report to the driver, which fails the test
    with open(result, "w") as f:
        f.write(f"failed: {e!r}\n")
