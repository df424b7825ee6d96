"""Batched controllers: member k of a batch equals the single flight with the same inputs.

Each batch member has its own nominal vehicle (mass, inertia), its own gains, its own
initial offset and loop rate; the batch flies the paper square in closed loop on
mcopter_sim's BatchPlant while every member is flown again alone (single controller on a
single Plant), and every command and state is compared member by member.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mcopter_offboard.config import VehicleFile, load_scenario, load_vehicle_file
from mcopter_offboard.control.allocation import Allocator, BatchAllocator
from mcopter_offboard.control.interface import BatchVehicleState, Reference, VehicleState
from mcopter_offboard.control.registry import (
    controller_names,
    make_batch_controller,
    make_controller,
)
from mcopter_offboard.trajectory import make_trajectory
from mcopter_sim.batch import BatchPlant
from mcopter_sim.plant import Plant
from mcopter_sim.state import RigidBodyState

ROOT = Path(__file__).resolve().parents[1]
VF = load_vehicle_file(ROOT / "configs" / "paper_quad.yaml")
SC = load_scenario(ROOT / "configs" / "scenarios" / "paper_square.yaml")
TRAJ = make_trajectory(SC.trajectory)
RTOL = 1e-9
#: At steps where the allocation saturates: its attitude-first solve divides by the slope
#: of the binding rotor-pair constraint, which magnifies round-off (1e-16 in the request
#: became 4e-9 of the rotor thrusts in the linear ablation's saturated take-off).
RTOL_SATURATED = 1e-7
#: The law about the world origin feeds t x (the rotational error) into the translation
#: (t ~ 1 m here): the last-bit differences of numpy's exp / arctan2 / arcsin from libm's
#: grew to 2.5e-9 of the rotor thrusts in 500 steps of the 12 % member.
RTOL_OF = {"motor_sta_world_origin": 1e-8}
#: Relative perturbation of each member (member 0 is the file as it is).
SCALES = (0.0, 0.08, -0.06, 0.12)
#: The gain each controller's members differ in (section, field).
GAIN_OF = {"motor_sta": ("motor_sta", "k1_translation"), "se3": ("se3", "kx"),
           "pid": ("pid", "position_p")}  # fmt: skip


def member_file(s: float, name: str) -> VehicleFile:
    """The vehicle file of a member: nominal mass and inertia and one gain scaled by 1 + s."""
    v = VF.vehicle
    inertia = tuple(tuple(j * (1.0 - s) for j in row) for row in v.inertia_kg_m2)
    vehicle = v.model_copy(update={"mass_kg": v.mass_kg * (1.0 + s), "inertia_kg_m2": inertia})
    section, field = GAIN_OF[name.split("_")[0] if name.startswith(("se3", "pid")) else "motor_sta"]
    gains = getattr(VF.controller, section)
    gains = gains.model_copy(update={field: tuple(k * (1.0 + s) for k in getattr(gains, field))})
    ctrl = VF.controller.model_copy(update={section: gains})
    return VF.model_copy(update={"vehicle": vehicle, "controller": ctrl})


def start(k: int) -> RigidBodyState:
    """Member k's initial state: hovering near the first waypoint, offset and tilted."""
    off = 0.02 * np.array([k, -k, 0.5 * k])
    half = 0.01 * k
    q = np.array([np.cos(half), np.sin(half), 0.0, 0.0])
    omega = np.full(VF.vehicle.n_rotors, VF.vehicle.omega_hover_rad_s)
    return RigidBodyState(np.array([0.0, 0.0, 1.0]) + off, np.zeros(3), q, np.zeros(3), omega)


def as_state(t_s: float, st: RigidBodyState) -> VehicleState:
    return VehicleState(t_s, np.array(st.p_enu), np.array(st.v_enu), np.array(st.q_enu_flu),
                        np.array(st.w_flu))  # fmt: skip


