"""The controller's model code imports only numpy, cv2, msgpack and the stdlib."""

import json
import subprocess
import sys

import pytest

MODULES = ["controller.settings", "controller.vision", "controller.mushroom_body",
           "controller.memory_consolidation", "controller.memory_store",
           "controller.central_complex", "controller.agent", "controller.bench"]


def test_no_forbidden_imports():
    code = (
        "import sys, json\n"
        + "".join(f"import {m}\n" for m in MODULES)
        + "print(json.dumps(sorted(m.split('.')[0] for m in sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=".")
    loaded = set(json.loads(out.stdout))
    assert not loaded & {"pybullet", "matplotlib", "simhost", "zenoh", "psutil"}


def test_bench_smoke(tmp_path):
    from controller import bench

    path = tmp_path / "out" / "bench.json"
    assert bench.main(["--steps", "60", "--naive-steps", "2", "--growth-steps", "60",
                       "--json", str(path)]) == 0
    result = json.loads(path.read_text())
    assert result["fast"]["n"] == 60 and result["arena_bytes"] <= 4 * 1024 * 1024
    assert result["ratio_p50"] > 1.0
    assert set(result["stages_p50_us"]) == {"vision", "pn_to_kc", "kwta", "mbon", "cx"}


@pytest.mark.parametrize("module", MODULES)
def test_modules_have_docstrings(module):
    mod = __import__(module, fromlist=["_"])
    assert mod.__doc__ and len(mod.__doc__) > 40
