"""FitDiagnostics: what a batch fit reports about the samples and dwells."""

import numpy as np


def test_dwell_quaternions_are_kept_in_one_hemisphere() -> None:
    from heftkit.estimation import JointPayloadEstimator
    from heftkit.io import read_wrench_log

    root = __import__("pathlib").Path(__file__).resolve().parents[2]
    samples = read_wrench_log(root / "examples" / "data" / "example_log.csv")
    quats = JointPayloadEstimator().fit(samples).estimate_.diagnostics.dwell_quats_wxyz
    assert len(quats) > 1 and np.all(quats[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-9)
