"""The trackers' heading model of the space_rider_class vehicle (generated).

Written by ``parafoil-sim tracker-model --vehicle space_rider_class --write-module FILE`` (simulator/tracker_model.py):
a (phi, psi, p, r) model fitted to the 9-state linearisation about the straight glide at
delta_s = 0, rho = 1.225 kg/m^3; do not edit, regenerate
(tests/simulator/test_tracker_model.py compares it with the vehicle file). Continuous time,
x' = A x + B delta_a; angles rad, rates rad/s, delta_a in [-1, 1] (positive turns right).
"""

VEHICLE = 'space_rider_class'
RHO_KGPM3 = 1.225
STATE_NAMES = ('phi', 'psi', 'p', 'r')
A = (
    (3.7825863047260405e-07, 0.0, 0.9999937531023455, -0.09430849071067454),
    (0.0, 0.0, 0.0, 1.0044364695146606),
    (-0.1448625793436651, 0.0, 0.060313938573035956, 0.4262370567284705),
    (0.06172236016744056, 0.0, -1.9101217205128136, -1.1151010807604562),
)
B = (8.545555338660901e-07, 0.0, -0.028878512683156537, 0.14684865908074063)
