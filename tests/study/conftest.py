"""Shared fixtures of the study tests."""

import numpy as np
import pytest


@pytest.fixture
def nan_after_02s(monkeypatch):
    """A fault in a run: from t > 0.2 s the road roughness the contacts see is NaN, both where
    the contact kinematics run in Python (Vehicle._contact_state) and where they are compiled
    (FleetKinematics, slot k of the fleet's roughness), so the run must stop there."""
    import vbgen.coupled.coupling as coupling
    import vbgen.coupled.fused as fused
    original = coupling.Vehicle._contact_state
    compiled = fused.FleetKinematics.__call__

    def poisoned(self, t):
        cs = original(self, t)
        if t > 0.2:
            cs.r[:] = np.nan
        return cs

    def poisoned_compiled(self, t, k):
        status = compiled(self, t, k)
        if t > 0.2:
            nct = self.fleet.nct
            self.fleet.r[k * nct: (k + 1) * nct] = np.nan      # the roughness of slot k
        return status
    monkeypatch.setattr(coupling.Vehicle, "_contact_state", poisoned)
    monkeypatch.setattr(fused.FleetKinematics, "__call__", poisoned_compiled)
