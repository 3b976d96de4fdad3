"""Vehicle dynamics models (3DOF, 4DOF, 6DOF) behind one protocol, and the registry that builds them.

``make_model("space_rider_class")`` builds the 6DOF model of a shipped vehicle file;
``make_model("snowflake", dof=4)`` its 4DOF reduction, ``dof=3`` the 3DOF one. A
:class:`~simulator.vehicles.params.VehicleParams` or a path to a ``.toml`` file works too.
"""

from __future__ import annotations

from pathlib import Path

from simulator.dynamics.protocol import StartState, VehicleModel, VehicleTruth

DEFAULT_VEHICLE = "space_rider_class"
SUPPORTED_DOF = (3, 4, 6)


def make_model(vehicle: "str | Path | object" = DEFAULT_VEHICLE, dof: int = 6,
               delta_s: float = 0.0) -> VehicleModel:
    """Build a vehicle model.

    ``vehicle``: a shipped vehicle name (``simulator/vehicles/<name>.toml``), a path to a vehicle
    file, or a ``VehicleParams``. ``dof``: 6 (thesis eqs. 79-82), 4 (eqs. 59-63) or 3 (eqs. 47-50).
    ``delta_s``: the symmetric deflection whose glide fixes the constant airspeeds of the 3DOF
    model (ignored by the others). Unknown ``dof`` is refused.
    """
    from simulator.vehicles.loader import load_vehicle
    from simulator.vehicles.params import VehicleParams

    if dof not in SUPPORTED_DOF:
        raise ValueError(f"dof must be one of {SUPPORTED_DOF}, got {dof!r}")
    params = vehicle if isinstance(vehicle, VehicleParams) else load_vehicle(vehicle)  # type: ignore[arg-type]
    if dof == 6:
        from simulator.dynamics.sixdof import SixDofModel

        return SixDofModel(params)
    if dof == 4:
        from simulator.dynamics.fourdof import FourDofModel, FourDofParams

        return FourDofModel(FourDofParams.from_vehicle(params))
    from simulator.dynamics.sixdof import SixDofModel
    from simulator.dynamics.threedof import ThreeDofModel, ThreeDofParams
    from simulator.trim import SEA_LEVEL_RHO_KGPM3

    glide = SixDofModel(params).glide_trim(delta_s, SEA_LEVEL_RHO_KGPM3)
    return ThreeDofModel(ThreeDofParams(
        v_ha0_mps=glide.horizontal_airspeed_mps, v_va0_mps=glide.sink_mps, k_psi_rad_s=params.k_psi_rad_s,
        t_psi_s=params.t_psi_s, k_psidot_m=params.k_psidot_m,
    ))


__all__ = ["DEFAULT_VEHICLE", "SUPPORTED_DOF", "StartState", "VehicleModel", "VehicleTruth", "make_model"]
