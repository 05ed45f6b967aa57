"""One model, one path: ``urva run`` and the diagnosis's base record are the same, sample for sample."""
from __future__ import annotations

import numpy as np

from urva_exudyn.job import run
from urva_exudyn.measurement import Run, Sensor
from urva_exudyn.diagnosis.model import RunModel


def test_urva_run_and_the_diagnosis_base_record_are_identical_with_non_default_soil_options(short_scenario):
    sc = short_scenario(simulation__duration_s=0.12, simulation__time_step_s=1e-4,
                        soil_model__self_term="cell", soil_model__sleeper_force_factor=0.8,
                        soil_model__frequency_max_hz=400.0)
    assert sc.soil_model.self_term == "cell"
    x = sc.conditions.step_position_m
    sensors = (Sensor("motor_wheel_acc_z", "acceleration", "m/s^2", body=sc.vehicle.motor_body.name),
               Sensor("ground_vel_z_2m", "velocity", "m/s", x_m=x, y_m=2.0),
               Sensor("ground_disp_z_8m", "displacement", "m", x_m=x + 0.3, y_m=8.0))
    placeholder = Run("virtual", ".", sc.conditions, sensors, np.arange(4) / 1000.0,
                      {s.name: np.zeros(4) for s in sensors})
    model = RunModel(placeholder, sc)
    diagnosed = model.from_passby(model.base_passby)

    # urva run of the same scenario with the sensors as its receivers
    result = run(model.scenario)
    assert result.receiver_names == ("ground_vel_z_2m", "ground_disp_z_8m")
    np.testing.assert_array_equal(diagnosed.time_s, result.passby.time_s)
    np.testing.assert_array_equal(diagnosed.signals["ground_vel_z_2m"], result.ground.velocity_m_s[0])
    np.testing.assert_array_equal(diagnosed.signals["ground_disp_z_8m"], result.ground.displacement_m[1])
    np.testing.assert_array_equal(diagnosed.signals["motor_wheel_acc_z"],
                                  result.passby.bodies[sc.vehicle.motor_body.name].acceleration_m_s2)
    # and the options did act: the default soil options give another record
    default = short_scenario(simulation__duration_s=0.12, simulation__time_step_s=1e-4)
    other = run(RunModel(placeholder, default).scenario)
    assert not np.allclose(other.ground.velocity_m_s[0], result.ground.velocity_m_s[0], rtol=1e-3, atol=0)
