"""The plant and controller as one system: target/fmu/PneumaticRobotSystem.ssp (docs/model.md §11) in libcosim
(the Open Simulation Platform's co-simulation engine, through libcosimpy) and in fmpy's SSP support.

libcosim moves values between the slaves only between steps (a Jacobi master): the controller samples
at t_k with the plant's measurement of t_k, as in the closed-loop FMU, but the plant receives the
flows of that sample one communication step later. These tests measure what that costs against the
closed-loop FMU, which applies each sample's flows at once.

Every metric is computed from outputs every 1 ms on [0.5 s, end] (docs/model.md §5), as in test_closed_loop.py.
"""

import shutil
import zipfile

import numpy as np
import pytest
from conftest import (CLOSED_LOOP, CONTROLLER, FLOWS, FMU_DIR, MEASURED, PLANT, S1_TARGETS, SIGNALS, Slave,
                      assert_documented, assert_physical, metrics, run_closed_loop)
from fmpy import read_model_description, simulate_fmu
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv
from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave
from lxml import etree

SSP = FMU_DIR / "PneumaticRobotSystem.ssp"
TS = 1e-4  # ctrl.Ts, the controller's sample period and the SSP's default step
NS = 1_000_000_000  # libcosim counts time in nanoseconds
OUTPUT_INTERVAL = 1e-3
# The plant's instance name in the SSD. Not "plant": OMSimulator reads a parameter `plant.x` of the
# set bound to a component `plant` as that component's variable `x` and skips the set.
PLANT_COMPONENT = "wrist"
_, S1_ANGLE_TARGET, S1_FORCE_TARGET, S1_FRICTION_TARGET = S1_TARGETS["noise on"]

# libcosim's bundled FMI Library reports the FMUs' independent variable `time` (which FMI 2.0 forbids a
# start value) as "Start attribute is required" (modelon-community/fmi-library#21, fixed upstream in #129);
# warnings and that false error would only clutter the test output.
log_output_level(CosimLogLevel.FATAL)


@pytest.fixture(scope="session", autouse=True)
def ssp_built():
    if not SSP.is_file():
        pytest.fail(f"{SSP} not found: build it with `cargo xtask fmu`", pytrace=False)


def variables(execution, slave):
    return {v.name.decode(): v for v in execution.slave_variables(slave)}


def set_initial_values(execution, start_values):
    """Start values by variable name, applied to every slave that has the variable."""
    setters = {CosimVariableType.REAL.value: execution.real_initial_value,
               CosimVariableType.INTEGER.value: execution.integer_initial_value,
               CosimVariableType.BOOLEAN.value: execution.boolean_initial_value}
    for info in execution.slave_infos():
        slave_variables = variables(execution, info.index)
        for name, value in start_values.items():
            if name in slave_variables:
                v = slave_variables[name]
                assert setters[v.type](info.index, v.reference, value), name


def simulate_in_libcosim(execution, stop_time, step, signals, output_interval=OUTPUT_INTERVAL):
    """Runs `execution` to `stop_time` and returns {"time", signal: array} every `output_interval`.

    Each signal is read from the slave that has it as an output (a system has one source per signal)."""
    steps = int(round(stop_time / step))
    observer = CosimObserver.create_time_series(buffer_size=steps + 1)
    execution.add_observer(observer)
    sources = {}
    for info in execution.slave_infos():
        for name, v in variables(execution, info.index).items():
            if name in signals and v.causality == CosimVariableCausality.OUTPUT.value:
                assert name not in sources, f"{name} is an output of two slaves"
                sources[name] = (info.index, v.reference)
    assert set(sources) == set(signals), set(signals) - set(sources)
    for slave, reference in sources.values():
        assert observer.start_time_series(slave, reference, CosimVariableType.REAL)
    assert execution.simulate_until(int(round(stop_time * NS)))
    every = int(round(output_interval / step))
    result = {}
    for name, (slave, reference) in sources.items():
        times, step_numbers, values = observer.time_series_real_samples(slave, reference, from_step=1,
                                                                        sample_count=steps)
        assert len(values) == steps, f"{name}: {len(values)} samples for {steps} steps"
        result["time"] = np.array(times[every - 1::every]) / NS
        result[name] = np.array(values[every - 1::every])
    return result


def run_ssp_in_libcosim(stop_time, start_values=None, step=None, ssp=SSP, signals=SIGNALS):
    """The SSP in libcosim at its default step (the DefaultExperiment's, ctrl.Ts) or at `step` (s)."""
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=None if step is None else int(round(step * NS)))
    assert execution.num_slaves() == 2
    set_initial_values(execution, start_values or {})
    return simulate_in_libcosim(execution, stop_time, step or TS, signals)