def fly_single(
    name: str, vf: VehicleFile, k: int, steps: int, first: int = 0
) -> dict[str, np.ndarray]:
    """Member k flown alone: single controller, single plant, exact state; the controller
    starts at step ``first`` (the plant holds the hover speeds until then)."""
    plant = Plant(VF.vehicle, SC, seed=k, initial=start(k))
    ctrl = make_controller(name, vf)
    per = round(SC.physics_rate_hz / SC.controller_rate_hz)
    rec: dict[str, list] = {"speeds": [], "thrust": [], "q_d": [], "w_d": [], "p": [], "sat": []}
    for _ in range(per * first):
        plant.step(start(k).omega_rad_s)
    for _ in range(steps - first):
        t = plant.t_s
        sp = ctrl.update(as_state(t, plant.state), TRAJ.reference(t))
        for key, val in (("speeds", sp.rotor_speeds_rad_s), ("thrust", sp.thrust_n),
                         ("q_d", sp.q_enu_flu_d), ("w_d", sp.w_flu_d),
                         ("p", plant.state.p_enu), ("sat", sp.saturated)):  # fmt: skip
            rec[key].append(np.array(val, dtype=float))
        for _ in range(per):
            plant.step(sp.rotor_speeds_rad_s)
    return {key: np.array(v) for key, v in rec.items()}


def fly_batch(
    name: str,
    vfs: list[VehicleFile],
    steps: int,
    poison: dict[int, int] | None = None,
    first: tuple[int, ...] | None = None,
) -> tuple[dict[str, np.ndarray], object]:
    """All members at once on a BatchPlant; ``poison`` {member: step} feeds that member a
    NaN position from that step on; member k is active from step ``first[k]`` (before, its
    plant holds the hover speeds)."""
    n = len(vfs)
    plant = BatchPlant([VF.vehicle] * n, SC, seeds=list(range(n)),
                       initial=[start(k) for k in range(n)])  # fmt: skip
    ctrl = make_batch_controller(name, vfs)
    per = round(SC.physics_rate_hz / SC.controller_rate_hz)
    rec: dict[str, list] = {"speeds": [], "thrust": [], "q_d": [], "w_d": [], "p": [], "sat": []}
    for i in range(steps):
        t = plant.t_s
        st = plant.state
        p = st.p_enu.copy()
        for member, at in (poison or {}).items():
            if i >= at:
                p[member] = np.nan
        active = None if first is None else i >= np.array(first)
        sp = ctrl.update(BatchVehicleState(t, p, st.v_enu, st.q_enu_flu, st.w_flu),
                         TRAJ.reference(t), active)  # fmt: skip
        if active is not None:
            idle = sp.rotor_speeds_rad_s[~active]
            np.testing.assert_array_equal(idle, VF.vehicle.omega_min_rad_s)
            sp.rotor_speeds_rad_s[~active] = VF.vehicle.omega_hover_rad_s
        for key, val in (("speeds", sp.rotor_speeds_rad_s), ("thrust", sp.thrust_n),
                         ("q_d", sp.q_enu_flu_d), ("w_d", sp.w_flu_d), ("p", st.p_enu),
                         ("sat", sp.saturated)):  # fmt: skip
            rec[key].append(np.array(val, dtype=float))
        for _ in range(per):
            plant.step(sp.rotor_speeds_rad_s)
    return {key: np.swapaxes(np.array(v), 0, 1) for key, v in rec.items()}, ctrl


