"""Time OpenSim 4.6 and MuJoCo 4.0.1 on the reference harness (shared/reference/README.md):
one muscle on a prescribed slider, 1 s simulated, output every 1 ms. Writes JSON.

OpenSim: Thelen2003Muscle, Millard2012EquilibriumMuscle and DeGrooteFregly2016Muscle, Runge-Kutta-Merson at several
accuracies; each run's error is the max |tendon force − reference| over the 1 ms samples (the
references were integrated at a fixed 1e-5 s step). MuJoCo: the muscle actuator on a slide
joint, mj_step at 1 ms, position and control overwritten before every step.
Run by bench/peers/run.sh, not by CI."""
import csv, json, math, sys, time

import mujoco
import opensim as osim

REF = sys.argv[1]      # folder with the reference CSVs
OUT = sys.argv[2]
REPEATS = 5
osim.Logger.setLevelString("error")


def excitation_fn(scenario):
    if scenario == "isostep":
        f = osim.PiecewiseLinearFunction()
        for t, u in [(0, 0.05), (0.10, 0.05), (0.11, 1), (0.60, 1), (0.61, 0.05), (1, 0.05)]:
            f.addPoint(t, u)
        return f
    return osim.Constant(0.5)


def length_fn(scenario):
    if scenario == "isostep":
        return osim.Constant(0.3)
    # 0.30 + 0.02 sin(2πt): Sine(amplitude, omega, phase, offset)
    return osim.Sine(0.02, 2 * math.pi, 0.0, 0.30)


def build(kind, scenario):
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    body = osim.Body("block", 1.0, osim.Vec3(0), osim.Inertia(1e-3))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), body)
    coord = joint.updCoordinate()
    coord.setName("x")
    coord.setPrescribedFunction(length_fn(scenario))
    coord.setDefaultIsPrescribed(True)
    coord.setDefaultValue(0.3)
    model.addJoint(joint)
    if kind == "thelen":
        m = osim.Thelen2003Muscle("muscle", 1000.0, 0.1, 0.2, 0.0)
        m.set_activation_time_constant(0.015)
        m.set_deactivation_time_constant(0.06)
    elif kind == "millard":
        m = osim.Millard2012EquilibriumMuscle("muscle", 1000.0, 0.1, 0.2, 0.0)
        m.set_activation_time_constant(0.015)
        m.set_deactivation_time_constant(0.06)
    else:
        m = osim.DeGrooteFregly2016Muscle()
        m.setName("muscle")
        m.set_max_isometric_force(1000.0)
        m.set_optimal_fiber_length(0.1)
        m.set_tendon_slack_length(0.2)
        m.set_activation_time_constant(0.015)
        m.set_deactivation_time_constant(0.06)
    m.set_max_contraction_velocity(10.0)
    m.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    m.addNewPathPoint("insertion", body, osim.Vec3(0))
    model.addForce(m)
    ctrl = osim.PrescribedController()
    ctrl.addActuator(m)
    ctrl.prescribeControlForActuator("muscle", excitation_fn(scenario))
    model.addController(ctrl)
    state = model.initSystem()
    m.setActivation(state, 0.05 if scenario == "isostep" else 0.5)
    model.equilibrateMuscles(state)
    return model, state, m


def reference_force(kind, scenario):
    with open(f"{REF}/opensim_{kind}_{scenario}.csv") as f:
        return [float(r["tendon_force"]) for r in csv.DictReader(f)]


def interp(ref, t):
    """Catmull-Rom interpolation of a 1 ms reference at time t (error ~1e-3 N here)."""
    x = t * 1000.0
    i = min(max(int(math.floor(x)), 1), len(ref) - 3)
    u = x - i
    p0, p1, p2, p3 = ref[i - 1], ref[i], ref[i + 1], ref[i + 2]
    return 0.5 * (2 * p1 + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u
                  + (-p0 + 3 * p1 - 3 * p2 + p3) * u ** 3)


