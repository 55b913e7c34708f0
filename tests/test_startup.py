"""What a sim trace imports: not what it does not use (joblib's parallel machinery, the hardware
backend, the tag tracker, scikit-learn), and the session's files it writes without joblib's
package read back with it."""

import subprocess
import sys

PROBE = """
import sys
from selfid_cli.cli.main import main
try:
    main(['trace', sys.argv[1], '-s', sys.argv[2], '--create', '-n', '6', '-q'])
except SystemExit as exc:
    assert exc.code == 0, exc.code
loaded = sorted(m for m in sys.modules if m.startswith(('joblib', 'selfid_cli.plants.hardware', 'sklearn')))
print(' '.join(loaded))
import joblib  # the real package after the bare one: its parallel machinery works, and it reads the files
from selfid_cli.core.model import ManipulationModel
assert joblib.Parallel(n_jobs=1)(joblib.delayed(abs)(-1) for _ in range(2)) == [1, 1]
assert isinstance(joblib.load(sys.argv[2] + '/model.joblib'), ManipulationModel)
print(sorted(joblib.load(sys.argv[2] + '/dataset.joblib')))
"""


def test_a_sim_trace_imports_only_what_it_uses(tmp_path):
    (tmp_path / "short.yaml").write_text("keypoints:\n  - [1.0, 0.0]\n")
    res = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / "short.yaml"), str(tmp_path / "s")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    loaded, arrays = res.stdout.strip().splitlines()[-2:]
    assert loaded.split() == ["joblib.backports", "joblib.compressor", "joblib.numpy_pickle",
                              "joblib.numpy_pickle_compat", "joblib.numpy_pickle_utils"]
    assert arrays == "['U', 'dZ', 'phase']"
