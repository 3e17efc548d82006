"""The README's Python example runs as written (with the embedded dataset),
and the commands it names exist: the README stays true."""

import os
import re
import subprocess
import sys

import pytest

import facelinked

HERE = os.path.dirname(os.path.abspath(__file__))
README = os.path.join(HERE, "..", "..", "README.md")

_probe = facelinked.vtkFaceLinkedEGLRenderWindow()
if not _probe.InitializeEGL():
    pytest.exit("no EGL OpenGL context: " + _probe.GetEGLError(), returncode=125)
del _probe


def _blocks(lang):
    text = open(README).read()
    return re.findall(r"```" + lang + r"\n(.*?)```", text, re.DOTALL)


def test_readme_python_example_runs(tmp_path):
    (example,) = _blocks("python")
    script = tmp_path / "example.py"
    script.write_text(example)
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    incomplete, bytes_per_face = r.stdout.split()[-2:]
    assert incomplete == "0" and float(bytes_per_face) > 0


def test_readme_is_short_and_its_links_exist():
    text = open(README).read()
    assert len(text.splitlines()) <= 210
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        if not link.startswith("http"):
            assert os.path.exists(os.path.join(os.path.dirname(README), link)), link