def closed_loop_reference(stop_time, start_values=None):
    """The closed-loop FMU's outputs every 1 ms from the first step on (libcosim records after each step)."""
    result = run_closed_loop(stop_time, start_values)
    return {name: result[name][1:] for name in ("time", *SIGNALS)}


def max_angle_difference(a, b, t_from=0.0):
    assert np.allclose(a["time"], b["time"])
    late = a["time"] >= t_from - 1e-9
    return max(float(np.max(np.abs(a[f"phi[{j}]"][late] - b[f"phi[{j}]"][late]))) for j in (1, 2))


def format_metrics(m):
    return f"angle {m[0]:.3e} rad, force {m[1]:.3f} N, friction {100 * m[2]:.2f} %"


@pytest.fixture(scope="module")
def s1_closed_loop():
    return closed_loop_reference(5.0)


@pytest.fixture(scope="module")
def s1_in_libcosim():
    return run_ssp_in_libcosim(5.0)


# ---- the package ------------------------------------------------------------------------------------


def test_no_parameter_of_any_set_begins_with_a_component_name_and_a_dot():
    ssd = read_ssd(str(SSP))
    names = [c.name for c in ssd.system.elements]
    with zipfile.ZipFile(SSP) as archive:
        for component in ssd.system.elements:
            (binding,) = component.parameterBindings
            root = etree.fromstring(archive.read(binding.source))
            parameters = [q.get("name") for q in root.iter("{*}Parameter")]
            assert len(parameters) > 10, binding.source
            clashes = [(q, n) for q in parameters for n in names if q.lower().startswith(n.lower() + ".")]
            assert clashes == [], f"{binding.source}: {clashes[:3]}"


def test_the_ssp_passes_fmpy_schema_validation_and_describes_the_closed_loop():
    ssd = read_ssd(str(SSP), validate=True)  # raises on any SSP 1.0 schema violation
    components = {c.name: c for c in ssd.system.elements}
    assert {name: c.source for name, c in components.items()} == {
        PLANT_COMPONENT: "resources/PneumaticRobotPlant.fmu", "controller": "resources/PneumaticRobotController.fmu"}
    connections = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert connections == ({(PLANT_COMPONENT, n, "controller", n) for n in MEASURED}
                           | {("controller", n, PLANT_COMPONENT, n) for n in FLOWS})
    with zipfile.ZipFile(SSP) as archive:
        ssd_root = etree.fromstring(archive.read("SystemStructure.ssd"))
    for name, fmu in [(PLANT_COMPONENT, PLANT), ("controller", CONTROLLER)]:
        # Each connector's kind and unit agree with the packed FMU's own model description.
        md = read_model_description(str(fmu))
        by_name = {v.name: v for v in md.modelVariables}
        connectors = ssd_root.findall(f".//{{*}}Component[@name='{name}']/{{*}}Connectors/{{*}}Connector")
        assert len(connectors) == len([v for v in md.modelVariables if v.causality not in ("independent", "local")])
        for connector in connectors:
            v = by_name[connector.get("name")]
            assert connector.get("kind") == v.causality
            typed = connector[0]
            assert etree.QName(typed).localname == v.type
            assert typed.get("unit") == v.unit
        # The parameter set holds every parameter at the FMU's start value.
        (binding,) = components[name].parameterBindings
        parameters = {p.name: p for p in read_ssv(str(SSP), resource=binding.source).parameters}
        declared = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
        assert set(parameters) == set(declared)
        for pname, v in declared.items():
            # Both files hold the values as XML text: compare them as values of the variable's type.
            parse = {"Real": float, "Integer": int, "Boolean": {"true": True, "false": False}.__getitem__}[v.type]
            assert parse(parameters[pname].value) == parse(v.start), pname
    step = ssd_root.find(".//{*}DefaultExperiment//{*}FixedStepAlgorithm").get("baseStepSize")
    controller = {v.name: v for v in read_model_description(str(CONTROLLER)).modelVariables}
    assert float(step) == float(controller["ctrl.Ts"].start) == TS


# ---- libcosim -------------------------------------------------------------------------------------------

