"""Adding a controller is its own module and a registry line: a controller written in a
file of its own (a yaw-moment bias, with its compiled step, parameter block and settings
section) runs in the compiled loop and through Python, and vehicle files take its section."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from evdiff.controllers import make_controller, names

MODULE = textwrap.dedent('''
    """A fixed torque difference on top of the speed unit: the simplest yaw-moment bias."""
    from pydantic import Field

    from evdiff._jit import njit
    from evdiff.controllers import registry, slip_limit, speed
    from evdiff.controllers.base import COMMON, COMMON_STATE, K_FIRST, P_TS, BuiltinController, Section
    from evdiff.controllers.split import split
    from evdiff.layout import Layout, Row


    class BiasSettings(Section):
        torque_difference_Nm: float = Field(default=0.0, description="T_RR - T_RL asked for")


    OWN = Layout("bias", [Row("torque_difference_Nm", "N m", "T_RR - T_RL")])
    PARAMS = Layout.join("bias parameters", [("", COMMON), ("speed", speed.PARAMS),
                                             ("slip_limit", slip_limit.PARAMS), ("bias", OWN)])
    STATE = Layout.join("bias state", [("", COMMON_STATE), ("speed", speed.STATE)])
    P_SPEED, P_SLIP, P_BIAS = PARAMS.offset("speed"), PARAMS.offset("slip_limit"), PARAMS.offset("bias")
    S_SPEED = STATE.offset("speed")


    @njit
    def step(cp, cs, vp, meas, cmd):
        t_base = speed.base_torque(cp, P_SPEED, cs, S_SPEED, cs[K_FIRST] != 0.0, cp[P_TS], vp, meas)
        split(vp, meas, t_base, cp[P_BIAS], 0.0, cmd)
        slip_limit.apply(cp, P_SLIP, vp, meas, cmd)
        cs[K_FIRST] = 0.0


    @registry.register
    class Bias(BuiltinController):
        name = "yaw-bias"
        PARAMS, STATE = PARAMS, STATE
        SECTIONS = {"bias": BiasSettings, "speed": speed.SpeedUnit, "slip_limit": slip_limit.SlipLimit}
        kernel = staticmethod(step)

        def initial_state(self, trim):
            return speed.initial_state("speed", self.cp[P_SPEED + speed.KI], trim)
''')

SCRIPT = textwrap.dedent('''
    import json, sys
    sys.path.insert(0, sys.argv[1])
    import my_bias  # its module, with its registry line (@registry.register)
    import numpy as np
    from evdiff.parameters.vehicle import load_vehicle
    from evdiff.scenarios import step
    from evdiff.simulation import Simulation

    car = load_vehicle("fsae-ev", **{"controllers.bias.torque_difference_Nm": 60.0})
    sc = step(0.0, duration_s=1.5)
    compiled = Simulation(car, "yaw-bias", sc).solve()

    class FromPython:  # the same controller called from Python
        def __init__(self): self.c = my_bias.Bias()
        def reset(self, **kw): self.c.reset(**kw)
        def step(self, m): return self.c.step(m)

    python = Simulation(car, FromPython(), sc).solve()
    print(json.dumps({
        "compiled": compiled.meta["compiled"], "same_log": bool(np.array_equal(compiled.log, python.log)),
        "yaw_rate_radps": float(compiled["yaw_rate_radps"][-1]),
        "dT": float(np.median(compiled["torque_rr_Nm"] - compiled["torque_rl_Nm"])),
        "section": car.controllers.bias.torque_difference_Nm,
    }))
''')


def test_a_controller_in_its_own_module_runs_compiled_and_from_python(tmp_path):
    (tmp_path / "my_bias.py").write_text(MODULE)
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["compiled"] and out["same_log"]
    assert out["section"] == 60.0  # the vehicle file took its section
    assert out["dT"] == pytest.approx(60.0, abs=1e-6)  # the bias it asked for
    assert out["yaw_rate_radps"] > 0.02  # more torque on the right yaws the car left


def test_unknown_controllers_are_refused_by_name():
    with pytest.raises(ValueError, match="unknown controller 'limited-slip'.*equal-torque"):
        make_controller("limited-slip")
    assert names()[:3] == ["equal-torque", "ackermann", "side-slip-pid"]


def test_registering_a_name_twice_or_a_clashing_section_is_refused():
    from evdiff.controllers import EqualTorque, registry
    from evdiff.controllers.base import Section

    class Again(EqualTorque):
        pass

    with pytest.raises(ValueError, match="already registered"):
        registry.register(Again)

    class Other(Section):
        x: float = 0.0

    class Clash(EqualTorque):
        name = "clash"
        SECTIONS = {"speed": Other}

    with pytest.raises(ValueError, match="section 'speed' is another controller's"):
        registry.register(Clash)
    assert "clash" not in names()
