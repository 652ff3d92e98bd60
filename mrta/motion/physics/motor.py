"""Pure drivetrain laws (no PyBullet): motor, gearbox friction, supply, battery, heating.

Every wheel of every robot is driven by the same permanent-magnet DC motor (gearbox
included, seen at the wheel), from a supply that is a battery for battery robots and a
fixed voltage otherwise:

- motor (MuJoCo's ``dcmotor`` without inductance): ``tau = (Kt / R) (V - Ke omega)``
  while driving, ``(Kt / R) (V + Ke |omega|)`` while braking (the driver reverses the
  voltage), capped at the current limit ``Kt * i_max`` (``max_torque``);
- winding resistance rising with temperature: ``R(T_w) = R0 (1 + alpha (T_w - T0))``,
  ``alpha = 0.0039 /K`` (copper), with the two-node thermal model of motor datasheets
  (winding -> housing -> ambient): ``C_w dT_w/dt = I^2 R(T_w) - (T_w - T_h) / R_wh`` and
  ``C_h dT_h/dt = (T_w - T_h) / R_wh - (T_h - T_amb) / R_ha``, ``C_w = tau_w / R_wh``,
  ``C_h = tau_m / R_ha`` (:class:`Thermal`; defaults from a maxon RE 25 datasheet);
- gearbox (drivetrain) friction at the wheel joint: Coulomb ``tau_c sign(omega)`` plus
  viscous ``c_v omega``;
- battery (Gazebo's linear battery): open-circuit voltage ``e0 + e1 soc``, terminal
  voltage ``e0 + e1 soc - r_int i``; its current is the motors' electrical power over the
  battery voltage plus the electronics' current, so a loaded robot drains it faster.

The torque limit of a wheel's velocity motor (the physics applies up to it toward the
commanded speed) is the motor's torque minus the resisting torques while driving, plus them
while braking. A negative limit (the resistance exceeds what the motor can give, e.g. a
weak or hot motor on grass) means the wheel is braked toward rest with that
torque: the resistance keeps acting on a wheel its motor cannot turn, instead of letting it
roll free. The motor of such a wheel, still commanded to turn, is stalled at its line torque:
it draws the stall current (heating, battery) while the wheel stands
(:meth:`WheelDrive.motor_torque`).

Units: V, A, ohm, A s, N m, N m s/rad, rad/s, s, K, W, J/K.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

ALPHA_COPPER = 0.0039  # 1/K: temperature coefficient of copper's resistance near 20 C
T_REF = 20.0  # C: temperature at which the winding resistance is R0
DRIVE_DEADBAND = 0.5  # rad/s: a wheel within this of its target counts as driving
ROLL_OMEGA = 0.05  # rad/s: a slower wheel is at rest (no sliding friction for the current)


@dataclass(frozen=True, slots=True)
class DCMotor:
    """A permanent-magnet DC wheel motor (gearbox included).

    kt: torque constant, N m/A; ke: back-EMF constant, V s/rad; resistance: winding
    resistance at 20 C, ohm; max_torque: current-limited torque, N m. Defaults: 12 V
    gives a no-load speed of 30 rad/s (the URDF's wheel velocity limit) and 0.2 N m at
    the nominal 20 rad/s (1 m/s with r = 0.05 m).
    """

    kt: float = 0.4
    ke: float = 0.4
    resistance: float = 8.0
    max_torque: float = 0.25

    def torque_limit(self, voltage: float, omega: float, target: float,
                     resistance: float | None = None) -> float:
        """Largest torque (N m, >= 0) the motor can apply at wheel speed ``omega`` rad/s
        toward wheel speed ``target`` rad/s on a supply of ``voltage`` V (winding at
        ``resistance`` ohm; default the cold R0).

        Driving (``target`` at or beyond ``omega`` in the direction of motion, within
        :data:`DRIVE_DEADBAND`): ``(Kt/R)(V - Ke|omega|)``, zero at the no-load speed
        ``V/Ke``; braking or reversing: ``(Kt/R)(V + Ke|omega|)``; both capped at
        ``max_torque``.
        """
        return self.line(voltage, omega, driving(omega, target), resistance)

    def line(self, voltage: float, omega: float, push: bool, resistance: float | None = None) -> float:
        """:meth:`torque_limit` with the driving test done (``push``: driving, else braking)."""
        k = self.kt / (self.resistance if resistance is None else resistance)
        speed = abs(omega)
        tau = k * (voltage - self.ke * speed) if push else k * (voltage + self.ke * speed)
        if tau < 0.0:
            return 0.0
        return tau if tau < self.max_torque else self.max_torque

    def current(self, torque: float) -> float:
        """Current (A) drawn to apply ``torque`` N m."""
        return abs(torque) / self.kt

    def electrical_power(self, torque: float, omega: float, resistance: float | None = None) -> float:
        """Electrical power (W) into the motor applying ``torque`` N m at ``omega`` rad/s:
        ``I^2 R + Ke omega I`` with ``I = tau / Kt`` (signed: negative when the load drives
        the motor, i.e. generating)."""
        i = torque / self.kt
        r = self.resistance if resistance is None else resistance
        return i * i * r + self.ke * omega * i


def driving(omega: float, target: float) -> bool:
    """True when a wheel at ``omega`` rad/s commanded to ``target`` rad/s is driven (pushed
    along its motion or started), False when it is braked or reversed."""
    if target >= 0.0:
        return omega >= 0.0 and target >= omega - DRIVE_DEADBAND
    return omega <= 0.0 and target <= omega + DRIVE_DEADBAND


def _wheel_limit(k: float, voltage: float, ke: float, cap: float, resist: float, omega: float,
                 target: float) -> float:
    """:meth:`WheelDrive.limits` of one wheel with the motor's ``k = Kt / R`` (N m/V),
    ``ke`` (V s/rad), current limit ``cap`` (N m) and resisting torque ``resist`` (N m)
    given: :func:`driving` and :meth:`DCMotor.line` inlined (the per-wheel hot path)."""
    if target >= 0.0:
        push = omega >= 0.0 and target >= omega - DRIVE_DEADBAND
    else:
        push = omega <= 0.0 and target <= omega + DRIVE_DEADBAND
    speed = omega if omega >= 0.0 else -omega
    tau = k * (voltage - ke * speed) if push else k * (voltage + ke * speed)
    if tau < 0.0:
        tau = 0.0
    elif tau > cap:
        tau = cap
    if push:
        return tau - resist  # < 0: braked (module docstring)
    return tau + resist


def gearbox_friction(omega: float, coulomb: float, viscous: float) -> float:
    """Drivetrain friction torque (N m, opposing rotation, sign of ``omega``):
    ``coulomb sign(omega) + viscous omega``; 0 at rest."""
    if omega == 0.0:
        return 0.0
    return math.copysign(coulomb, omega) + viscous * omega


def rolling_resistance_torque(c_rr: float, normal_force: float, radius: float) -> float:
    """Resisting torque (N m) of a wheel rolling on the ground: ``C_rr N r`` (``N`` the
    wheel's normal force, N; ``r`` its radius, m). The force at the contact is ``C_rr N``."""
    return c_rr * normal_force * radius


def winding_resistance(r0: float, temperature: float, alpha: float = ALPHA_COPPER,
                       t0: float = T_REF) -> float:
    """Winding resistance (ohm) at ``temperature`` C: ``R0 (1 + alpha (T - T0))``."""
    return r0 * (1.0 + alpha * (temperature - t0))


def thermal_step(winding: float, housing: float, heat: float, th: Thermal,
                 dt: float) -> tuple[float, float]:
    """(winding, housing) temperatures (C) after ``dt`` s of ``heat`` W into the winding of
    the two-node model ``th``, exact for constant heat: the rises over ambient relax to the
    steady state ``(heat (R_wh + R_ha), heat R_ha)`` K through ``expm(A dt)``, ``A`` the
    2x2 conduction matrix (real eigenvalues, both negative)."""
    a = 1.0 / th.tau_w  # 1/(C_w R_wh), 1/s
    c_h = th.tau_m / th.r_ha
    b, c = 1.0 / (c_h * th.r_wh), 1.0 / th.tau_m  # 1/(C_h R_wh), 1/(C_h R_ha), 1/s
    y_w = winding - th.ambient - heat * (th.r_wh + th.r_ha)  # K off the steady state
    y_h = housing - th.ambient - heat * th.r_ha
    half = 0.5 * (a + b + c)
    root = math.sqrt(half * half - a * c)
    l1, l2 = -half + root, -half - root  # eigenvalues of A = [[-a, a], [b, -(b + c)]], 1/s
    e1, e2 = math.exp(l1 * dt), math.exp(l2 * dt)
    # expm(A dt) = (e1 (A - l2 I) - e2 (A - l1 I)) / (l1 - l2)
    k = 1.0 / (l1 - l2)
    m_ww = k * (e1 * (-a - l2) - e2 * (-a - l1))
    m_hh = k * (e1 * (-(b + c) - l2) - e2 * (-(b + c) - l1))
    m_wh, m_hw = k * (e1 - e2) * a, k * (e1 - e2) * b
    return (th.ambient + heat * (th.r_wh + th.r_ha) + m_ww * y_w + m_wh * y_h,
            th.ambient + heat * th.r_ha + m_hw * y_w + m_hh * y_h)


def battery_current(motor_power: float, voltage: float, electronics: float) -> float:
    """Battery current (A): the motors' electrical power (W, generating counts 0: the
    driver dissipates it) over the battery voltage (V), plus the electronics (A)."""
    if voltage <= 0.0:
        return electronics
    return max(motor_power, 0.0) / voltage + electronics


@dataclass(frozen=True, slots=True)
class LinearBattery:
    """Gazebo's linear battery: e0, e1 in V, capacity in A s, internal resistance in ohm."""

    capacity: float
    e0: float = 5.0
    e1: float = 7.0
    resistance: float = 0.2

    def voltage(self, charge_drawn: float, current: float) -> float:
        """Terminal voltage (V) after ``charge_drawn`` A s, delivering ``current`` A
        (the state of charge is clipped to [0, 1]; never below 0 V)."""
        soc = 1.0 - min(max(charge_drawn / self.capacity, 0.0), 1.0)
        return max(self.e0 + self.e1 * soc - self.resistance * current, 0.0)


@dataclass(frozen=True, slots=True)
class Thermal:
    """Two-node motor thermal model (winding -> housing -> ambient), as motor datasheets
    give it: thermal resistances ``r_wh`` winding-housing and ``r_ha`` housing-ambient,
    K/W; thermal time constants ``tau_w`` of the winding and ``tau_m`` of the motor, s
    (``C_w = tau_w / r_wh``, ``C_h = tau_m / r_ha``, J/K); ``ambient`` C.

    Defaults: maxon RE 25 (118743, 12 V, 10 W) datasheet, maxon catalogue: R_th1 3.1 K/W,
    R_th2 14 K/W, 12.0 s, 612 s (a larger motor than this drivetrain's 4.5 W line, so
    if anything it heats less than ours would).
    """

    r_wh: float = 3.1
    r_ha: float = 14.0
    tau_w: float = 12.0
    tau_m: float = 612.0
    ambient: float = T_REF


class WheelDrive:
    """State of one robot's two wheel motors, gearbox and supply.

    ``battery`` None: a fixed ``supply`` V. ``thermal`` None: the winding stays at R0
    (a healthy motor warms by less than 1 K at these currents, see docs/physics.md).
    ``coulomb`` N m: the gearbox's Coulomb friction and ``rolling`` (left, right) N m: each
    wheel's rolling resistance ``C_rr N r`` (set per surface), both folded into the
    velocity motor's torque limit (the viscous part acts in the physics as joint damping). Call
    :meth:`update` once per control period with the wheels' measured speeds, the torques
    the physics applied and the targets: it integrates charge and temperature over the
    elapsed time and returns each wheel's torque limit for the physics' velocity motor.
    """

    __slots__ = ("motor", "battery", "supply", "thermal", "coulomb", "viscous", "rolling",
                 "electronics_current", "charge", "current", "temperature", "housing", "last_update", "knee",
                 "stateful", "_fixed_line")

    def __init__(self, motor: DCMotor, supply: float = 12.0, battery: LinearBattery | None = None,
                 thermal: Thermal | None = None, coulomb: float = 0.0, viscous: float = 0.0,
                 electronics_current: float = 1.0, soc: float = 1.0) -> None:
        self.motor = motor
        self.battery = battery
        self.supply = supply
        self.thermal = thermal
        self.coulomb = coulomb
        self.viscous = viscous
        self.rolling = [0.0, 0.0]  # N m: rolling resistance of (left, right)
        self.electronics_current = electronics_current
        self.charge = (1.0 - soc) * battery.capacity if battery is not None else 0.0  # A s drawn
        self.current = electronics_current  # A drawn from the battery in the last period
        self.temperature = thermal.ambient if thermal is not None else T_REF  # C: winding
        self.housing = self.temperature  # C: motor housing
        self.last_update = 0.0  # s: physics time of the last update
        # True when time matters at rest too (a battery drains, a motor cools)
        self.stateful = battery is not None or thermal is not None
        self.knee = 0.0
        # (Kt/R N m/V, supply V, Ke V s/rad, current limit N m) of a fixed supply and a cold
        # winding, which never change between current limits (None: battery or heating)
        self._fixed_line: tuple[float, float, float, float] | None = None
        self.set_current_limit(motor.max_torque)

    def set_current_limit(self, torque: float) -> None:
        """Give the motor the current limit ``torque`` N m (and update :attr:`knee`: below
        this wheel speed a fixed-supply motor's line exceeds its current limit, so its
        torque limit does not depend on the speed; 0 = always measure)."""
        motor = self.motor = dataclasses.replace(self.motor, max_torque=torque)
        k = motor.kt / motor.resistance
        self.knee = 0.0 if self.stateful or k * self.supply <= torque else \
            (self.supply - torque / k) / motor.ke
        self._fixed_line = None if self.stateful else (k, self.supply, motor.ke, torque)

    def set_soc(self, soc: float) -> None:
        """Start from state of charge ``soc`` (0-1]: the charge already drawn is (1 - soc) C."""
        if self.battery is not None:
            self.charge = (1.0 - soc) * self.battery.capacity

    @property
    def resistance(self) -> float:
        """Winding resistance now (ohm)."""
        return winding_resistance(self.motor.resistance, self.temperature)

    @property
    def voltage(self) -> float:
        """Supply voltage (V) at the last period's current."""
        if self.battery is None:
            return self.supply
        return self.battery.voltage(self.charge, self.current)

    def limits(self, omega: float, target: float, wheel: int = 0) -> float:
        """Velocity-motor torque limit (N m) of wheel ``wheel`` (0 left, 1 right) now: the
        motor's line minus the resisting torques (gearbox Coulomb friction, rolling
        resistance) while driving, plus them while braking (they help)."""
        motor = self.motor
        r = motor.resistance if self.thermal is None else self.resistance
        v = self.supply if self.battery is None else self.battery.voltage(self.charge, self.current)
        push = driving(omega, target)
        tau = motor.line(v, omega, push, r)
        resist = self.coulomb + self.rolling[wheel]
        if push:
            return tau - resist  # < 0: braked (module docstring)
        return tau + resist

    def pair_limits(self, omega_l: float, omega_r: float, target_l: float,
                    target_r: float) -> tuple[float, float]:
        """``(limits(omega_l, target_l, 0), limits(omega_r, target_r, 1))``, N m: both
        wheels of the robot in one call (the supply and the winding evaluated once; the
        same arithmetic, so the same floats)."""
        line = self._fixed_line
        if line is None:
            motor = self.motor
            r = motor.resistance if self.thermal is None else self.resistance
            v = self.supply if self.battery is None else self.battery.voltage(self.charge, self.current)
            k, ke, cap = motor.kt / r, motor.ke, motor.max_torque
        else:
            k, v, ke, cap = line
        coulomb, rolling = self.coulomb, self.rolling
        return (_wheel_limit(k, v, ke, cap, coulomb + rolling[0], omega_l, target_l),
                _wheel_limit(k, v, ke, cap, coulomb + rolling[1], omega_r, target_r))

    def pair_flat_limits(self, previous_l: float, previous_r: float, target_l: float,
                         target_r: float) -> tuple[float, float]:
        """``(flat_limit(previous_l, target_l, 0), flat_limit(previous_r, target_r, 1))``,
        N m, in one call."""
        cap, coulomb, rolling = self.motor.max_torque, self.coulomb, self.rolling
        resist_l, resist_r = coulomb + rolling[0], coulomb + rolling[1]
        if driving(previous_l, target_l):
            left = cap - resist_l
        else:
            left = cap + resist_l
        if driving(previous_r, target_r):
            right = cap - resist_r
        else:
            right = cap + resist_r
        return left, right

    def flat_limit(self, previous: float, target: float, wheel: int = 0) -> float:
        """Torque limit (N m) of a wheel commanded below :attr:`knee` (fixed supply): the
        current limit minus the resisting torques while the command holds or grows in its
        direction (driving), plus them while it falls (braking; the braking line is above
        the current limit there). ``previous`` is the last command, rad/s."""
        resist = self.coulomb + self.rolling[wheel]
        cap = self.motor.max_torque
        if driving(previous, target):
            return cap - resist
        return cap + resist

    def update(self, omegas: tuple[float, float], torques: tuple[float, float],
               targets: tuple[float, float], t: float) -> tuple[float, float]:
        """Integrate to physics time ``t`` s at the last period's currents, then the torque
        limits (N m) of (left, right) from the measured wheel speeds (rad/s), the torques
        the physics' motors applied (N m) and the targets (rad/s)."""
        dt = t - self.last_update
        self.last_update = t
        if self.stateful:
            self._integrate(omegas, torques, targets, dt)
        return self.pair_limits(omegas[0], omegas[1], targets[0], targets[1])

    def motor_torque(self, omega: float, applied: float, wheel: int = 0, target: float = 0.0) -> float:
        """Torque (N m) the motor itself delivers: what the physics' velocity motor applied
        plus the resisting torques it overcomes while the wheel turns faster than
        :data:`ROLL_OMEGA` (Coulomb friction, rolling resistance; the viscous friction is
        applied by the physics as joint damping, so ``applied`` already balances it).

        A wheel at rest that its command ``target`` (rad/s) pushes (beyond
        :data:`DRIVE_DEADBAND`): the motor overcomes the resistance before the physics
        applies anything, ``applied + resistance`` up to its line torque; against a
        resistance at or above that torque (a braked wheel: the physics' torque is the brake,
        not the motor) it is stalled at its line torque, so it draws its stall current. A
        wheel at rest that is not pushed: ``applied`` (friction holds, the motor needn't)."""
        resist = self.coulomb + self.rolling[wheel]
        if -ROLL_OMEGA < omega < ROLL_OMEGA:
            if -DRIVE_DEADBAND <= target <= DRIVE_DEADBAND or not driving(omega, target):
                return applied
            line = self.motor.line(self.voltage, omega, True, self.resistance)
            along = applied if target > 0.0 else -applied  # N m toward the target
            delivered = line if line <= resist else min((along if along > 0.0 else 0.0) + resist, line)
            return delivered if target > 0.0 else -delivered
        return applied + math.copysign(resist, omega)

    def _integrate(self, omegas: tuple[float, float], torques: tuple[float, float],
                   targets: tuple[float, float], dt: float) -> None:
        motor, r = self.motor, self.resistance
        tau0 = self.motor_torque(omegas[0], torques[0], 0, targets[0])
        tau1 = self.motor_torque(omegas[1], torques[1], 1, targets[1])
        if self.battery is not None:
            self.charge += self.current * dt
            power = motor.electrical_power(tau0, omegas[0], r) + motor.electrical_power(tau1, omegas[1], r)
            v = self.battery.voltage(self.charge, self.current)
            self.current = battery_current(power, v, self.electronics_current)
        if self.thermal is not None and dt > 0.0:
            i0, i1 = tau0 / motor.kt, tau1 / motor.kt
            heat = 0.5 * (i0 * i0 + i1 * i1) * r  # W per motor (the mean of the two)
            self.temperature, self.housing = thermal_step(self.temperature, self.housing, heat,
                                                          self.thermal, dt)