SINGLE_SLAVE_CASES = {
    # FMU, communication step, start values (held inputs included), outputs compared
    "PneumaticRobotPlant": (PLANT, 1e-3, {"mdot[1]": 1e-3, "mdot[2]": -5e-4, "mdot[3]": 0.0},
                            ["phi[1]", "phi[2]", "p[1]", "F[2]", "dX10_meas", "p_meas[3]"]),
    # Pressures near the operating point (1 bar, the inputs' start, would saturate every flow).
    "PneumaticRobotController": (CONTROLLER, TS, {f"p_meas[{i}]": 4.4e5 + 1e4 * i for i in (1, 2, 3)}, ["mdot[1]", "mdot[2]", "mdot[3]", "phi_des[2]", "F_des[1]",
                                                      "phi_est[1]", "tau_f_est[1]"]),
    "PneumaticRobot": (CLOSED_LOOP, 1e-3, {}, ["phi[1]", "phi[2]", "F[1]", "p[2]", "tau_f_est[1]", "mdot[3]"]),
}


@pytest.mark.parametrize("case", SINGLE_SLAVE_CASES)
def test_every_fmu_as_a_single_libcosim_slave_agrees_with_fmpy(case):
    fmu, step, start_values, outputs = SINGLE_SLAVE_CASES[case]
    stop = 0.5
    execution = CosimExecution.from_step_size(int(round(step * NS)))
    execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=case))
    set_initial_values(execution, start_values)
    cosim = simulate_in_libcosim(execution, stop, step, outputs, output_interval=step)
    reference = simulate_fmu(str(fmu), stop_time=stop, output_interval=step, output=outputs, start_values=start_values)
    assert np.allclose(cosim["time"], reference["time"][1:], rtol=0, atol=1e-12)
    for name in outputs:
        scale = max(float(np.max(np.abs(reference[name]))), 1e-12)
        difference = float(np.max(np.abs(cosim[name] - reference[name][1:]))) / scale
        # The same FMU stepped with the same inputs at the same points: the same numbers.
        assert difference <= 1e-12, f"{case} {name}: relative difference {difference:.2e}"
        assert np.ptp(cosim[name]) > 0.0, f"{case} {name} never changes: the comparison would prove nothing"


def test_the_ssp_runs_in_libcosim_at_its_default_step_and_meets_the_s1_noisy_targets(s1_in_libcosim, s1_closed_loop):
    times = s1_in_libcosim["time"]
    assert times[0] == pytest.approx(1e-3) and times[-1] == pytest.approx(5.0) and len(times) == 5000
    angle, force, friction = metrics(s1_in_libcosim)
    reference = metrics(s1_closed_loop)
    print(f"S1 noise on, SSP in libcosim (step ctrl.Ts): {format_metrics((angle, force, friction))}")
    print(f"S1 noise on, closed-loop FMU:                {format_metrics(reference)}")
    assert angle <= S1_ANGLE_TARGET
    assert force <= S1_FORCE_TARGET
    assert friction <= S1_FRICTION_TARGET
    assert_physical(s1_in_libcosim, slack_free_after=0.0)
    # The controller follows its built-in S1 sine in both (phi_ref is unconnected in the SSP).
    assert np.max(np.abs(s1_in_libcosim["phi_des[1]"] - 0.2 * np.sin(2 * np.pi * times))) < 1e-12


def jacobi_co_simulation(stop_time, step):
    """Plant and controller FMUs driven by a master that, like libcosim, steps both from t_k with the
    values exchanged at t_k and exchanges again only after both steps: the plant integrates
    [t_k, t_k + h] on the flows of the previous controller step."""
    plant = Slave(PLANT, "plant", {})
    controller = Slave(CONTROLLER, "controller", {})
    controller.set(MEASURED, plant.get(MEASURED))
    plant.set(FLOWS, controller.get(FLOWS))
    plant.fmu.exitInitializationMode()
    controller.fmu.exitInitializationMode()
    times, phis = [], []
    every = int(round(OUTPUT_INTERVAL / step))
    for k in range(int(round(stop_time / step))):
        t = k * step
        controller.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        measured, flows = plant.get(MEASURED), controller.get(FLOWS)
        controller.set(MEASURED, measured)
        plant.set(FLOWS, flows)
        if (k + 1) % every == 0:
            times.append((k + 1) * step)
            phis.append(plant.get(["phi[1]", "phi[2]"]))
    for s in (plant, controller):
        s.fmu.terminate()
        s.fmu.freeInstance()
    phis = np.array(phis)
    return {"time": np.array(times), "phi[1]": phis[:, 0], "phi[2]": phis[:, 1]}


