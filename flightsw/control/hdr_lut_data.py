"""Steady heading rate against asymmetric deflection of the space_rider_class vehicle (generated).

Written by ``parafoil-sim hdr-lut --vehicle space_rider_class --write-module FILE`` (simulator/hdr_lut.py)
from the 6DOF model's steady turns at delta_s = 0.0, rho = 1.225 kg/m^3; do not edit,
regenerate (tests/simulator/test_hdr_lut.py compares it with the vehicle file). PCON's
look-up-table conversion (flightsw/control/hdr_conversion.py, thesis Fig. 3-3).
"""

VEHICLE = 'space_rider_class'
DELTA_S = 0.0
RHO_KGPM3 = 1.225
TABLE_DELTA_A_HDR_DEG_S = (
    (-1.0, -6.807816021317767),
    (-0.9, -6.153037073798751),
    (-0.8, -5.490565212829977),
    (-0.7, -4.8209648875347435),
    (-0.6, -4.144903900066539),
    (-0.5, -3.46314103561021),
    (-0.3999999999999999, -2.776512474243686),
    (-0.29999999999999993, -2.0859178266100464),
    (-0.19999999999999996, -1.39230638313637),
    (-0.09999999999999998, -0.6966638992618319),
    (0.0, 0.0),
    (0.10000000000000009, 0.6966638992618327),
    (0.20000000000000018, 1.3923063831363713),
    (0.30000000000000004, 2.0859178266100478),
    (0.40000000000000013, 2.7765124742436877),
    (0.5, 3.46314103561021),
    (0.6000000000000001, 4.14490390006654),
    (0.7000000000000002, 4.820964887534745),
    (0.8, 5.490565212829977),
    (0.9000000000000001, 6.153037073798753),
    (1.0, 6.80781602131777),
)
"""(delta_a (1), steady heading rate (deg/s, positive right)), delta_a increasing."""