def run_opensim(kind, scenario, accuracy):
    """One `integrate(1.0)` call (OpenSim's usual use; it stores a state per step). Its error
    is the max |tendon force − reference| over the stored states, the reference interpolated
    to their times. Also timed: integrating sample by sample to a 1 ms output, which
    restarts the integrator at every sample."""
    ref = reference_force(kind, scenario)
    whole, sampled, err = [], [], 0.0
    for rep in range(REPEATS + 1):
        model, state, m = build(kind, scenario)
        manager = osim.Manager(model)
        manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
        manager.setIntegratorAccuracy(accuracy)
        manager.initialize(state)
        t0 = time.perf_counter()
        manager.integrate(1.0)
        t_whole = time.perf_counter() - t0
        if rep == 0:
            table = manager.getStatesTrajectory() if hasattr(manager, "getStatesTrajectory") else None
            traj = osim.StatesTrajectory.createFromStatesTable(model, manager.getStatesTable())
            steps = traj.getSize()
            for k in range(steps):
                st = traj.get(k)
                model.realizeDynamics(st)
                t = st.getTime()
                if 0.001 <= t <= 0.997:
                    err = max(err, abs(m.getTendonForce(st) - interp(ref, t)))
        model, state, m = build(kind, scenario)
        manager = osim.Manager(model)
        manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
        manager.setIntegratorAccuracy(accuracy)
        manager.initialize(state)
        t0 = time.perf_counter()
        for k in range(1, 1001):
            s = manager.integrate(k * 1e-3)
            m.getTendonForce(s)
        t_sampled = time.perf_counter() - t0
        if rep > 0:
            whole.append(t_whole)
            sampled.append(t_sampled)
    whole.sort()
    sampled.sort()
    return {"seconds_per_sim_s": whole[len(whole) // 2],
            "seconds_per_sim_s_sampled_1ms": sampled[len(sampled) // 2],
            "steps": steps,
            "max_force_error_n": err}


MJCF = """
<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <worldbody>
    <site name="origin" pos="0 0 0"/>
    <body name="block" pos="0 0 0">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.01" mass="1"/>
      <site name="insertion" pos="0 0 0"/>
    </body>
  </worldbody>
  <tendon><spatial name="path"><site site="origin"/><site site="insertion"/></spatial></tendon>
  <actuator>
    <muscle name="m" tendon="path" force="1000" lengthrange="0.275 0.305" range="0.75 1.05"
            timeconst="0.015 0.06"/>
  </actuator>
</mujoco>
"""


def run_mujoco(scenario):
    model = mujoco.MjModel.from_xml_string(MJCF)
    data = mujoco.MjData(model)
    times = []
    for rep in range(REPEATS + 1):
        mujoco.mj_resetData(model, data)
        t0 = time.perf_counter()
        for k in range(1000):
            t = k * 1e-3
            if scenario == "isostep":
                data.qpos[0], data.qvel[0] = 0.3, 0.0
                u = 0.05 if t < 0.10 else (0.05 + 0.95 * (t - 0.10) / 0.01 if t < 0.11 else (1.0 if t < 0.60 else (1.0 - 0.95 * (t - 0.60) / 0.01 if t < 0.61 else 0.05)))
            else:
                data.qpos[0] = 0.30 + 0.02 * math.sin(2 * math.pi * t)
                data.qvel[0] = 0.04 * math.pi * math.cos(2 * math.pi * t)
                u = 0.5
            data.ctrl[0] = u
            mujoco.mj_step(model, data)
        dt = time.perf_counter() - t0
        if rep > 0:
            times.append(dt)
    times.sort()
    # the same loop without mj_step: the Python overhead to subtract
    t0 = time.perf_counter()
    for k in range(1000):
        data.qpos[0] = 0.3
        data.ctrl[0] = 0.5
    overhead = time.perf_counter() - t0
    # MuJoCo's C loop alone: 1000 steps by mujoco.rollout (no Python per step; the slider then
    # moves under the muscle instead of being prescribed, which does not change the cost)
    from mujoco import rollout
    import numpy as np
    state0 = np.zeros((1, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_resetData(model, data)
    data.qpos[0] = 0.3
    mujoco.mj_getState(model, data, state0[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    ctrl = np.full((1, 1000, 1), 0.5)
    c_times = []
    for rep in range(REPEATS + 1):
        t0 = time.perf_counter()
        rollout.rollout(model, data, state0, ctrl)
        if rep > 0:
            c_times.append(time.perf_counter() - t0)
    c_times.sort()
    return {"seconds_per_sim_s": times[len(times) // 2], "python_loop_overhead_s": overhead, "steps": 1000,
            "c_loop_seconds_per_1000_steps": c_times[len(c_times) // 2]}


results = {"opensim": {}, "mujoco": {}, "versions": {"opensim": osim.__version__, "mujoco": mujoco.__version__}}
for kind in ["thelen", "millard", "degroote"]:
    for scenario in ["isostep", "sine"]:
        for acc in [1e-4, 1e-6, 1e-8]:  # the fixed 1e-5 s reference is far tighter
            r = run_opensim(kind, scenario, acc)
            results["opensim"][f"{kind}/{scenario}/acc{acc:g}"] = r
            print(kind, scenario, acc, r, flush=True)
for scenario in ["isostep", "sine"]:
    results["mujoco"][scenario] = run_mujoco(scenario)
    print("mujoco", scenario, results["mujoco"][scenario], flush=True)
with open(OUT + ".tmp", "w") as f:
    json.dump(results, f, indent=1)
import os
os.replace(OUT + ".tmp", OUT)
