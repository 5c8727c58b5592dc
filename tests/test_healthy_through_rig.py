"""A healthy multi-body bearing does not look like a spalled one to the diagnostics.

The model's housing acceleration goes through the rig (bearing_sim.rig: housing modes, gear
mesh, shaft lines, structural and sensor noise) and the diagnostic node's offline pipeline
(bearing_diag.dsp.analysis.diagnose_recording: kurtogram band, squared envelope spectrum,
harmonic search). Before the light-load traction and the film lag, the healthy model's
ball-cage transients gave BPFO detections at 600 rpm (5 of 57 window-channels in 6 s,
fundamental up to 10.3 dB over its floor against the 8 dB threshold).
"""

import math

import numpy as np
import pytest

from bearing_diag.dsp.analysis import diagnose_recording
from bearing_diag.dsp.detection import DetectionConfig
from bearing_sim.model import BearingModel, Defect, ModelConfig
from bearing_sim.rig.chain import RigChain, RigConfig


def _diagnose(defect, rpm=600.0, dur_s=6.0):
    w = rpm * 2 * math.pi / 60
    m = BearingModel(ModelConfig(output_rate_hz=51200.0, defect=defect))
    rig = RigChain(RigConfig())
    m.advance(int(0.5 * 51200), [0.0], [w])          # settling
    blocks = []
    for _ in range(int(round(dur_s / 0.1))):
        b = m.advance(5120, [0.0], [w])
        blocks.append(rig.process(b.accel_m_s2, np.full(5120, w))['triaxial'])
    res = diagnose_recording(np.concatenate(blocks, axis=1), 25600.0,
                             m.bearing.fault_orders(), rpm / 60)
    bpfo = [d for _, dets in res for d in dets if d.fault_type == 'BPFO']
    assert len(bpfo) > 30
    return bpfo


@pytest.mark.parametrize('defect', [None, Defect(kind='outer_race')], ids=['healthy', 'spall'])
def test_bpfo_detection_only_with_a_spall(defect):
    """Healthy: no window-channel detects BPFO and every fundamental stays below the
    detector's SNR threshold (measured max 4.1 dB). Spall (the positive control, seed's
    2 mm): BPFO is detected in at least a quarter of the window-channels (measured 24 of 57:
    the two radial channels once persistence is reached; the axial one sees little of a
    radial spall) and its best fundamental stands >= 10 dB over the threshold."""
    bpfo = _diagnose(defect)
    thr = DetectionConfig().snr_db
    if defect is None:
        assert not any(d.detected for d in bpfo)
        assert max(d.evidence.fundamental.snr_db for d in bpfo) < thr
    else:
        assert sum(d.detected for d in bpfo) >= len(bpfo) / 4
        assert max(d.evidence.fundamental.snr_db for d in bpfo) >= thr + 10.0