def test_libcosim_is_a_master_that_delays_the_flows_by_one_step(s1_in_libcosim, s1_closed_loop):
    # The closed-loop FMU applies each sample's flows at once; libcosim one step (ctrl.Ts) later.
    whole = max_angle_difference(s1_in_libcosim, s1_closed_loop)
    late = max_angle_difference(s1_in_libcosim, s1_closed_loop, t_from=0.5)
    print(f"SSP in libcosim vs closed-loop FMU, S1 noise on: max |phi difference| {whole:.2e} rad on [0, 5] s, "
          f"{late:.2e} rad on [0.5, 5] s")
    assert whole > 1e-6, "libcosim should differ from the closed-loop FMU by the one-step delay"
    # The difference is exactly that delay: a Jacobi master of our own reproduces libcosim to rounding.
    jacobi = jacobi_co_simulation(0.5, TS)
    first = {name: s1_in_libcosim[name][:500] for name in ("time", "phi[1]", "phi[2]")}
    assert max_angle_difference(first, jacobi) <= 1e-12


def test_the_one_step_delay_costs_force_accuracy_and_longer_steps_cost_more(s1_in_libcosim, s1_closed_loop):
    reference = metrics(s1_closed_loop)
    at_ts = metrics(s1_in_libcosim)
    at_2ts = metrics(run_ssp_in_libcosim(5.0, step=2 * TS))
    print(f"closed-loop FMU:           {format_metrics(reference)}")
    print(f"SSP in libcosim, step Ts:  {format_metrics(at_ts)}")
    print(f"SSP in libcosim, step 2Ts: {format_metrics(at_2ts)}")
    # The angle loop hardly notices one sample of extra delay (the sensor delay is one sample already) ...
    assert at_ts[0] == pytest.approx(reference[0], rel=0.03)
    # ... the force loop (lambda_F = 1100 1/s, 0.9 ms) does: its error grows by more than a third.
    assert at_ts[1] > 1.3 * reference[1]
    # Two controller samples per step: the measurement is held for two samples and the flows arrive two
    # samples late; the force error grows again and misses the target.
    assert at_2ts[1] > 1.5 * at_ts[1] and at_2ts[1] > S1_FORCE_TARGET
    # docs/guides/ssp.md's table states these three runs.
    for row, measured in [("closed-loop FMU", reference), ("SSP in libcosim, step `ctrl.Ts` (the default)", at_ts),
                          ("SSP in libcosim, step 2 `ctrl.Ts`", at_2ts)]:
        for column, value in zip((1, 2, 3), (measured[0], measured[1], 100 * measured[2])):
            assert_documented("docs/guides/ssp.md", row, column, value)


def test_a_shorter_sample_period_makes_the_delay_negligible():
    # The controller FMU takes only whole multiples of ctrl.Ts, so the delay cannot be shorter than
    # ctrl.Ts: shortening the delay means sampling faster, in the SSP and in the closed-loop FMU alike.
    stop = 1.0
    differences = {}
    for ts in (TS, TS / 4):
        start_values = {"ctrl.Ts": ts}
        cosim = run_ssp_in_libcosim(stop, start_values, step=ts)
        reference = closed_loop_reference(stop, start_values)
        differences[ts] = (max_angle_difference(cosim, reference, t_from=0.5), metrics(cosim), metrics(reference))
        print(f"ctrl.Ts = step = {ts:g} s: max |phi difference| on [0.5, 1] s {differences[ts][0]:.2e} rad; "
              f"SSP {format_metrics(differences[ts][1])}; closed loop {format_metrics(differences[ts][2])}")
    (d_ts, m_ts, r_ts), (d_quarter, m_quarter, r_quarter) = differences[TS], differences[TS / 4]
    # A quarter of the delay: a difference in the angles at least halved, and the force error within
    # 15 % of the closed loop's instead of more than 30 % above it.
    assert d_quarter < 0.5 * d_ts
    assert m_ts[1] > 1.3 * r_ts[1]
    assert m_quarter[1] < 1.15 * r_quarter[1]


# ---- fmpy's SSP support ---------------------------------------------------------------------------------


def fmpy_ssp_result(result, step):
    """fmpy's simulate_ssp labels each row with the time at the start of the step that produced it, and
    names the signals component.connector: the 1 ms samples of SIGNALS at their true times."""
    times = result["time"] + step
    every = int(round(OUTPUT_INTERVAL / step))
    rows = slice(every - 1, None, every)
    out = {"time": times[rows]}
    for name in SIGNALS:
        sources = [c for c in (PLANT_COMPONENT, "controller") if f"{c}.{name}" in result.dtype.names]
        assert len(sources) == 1, (name, sources)
        component = sources[0]
        out[name] = result[f"{component}.{name}"][rows]
    return out