def assert_member_equals_single(batch: dict, single: dict, k: int, name: str) -> None:
    """Every recorded signal of member k within RTOL of the single flight (relative to the
    signal's largest magnitude). Rotor speeds are compared as rotor thrusts b w^2: w =
    sqrt(F / b) has an infinite slope at a rotor's zero floor, where a 1e-16 N difference of
    round-off (numpy's exp, arctan2, arcsin differ from libm's in the last bit) is 8e-6 rad/s."""
    sat = single["sat"] > 0.5
    np.testing.assert_array_equal(batch["sat"][k] > 0.5, sat)
    for key in ("speeds", "thrust", "q_d", "w_d", "p"):
        a, b = batch[key][k], single[key]
        if key == "speeds":
            a, b = a * a, b * b
        err = np.abs(a - b).reshape(len(b), -1).max(axis=1) / (np.max(np.abs(b)) + 1e-300)
        worst, worst_sat = err[~sat].max(initial=0.0), err[sat].max(initial=0.0)
        rtol = RTOL_OF.get(name, RTOL)
        assert worst <= rtol, f"{name} member {k} {key}: relative difference {worst:.3g}"
        assert worst_sat <= RTOL_SATURATED, f"{name} member {k} {key} saturated: {worst_sat:.3g}"


@pytest.mark.parametrize("name", controller_names())
def test_every_member_equals_its_single_flight(name):
    """2 s of the paper square (500 steps at 250 Hz): each of 4 members with its own nominal
    vehicle, gain and start equals the single controller on a single plant to 1e-9."""
    steps = 500
    vfs = [member_file(s, name) for s in SCALES]
    batch, ctrl = fly_batch(name, vfs, steps)
    assert not ctrl.diverged().any()
    for k, vf in enumerate(vfs):
        assert_member_equals_single(batch, fly_single(name, vf, k, steps), k, name)
    # the members really differ (else the test could not fail on a mixed-up member)
    spread = np.ptp(batch["speeds"][:, 50:], axis=0).max()
    assert spread > 1.0, f"{name}: members within {spread:.3g} rad/s of each other"
    # and every member flew, none diverged: within 0.15 m of the reference after 2 s (the
    # world-origin ablation, which feeds t x the rotational error into the translation,
    # within 1 m)
    ref = TRAJ.reference((steps - 1) / SC.controller_rate_hz).p_enu
    bound = 1.0 if name == "motor_sta_world_origin" else 0.15
    assert np.abs(batch["p"][:, -1] - ref).max() < bound


@pytest.mark.parametrize("name", ["motor_sta", "se3", "pid"])
def test_batch_of_one_equals_the_single_controller(name):
    batch, _ = fly_batch(name, [member_file(0.05, name)], 200)
    single = fly_single(name, member_file(0.05, name), 0, 200)
    assert_member_equals_single(batch, single, 0, name)


@pytest.mark.parametrize("name", ["motor_sta", "se3", "pid"])
@pytest.mark.parametrize("n", [1, 3])
def test_a_non_finite_member_is_latched_and_poisons_no_other(name, n):
    """Member n-1 is fed a NaN position from step 40: it is latched as diverged (no error)
    and commanded idle; the other members fly exactly their single flights."""
    steps = 120
    vfs = [member_file(s, name) for s in SCALES[:n]]
    bad = n - 1
    batch, ctrl = fly_batch(name, vfs, steps, poison={bad: 40})
    expect = np.zeros(n, dtype=bool)
    expect[bad] = True
    np.testing.assert_array_equal(ctrl.diverged(), expect)
    idle = vfs[bad].vehicle.omega_min_rad_s
    np.testing.assert_array_equal(batch["speeds"][bad, 40:], idle)
    np.testing.assert_array_equal(batch["thrust"][bad, 40:], 0.0)
    assert np.all(np.isfinite(batch["speeds"]))
    for k in range(n - 1):
        assert_member_equals_single(batch, fly_single(name, vfs[k], k, steps), k, name)
    ctrl.reset()
    assert not ctrl.diverged().any()


