"""The documentation builds offline with warnings as errors, and its generated tables are the
registries' contents (the reference: `rodstab.model.ENDS`, `LOADS`, `rodstab.drag.DRAG_LAWS`
and the scene files on disk)."""
import subprocess
import sys
from pathlib import Path

from rodstab.drag import DRAG_LAWS
from rodstab.model import ENDS, LOADS
from rodstab.scene import shipped_scenes

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_docs_build_without_warnings(tmp_path):
    out = tmp_path / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q",
                           "-b", "html", "-d", str(tmp_path / "doctrees"), str(DOCS), str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    scene_page = (out / "scene_format.html").read_text()
    for kind in ENDS:
        assert f"<code class=\"docutils literal notranslate\"><span class=\"pre\">{kind}</span>" \
            in scene_page
    for key in LOADS:
        assert f"loads.{key}" in scene_page
    for law in DRAG_LAWS:
        assert f"<span class=\"pre\">{law}</span>" in scene_page
    commands_page = (out / "commands.html").read_text()
    assert all(name in commands_page for name in shipped_scenes())
    api = (out / "api.html").read_text()
    assert "rodstab.stability.critical_load" in api and "rodstab.orbit.periodic_orbit" in api