def test_fmpy_simulate_ssp_runs_the_system_near_the_closed_loop(s1_in_libcosim, s1_closed_loop):
    # fmpy's master loop reads and writes every connector one call at a time (1 ms of wall time per
    # step here), so it runs half an S1 period after the start-up only: [0.5, 1] s.
    stop = 1.0
    result = fmpy_ssp_result(simulate_ssp(str(SSP), stop_time=stop, step_size=TS), TS)
    # Its loop adds the step to the time 10,000 times: the last row may be one step past the end.
    n = int(round(stop / OUTPUT_INTERVAL))
    result = {k: v[:n] for k, v in result.items()}
    window = {k: v[:n] for k, v in s1_closed_loop.items()}
    libcosim = {k: v[:n] for k, v in s1_in_libcosim.items()}
    assert np.allclose(result["time"], window["time"], rtol=0, atol=1e-9)
    ours, reference, cosim = metrics(result), metrics(window), metrics(libcosim)
    print(f"S1 noise on, [0.5, 1] s: SSP in fmpy {format_metrics(ours)}; in libcosim {format_metrics(cosim)}; "
          f"closed-loop FMU {format_metrics(reference)}")
    print(f"max |phi difference| on [0.5, 1] s: fmpy vs closed-loop FMU "
          f"{max_angle_difference(result, window, 0.5):.2e} rad, fmpy vs libcosim "
          f"{max_angle_difference(result, libcosim, 0.5):.2e} rad")
    assert ours[0] <= S1_ANGLE_TARGET and ours[1] <= S1_FORCE_TARGET and ours[2] <= S1_FRICTION_TARGET
    # fmpy is a Jacobi master as well (every component steps, then every connection is applied), but it
    # starts every connector at 0 instead of initialising the inputs from the outputs: the controller's
    # first sample sees 0 m and 0 Pa and commands full flow. That start differs from libcosim by
    # milliradians, and is forgotten to rounding within the first 0.5 s.
    start = {k: v[:100] for k, v in result.items()}
    assert max_angle_difference(start, {k: v[:100] for k, v in libcosim.items()}) > 1e-4
    assert max_angle_difference(result, libcosim, 0.5) <= 1e-9


def ssp_with_parameters(destination, changes):
    """A copy of the SSP whose parameter sets carry `changes`: {component: {parameter: value text}}."""
    shutil.copy(SSP, destination)
    with zipfile.ZipFile(SSP) as source:
        entries = {info.filename: source.read(info) for info in source.infolist()}
    for component, values in changes.items():
        name = f"resources/{component}.ssv"
        root = etree.fromstring(entries[name])
        for parameter, value in values.items():
            (element,) = root.xpath(f"//ssv:Parameter[@name='{parameter}']/*", namespaces=root.nsmap)
            element.set("value", value)
        entries[name] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    with zipfile.ZipFile(destination, "w") as target:
        for name, data in entries.items():
            target.writestr(name, data, compress_type=zipfile.ZIP_STORED if name.endswith(".fmu")
                            else zipfile.ZIP_DEFLATED)
    return destination


def test_libcosim_applies_an_edited_parameter_set_and_fmpy_needs_it_passed_explicitly(tmp_path):
    amplitude = 0.1
    edited = ssp_with_parameters(tmp_path / "edited.ssp", {"controller": {"ctrl.traj.amplitude[1]": str(amplitude)}})
    stop = 0.05
    sine = np.sin(2 * np.pi * stop)  # phi_des[1] = A sin(2 pi t)
    cosim = run_ssp_in_libcosim(stop, ssp=edited, signals=["phi_des[1]"])
    assert cosim["phi_des[1]"][-1] == pytest.approx(amplitude * sine, abs=1e-9)
    # fmpy's simulate_ssp ignores the SSD's ParameterBindings: it applies only a ParameterSet passed as
    # `parameter_set`, whose names must carry the component's name as a prefix.
    ignored = simulate_ssp(str(edited), stop_time=stop, step_size=TS)
    assert ignored["controller.phi_des[1]"][int(round(stop / TS)) - 1] == pytest.approx(0.2 * sine, abs=1e-9)
    ssd = read_ssd(str(edited))
    (controller,) = [c for c in ssd.system.elements if c.name == "controller"]
    parameter_set = controller.parameterBindings[0].parameterValues[0]
    for parameter in parameter_set.parameters:
        parameter.name = f"controller.{parameter.name}"
    applied = simulate_ssp(str(edited), stop_time=stop, step_size=TS, parameter_set=parameter_set)
    assert applied["controller.phi_des[1]"][int(round(stop / TS)) - 1] == pytest.approx(amplitude * sine, abs=1e-9)