@pytest.mark.parametrize("seed", range(3))
def test_batch_allocation_is_the_single_allocation_bit_for_bit(seed):
    """The allocation has no transcendental function: the batch equals the single
    allocation exactly, saturation included (half the requests here saturate)."""
    rng = np.random.default_rng(seed)
    vehicles = [member_file(s, "motor_sta").vehicle for s in SCALES] * 16
    n = len(vehicles)
    weight = VF.vehicle.mass_kg * VF.vehicle.gravity_m_s2
    thrust = weight * rng.uniform(0.0, 4.0, n)
    torque = rng.normal(scale=[2.0, 2.0, 0.3], size=(n, 3)) * rng.uniform(0, 1, (n, 1))
    forces, speeds, t_out, tq_out, sat = BatchAllocator(vehicles).parts(thrust, tuple(torque.T))
    assert 0.3 < np.mean(sat) < 0.9
    for k, v in enumerate(vehicles):
        one = Allocator(v).allocate(thrust[k], torque[k])
        np.testing.assert_array_equal([f[k] for f in forces], one.forces_n)
        np.testing.assert_array_equal([w[k] for w in speeds], one.rotor_speeds_rad_s)
        assert t_out[k] == one.thrust_n and bool(sat[k]) == one.saturated
        np.testing.assert_array_equal([c[k] for c in tq_out], one.torque_flu_nm)


@pytest.mark.parametrize("name", ["motor_sta", "motor_sta_linear", "se3", "pid"])
def test_members_that_start_late_equal_their_single_flights(name):
    """Members become active at steps 0, 3 and 1 (their first measurement in): each equals
    its single flight whose controller starts at that step; before, the batch commands it
    idle and keeps it initial; a started member cannot be stopped. (Three members: the
    fourth, started late, saturates for 30 steps in the linear ablation, where the
    attitude-first allocation itself jumps: 1e-10 of request moved one rotor by 143 rad/s.)"""
    steps, first = 150, (0, 3, 1)
    vfs = [member_file(s, name) for s in SCALES[:3]]
    batch, ctrl = fly_batch(name, vfs, steps, first=first)
    for k, vf in enumerate(vfs):
        tail = {key: v[:, first[k] :] for key, v in batch.items()}
        assert_member_equals_single(tail, fly_single(name, vf, k, steps, first[k]), k, name)
    state = BatchVehicleState(1.0, np.zeros((3, 3)), np.zeros((3, 3)),
                              np.tile([1.0, 0, 0, 0], (3, 1)), np.zeros((3, 3)))  # fmt: skip
    with pytest.raises(ValueError, match="started member"):
        ctrl.update(state, TRAJ.reference(1.0), np.array([True, False, True]))


def test_members_that_cannot_share_a_batch_are_refused():
    off = VF.controller.motor_sta.ablation("no_estimator")
    other = VF.model_copy(
        update={"controller": VF.controller.model_copy(update={"motor_sta": off})}
    )
    with pytest.raises(ValueError, match=r"estimator\.enabled"):
        make_batch_controller("motor_sta", [VF, other])
    with pytest.raises(ValueError, match="states"):
        make_batch_controller("motor_sta", [VF, VF]).update(
            BatchVehicleState(0.0, np.zeros((3, 3)), np.zeros((3, 3)),
                              np.tile([1.0, 0, 0, 0], (3, 1)), np.zeros((3, 3))),
            Reference(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), 0.0),
        )  # fmt: skip


def test_make_batch_controller_names_rates_and_sizes():
    """Unknown names list the known ones; rate_hz reaches every member (the integral of
    motor_sta grows by dt alpha sign z per step: 0.01 s at 100 Hz); an empty batch is refused."""
    with pytest.raises(KeyError, match="known: motor_sta"):
        make_batch_controller("lqr", [VF])
    with pytest.raises(ValueError, match="at least one"):
        make_batch_controller("motor_sta", [])
    ctrl = make_batch_controller("motor_sta", [VF, VF], rate_hz=100.0)
    state = BatchVehicleState(0.0, np.zeros((2, 3)), np.tile([1.0, -1.0, 1.0], (2, 1)),
                              np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((2, 3)))  # fmt: skip
    ctrl.update(state, Reference(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), 0.0))
    alpha = np.array(VF.controller.motor_sta.alpha_translation)
    nu = np.array(ctrl.state.nu_translation)  # (3, N)
    np.testing.assert_allclose(nu.T, [0.01 * alpha * [-1.0, 1.0, -1.0]] * 2, rtol=1e-12)
