"""What a sim trace imports: not what it does not use (joblib, the hardware backend, the tag
tracker, rich under -q, scikit-learn, pydantic: typer below 0.29 checks parameters without it)."""

import subprocess
import sys

PROBE = """
import sys
from selfid_cli.cli.main import main
try:
    main(['trace', sys.argv[1], '-s', sys.argv[2], '--create', '-n', '6', '-q'])
except SystemExit as exc:
    assert exc.code == 0, exc.code
print(' '.join(sorted(m for m in sys.modules if m.startswith(
    ('joblib', 'selfid_cli.plants.hardware', 'selfid_cli.plants.sim.camera', 'sklearn', 'rich', 'pydantic')))))
print('selfid_cli.plants.sim.plant' in sys.modules)
"""


def test_a_sim_trace_imports_only_what_it_uses(tmp_path):
    (tmp_path / "short.yaml").write_text("keypoints:\n  - [1.0, 0.0]\n")
    res = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / "short.yaml"), str(tmp_path / "s")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    loaded, traced = res.stdout.splitlines()[-2:]
    assert loaded == "" and traced == "True", res.stdout
