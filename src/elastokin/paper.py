"""Numbers printed in Hou, Luo & Zhang's paper, for tests and the reproduction report.

Table II lists, for five platform poses, the actuator inputs of their linear
elastokinematic model and of their (small-deflection) ANSYS FEA model.
"""

import numpy as np

#: Table II poses: (x, y, z, rx, ry, rz), mm and degrees.
TABLE2_POSES = np.array(
    [
        [6.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 6.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 6.0, 0.0, 0.0, 0.0],
        [3.0, 3.0, 3.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 3.0, 3.0, 3.0],
    ]
)
TABLE2_POSES.setflags(write=False)

#: Table II, "Elastokinematic model" rows: s1..s6, mm.
TABLE2_ELASTOKINEMATIC = np.array(
    [
        [5.9999, 0.5819, 6.0, 6.0, -0.5819, 5.9999],
        [4.2856, 5.9999, -2.7290, 2.7290, 5.9999, -4.2856],
        [-8.1883, -6.6944, 7.3200, 7.3200, 6.6944, -8.1883],
        [1.0486, -0.0563, 5.2955, 8.0245, 6.0563, -3.2369],
        [1.6990, -1.8456, 1.1017, 0.2602, -1.0025, 0.8555],
    ]
)
TABLE2_ELASTOKINEMATIC.setflags(write=False)

#: Table II, "FEA model" rows: s1..s6, mm.
TABLE2_FEA = np.array(
    [
        [6.0, 0.58211, 6.0, 6.0, -0.58211, 6.0],
        [4.2858, 6.0, -2.7288, 2.7288, 6.0, -4.2858],
        [-8.1884, -6.6944, 7.3199, 7.3199, 6.6945, -8.1884],
        [1.0487, -0.0561, 5.2956, 8.0243, 6.0562, -3.2371],
        [1.6992, -1.8455, 1.1018, 0.26027, -1.0027, 0.85546],
    ]
)
TABLE2_FEA.setflags(write=False)

#: Section IV-B: centre-point displacement reached in the FEA forward check, mm.
FORWARD_CHECK = {
    "x": {"commanded": 6.0, "fea_inputs": 5.9957, "elastokinematic_inputs": 5.9954},
    "y": {"commanded": 6.0, "fea_inputs": 5.991, "elastokinematic_inputs": 5.9906},
}

#: Section IV-B: max circular-track errors (radius 6 mm, xy-plane), µm.
CIRCLE_MAX_ERROR_UM = {
    "elastokinematic": {"x": 4.6, "y": 9.5},
    "fea": {"x": 4.4, "y": 9.0},
}

#: Section V: laser-interferometer readings for commanded moves, mm.
EXPERIMENT = [
    {"axis": "x", "commanded": 1.0, "measured": 0.998437},
    {"axis": "x", "commanded": 6.0, "measured": 6.019799},
    {"axis": "y", "commanded": 1.0, "measured": 1.003296},
    {"axis": "y", "commanded": 6.0, "measured": 6.010391},
]
