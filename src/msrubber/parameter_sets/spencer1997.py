"""The MR damper of Spencer, Dyke, Sain & Carlson (1997), identified with the modified Bouc-Wen model.

Source: Spencer BF Jr, Dyke SJ, Sain MK, Carlson JD (1997) Phenomenological model for magnetorheological
dampers. J. Eng. Mech. 123(3):230-238, doi:10.1061/(ASCE)0733-9399(1997)123:3(230), Table 1 (the
Lord prototype damper, command in volts), converted from cm to m. Their eta = 190 1/s is the actuator
lag tau_b = 1/190 s here; f0 = -k1 x0 with x0 = 14.3 cm.
"""

from ..mrdamper.parameters import BoucWenParameters

SOURCE = "Spencer et al. (1997) J. Eng. Mech. 123(3):230-238, Table 1 (cm converted to m)"

#: Spencer's first-order filter eta [1/s] as the actuator's lag [s]
TAU_B_S = 1.0 / 190.0

#: the command range of the identification, 0 to 2.25 V (Spencer et al. 1997, Sec. "Experimental setup";
#: Dyke, Spencer, Sain & Carlson 1996, Smart Mater. Struct. 5:565-575)
COMMAND_MAX_V = 2.25

damper = BoucWenParameters(
    alpha_a=140.0e2, alpha_b=695.0e2, c0a=21.0e2, c0b=3.50e2, c1a=283.0e2, c1b=2.95e2, k0=46.9e2, k1=5.00e2,
    f0=-5.00e2 * 0.143, gamma=363.0e4, beta=363.0e4, A=301.0, n=2.0, command_unit="V", source=SOURCE,
)
