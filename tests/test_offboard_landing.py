"""Touchdown on a height estimate that drifts: the accelerometer's support evidence
(offboard/mission/support.py) against the scripted vehicle, and the cases it must leave to
the autopilot (no accelerometer, a vehicle that really hovers with a stuck estimate).

PX4 SIH's EKF2 height climbed from -0.45 to +1.06 m after a touchdown while fly's thrust sat
at its minimum (CI run of issue 14); PX4's land detector never saw ground contact and
refused the disarm, and fly handed the landing to PX4 (exit 5).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from test_offboard_flight import CMD, Rig, mission
from test_offboard_support import MASS_KG

from mcopter_offboard.offboard import errors
from mcopter_offboard.offboard.log.flightlog import load_log
from mcopter_offboard.offboard.mission.support import (
    FREE_FALL_M_S2,
    G_M_S2,
    LOW_THRUST_WEIGHT_FRACTION,
    SUPPORTED_S,
    SupportEvidence,
)
from mcopter_offboard.offboard.phase import Phase
from mcopter_offboard.offboard.vehicle.view import VehicleView

FORCED = 21196.0


def _disarms(rig: Rig) -> list[float]:
    """param2 of every disarm sent (0: normal, 21196: forced)."""
    return [p[1] for p in rig.commands(CMD.MAV_CMD_COMPONENT_ARM_DISARM) if p[0] == 0.0]


def test_a_height_estimate_drifting_up_on_the_ground_lands_with_a_forced_disarm(
    tmp_path: Path,
) -> None:
    """The estimate climbs 0.5 m/s after touchdown and the land detector says IN_AIR: the
    accelerometer (g at low thrust) is the touchdown, the refused disarm is forced, exit 0."""
    rig = Rig(tmp_path)
    knobs = rig.fake.knobs
    knobs.imu, knobs.land_detector_in_air, knobs.drift_up_m_s = True, True, 0.5
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_OK, "landed"), r.message
    assert not rig.fake.armed and rig.fake.disarmed_at_height_m == 0.0  # on the ground
    # a normal disarm waits for the land detector's ON_GROUND, which never came: forced once
    assert _disarms(rig) == [FORCED]
    assert not rig.commands(CMD.MAV_CMD_NAV_LAND)
    c, meta = load_log(rig.log_dir)
    assert meta["touchdown"] == "support" and "specific force 9.8" in meta["forced_disarm"]
    land = c["phase"] == Phase.LAND
    h = c["p_enu"][land, 2] - c["p_enu"][0, 2]
    assert h.max() > 1.0  # the estimate was > 0.8 m above the ground when it touched down
    weight = MASS_KG * 9.81
    assert c["out_thrust_n"][land][-50:].max() <= LOW_THRUST_WEIGHT_FRACTION * weight


def test_without_an_accelerometer_the_drifting_estimate_goes_to_the_autopilot(
    tmp_path: Path,
) -> None:
    """No HIGHRES_IMU: no support evidence, the not-descending monitor hands over (exit 5)."""
    rig = Rig(tmp_path)
    knobs = rig.fake.knobs
    knobs.land_detector_in_air, knobs.drift_up_m_s = True, 0.5
    r = rig.fly()
    assert (r.exit_code, r.outcome) == (errors.EXIT_AUTOPILOT_LAND, "autopilot_land"), r.message
    assert "not descending" in r.message
    assert len(rig.commands(CMD.MAV_CMD_NAV_LAND)) >= 1 and FORCED not in _disarms(rig)


def test_a_vehicle_hovering_on_a_stuck_estimate_is_not_disarmed(tmp_path: Path) -> None:
    """The vehicle really hovers 0.7 m up, its estimate stuck, the IMU reads g: the thrust
    the law sends (45 % of the weight) stays above the 35 % the evidence needs, so the
    landing is handed to the autopilot (exit 5) and no disarm is ever sent."""
    rig = Rig(tmp_path)
    knobs = rig.fake.knobs
    knobs.imu, knobs.land_detector_in_air, knobs.stuck_hover_m = True, True, 0.7
    m = mission(land={"descent_speed_m_s": 1.0, "max_height_error_m": 0.5})
    r = rig.fly(m)
    assert (r.exit_code, r.outcome) == (errors.EXIT_AUTOPILOT_LAND, "autopilot_land"), r.message
    assert "not descending" in r.message
    assert _disarms(rig) == []  # neither asked nor forced: the autopilot landed and disarmed
    c, meta = load_log(rig.log_dir)
    assert meta["touchdown"] == "" and meta["forced_disarm"] == ""
    land = np.nonzero(c["phase"] == Phase.LAND)[0]
    weight = MASS_KG * 9.81
    assert c["out_thrust_n"][land][-50:].min() > 1.2 * LOW_THRUST_WEIGHT_FRACTION * weight


# -- the evidence itself, sample by sample ------------------------------------------------------
def _feed(ev: SupportEvidence, view: VehicleView, seconds: float, f_m_s2: float, **kw) -> None:
    """50 Hz IMU samples of |f| = ``f_m_s2`` for ``seconds``, one cycle each."""
    t0 = 0.0 if math.isnan(view.imu_t_s) else view.imu_t_s + 0.02
    for k in range(round(seconds / 0.02)):
        view.specific_force_m_s2, view.imu_t_s = f_m_s2, t0 + 0.02 * k
        view.imu_count += 1
        ev.observe(view, low_thrust=kw.get("low_thrust", True), v_up_m_s=kw.get("v_up", 0.3))


def test_support_needs_low_thrust_no_free_fall_no_fast_fall_and_about_g() -> None:
    view, ev = VehicleView(), SupportEvidence()
    ev.observe(view, low_thrust=True, v_up_m_s=0.0)
    assert ev.held_s() == 0.0  # no IMU: no evidence
    _feed(ev, view, 2.5, G_M_S2)
    assert ev.held_s() >= SUPPORTED_S  # at rest on the ground at low thrust
    _feed(ev, view, 0.02, FREE_FALL_M_S2 - 0.1)  # one sample of free fall: start again
    assert ev.held_s() == 0.0
    _feed(ev, view, 2.5, G_M_S2, low_thrust=False)  # the rotors may bear the weight
    assert ev.held_s() == 0.0
    _feed(ev, view, 2.5, G_M_S2, v_up=-9.0)  # falling at terminal speed: drag bears it
    assert ev.held_s() == 0.0
    _feed(ev, view, 2.5, 0.5 * G_M_S2)  # half the weight borne: not resting
    assert ev.held_s() == 0.0
    ev.reset()
    _feed(ev, view, 2.5, 1.1 * G_M_S2)
    assert ev.held_s() >= SUPPORTED_S
