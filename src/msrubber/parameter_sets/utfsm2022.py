"""The MR damper of the UTFSM data set, identified by msrubber with the Bouc-Wen model of Spencer et al. (1997).

Data: a magnetorheological damper on a uniaxial MTS press, sinusoidal displacement at six amplitude and
frequency pairs (2 mm / 5 Hz to 25 mm / 0.1 Hz) at five coil currents (0 to 1 A), 30 records; measured by
María Quiroz for a master's thesis on real-time hybrid simulation, UTFSM, Chile (2022); repository
DanielMaurelE/vRTHS_AMBC_MRdamper, commit 08753ffd7abd5b19053f7e79149c3a68f49bf73c, MIT licence (the
shared data's PROVENANCE.md; decimated copies of the 30 records are in tests/data/mr-damper-utfsm).

Identification: ``msrubber records import`` of the 30 raw files, then ``msrubber fit-records *.csv --model
bouc-wen --units force`` (msrubber 0.1.0, 2026-12-18, default options: A = 301 and n = 2 held, 8 starts).
Relative RMS force error 13.2 % overall (7.7 % to 20 % per record); k0 and the ratio
gamma/beta ran to the bounds of the search (the records do not determine them; docs/interpretations.md
D3). Values rounded to six significant digits. The command is the coil current [A], 0 to 1 A.
"""

from ..mrdamper.parameters import BoucWenParameters

SOURCE = ("UTFSM MR damper (DanielMaurelE/vRTHS_AMBC_MRdamper, measured by M. Quiroz, 2022), Bouc-Wen identified "
          "by msrubber fit-records from its 30 records")

#: the coil current range of the records [A]
COMMAND_MAX_A = 1.0

damper = BoucWenParameters(
    alpha_a=3648.0, alpha_b=25747.4, c0a=1038.98, c0b=7445.85, c1a=13840.3, c1b=107418.0, k0=0.000606789,
    k1=1072.75, f0=0.52049, gamma=130378.0, beta=130378.0, A=301.0, n=2.0, command_unit="A", source=SOURCE,
)
