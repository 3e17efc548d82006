"""Run by the paraview GUI (facelinked-paraview --script=... --exit, under
Xvfb): the launcher has loaded the plugin, a .vtu with appended data reads
whole, and the Face-Linked Volume representation is offered for it. Writes
'ok' to the file named by FACELINKED_GUI_RESULT, else what failed."""

import os

import paraview.simple as ps

result = os.environ["FACELINKED_GUI_RESULT"]
try:
    assert hasattr(ps, "FaceLinkedGrid"), "the launcher did not load the FaceLinked plugin"
    reader = ps.XMLUnstructuredGridReader(FileName=[os.environ["FACELINKED_MESH"]])
    reader.UpdatePipeline()
    cells = reader.GetDataInformation().GetNumberOfCells()
    assert cells == 16785, f"the appended .vtu read {cells} cells, not 16785"
    display = ps.Show(reader)
    available = display.GetProperty("Representation").Available
    assert "Face-Linked Volume" in available, available
    with open(result, "w") as f:
        f.write("ok\n")
except Exception as e:  # report to the driver, which fails the test
    with open(result, "w") as f:
        f.write(f"failed: {e!r}\n")
