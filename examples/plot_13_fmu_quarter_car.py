"""
The mount as an FMU in someone else's car
=========================================

``msrubber export fmu`` writes the MS-rubber mount with its H∞ controller as an FMI 2.0 co-simulation FMU.
Here a quarter car written in a few lines of plain Python (Newmark's average acceleration, the paper's
masses and tire) uses it through fmpy, as CarMaker, Simulink or Chrono would: each step the master tries
a device force, hands the FMU the deflection that it gives, and repeats (the secant method) with the FMU's
state restored, until the force and the deflection agree. The body acceleration equals msrubber's own
simulation of the paper's bump.
"""

import shutil
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from msrubber import get_parameter_set
from msrubber.export.c_library import MountLaw
from msrubber.export.fmu import write_fmu
from msrubber.roads import bump_road
from msrubber.simulation.vehicle import VehicleSimulation
from msrubber.vehicle import WANG2021_QUARTER_CAR as car

folder = Path(tempfile.mkdtemp())
path = write_fmu(get_parameter_set("wang2021-round3"), folder / "mount.fmu", law=MountLaw("hinf")).path
md = read_model_description(str(path))
vr = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(folder / "x")),
                modelIdentifier="msrubber_mount")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
names = [vr[n] for n in ("deflection", "deflection_velocity", "tire_deflection", "body_velocity", "wheel_velocity")]

road = bump_road()
zg, dt = road.elevation_m, road.dt
M, K = np.diag([car.m_s, car.m_t]), np.array([[0.0, 0.0], [0.0, car.k_t]])
ell = np.array([1.0, -1.0])  # deflection = body - wheel; the device's force acts as -ell F
Ainv = np.linalg.inv(4 / dt**2 * M + K)
q, v, a = (np.zeros((zg.size, 2)) for _ in range(3))
force = 0.0
for k in range(1, zg.size):
    rhs = M @ (4 / dt**2 * (q[k - 1] + dt * v[k - 1]) + a[k - 1]) + [0.0, car.k_t * zg[k]]
    saved = fmu.getFMUstate()

    def residual(f):  # the FMU's force at the deflection that force f gives, minus f
        qk = Ainv @ (rhs - ell * f)
        vk = 2 / dt * (qk - q[k - 1]) - v[k - 1]
        fmu.setFMUstate(saved)
        fmu.setReal(names, [ell @ qk, ell @ vk, qk[1] - zg[k], vk[0], vk[1]])
        fmu.doStep(currentCommunicationPoint=(k - 1) * dt, communicationStepSize=dt)
        return fmu.getReal([vr["force"]])[0] - f

    f0, g0 = force, residual(force)
    f1 = f0 + g0
    g1 = residual(f1)
    while abs(g1) > 1e-10:
        f0, g0, f1 = f1, g1, f1 - g1 * (f1 - f0) / (g1 - g0)
        g1 = residual(f1)
    fmu.freeFMUstate(saved)
    force = f1 + g1
    q[k] = Ainv @ (rhs - ell * force)
    v[k] = 2 / dt * (q[k] - q[k - 1]) - v[k - 1]
    a[k] = 4 / dt**2 * (q[k] - q[k - 1] - dt * v[k - 1]) - a[k - 1]
fmu.terminate()
fmu.freeInstance()
shutil.rmtree(folder, ignore_errors=True)

own = VehicleSimulation("quarter", "hinf", road, speed=25.0).run()
print(f"RMS body acceleration: FMU in a plain-Python car {np.sqrt(np.mean(a[:, 0] ** 2)):.9f} m/s², "
      f"msrubber {own.to_dict()['rms']['body_acceleration']:.9f} m/s²")
fig, ax = plt.subplots(figsize=(8, 3.2))
ax.plot(own.time_s, own.body_acceleration, lw=2.5, label="msrubber simulate (hinf)")
ax.plot(road.time_s, a[:, 0], "--", lw=1.2, label="the FMU in a plain-Python quarter car (fmpy)")
ax.set_xlim(0, 1.0)
ax.set_xlabel("time [s]")
ax.set_ylabel("body acceleration [m/s²]")
ax.legend()
ax.grid(True, alpha=0.3)
fig.tight_layout()
