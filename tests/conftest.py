"""Shared fixtures of the foundation's tests.

The admittance parameters are pinned to ANYmal-class numbers (the public ANYmal C
description: 52.1 kg, I_zz 6.26 kg m^2) so the block tests do not depend on the robot model.
"""

from __future__ import annotations

import pytest

from guide_diagram.control.admittance import AdmittanceParams
from guide_diagram.control.tank import TankParams

MASS = 52.1
INERTIA_ZZ = 6.26


@pytest.fixture
def admittance_params() -> AdmittanceParams:
    """The paper's admittance (k_N = 40, derived k_psi, d_N, d_psi) for a 52.1 kg robot."""
    return AdmittanceParams(mass=MASS, inertia_zz=INERTIA_ZZ).resolved()


@pytest.fixture
def tank_params() -> TankParams:
    """The paper's tank: e_min 0.1, e_max 3, e(0) 0.5 [J]."""
    return TankParams()
